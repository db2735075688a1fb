"""The manifest of :mod:`sphpf.precompile`: the outermost Numba kernels the default job
compiles on an empty cache, in the order it compiles them (module, function, argument
types), one a line.

    python benchmarks/precompile_manifest.py [--out sphpf/precompile.txt]

The job runs in a scratch folder with an empty ``NUMBA_CACHE_DIR`` and no background
compiler (about a minute). Rerun it when a kernel of the default job changes its name or
its arguments; ``pytest -m slow tests/test_precompile.py`` tells when.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# the child: compose the default config as `python -m sphpf.run` does, run it with a
# listener on Numba's compile events, write the outermost ones
CHILD = """
import sys
from pathlib import Path
from hydra import compose, initialize_config_dir
from numba.core import event
import sphpf.run as entry
from sphpf.runner import run

seen, depth = [], [0]

class Outermost(event.Listener):
    def on_start(self, ev):
        if depth[0] == 0:
            function = ev.data["dispatcher"].py_func
            item = (function.__module__, function.__qualname__, repr(ev.data["args"]))
            if item not in seen:
                seen.append(item)
        depth[0] += 1

    def on_end(self, ev):
        depth[0] -= 1

with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
    config = entry.to_config(compose(config_name="config"))
with event.install_listener("numba:compile", Outermost()):
    run(config, Path("run"))
Path(sys.argv[1]).write_text(
    "# the default job's outermost Numba kernels in the order it compiles them "
    "(benchmarks/precompile_manifest.py)\\n" + "".join(f"{m} {f} {s}\\n" for m, f, s in seen))
"""


def record(out: Path) -> None:
    with tempfile.TemporaryDirectory() as scratch:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(scratch) / "numba"),
               "SPHPF_PRECOMPILE": "0", "PYTHONPATH": str(REPO)}
        # in the scratch folder, so that the job's caches and outputs land there
        subprocess.run([sys.executable, "-c", CHILD, str(out.resolve())], env=env,
                       cwd=scratch, check=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "sphpf" / "precompile.txt")
    record(parser.parse_args().out)


if __name__ == "__main__":
    main()
