"""NGF in the prediction geometries: planar shear under gravity and the vertical chute.

Both are steady flows whose stress is fixed by statics, so that NGF stays
one-dimensional (SPEC section 11; ``docs/continuum.md`` section 5).  Both use
the planar metric of :mod:`ngf.continuum.fluidity` (``w = 1``).

Planar shear under gravity (:func:`solve_gravity_shear`)
    Fixed rough wall at ``y = 0``, pressure-controlled wall at ``y = H`` driven
    along ``x``, gravity towards ``y = 0``.  Shear stress ``tau`` uniform,
    pressure ``P(y) = P_top + weight (H - y)/H`` (a layer of uniform density
    whose weight per unit length is ``weight``) or a given profile, so
    ``mu(y) = tau/P(y)`` is largest at the top.  The local law flows only in
    the top layer where ``mu > mu_s``, of depth
    ``H (P_top/weight)(mu_top/mu_s - 1)``; NGF creeps below it with
    ``xi(y) = A d / sqrt(mu_s - mu(y))``.  ``v(0) = 0``, ``sol.V = v[-1]``.

Vertical chute (:func:`solve_chute`)
    Fixed walls at ``x = 0`` and ``x = W``, gravity along the walls.  ``P``
    uniform, ``tau(x)`` linear and zero at the centre, so
    ``mu(x) = mu_w |1 - 2x/W|``.  The local law leaves a rigid plug of width
    ``W mu_s/mu_w`` and does not flow at all for ``mu_w <= mu_s``.  The
    velocity is along gravity, 0 at the walls and largest at the centre:
    ``v(x) = int_0^x sign(W/2 - s) gdot(s) ds``, ``sol.V = v[n // 2]``.

Measured profiles (:func:`solve_gravity_shear_profile`,
:func:`solve_chute_profile`) take ``mu`` and ``P`` on a DEM grid and
interpolate them onto a uniform solver grid, as
:func:`ngf.continuum.solve_annular_profile` does.

The steady equation flows wherever ``mu > mu_s`` somewhere, however narrow the
chute; the threshold of flow needs the dynamic form of NGF and is in
:mod:`ngf.continuum.stability`.

Examples
--------
>>> from ngf.rheology import LocalRheology
>>> loc = LocalRheology(mu_s=0.265, mu0=0.27, b=1.45, C=0.025)
>>> sol = solve_gravity_shear(40.0, 0.30, loc, 0.8, weight=0.5)
>>> round(sol.info["yield_depth"], 3)   # 40 (1/0.5)(0.30/0.265 - 1)
10.566
>>> bool(sol.g[0] == 0 and sol.g[sol.y.size // 2] > 0)   # creep below the yield depth
True
>>> sol = solve_chute(40.0, 0.35, loc, 0.8)
>>> sol.info["geometry"], round(sol.info["plug_width"], 3)
('chute', 30.286)
>>> bool(sol.V == sol.v.max() > 0 and sol.v[0] == 0)
True
"""
from __future__ import annotations

import numpy as np

from ngf.errors import ParameterError, check_number
from ngf.continuum.annular import default_points, source_width
from ngf.continuum.fluidity import (NGFSolution, STATUS_MESSAGES, check_common,
                                    check_rheology, integrate_velocity, solution_info,
                                    solve_fields, solve_on_grid)
from ngf.continuum.planar import nodes_of_arrays, on_nodes, planar_points, positive_profile

__all__ = ["solve_gravity_shear", "solve_gravity_shear_profile", "solve_chute",
           "solve_chute_profile", "chute_velocity", "N_MIN"]

#: fewest nodes of the default grids here (odd): narrow cells with a large A, where the
#: spacing rule of :func:`ngf.continuum.default_points` alone gives ~1e2 nodes, stay within
#: 1e-4 of the 4x refined solution (measured: ``docs/continuum.md``)
N_MIN = 401


