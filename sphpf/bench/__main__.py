"""``python -m sphpf.bench``: :func:`sphpf.bench.main`."""

import sys

from sphpf.bench import main

sys.exit(main())
