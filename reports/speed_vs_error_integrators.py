"""Report of study ``speed_vs_error_integrators``: study ``speed_vs_error``'s report
(:mod:`speed_vs_error`) on runs of several integrators, each (method, integrator) a curve
and every method's best integrator named.

    python reports/speed_vs_error_integrators.py multirun/speed_vs_error_integrators/<date>
        [more sweep dirs] [--reference 2.1062] [--target MLS-S4] [--time 0.2]
"""

import runpy
from pathlib import Path

if __name__ == "__main__":
    runpy.run_path(str(Path(__file__).with_name("speed_vs_error.py")), run_name="__main__")