# ---------------------------------------------------------------- planar shear under gravity
def solve_gravity_shear(H, tau, rheology, A, *, P_top=1.0, weight=0.0, P=None, bc="dirichlet",
                        d=1.0, m=1.0, n=None):
    """Solve NGF in planar shear under gravity (uniform shear stress, pressure rising downwards).

    Parameters
    ----------
    H : float
        Gap between the fixed wall (``y = 0``) and the driven wall (``y = H``) [d], > 0.
    tau : float
        Shear stress [P_w], uniform across the gap (statics), >= 0.
    rheology : LocalRheology
        The local law (``mu_s`` and the inverse ``I(mu)``).
    A : float
        Nonlocal amplitude [-], > 0.
    P_top : float, optional
        Pressure at the driven wall ``y = H`` [P_w], > 0 (default 1).
    weight : float, optional
        Weight of the layer per unit length of wall [P_w d / d = P_w], >= 0:
        ``P(y) = P_top + weight (H - y)/H`` (``weight = phi rho_s g H``).
    P : callable or array_like, optional
        A given pressure profile [P_w] instead (then ``P_top`` and ``weight``
        keep their defaults): a function ``P(y)`` or values on ``n`` uniform
        nodes from 0 to ``H``; > 0, finite.
    bc : {"dirichlet", "neumann"} or (bc_at_y0, bc_at_H), optional
        Fluidity wall conditions (``g = g_loc``, ``g' = 0``, or a number: ``g``
        at that wall [1/time]); default ``g = g_loc`` at both walls.
    d, m : float, optional
        Grain diameter [d] and mass [m].
    n : int, optional
        Grid nodes (uniform, walls included); default from
        :func:`ngf.continuum.default_points`, at least :data:`N_MIN`.

    Returns
    -------
    NGFSolution
        ``r`` (alias ``y``) the distance from the fixed wall [d]; ``mu = tau/P``;
        ``v`` 0 at ``y = 0``, ``sol.V = v[-1]`` the driven wall's speed.
        ``info`` has ``geometry = "gravity-shear"``, ``H, tau, P_top,
        weight, mu_top`` (``tau/P`` at the driven wall) and ``yield_depth``:
        the depth below the driven wall [d] of the layer where ``mu > mu_s``,
        where alone the local law flows (``H`` if it fills the gap).

    Raises
    ------
    ngf.errors.ParameterError
        On invalid input, naming the parameter.
    """
    H, tau, P_top, weight, A, bc, d, m, n = _check_gravity_shear(
        H, tau, rheology, A, P_top=P_top, weight=weight, P=P, bc=bc, d=d, m=m, n=n)
    y, muy, Py, hint = _gravity_shear_grid(H, tau, rheology.mu_s, A, d, n, P_top=P_top,
                                           weight=weight, P=P)
    info = _gravity_shear_info(H, tau, y, muy, Py, rheology.mu_s, P_top=P_top, weight=weight, P=P)
    return solve_on_grid(y, muy, rheology, A, geometry="planar", bc=bc, d=d, P=Py, m=m, info=info,
                         status_hint=hint, flow="gravity-shear")


def _check_gravity_shear(H, tau, rheology, A, *, P_top, weight, P, bc, d, m, n):
    """The inputs of :func:`solve_gravity_shear` checked (ParameterError naming the first bad
    one): ``(H, tau, P_top, weight, A, bc, d, m, n)``, ``n`` fixed by an array ``P``."""
    H = check_number("H", H, 0.0, None, lo_open=True)
    tau = check_number("tau", tau, 0.0, None)
    check_rheology(rheology)
    P_top = check_number("P_top", P_top, 0.0, None, lo_open=True)
    weight = check_number("weight", weight, 0.0, None)
    A, bc, d, _, m = check_common(A, bc, d, 1.0, m)
    n = _check_n(n)
    if P is not None:
        if weight != 0.0 or P_top != 1.0:
            raise ParameterError(f"P = {_short(P)}: give a pressure profile P, or P_top and weight, "
                                 f"not both (P_top = {P_top!r}, weight = {weight!r})")
        if not callable(P) and np.ndim(P) == 0:
            raise ParameterError(f"P = {P!r}: expected a function P(y) or an array of values on the "
                                 "nodes; a uniform pressure is P_top")
        n = nodes_of_arrays(n, P=P)
    return H, tau, P_top, weight, A, bc, d, m, n


