"""NGF in the annular (Couette) cell: axisymmetric solve, general mu(r), wall-speed root-find.

Geometry (SPEC sections 4, 7): inner wall of radius ``R`` turning with
tangential speed ``V``, fixed outer wall at ``Ro``; stress ratio from torque
balance (paper Eq. 6) ``mu(r) = mu_wall (R/r)^2`` with ``mu_wall = S_w/P_w``
and uniform pressure ``P``.  See :mod:`ngf.continuum.fluidity` for the
equation and its discretisation.
"""
from __future__ import annotations

import math

import numpy as np

from ngf.errors import ParameterError, check_number
from ngf.continuum.fluidity import NGFSolution, check_common, check_rheology, solve_on_grid

__all__ = ["solve_annular", "solve_annular_profile", "solve_annular_velocity", "default_points",
           "annulus_scales", "source_width", "H_OVER_XI", "H_OVER_W", "H_MAX", "N_MAX"]

#: default grid spacing as a fraction of the smallest cooperativity length
H_OVER_XI = 0.015
#: default grid spacing as a fraction of the width of the flowing (mu > mu_s) layer
H_OVER_W = 0.06
#: largest default grid spacing [d]
H_MAX = 0.1
#: most grid points the default grid will use (beyond it: status 1)
N_MAX = 200_001


def default_points(L, A, d, dmu_max, w_src=None, *, h_over_xi=H_OVER_XI, h_over_w=H_OVER_W,
                   h_max=H_MAX, n_max=N_MAX):
    """Number of nodes of the default uniform grid over a gap ``L`` [d].

    The spacing is ``h = min(h_max d, h_over_xi * xi_min, h_over_w * w_src)``
    with the smallest cooperativity length ``xi_min = A d / sqrt(dmu_max)``
    (``dmu_max`` the largest ``|mu - mu_s|`` in the gap) and ``w_src`` the width
    of the region where ``mu > mu_s`` (the fluidity source).  The constants
    were measured over Table 2 materials, ``R = 25..100``, ``A`` from 0.1 to 3
    times the published value, ``mu_wall - mu_s`` from 0.005 to 0.8, both
    boundary conditions: the largest relative error of ``g`` where
    ``I > 1e-6`` was 6.5e-5 (target 1e-4; see ``docs/continuum.md``).

    Returns
    -------
    n : int
        Node count (>= 3).
    resolved : bool
        False if ``n`` was capped at ``n_max`` (the target spacing not reached).
    """
    h = h_max * d
    if dmu_max > 0:
        h = min(h, h_over_xi * A * d / math.sqrt(dmu_max))
    if w_src is not None and w_src > 0:
        h = min(h, h_over_w * w_src)
    n = int(math.ceil(L / h)) + 1
    if n > n_max:
        return int(n_max), False
    return max(n, 3), True


def annulus_scales(R, Ro, mu_wall, mu_s):
    """(largest |mu - mu_s|, width of the layer with mu > mu_s) for mu = mu_wall (R/r)^2: with
    :func:`default_points`, the grid :func:`solve_annular` takes by default (and
    :func:`ngf.calibrate.fit_A` for its curves)."""
    dmu_max = max(abs(mu_wall - mu_s), abs(mu_s - mu_wall * (R / Ro) ** 2))
    if mu_wall <= mu_s:
        w = 0.0
    elif mu_s <= 0:
        w = Ro - R
    else:
        w = min(R * math.sqrt(mu_wall / mu_s), Ro) - R
    return dmu_max, w


def source_width(r, mu, mu_s, samples=4001):
    """Total length [d] of ``{r : mu(r) > mu_s}`` for a profile (linear interpolation)."""
    x = np.linspace(r[0], r[-1], samples)
    return float(np.mean(np.interp(x, r, mu) > mu_s) * (r[-1] - r[0]))


def _check_geometry(R, Ro):
    """The wall radii checked: ``0 < R < Ro``."""
    R = check_number("R", R, 0.0, None, lo_open=True)
    Ro = check_number("Ro", Ro, 0.0, None, lo_open=True)
    if not Ro > R:
        raise ParameterError(f"Ro = {Ro!r}: must exceed R = {R!r} (allowed range is ({R!r}, inf))")
    return R, Ro


def _check_n(n):
    """A node count checked (an integer >= 3), or None (the default grid)."""
    if n is None:
        return None
    return check_number("n", n, 3, None, integer=True)


