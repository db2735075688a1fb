"""sphpf: meshfree SPH phase-field simulation of dendritic solidification.

The method is the SPH-PFM of Ghoneim (J. Comput. Phys. 2019): fixed particles carry
meshfree interpolants (normalized SPH kernels, radial basis functions or moving least
squares) built once, the Laplacian is Brookshaw's first-derivative form (Eq. 22) and the
phase field is stepped only in a narrow band around the interface.

The library is usable without Hydra; ``python -m sphpf.run`` is the configurable entry point.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("sphpf")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0+unknown"


class SphpfError(Exception):
    """Base of the errors sphpf reports to a user as one line (no traceback)."""


class ConfigError(SphpfError, ValueError):
    """A configuration value is out of range or inconsistent; the message names the key."""


class NumericalError(SphpfError, RuntimeError):
    """A numerical construction failed (ill-conditioned system, unstable step, blow-up)."""


class RunInterrupted(SphpfError):
    """The user stopped a run (Ctrl-C); its result file holds the last good record.

    ``result`` carries the solver's partial result where one exists."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result