def _gravity_shear_grid(H, tau, mu_s, A, d, n, *, P_top, weight, P):
    """The solver grid of shear under gravity: ``(y, mu, P, hint)``, the nodes from 0 to ``H``
    (``n``, or the default grid: at least :data:`N_MIN`), ``mu = tau/P`` and the pressure on
    them (the number ``P_top`` where uniform), the status hint (1: the default ``n`` capped)."""
    def pressure(y):
        """P [P_w] at ``y``."""
        if P is None:
            return P_top if weight == 0.0 else P_top + weight * (H - y) / H
        return positive_profile("P", on_nodes("P", P, y))

    hint = 0
    if n is None:
        mu_of_y = tau / P_top if P is None and weight == 0.0 else (lambda y: tau / pressure(y))
        n, ok = planar_points(H, mu_of_y, mu_s, A, d)
        n = max(n, N_MIN)
        hint = 0 if ok else 1
    y = np.linspace(0.0, H, n)
    Py = pressure(y)
    muy = np.full(n, tau / Py) if np.ndim(Py) == 0 else tau / Py
    return y, muy, Py, hint


def _gravity_shear_info(H, tau, y, mu, P_y, mu_s, *, P_top, weight, P):
    """The geometry's entries of :func:`solve_gravity_shear`'s ``info``, the yield depth among
    them (from the statics for ``P_top, weight``; measured on the grid for a profile ``P``)."""
    mu_top = float(mu[-1])
    if P is None:
        if mu_top <= mu_s:
            depth = 0.0
        elif weight == 0.0 or mu_s == 0.0:
            depth = H
        else:
            depth = min(H, H * (P_top / weight) * (mu_top / mu_s - 1.0))
    else:
        depth = source_width(y, mu, mu_s)
    return {"H": H, "h": H / (y.size - 1), "tau": tau, "P_top": P_top if P is None else float(P_y[-1]),
            "weight": weight if P is None else float(P_y[0] - P_y[-1]), "mu_top": mu_top,
            "yield_depth": float(depth)}


def solve_gravity_shear_profile(y, mu, rheology, A, *, P=1.0, bc="dirichlet", d=1.0, m=1.0,
                                n=None, walls=None):
    """Solve NGF in shear under gravity for measured ``mu(y)`` and ``P(y)`` (e.g. a DEM run's).

    ``mu`` (and ``P`` if it is an array) are interpolated linearly from the
    points ``y`` onto a uniform solver grid between the walls (held at their
    end values beyond the data); with ``n = len(y)``, a uniform ``y`` and the
    walls at its ends, the solve uses ``y`` itself.

    Parameters
    ----------
    y : array_like, shape (k,)
        Strictly increasing heights [d] (k >= 3), in any origin.
    mu : array_like, shape (k,)
        Stress ratio ``tau/P`` [-] at ``y`` (finite, >= 0).
    rheology, A, bc, d, m
        As in :func:`solve_gravity_shear`.
    P : float or array_like, shape (k,), optional
        Pressure [P_w], uniform or at ``y`` (> 0).
    n : int, optional
        Solver grid nodes; default from :func:`ngf.continuum.default_points`,
        at least :data:`N_MIN`.
    walls : (float, float), optional
        Heights of the fixed and the driven wall [d] in the coordinate of ``y``
        (default ``y[0], y[-1]``).

    Returns
    -------
    NGFSolution
        On the solver grid, ``r`` (alias ``y``) the distance from the fixed
        wall [d]; ``info`` as :func:`solve_gravity_shear` (``tau`` and
        ``weight`` from the interpolated profile: ``mu P`` at the top and
        ``P(0) - P(H)``) plus ``y0``, the fixed wall's height in the
        coordinate of ``y``.
    """
    check_rheology(rheology)
    A, bc, d, _, m = check_common(A, bc, d, 1.0, m)
    mu_s = rheology.mu_s
    s, mus, Ps, n, hint, y0, H = _profile_grid(y, mu, P, mu_s, A, d, n, walls, odd=False)
    Pv = np.broadcast_to(Ps, s.shape)
    info = {"H": H, "h": H / (n - 1), "tau": float(mus[-1] * Pv[-1]), "P_top": float(Pv[-1]),
            "weight": float(Pv[0] - Pv[-1]), "mu_top": float(mus[-1]),
            "yield_depth": source_width(s, mus, mu_s), "y0": y0}
    return solve_on_grid(s, mus, rheology, A, geometry="planar", bc=bc, d=d, P=Ps, m=m, info=info,
                         status_hint=hint, flow="gravity-shear")


