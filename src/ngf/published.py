"""The paper's calibrated continuum parameters (Table 2, SPEC section 9).

Each record holds the surface friction of the grains ``mu_surf``, the
calibrated nonlocal amplitude ``A`` and the local-rheology parameters
``mu_s, mu0, b, C`` of Eq. 5.  All dimensionless.
"""
from __future__ import annotations

from ngf.errors import ParameterError
from ngf.rheology import LocalRheology

__all__ = ["table2", "MU_SURF_VALUES", "I_WINDOW", "record", "local_rheology", "nonlocal_amplitude"]

#: the paper's calibration window of the inertial number, I in [5·10⁻⁴, 5·10⁻²] (SPEC §8): the
#: points A is fitted on, and the default of every I range in ngf (``calibration.I_range``,
#: ``fit_A``, ``ngf fit A --i-range``, the windows shaded in the figures)
I_WINDOW = (5e-4, 5e-2)

_TABLE2 = (
    # mu_surf, A,    mu_s,  mu0,   b,    C
    (0.8,   0.84, 0.290, 0.300, 1.50, 0.014),
    (0.4,   0.80, 0.265, 0.270, 1.45, 0.025),
    (0.2,   0.85, 0.245, 0.250, 1.35, 0.020),
    (0.1,   0.83, 0.205, 0.215, 1.35, 0.033),
    (0.05,  0.97, 0.170, 0.200, 1.20, 0.025),
    (0.025, 1.03, 0.145, 0.185, 1.20, 0.022),
    (0.0,   1.05, 0.106, 0.160, 1.25, 0.011),
)
_KEYS = ("mu_surf", "A", "mu_s", "mu0", "b", "C")

#: the surface frictions of Table 2, in the paper's order
MU_SURF_VALUES = tuple(row[0] for row in _TABLE2)


def table2():
    """The paper's Table 2 as a list of records.

    Returns
    -------
    list of dict
        One dict per surface friction (paper order, 0.8 down to 0), keys
        ``mu_surf, A, mu_s, mu0, b, C``.  A fresh copy on every call.

    Examples
    --------
    >>> rows = table2()
    >>> rows[1]["mu_surf"], rows[1]["A"]
    (0.4, 0.8)
    """
    return [dict(zip(_KEYS, row)) for row in _TABLE2]


def record(mu_surf):
    """The Table 2 record of one surface friction.

    Raises
    ------
    ngf.errors.ParameterError
        If ``mu_surf`` is not one of :data:`MU_SURF_VALUES` (within 1e-9).
    """
    try:
        x = float(mu_surf)
    except (TypeError, ValueError):
        x = None
    if x is not None:
        for row in _TABLE2:
            if abs(row[0] - x) <= 1e-9:
                return dict(zip(_KEYS, row))
    allowed = ", ".join(f"{v:g}" for v in MU_SURF_VALUES)
    raise ParameterError(f"mu_surf = {mu_surf!r}: not in the paper's Table 2; allowed values are {allowed}")


def local_rheology(mu_surf):
    """The :class:`~ngf.rheology.LocalRheology` of Table 2 for ``mu_surf``."""
    return LocalRheology.from_dict(record(mu_surf))


def nonlocal_amplitude(mu_surf):
    """The calibrated nonlocal amplitude ``A`` of Table 2 for ``mu_surf``."""
    return record(mu_surf)["A"]
