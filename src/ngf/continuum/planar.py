"""NGF in planar shear between two parallel walls.

The bottom wall (``y = 0``) is fixed, the top wall (``y = H``) moves along the
flow; ``gdot = dv/dy``.  With a uniform stress ratio and pressure the fluidity
equation has the exact solution ``g = g_loc`` for any boundary conditions
(paper section 3), which the discrete solve reproduces to rounding.  The
pressure may vary with ``y`` (a number, a function or an array); shear under
gravity, built on this solver, is in :mod:`ngf.continuum.flows`.
"""
from __future__ import annotations

import numpy as np

from ngf.errors import ParameterError, check_number
from ngf.continuum.annular import default_points, source_width
from ngf.continuum.fluidity import check_common, check_rheology, solve_on_grid

__all__ = ["solve_planar"]


def solve_planar(H, mu, rheology, A, *, bc="dirichlet", d=1.0, P=1.0, m=1.0, n=None):
    """Solve NGF across a planar shear cell of gap ``H``.

    Parameters
    ----------
    H : float
        Gap between the walls [d], > 0.
    mu : float, callable or array_like
        Stress ratio [-] (>= 0): a number (uniform), a function ``mu(y)`` of
        the distance from the bottom wall, or values on ``n`` uniform nodes
        from ``y = 0`` to ``H``.
    rheology, A, d, m, n
        As in :func:`ngf.continuum.solve_annular`.
    bc : {"dirichlet", "neumann"} or (bc_at_y0, bc_at_H), optional
        ``g = g_loc`` (default) or ``g' = 0`` at both walls, or one condition
        per wall, each of those or a number (Dirichlet with that ``g``
        [1/time]).
    P : float, callable or array_like, optional
        Pressure [P_w] (> 0, finite): a number (uniform, default 1), a function
        ``P(y)``, or values on the same ``n`` uniform nodes as an array ``mu``
        (or, with a number or function ``mu``, defining those nodes).  It
        enters ``g_loc = sqrt(P/m) I_loc(mu)/mu`` and ``I = gdot sqrt(m/P)``.

    Returns
    -------
    NGFSolution
        With ``r`` (alias ``y``) the distance from the fixed wall [d] and ``v``
        the velocity (0 at ``y = 0``; ``sol.V = v[-1]``).
    """
    H = check_number("H", H, 0.0, None, lo_open=True)
    check_rheology(rheology)
    A, bc, d, P, m = check_common(A, bc, d, P, m, P_callable=True)
    if n is not None:
        n = check_number("n", n, 3, None, integer=True)
    n = nodes_of_arrays(n, mu=mu, P=P)
    if not callable(mu) and np.ndim(mu) == 0:
        mu = check_number("mu", mu, 0.0, None)
    hint = 0
    if n is None:
        n, ok = planar_points(H, mu, rheology.mu_s, A, d)
        hint = 0 if ok else 1
    y = np.linspace(0.0, H, n)
    muy = on_nodes("mu", mu, y)
    if not np.all(np.isfinite(muy)) or np.any(muy < 0):
        raise ParameterError("mu: expected finite values >= 0")
    Py = P if np.ndim(P) == 0 and not callable(P) else positive_profile("P", on_nodes("P", P, y))
    info = {"H": H, "h": H / (n - 1)}
    return solve_on_grid(y, muy, rheology, A, geometry="planar", bc=bc, d=d, P=Py, m=m, info=info,
                         status_hint=hint)


def nodes_of_arrays(n, **values):
    """The node count that the arrays among ``values`` fix (they must agree with each other
    and with ``n``); ``n`` itself if none is an array.  Numbers and callables fix nothing."""
    for name, value in values.items():
        if callable(value) or np.ndim(value) == 0:
            continue
        arr = np.asarray(value, dtype=float)
        if arr.ndim != 1 or arr.size < 3 or (n is not None and arr.size != n):
            what = f"n = {n} nodes" if n is not None else "n >= 3 values"
            raise ParameterError(f"{name}: shape {arr.shape}; expected a 1-D array of {what}")
        n = arr.size
    return n


def on_nodes(name, value, y):
    """A number, a function of ``y`` or an array of values on the nodes ``y``, as an array."""
    if callable(value):
        out = np.asarray(value(y), dtype=float) * np.ones(y.size)
        if out.shape != y.shape:
            raise ParameterError(f"{name}: the function returned shape {out.shape}; expected {y.shape}")
        return out
    if np.ndim(value) == 0:
        return np.full(y.size, float(value))
    return np.asarray(value, dtype=float)


def positive_profile(name, values):
    """``values`` if they are all finite and > 0, else ParameterError."""
    if not np.all(np.isfinite(values)) or np.any(values <= 0):
        bad = values[~(np.isfinite(values) & (values > 0))][0]
        raise ParameterError(f"{name} = {float(bad)!r} in the profile: expected finite values > 0")
    return values


def planar_points(H, mu, mu_s, A, d):
    """Default node count over a planar gap ``H`` for ``mu`` a number or a function of ``y``
    (sampled on 101 points); see :func:`ngf.continuum.annular.default_points`."""
    y0 = np.linspace(0.0, H, 101)
    mu0 = np.broadcast_to(mu(y0) if callable(mu) else mu, y0.shape)
    return default_points(H, A, d, float(np.max(np.abs(mu0 - mu_s))), source_width(y0, mu0, mu_s))