def solve_annular(R, Ro, mu_wall, rheology, A, *, bc="dirichlet", d=1.0, P=1.0, m=1.0, n=None):
    """Solve NGF in an annulus with the torque-balance stress ``mu = mu_wall (R/r)^2``.

    Parameters
    ----------
    R, Ro : float
        Inner and outer wall radii [d], ``0 < R < Ro``.
    mu_wall : float
        Stress ratio at the inner wall, ``S_w / P`` [-], > 0.
    rheology : LocalRheology
        The local law (``mu_s`` and the inverse ``I(mu)``).
    A : float
        Nonlocal amplitude [-], > 0.
    bc : {"dirichlet", "neumann"}, optional
        ``g = g_loc`` (default) or ``g' = 0`` at both walls.
    d : float, optional
        Grain diameter [d] (the length in ``xi = A d / sqrt(|mu - mu_s|)``).
    P : float, optional
        Pressure [P_w], uniform.
    m : float, optional
        Grain mass [m].
    n : int, optional
        Number of grid nodes (uniform, walls included).  Default: from
        :func:`default_points` (converged to 1e-4 relative where I > 1e-6).

    Returns
    -------
    NGFSolution
        Arrays ``r, mu, g, g_loc, I, v`` (and ``P, xi, gdot``), ``status``,
        ``message``, ``success``, ``info``.  ``v`` is the tangential velocity,
        0 at ``Ro``; ``sol.V = v[0]`` is the inner-wall speed.

    Raises
    ------
    ngf.errors.ParameterError
        On invalid input (non-finite, ``A <= 0``, ``mu_wall <= 0``, ``Ro <= R``,
        bad ``bc``...).  Numerical trouble is reported in ``status`` instead.

    Examples
    --------
    >>> from ngf.rheology import LocalRheology
    >>> loc = LocalRheology(mu_s=0.265, mu0=0.27, b=1.45, C=0.025)
    >>> sol = solve_annular(R=25.0, Ro=75.0, mu_wall=0.40, rheology=loc, A=0.80)
    >>> sol.success, float(sol.r[0]), float(sol.r[-1])
    (True, 25.0, 75.0)
    >>> bool(sol.v[0] > 0 and sol.v[-1] == 0)
    True
    """
    R, Ro = _check_geometry(R, Ro)
    mu_wall = check_number("mu_wall", mu_wall, 0.0, None, lo_open=True)
    check_rheology(rheology)
    A, bc, d, P, m = check_common(A, bc, d, P, m)
    n = _check_n(n)
    return _solve(R, Ro, mu_wall, rheology, A, bc=bc, d=d, P=P, m=m, n=n)


def _solve(R, Ro, mu_wall, rheology, A, *, bc, d, P, m, n):
    """:func:`solve_annular` on checked inputs (``n`` None: the default grid)."""
    mu_s = rheology.mu_s
    hint = 0
    if n is None:
        dmu_max, w = annulus_scales(R, Ro, mu_wall, mu_s)
        n, ok = default_points(Ro - R, A, d, dmu_max, w)
        hint = 0 if ok else 1
    r = np.linspace(R, Ro, n)
    mu = mu_wall * (R / r) ** 2
    info = {"R": R, "Ro": Ro, "mu_wall": mu_wall, "h": (Ro - R) / (n - 1)}
    return solve_on_grid(r, mu, rheology, A, geometry="annular", bc=bc, d=d, P=P, m=m, info=info,
                         status_hint=hint)


def solve_annular_profile(r, mu, rheology, A, *, bc="dirichlet", d=1.0, P=1.0, m=1.0, n=None):
    """Solve NGF in an annulus for a given (e.g. measured) stress-ratio profile.

    ``mu`` (and ``P`` if it is an array) are interpolated linearly from the
    points ``r`` onto a uniform solver grid spanning ``[r[0], r[-1]]`` (the
    walls).  With ``n = len(r)`` and a uniform ``r`` the solve uses ``r``
    itself.

    Parameters
    ----------
    r : array_like, shape (k,)
        Strictly increasing radii [d] (k >= 3), ``r[0] > 0``; the walls are
        ``r[0]`` and ``r[-1]``.
    mu : array_like, shape (k,)
        Stress ratio ``tau/P`` [-] at ``r`` (finite, >= 0).
    rheology, A, bc, d, m
        As in :func:`solve_annular`.
    P : float or array_like, shape (k,)
        Pressure [P_w], uniform or a profile at ``r`` (> 0).
    n : int, optional
        Solver grid nodes; default from :func:`default_points`.

    Returns
    -------
    NGFSolution
        On the solver grid (``info`` has ``R = r[0]``, ``Ro = r[-1]``,
        ``mu_wall = mu`` interpolated at ``R``).
    """
    r, mu, P = _check_profile(r, mu, rheology, P)
    A, bc, d, P, m = check_common(A, bc, d, P, m)
    n = _check_n(n)
    hint = 0
    if n is None:
        n, ok = default_points(r[-1] - r[0], A, d, float(np.max(np.abs(mu - rheology.mu_s))),
                               source_width(r, mu, rheology.mu_s))
        hint = 0 if ok else 1
    x, mux, Px = _profile_on_grid(r, mu, P, n)
    info = {"R": float(r[0]), "Ro": float(r[-1]), "mu_wall": float(mux[0]),
            "h": float((r[-1] - r[0]) / (n - 1))}
    return solve_on_grid(x, mux, rheology, A, geometry="annular", bc=bc, d=d, P=Px, m=m, info=info,
                         status_hint=hint)


