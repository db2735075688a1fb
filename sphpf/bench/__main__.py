"""``python -m sphpf.bench``: :func:`sphpf.bench.main`."""

import sys

from sphpf.bench import main

if __name__ == "__main__":  # not on import (the docs' autodoc imports every module)
    sys.exit(main())