# ---------------------------------------------------------------- vertical chute
def solve_chute(W, mu_w, rheology, A, *, P=1.0, bc="dirichlet", d=1.0, m=1.0, n=None, half=True):
    """Solve NGF in a vertical chute: fixed walls at ``x = 0, W``, gravity along them.

    Statics: ``tau(x)`` linear and zero at the centre, so
    ``mu(x) = mu_w |1 - 2x/W|`` with ``mu_w = phi rho_s g W / (2 P)``.

    Parameters
    ----------
    W : float
        Width between the walls [d], > 0.
    mu_w : float
        Stress ratio at the walls [-], > 0.
    rheology, A
        As in :func:`solve_gravity_shear`.
    P : float, callable or array_like, optional
        Pressure [P_w] (> 0): a number (uniform, default 1), a function
        ``P(x)`` or values on the ``n`` uniform nodes from 0 to ``W``.  It
        enters ``g_loc`` and ``I`` only: ``mu(x)`` stays ``mu_w |1 - 2x/W|``
        (for a measured ``tau/P`` use :func:`solve_chute_profile`).  With
        ``half=True`` it must be symmetric about the centre.
    bc : {"dirichlet", "neumann"} or (bc_at_x0, bc_at_W), optional
        The walls' fluidity condition (``g = g_loc``, ``g' = 0``, or a number:
        ``g`` there [1/time]).  With ``half=True`` both walls take the same
        (a pair must have equal entries).
    d, m : float, optional
        Grain diameter [d] and mass [m].
    n : int, optional
        Nodes across the full width (odd, >= 5: a node at the centre);
        default from :func:`ngf.continuum.default_points`, at least
        :data:`N_MIN`, made odd.
    half : bool, optional
        True (default): solve on ``[0, W/2]``, ``bc`` at the wall and ``g' = 0``
        at the centre (by symmetry: the same discrete equations as the full
        width), and mirror.  False: the full width, ``bc`` at both walls (needed
        for a non-symmetric ``P``); for symmetric input the two agree to rounding.

    Returns
    -------
    NGFSolution
        On the full width: ``r`` the distance from the wall at ``x = 0`` [d],
        ``mu = |tau|/P``; ``v`` the velocity along gravity,
        ``v(x) = int_0^x sign(W/2 - s) gdot(s) ds`` (0 at ``x = 0``, largest at
        the centre), ``sol.V = v[n // 2]`` the centre speed.  ``info`` has
        ``geometry = "chute"``, ``W, mu_w, half``, ``plug_width`` (the local
        law's rigid plug, ``W min(1, mu_s/mu_w)``) and ``v_end`` (``v`` at
        ``x = W``: 0 for a symmetric chute, to rounding; not 0 where the
        assumed zero of ``tau`` at ``W/2`` does not fit the input).

    Raises
    ------
    ngf.errors.ParameterError
        On invalid input, naming the parameter.
    """
    W, mu_w, A, bc, d, P, m, n = _check_chute(W, mu_w, rheology, A, P=P, bc=bc, d=d, m=m, n=n,
                                              half=half)
    x, mu, Px, hint = _chute_grid(W, mu_w, P, n, rheology.mu_s, A, d)
    info = _chute_info(W, mu_w, half, x.size, rheology.mu_s)
    if half:
        return _solve_half_chute(x, mu, Px, rheology, A, bc=bc, d=d, m=m, info=info, hint=hint)
    return _solve_full_chute(x, mu, Px, rheology, A, bc=bc, d=d, m=m, info=info, hint=hint)