def _check_profile(r, mu, rheology, P):
    """``r, mu`` (and an array ``P``) of :func:`solve_annular_profile` as float arrays, checked;
    ParameterError naming the first bad one (``r, mu``, then ``rheology``, then ``P``)."""
    r = np.asarray(r, dtype=float)
    mu = np.asarray(mu, dtype=float)
    if r.ndim != 1 or r.size < 3 or mu.shape != r.shape:
        raise ParameterError(f"r, mu: shapes {r.shape}, {mu.shape}; expected equal 1-D arrays of >= 3 points")
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(mu))):
        raise ParameterError("r, mu: non-finite values; expected finite numbers")
    if r[0] <= 0 or np.any(np.diff(r) <= 0):
        raise ParameterError(f"r: must be strictly increasing with r[0] > 0 (r[0] = {r[0]!r})")
    if np.any(mu < 0):
        raise ParameterError(f"mu = {float(mu.min())!r}: allowed range is [0, inf)")
    check_rheology(rheology)
    if np.ndim(P) != 0:
        P = np.asarray(P, dtype=float)
        if P.shape != r.shape or not np.all(np.isfinite(P)) or np.any(P <= 0):
            raise ParameterError("P: expected a positive finite number or an array like r")
    return r, mu, P


def _profile_on_grid(r, mu, P, n):
    """``(x, mu, P)`` on the uniform solver grid of ``n`` nodes over ``[r[0], r[-1]]``: ``r``
    itself if it is that grid, else ``mu`` (and an array ``P``) interpolated linearly."""
    h = np.diff(r)
    if n == r.size and np.allclose(h, h[0], rtol=1e-12, atol=0):
        return r, mu, P
    x = np.linspace(r[0], r[-1], n)
    mux = np.interp(x, r, mu)
    Px = P if np.ndim(P) == 0 else np.interp(x, r, P)
    return x, mux, Px


def solve_annular_velocity(R, Ro, V, rheology, A, *, bc="dirichlet", d=1.0, P=1.0, m=1.0, n=None,
                           rtol=1e-10, mu_max=None):
    """Find the inner-wall stress ratio for which the inner wall moves at ``V``.

    Solves ``v(R; mu_wall) = V`` for ``mu_wall`` by Brent's method (each
    evaluation one :func:`solve_annular`).  ``v(R)`` is 0 for ``mu_wall <=
    mu_s`` and increases with ``mu_wall``; the upper end of the bracket is
    doubled from ``mu_s`` until it passes ``V``.  The grid is fixed during the
    search (the default grid of the upper bracket end), so the returned
    solution satisfies ``|v(R) - V| <= rtol V`` on its own grid.

    Parameters
    ----------
    R, Ro, rheology, A, bc, d, P, m, n
        As in :func:`solve_annular`.
    V : float
        Inner-wall tangential speed [d sqrt(P_w/m)], > 0.
    rtol : float, optional
        Relative tolerance on ``v(R)`` (default 1e-10).
    mu_max : float, optional
        Largest ``mu_wall`` to try (default ``mu_s + 100``); not reaching
        ``V`` below it is reported as ``status = 2``.

    Returns
    -------
    NGFSolution
        The solution at the root; ``info["mu_wall"]`` is the root, and
        ``info["V_target"]``, ``info["nfev"]`` record the search.  Status 2
        (``success`` False) if no bracket or no convergence.
    """
    R, Ro = _check_geometry(R, Ro)
    V = check_number("V", V, 0.0, None, lo_open=True)
    check_rheology(rheology)
    A, bc, d, P, m = check_common(A, bc, d, P, m)
    n = _check_n(n)
    rtol = check_number("rtol", rtol, 1e-15, 1e-2)
    mu_s = rheology.mu_s
    mu_max = mu_s + 100.0 if mu_max is None else check_number("mu_max", mu_max, mu_s, None, lo_open=True)
    speed = _WallSpeed(R, Ro, rheology, A, bc=bc, d=d, P=P, m=m)
    lo, hi, nn, sol, failure = _bracket(speed, V, mu_max, n)
    if failure is not None:
        return _relabelled(sol, 2, failure, V, speed.nfev)
    try:
        root, res = _find_root(speed, V, lo, hi, nn)
        if n is None:
            root, res, nn = _refine_root(speed, V, root, res, hi, nn)
    except ValueError as exc:  # no sign change (should not happen)
        return _relabelled(sol, 2, f"root bracket lost: {exc}", V, speed.nfev)
    sol = speed.solve(root, nn)
    status, message = sol.status, sol.message
    if not res.converged or abs(sol.V - V) > rtol * V:
        status, message = 2, (f"root-find did not reach rtol = {rtol!r}: v(R) = {sol.V!r}, "
                              f"V = {V!r} ({res.flag})")
    return _relabelled(sol, status, message, V, speed.nfev)


