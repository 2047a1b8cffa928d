"""ngf — from grain properties to the constants of a continuum model.

2D discrete-element simulation of frictional disks in planar and annular shear
cells, coarse-graining, the local inertial rheology mu(I), the nonlocal
granular fluidity (NGF) model and the calibration of its nonlocal amplitude A.

Units are non-dimensional: mean grain diameter d = 1, mean grain mass m = 1,
wall pressure P_w = 1 (time unit sqrt(m/P_w)).
"""
__version__ = "0.2.0"

from ngf.errors import ParameterError  # noqa: E402
from ngf.material import Material  # noqa: E402

#: the sub-packages, imported on first use (`import ngf` stays fast and compiles no kernel)
SUBPACKAGES = ("dem", "measure", "rheology", "continuum", "calibrate", "published", "campaign", "report",
               "metadata", "io")

__all__ = ["__version__", "ParameterError", "Material", *SUBPACKAGES]


def __getattr__(name):
    import importlib

    if name in SUBPACKAGES:
        return importlib.import_module(f"ngf.{name}")
    raise AttributeError(f"module 'ngf' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(SUBPACKAGES))
