"""Sphinx configuration of sphpf's documentation site (``sphinx-build -W -b html docs
docs/_build/html``).

MyST Markdown for the pages, so that the repository's Markdown (ARCHITECTURE.md, the studies'
committed reports, the benchmark tables) is included as it is instead of being copied;
numpydoc for the API pages, the docstring convention of the scientific Python projects sphpf
sits beside. The configuration reference is generated from the schemas at every build
(``_ext/config_reference.py``), so it cannot drift from the code.
"""

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # this checkout's sphpf, not an installed copy
sys.path.insert(0, str(DOCS / "_ext"))

project = "sphpf"
author = "the sphpf developers"
copyright = "the sphpf developers"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "config_reference",
    "study_pages",
]

# .rst too: numpydoc loads autosummary, which refuses to run without it
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
# pages that begin with "_" are included into others, never built alone
exclude_patterns = ["_build", "_*.md", "**/_*.md"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = "sphpf"

autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc prose names the types; signatures stay short
numpydoc_show_class_members = False  # dataclass fields are documented by their comments
numpydoc_class_members_toctree = False