def _check_chute(W, mu_w, rheology, A, *, P, bc, d, m, n, half):
    """The inputs of :func:`solve_chute` checked (ParameterError naming the first bad one):
    ``(W, mu_w, A, bc, d, P, m, n)``, ``n`` fixed by an array ``P``."""
    W = check_number("W", W, 0.0, None, lo_open=True)
    mu_w = check_number("mu_w", mu_w, 0.0, None, lo_open=True)
    check_rheology(rheology)
    A, bc, d, P, m = check_common(A, bc, d, P, m, P_callable=True)
    if not isinstance(half, (bool, np.bool_)):
        raise ParameterError(f"half = {half!r}: allowed values are True, False")
    _chute_bc(bc, half)  # a half-width solve needs the same condition at both walls
    n = _check_n(n, odd=True)
    n = nodes_of_arrays(n, P=P)
    if n is not None and n % 2 == 0:
        raise ParameterError(f"P: {n} values; the chute needs an odd number of nodes (one at the centre)")
    return W, mu_w, A, bc, d, P, m, n


def _chute_grid(W, mu_w, P, n, mu_s, A, d):
    """The solver grid of the chute: ``(x, mu, P, hint)``, the nodes from 0 to ``W`` (``n``, or
    the default grid: odd, at least :data:`N_MIN`), ``mu = mu_w |1 - 2x/W|`` and the pressure
    on them (a number stays one), the status hint (1: the default ``n`` capped)."""
    hint = 0
    if n is None:
        dmu_max = max(abs(mu_w - mu_s), mu_s)
        w_src = W * max(0.0, 1.0 - mu_s / mu_w)
        n, ok = default_points(W, A, d, dmu_max, w_src)
        n = max(n + 1 - n % 2, N_MIN)
        hint = 0 if ok else 1
    x = np.linspace(0.0, W, n)
    mu = mu_w * np.abs(1.0 - 2.0 * x / W)
    Px = P if np.ndim(P) == 0 and not callable(P) else positive_profile("P", on_nodes("P", P, x))
    return x, mu, Px, hint


def _chute_info(W, mu_w, half, n, mu_s):
    """The geometry's entries of :func:`solve_chute`'s ``info`` on ``n`` nodes (the solve adds
    ``v_end``)."""
    return {"W": W, "mu_w": mu_w, "half": bool(half), "h": W / (n - 1),
            "plug_width": W * min(1.0, mu_s / mu_w) if mu_s > 0 else 0.0}


def solve_chute_profile(x, mu, rheology, A, *, P=1.0, bc="dirichlet", d=1.0, m=1.0, n=None,
                        walls=None):
    """Solve NGF across a chute for measured ``mu(x)`` and ``P(x)`` (e.g. a DEM run's).

    The full width is solved (no symmetry assumed) with ``bc`` at both walls;
    ``mu`` (and ``P`` if it is an array) are interpolated linearly from the
    points ``x`` onto a uniform solver grid between the walls (held at their
    end values beyond the data).  The velocity is
    ``v(x) = int_0^x sign(W/2 - s) gdot(s) ds`` as in :func:`solve_chute`.

    Parameters
    ----------
    x : array_like, shape (k,)
        Strictly increasing positions across the chute [d] (k >= 3), in any origin.
    mu : array_like, shape (k,)
        Stress ratio ``|tau|/P`` [-] at ``x`` (finite, >= 0).
    rheology, A, bc, d, m
        As in :func:`solve_chute`.
    P : float or array_like, shape (k,), optional
        Pressure [P_w], uniform or at ``x`` (> 0).
    n : int, optional
        Solver grid nodes (odd, >= 5); default from
        :func:`ngf.continuum.default_points`, at least :data:`N_MIN`, made odd.
    walls : (float, float), optional
        Positions of the two walls [d] in the coordinate of ``x`` (default
        ``x[0], x[-1]``).

    Returns
    -------
    NGFSolution
        On the solver grid, ``r`` the distance from the first wall [d];
        ``info`` as :func:`solve_chute` (``mu_w`` the mean of the two walls'
        interpolated ``mu``, ``half = False``) plus ``x0``, the first wall's
        position in the coordinate of ``x``.
    """
    check_rheology(rheology)
    A, bc, d, _, m = check_common(A, bc, d, 1.0, m)
    mu_s = rheology.mu_s
    s, mus, Ps, n, hint, x0, W = _profile_grid(x, mu, P, mu_s, A, d, n, walls, odd=True)
    mu_w = 0.5 * float(mus[0] + mus[-1])
    info = {"W": W, "mu_w": mu_w, "half": False, "h": W / (n - 1), "x0": x0,
            "plug_width": W - source_width(s, mus, mu_s)}
    return _solve_full_chute(s, mus, Ps, rheology, A, bc=bc, d=d, m=m, info=info, hint=hint)