class _WallSpeed:
    """The annulus of :func:`solve_annular_velocity` solved at a given inner-wall stress ratio on
    a given grid; ``nfev`` counts the solves."""

    def __init__(self, R, Ro, rheology, A, **options):
        self.R, self.Ro, self.rheology, self.A = R, Ro, rheology, A
        self.options = options  # bc, d, P, m, checked
        self.nfev = 0

    def solve(self, mu_wall, n):
        """The solution at ``mu_wall`` on ``n`` nodes."""
        self.nfev += 1
        return _solve(self.R, self.Ro, mu_wall, self.rheology, self.A, n=n, **self.options)

    def excess(self, mu_wall, n, V):
        """``v(R) - V`` at ``mu_wall`` on ``n`` nodes: the function whose root is sought."""
        return self.solve(mu_wall, n).V - V

    def grid_n(self, mu_wall):
        """The default node count at ``mu_wall``."""
        return _solve_grid_n(self.R, self.Ro, mu_wall, self.rheology.mu_s, self.A, self.options["d"])


def _bracket(speed, V, mu_max, n):
    """Bracket the root of ``v(R) = V``: the upper end stepped up from ``mu_s`` (the step doubled
    each time) until ``v(R) >= V``, on ``n`` nodes or (None) the upper end's default grid.

    Returns ``(lo, hi, nn, sol, failure)``: the bracket, its grid, the last solution and None,
    or the reason (a message) why there is no bracket below ``mu_max``.
    """
    mu_s = speed.rheology.mu_s
    lo = mu_s if mu_s > 0 else 1e-12
    step = max(0.05, 0.25 * mu_s)
    hi = lo + step
    while True:
        nn = n
        if nn is None:
            nn = speed.grid_n(hi)
        sol = speed.solve(hi, nn)
        if not sol.success:
            return lo, hi, nn, sol, f"solve failed at mu_wall = {hi!r}: {sol.message}"
        if sol.V >= V:
            return lo, hi, nn, sol, None
        lo = hi
        step *= 2.0
        if hi >= mu_max:
            return lo, hi, nn, sol, f"inner-wall speed {sol.V:.6g} < V = {V!r} even at mu_wall = {hi!r}"
        hi = min(hi + step, mu_max)


def _find_root(speed, V, lo, hi, nn):
    """Brent's method for ``v(R; mu_wall) = V`` in ``[lo, hi]`` on ``nn`` nodes:
    ``(root, RootResults)``; ValueError if ``v(R) - V`` does not change sign."""
    from scipy.optimize import brentq

    return brentq(speed.excess, lo, hi, args=(nn, V), xtol=1e-15, rtol=4 * np.finfo(float).eps,
                  maxiter=200, full_output=True, disp=False)


def _refine_root(speed, V, root, res, hi, nn):
    """The layer ``mu > mu_s`` is thinner at the root than at the bracket end ``hi``: if the
    root's default grid is finer than ``nn``, bracket the root again on it and polish it there.

    Returns ``(root, res, nn)``, unchanged if ``nn`` nodes suffice.
    """
    mu_s = speed.rheology.mu_s
    nn2 = max(nn, speed.grid_n(root))
    if nn2 <= nn:
        return root, res, nn
    nn = nn2
    a, b = root * (1 - 1e-3), min(root * (1 + 1e-3), hi)
    a = max(a, mu_s)
    while speed.excess(a, nn, V) > 0 and a > mu_s:
        a = max(mu_s, root - 4 * (root - a))
    while speed.excess(b, nn, V) < 0:
        b = b + 4 * (b - root)
    root, res = _find_root(speed, V, a, b, nn)
    return root, res, nn


def _solve_grid_n(R, Ro, mu_wall, mu_s, A, d):
    """The node count of the default grid of :func:`solve_annular` at ``mu_wall``."""
    return default_points(Ro - R, A, d, *annulus_scales(R, Ro, mu_wall, mu_s))[0]


def _relabelled(sol, status, message, V, nfev):
    """``sol`` with ``status`` and ``message``, and the search's ``V_target, nfev`` in its info."""
    info = dict(sol.info, V_target=V, nfev=nfev)
    return NGFSolution(status, message, info, **{k: getattr(sol, k) for k in NGFSolution._arrays})

