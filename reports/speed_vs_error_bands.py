"""Report of study ``speed_vs_error_bands``: study ``speed_vs_error``'s report
(:mod:`speed_vs_error`) on narrow-band runs, each (method, band) a curve over the band's
spacing, beside the full-domain runs of any further sweep directory given.

    python reports/speed_vs_error_bands.py multirun/speed_vs_error_bands/<date>
        [more sweep dirs] [--reference 2.1062] [--target MLS-S4] [--time 0.2]
"""

import runpy
from pathlib import Path

if __name__ == "__main__":
    runpy.run_path(str(Path(__file__).with_name("speed_vs_error.py")), run_name="__main__")