def chute_velocity(x, gdot, xc):
    """Velocity along gravity ``v(x) = int_{x[0]}^x sign(xc - s) gdot(s) ds`` [d/time].

    Trapezoidal rule on each side of ``xc``; a cell that contains ``xc`` is
    split there (``gdot`` interpolated linearly), so the kink of
    ``sign(xc - s) gdot`` costs no accuracy: second order.
    """
    h = np.diff(x)
    gm = 0.5 * (gdot[1:] + gdot[:-1])
    left, right = x[1:] <= xc, x[:-1] >= xc
    seg = np.where(left, gm * h, -gm * h)
    for i in np.flatnonzero(~left & ~right):  # x[i] < xc < x[i+1]
        t = (xc - x[i]) / h[i]
        gc = gdot[i] + t * (gdot[i + 1] - gdot[i])
        seg[i] = 0.5 * (gdot[i] + gc) * (xc - x[i]) - 0.5 * (gc + gdot[i + 1]) * (x[i + 1] - xc)
    return np.concatenate(([0.0], np.cumsum(seg)))


def _solve_half_chute(x, mu, P, rheology, A, *, bc, d, m, info, hint):
    """Solve on ``[0, W/2]`` (the wall's ``bc``, ``g' = 0`` at the centre) and mirror.

    The centre's full cell is folded onto its half (the ``"symmetry"`` row of
    :func:`ngf.continuum.fluidity.assemble`): the same discrete equations as the full width.
    """
    n = x.size
    nh = (n + 1) // 2
    Ph = P
    if np.ndim(P) > 0:
        if not np.allclose(P, P[::-1], rtol=1e-10, atol=0.0):
            k = int(np.argmax(np.abs(P - P[::-1])))
            raise ParameterError(f"P = {float(P[k])!r} at x = {float(x[k])!r} but {float(P[-1 - k])!r} at "
                                 f"x = {float(x[-1 - k])!r}: not symmetric about the centre; use half=False")
        Ph = P[:nh]
    fields, st = solve_fields(x[:nh], mu[:nh], rheology, A, geometry="planar",
                              bc=(_chute_bc(bc, True), "symmetry"), d=d, P=Ph, m=m)
    v = integrate_velocity(x[:nh], fields["gdot"], "planar")
    full = {k: np.concatenate((a, a[-2::-1])) for k, a in fields.items() if k != "r"}
    full["v"] = np.concatenate((v, v[-2::-1]))
    status = st if st != 0 else hint
    info = dict(info, v_end=float(full["v"][-1]))
    info = solution_info(info, geometry="chute", bc=bc, A=A, d=d, m=m, n=n, P=P)
    return NGFSolution(status, STATUS_MESSAGES[status], info, r=x, **full)


def _solve_full_chute(x, mu, P, rheology, A, *, bc, d, m, info, hint):
    """Solve across the full width, ``bc`` at both walls, and integrate the velocity along
    gravity (:func:`chute_velocity`, the kink at the centre)."""
    fields, st = solve_fields(x, mu, rheology, A, geometry="planar", bc=bc, d=d, P=P, m=m)
    v = chute_velocity(x, fields["gdot"], 0.5 * (x[0] + x[-1]))
    status = st if st != 0 else hint
    info = dict(info, v_end=float(v[-1]))
    info = solution_info(info, geometry="chute", bc=bc, A=A, d=d, m=m, n=x.size, P=P)
    return NGFSolution(status, STATUS_MESSAGES[status], info, v=v, **fields)


