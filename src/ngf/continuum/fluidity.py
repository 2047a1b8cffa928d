"""The NGF fluidity equation on a 1-D grid: assembly, tridiagonal solve, results.

With the stress ratio ``mu(x)`` known, the nonlocal granular fluidity equation
(paper Eq. 2-3, SPEC section 7)

.. math::

    g = g_{loc} + \\xi^2 \\nabla^2 g, \\qquad \\xi = \\frac{A d}{\\sqrt{|\\mu - \\mu_s|}}

is linear in ``g``.  Written with ``k(x) = |mu - mu_s| / (A d)^2`` [1/d^2] it is

.. math::

    \\frac{1}{w}\\frac{d}{dx}\\Big(w \\frac{dg}{dx}\\Big) - k g = -k g_{loc},

with the metric ``w = r`` (axisymmetric annulus, ``x = r``) or ``w = 1``
(planar, ``x = y``).  The finite-volume discretisation lives here; the
geometry-specific entry points are in :mod:`ngf.continuum.annular` and
:mod:`ngf.continuum.planar`.

Discretisation (vertex-centred finite volumes, flux form)
    Nodes ``x_0 < ... < x_{n-1}`` include both walls; node ``i`` owns the
    control volume between the face midpoints ``x_{i-1/2}, x_{i+1/2}`` (a half
    cell at a wall).  Integrating over it,

    ``a_{i+1/2}(g_{i+1} - g_i) - a_{i-1/2}(g_i - g_{i-1}) - V_i k_i (g_i - g_loc,i) = 0``

    with face conductances ``a_{i+1/2} = w(x_{i+1/2}) / (x_{i+1} - x_i)`` and
    volumes ``V_i = int w dx`` over the control volume (exact).  Multiplied by
    -1 this is a symmetric positive-definite tridiagonal system (diagonally
    dominant since ``k >= 0``), solved by LAPACK ``dptsv`` in O(n).
    ``bc="dirichlet"``: ``g = g_loc`` at the wall nodes (eliminated);
    ``bc="neumann"``: zero flux through the wall face of the half cell
    (``g' = 0``).  Both are second order on a uniform grid (measured: see
    ``docs/continuum.md``).
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ngf.errors import ParameterError, check_choice, check_number

BCS = ("dirichlet", "neumann")
GEOMETRIES = ("annular", "planar")

STATUS_MESSAGES = {
    0: "solved",
    1: "solved, but the grid does not resolve the cooperativity length (h > h_target); "
       "accuracy not guaranteed",
    -1: "the linear system is singular (zero fluidity source and Neumann walls)",
    -2: "non-finite values in the solution",
}


class NGFSolution:
    """Solution of the NGF equation on a 1-D grid (read-only arrays).

    Attributes
    ----------
    r : ndarray, shape (n,)
        Node coordinates [d]: radius for the annulus, distance from the fixed
        (bottom) wall for planar shear (alias :attr:`y`).
    mu : ndarray, shape (n,)
        Stress ratio ``tau/P`` [-] at the nodes.
    P : ndarray, shape (n,)
        Pressure [P_w].
    g : ndarray, shape (n,)
        Granular fluidity [sqrt(P_w/m)/d ... i.e. 1/time, ``gdot = g mu``].
    g_loc : ndarray, shape (n,)
        Local fluidity ``sqrt(P/m) I_loc(mu)/mu`` [1/time] (0 where mu <= mu_s).
    xi : ndarray, shape (n,)
        Cooperativity length ``A d / sqrt(|mu - mu_s|)`` [d] (inf where mu = mu_s).
    gdot : ndarray, shape (n,)
        Shear rate ``g mu`` [1/time].
    I : ndarray, shape (n,)
        Inertial number ``gdot sqrt(m/P)`` [-].
    v : ndarray, shape (n,)
        Velocity [d/time]: tangential velocity ``v_theta`` for the annulus
        (``v = 0`` at the outer wall, from ``gdot = -r d(v/r)/dr``); for planar
        shear the velocity along the flow, ``v = 0`` at the bottom wall
        (``gdot = dv/dy``).
    status : int
        0 solved; 1 solved on a grid coarser than the accuracy target;
        -1 singular system; -2 non-finite result.
    message : str
        Explanation of ``status``.
    success : bool
        ``status >= 0``.
    info : dict
        Inputs and grid: ``geometry, bc, A, d, P, m, n, h`` and, for the
        annulus, ``R, Ro, mu_wall``.
    """

    _arrays = ("r", "mu", "P", "g", "g_loc", "xi", "gdot", "I", "v")

    def __init__(self, status, message, info, **arrays):
        for name in self._arrays:
            a = np.asarray(arrays[name], dtype=float)
            a.setflags(write=False)
            setattr(self, name, a)
        self.status = int(status)
        self.message = str(message)
        self.success = self.status >= 0
        self.info = dict(info)

    @property
    def y(self):
        """Alias of :attr:`r` (planar shear: distance from the fixed wall [d])."""
        return self.r

    @property
    def V(self):
        """Velocity of the moving wall [d/time]: ``v[0]`` (annulus) or ``v[-1]`` (planar)."""
        return float(self.v[0] if self.info.get("geometry") == "annular" else self.v[-1])

    def table(self, columns=("r", "mu", "g", "g_loc", "I", "v")):
        """The solution as a 2-D array, one column per name in ``columns``."""
        return np.column_stack([getattr(self, c) for c in columns])

    def __repr__(self):
        keys = ("geometry", "bc", "A", "n")
        inf = ", ".join(f"{k}={self.info[k]!r}" for k in keys if k in self.info)
        return f"NGFSolution({inf}, status={self.status}, success={self.success})"


def check_rheology(rheology):
    """Raise ParameterError unless ``rheology`` has ``mu_s`` and a vectorised ``I(mu)``."""
    if not (hasattr(rheology, "I") and hasattr(rheology, "mu_s")):
        raise ParameterError(f"rheology = {rheology!r}: expected a LocalRheology "
                             "(an object with mu_s and I(mu))")
    check_number("rheology.mu_s", rheology.mu_s, 0.0, None)
    return rheology


def check_common(A, bc, d, P, m):
    A = check_number("A", A, 0.0, None, lo_open=True)
    bc = check_choice("bc", bc, BCS)
    d = check_number("d", d, 0.0, None, lo_open=True)
    m = check_number("m", m, 0.0, None, lo_open=True)
    if np.ndim(P) == 0:
        P = check_number("P", P, 0.0, None, lo_open=True)
    return A, bc, d, P, m


def local_fluidity(mu, rheology, P, m):
    """``g_loc = sqrt(P/m) I_loc(|mu|)/|mu|`` [1/time], 0 where ``|mu| <= mu_s``."""
    amu = np.abs(mu)
    I = rheology.I(amu)
    with np.errstate(divide="ignore", invalid="ignore"):
        gl = np.where(I > 0, np.sqrt(P / m) * I / np.where(amu > 0, amu, 1.0), 0.0)
    return gl


def _geometry_weights(x, geometry):
    """Face conductances a (n-1,), control volumes V (n,)."""
    xf = 0.5 * (x[1:] + x[:-1])
    dx = np.diff(x)
    edges = np.concatenate(([x[0]], xf, [x[-1]]))
    if geometry == "annular":
        a = xf / dx
        V = 0.5 * (edges[1:] ** 2 - edges[:-1] ** 2)
    else:
        a = 1.0 / dx
        V = np.diff(edges)
    return a, V


def source_integrals(x, S, geometry):
    """Control-volume integrals ``int w S dx`` of a source known at the nodes.

    Fourth-order on a uniform grid: interior volumes use
    ``h (F_{i-1} + 22 F_i + F_{i+1}) / 24`` and the wall half-cells the
    integral of the quadratic through the three nearest nodes,
    ``h (8 F_0 + 5 F_1 - F_2) / 24``, with ``F = w S``.  These are exact for a
    uniform source in planar geometry, so uniform mu still gives g = g_loc to
    rounding, and they remove the leading error of a source concentrated in a
    thin layer at the wall.
    """
    h = (x[-1] - x[0]) / (x.size - 1)
    F = S * x if geometry == "annular" else S.astype(float, copy=True)
    out = np.empty_like(F)
    if x.size == 3:  # Simpson over the two half-cells
        out[0] = h * (8 * F[0] + 5 * F[1] - F[2]) / 24
        out[2] = h * (8 * F[2] + 5 * F[1] - F[0]) / 24
        out[1] = h * (F[0] + 22 * F[1] + F[2]) / 24
        return out
    out[1:-1] = h * (F[:-2] + 22.0 * F[1:-1] + F[2:]) / 24.0
    out[0] = h * (8.0 * F[0] + 5.0 * F[1] - F[2]) / 24.0
    out[-1] = h * (8.0 * F[-1] + 5.0 * F[-2] - F[-3]) / 24.0
    return out


def solve_fluidity(x, k, g_loc, geometry="annular", bc="dirichlet"):
    """Solve ``(1/w)(w g')' - k g = -k g_loc`` on the nodes ``x``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Uniformly spaced, increasing node coordinates [d], walls at ``x[0]``
        and ``x[-1]`` (radii > 0 for ``geometry="annular"``); n >= 3.
    k : ndarray, shape (n,)
        ``|mu - mu_s| / (A d)^2`` [1/d^2], >= 0.
    g_loc : ndarray, shape (n,)
        Local fluidity [1/time].
    geometry : {"annular", "planar"}
        Metric ``w = x`` or ``w = 1``.
    bc : {"dirichlet", "neumann"}
        ``g = g_loc`` or ``g' = 0`` at both walls.

    Returns
    -------
    g : ndarray, shape (n,)
        Fluidity [1/time] (NaN on failure).
    status : int
        0, or -1 (singular system) / -2 (non-finite result).
    """
    n = x.size
    a, V = _geometry_weights(x, geometry)
    Vk = V * k
    # -(operator): diagonal a_{i-1/2} + a_{i+1/2} + V_i k_i, off-diagonal -a
    diag = Vk.copy()
    diag[:-1] += a
    diag[1:] += a
    rhs = source_integrals(x, k * g_loc, geometry)
    if bc == "dirichlet":
        g = np.empty(n)
        g[0], g[-1] = g_loc[0], g_loc[-1]
        D = diag[1:-1].copy()
        E = -a[1:-1]
        B = rhs[1:-1].copy()
        B[0] += a[0] * g_loc[0]
        B[-1] += a[-1] * g_loc[-1]
        if D.size == 0:
            return g, 0
        _, _, sol, info = lapack.dptsv(D, E, B)
        g[1:-1] = sol
    else:
        _, _, g, info = lapack.dptsv(diag, -a, rhs)
    if info != 0:
        return np.full(n, np.nan), -1
    if not np.all(np.isfinite(g)):
        return g, -2
    return g, 0


def integrate_velocity(x, gdot, geometry):
    """Velocity from the shear rate by the trapezoidal rule (second order).

    Annulus: ``gdot = -r d(v/r)/dr`` with ``v(x[-1]) = 0``, i.e.
    ``v(r) = r int_r^Ro gdot(s)/s ds``.  Planar: ``gdot = dv/dy`` with
    ``v(x[0]) = 0``.
    """
    if geometry == "annular":
        f = gdot / x
        seg = 0.5 * (f[1:] + f[:-1]) * np.diff(x)
        omega = np.concatenate((np.cumsum(seg[::-1])[::-1], [0.0]))
        return x * omega
    seg = 0.5 * (gdot[1:] + gdot[:-1]) * np.diff(x)
    return np.concatenate(([0.0], np.cumsum(seg)))


def solve_on_grid(x, mu, rheology, A, *, geometry, bc, d, P, m, info, status_hint=0):
    """Assemble, solve and post-process on a prepared grid (inputs already checked)."""
    mu_s = rheology.mu_s
    P_arr = np.broadcast_to(np.asarray(P, dtype=float), x.shape)
    gl = local_fluidity(mu, rheology, P_arr, m)
    dmu = np.abs(np.abs(mu) - mu_s)
    k = dmu / (A * d) ** 2
    g, st = solve_fluidity(x, k, gl, geometry=geometry, bc=bc)
    status = st if st != 0 else status_hint
    gdot = g * np.abs(mu)
    I = gdot * np.sqrt(m / P_arr)
    v = integrate_velocity(x, gdot, geometry)
    with np.errstate(divide="ignore"):
        xi = np.where(dmu > 0, A * d / np.sqrt(dmu), np.inf)
    info = dict(info, geometry=geometry, bc=bc, A=A, d=d, m=m, n=int(x.size))
    info["P"] = float(P) if np.ndim(P) == 0 else "profile"
    return NGFSolution(status, STATUS_MESSAGES[status], info, r=x, mu=mu, P=P_arr, g=g, g_loc=gl,
                       xi=xi, gdot=gdot, I=I, v=v)
