"""NGF in planar shear between two parallel walls.

The bottom wall (``y = 0``) is fixed, the top wall (``y = H``) moves along the
flow; ``gdot = dv/dy``.  With a uniform stress ratio the fluidity equation has
the exact solution ``g = g_loc`` for either boundary condition (paper section
3), which the discrete solve reproduces to rounding.
"""
from __future__ import annotations

import numpy as np

from ngf.errors import ParameterError, check_number
from ngf.continuum.annular import default_points, source_width
from ngf.continuum.fluidity import check_common, check_rheology, solve_on_grid

__all__ = ["solve_planar"]


def solve_planar(H, mu, rheology, A, bc="dirichlet", d=1.0, P=1.0, m=1.0, n=None):
    """Solve NGF across a planar shear cell of gap ``H``.

    Parameters
    ----------
    H : float
        Gap between the walls [d], > 0.
    mu : float, callable or array_like
        Stress ratio [-] (>= 0): a number (uniform), a function ``mu(y)`` of
        the distance from the bottom wall, or values on ``n`` uniform nodes.
    rheology, A, bc, d, P, m, n
        As in :func:`ngf.continuum.solve_annular` (``P`` uniform).

    Returns
    -------
    NGFSolution
        With ``r`` (alias ``y``) the distance from the fixed wall [d] and ``v``
        the velocity (0 at ``y = 0``; ``sol.V = v[-1]``).
    """
    H = check_number("H", H, 0.0, None, lo_open=True)
    check_rheology(rheology)
    A, bc, d, P, m = check_common(A, bc, d, P, m)
    if np.ndim(P) != 0:
        raise ParameterError("P: expected a number for planar shear")
    if n is not None:
        n = check_number("n", n, 3, None, integer=True)
    arr = None
    if not callable(mu) and np.ndim(mu) > 0:
        arr = np.asarray(mu, dtype=float)
        if arr.ndim != 1 or arr.size < 3 or (n is not None and arr.size != n):
            raise ParameterError(f"mu: shape {arr.shape}; expected a 1-D array of n >= 3 values")
        n = arr.size
    elif not callable(mu):
        mu = check_number("mu", mu, 0.0, None)
    hint = 0
    if n is None:
        y0 = np.linspace(0.0, H, 101)
        mu0 = np.broadcast_to(mu(y0) if callable(mu) else mu, y0.shape)
        n, ok = default_points(H, A, d, float(np.max(np.abs(mu0 - rheology.mu_s))),
                               source_width(y0, mu0, rheology.mu_s))
        hint = 0 if ok else 1
    y = np.linspace(0.0, H, n)
    if arr is not None:
        muy = arr
    elif callable(mu):
        muy = np.asarray(mu(y), dtype=float) * np.ones(n)
    else:
        muy = np.full(n, mu)
    if not np.all(np.isfinite(muy)) or np.any(muy < 0):
        raise ParameterError("mu: expected finite values >= 0")
    info = {"H": H, "h": H / (n - 1)}
    return solve_on_grid(y, muy, rheology, A, geometry="planar", bc=bc, d=d, P=P, m=m, info=info,
                         status_hint=hint)