def _chute_bc(bc, half):
    """The wall condition of a half-width solve: ``bc`` itself, or the first of a pair; with
    ``half`` a pair of different conditions is a ParameterError."""
    if isinstance(bc, str):
        return bc
    if half and bc[0] != bc[1]:
        raise ParameterError(f"bc = {bc!r}: half=True needs the same condition at both walls; "
                             "use half=False for different ones")
    return bc[0]


# ---------------------------------------------------------------- shared checks
def _check_n(n, odd=False):
    """A node count checked (an integer >= 3; with ``odd`` odd and >= 5), or None (the default grid)."""
    if n is None:
        return None
    n = check_number("n", n, 5 if odd else 3, None, integer=True)
    if odd and n % 2 == 0:
        raise ParameterError(f"n = {n!r}: the chute needs an odd number of nodes (one at the centre)")
    return n


def _short(value):
    """``value`` for a message: its repr if a number, else ``<function>`` or ``<array>``."""
    return "<function>" if callable(value) else ("<array>" if np.ndim(value) > 0 else repr(value))


def _profile_grid(x, mu, P, mu_s, A, d, n, walls, *, odd):
    """Check a measured profile and put it on the uniform solver grid from its first wall.

    Returns ``(s, mu_s, P_s, n, hint, x0, L)``: nodes ``s`` from 0 to ``L``
    (the distance from the wall at ``x0``), the interpolated ``mu`` and ``P``
    (a number stays one), the node count, the status hint (1: ``n`` capped).
    """
    x = np.asarray(x, dtype=float)
    mu = np.asarray(mu, dtype=float)
    if x.ndim != 1 or x.size < 3 or mu.shape != x.shape:
        raise ParameterError(f"x, mu: shapes {x.shape}, {mu.shape}; expected equal 1-D arrays of >= 3 points")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(mu))):
        raise ParameterError("x, mu: non-finite values; expected finite numbers")
    if np.any(np.diff(x) <= 0):
        raise ParameterError("x: must be strictly increasing")
    if np.any(mu < 0):
        raise ParameterError(f"mu = {float(mu.min())!r}: allowed range is [0, inf)")
    if np.ndim(P) != 0:
        P = np.asarray(P, dtype=float)
        if P.shape != x.shape or not np.all(np.isfinite(P)) or np.any(P <= 0):
            raise ParameterError("P: expected a positive finite number or an array like x")
    else:
        P = check_number("P", P, 0.0, None, lo_open=True)
    n = _check_n(n, odd=odd)
    if walls is None:
        x0, x1 = float(x[0]), float(x[-1])
    else:
        if np.ndim(walls) != 1 or len(walls) != 2:
            raise ParameterError(f"walls = {walls!r}: expected a pair (first wall, second wall) [d]")
        x0 = check_number("walls[0]", walls[0])
        x1 = check_number("walls[1]", walls[1])
        if not x1 > x0:
            raise ParameterError(f"walls = {(x0, x1)!r}: the second wall must lie beyond the first")
    L = x1 - x0
    hint = 0
    if n is None:
        sample = np.interp(np.linspace(x0, x1, 4001), x, mu)
        n, ok = default_points(L, A, d, float(np.max(np.abs(sample - mu_s))),
                               float(np.mean(sample > mu_s) * L))
        n = max(n, N_MIN)
        if odd:
            n += 1 - n % 2
        hint = 0 if ok else 1
    h = np.diff(x)
    if n == x.size and (x0, x1) == (x[0], x[-1]) and np.allclose(h, h[0], rtol=1e-12, atol=0):
        return x - x0, mu, P, n, hint, x0, L
    s = np.linspace(0.0, L, n)
    mus = np.interp(s + x0, x, mu)
    Ps = P if np.ndim(P) == 0 else np.interp(s + x0, x, P)
    return s, mus, Ps, n, hint, x0, L
