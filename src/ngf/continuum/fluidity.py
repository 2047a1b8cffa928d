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

    ``a_{i+1/2}(g_{i+1} - g_i) - a_{i-1/2}(g_i - g_{i-1}) - int_CV w k (g - g_loc) dx = 0``

    with face conductances ``a_{i+1/2} = w(x_{i+1/2}) / h``; the reaction
    integral over the control volume uses the quadratic interpolant of
    ``w k (g - g_loc)`` (weights ``h (1, 22, 1)/24``; on a wall
    half-cell: ``h (8, 5, -1)/24``), see :func:`assemble`.  The system is
    tridiagonal (the Neumann wall rows are folded into tridiagonal form) and
    diagonally dominant; LAPACK ``dgtsv`` solves it in O(n).
    ``bc="dirichlet"``: ``g = g_loc`` at the wall nodes (eliminated);
    ``bc="neumann"``: zero flux through the wall face of the half cell
    (``g' = 0``).  Both are second order on a uniform grid (measured: see
    ``docs/continuum.md``).  ``bc`` may also be a pair ``(bc_at_x0,
    bc_at_x_end)``, one condition per wall, each ``"dirichlet"``,
    ``"neumann"`` or a number: Dirichlet with that value of ``g`` [1/time]
    (:func:`check_bc`, :func:`wall_conditions`).
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ngf.errors import ParameterError, check_number

BCS = ("dirichlet", "neumann")
GEOMETRIES = ("annular", "planar")

STATUS_MESSAGES = {
    0: "solved",
    1: "solved, but the grid does not resolve the cooperativity length (h > h_target); "
       "accuracy not guaranteed",
    -1: "the linear system is singular (zero fluidity source and Neumann walls)",
    -2: "non-finite values in the solution",
    2: "root-find for the inner-wall speed failed",
}


class NGFSolution:
    """Solution of the NGF equation on a 1-D grid (read-only arrays).

    Attributes
    ----------
    r : ndarray, shape (n,)
        Node coordinates [d]: radius for the annulus, distance from the fixed
        (bottom) wall for planar shear and shear under gravity (alias
        :attr:`y`), distance from the wall at ``x = 0`` for the chute.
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
        (``gdot = dv/dy``); for the chute the velocity along gravity, ``v = 0``
        at the walls, largest at the centre.
    status : int
        0 solved; 1 solved on a grid coarser than the accuracy target
        (``n`` capped); 2 the inner-wall speed root-find failed (the arrays
        are the last solve); -1 singular system; -2 non-finite result.
    message : str
        Explanation of ``status``.
    success : bool
        ``status`` is 0 or 1.
    info : dict
        Inputs and grid: ``geometry`` (``"annular"``, ``"planar"``,
        ``"gravity-shear"`` or ``"chute"``), ``bc`` (a string, or the pair
        of the two walls' conditions), ``A, d, P, m, n, h`` and, for the
        annulus, ``R, Ro, mu_wall``; the new geometries add theirs
        (:mod:`ngf.continuum.flows`).
    """

    _arrays = ("r", "mu", "P", "g", "g_loc", "xi", "gdot", "I", "v")

    def __init__(self, status, message, info, **arrays):
        for name in self._arrays:
            a = np.asarray(arrays[name], dtype=float)
            a.setflags(write=False)
            setattr(self, name, a)
        self.status = int(status)
        self.message = str(message)
        self.success = self.status in (0, 1)
        self.info = dict(info)

    @property
    def y(self):
        """Alias of :attr:`r` (planar shear: distance from the fixed wall [d])."""
        return self.r

    #: units and long names of the arrays (d = m = P_w = 1)
    UNITS = {"mu": ("1", "stress ratio tau/P"), "P": ("P_w", "pressure"),
             "g": ("sqrt(P_w/m)", "granular fluidity (gamma_dot = g mu)"),
             "g_loc": ("sqrt(P_w/m)", "local fluidity sqrt(P/m) I_loc(mu)/mu"),
             "xi": ("d", "cooperativity length A d / sqrt(|mu - mu_s|)"),
             "gdot": ("sqrt(P_w/m)", "shear rate"), "I": ("1", "inertial number"),
             "v": ("d sqrt(P_w/m)", "velocity along the flow (annulus: v_theta)")}

    def to_xarray(self):
        """The solution as an ``xarray.Dataset`` on the coordinate ``r`` (planar: the
        distance from the fixed wall), with units, long names and the inputs of
        :attr:`info`, ``status`` and ``message`` as attributes."""
        import xarray as xr

        where = {"annular": "radius", "chute": "distance from the wall at x = 0"}.get(
            self.info.get("geometry"), "distance from the fixed wall")
        data = {k: ("r", getattr(self, k), {"units": u, "long_name": n}) for k, (u, n) in self.UNITS.items()}
        attrs = {k: v for k, v in self.info.items() if isinstance(v, (int, float, str))}
        # a pair of wall conditions (or any other tuple of numbers and words) as one string
        attrs.update({k: ", ".join(str(e) for e in v) for k, v in self.info.items()
                      if isinstance(v, tuple) and all(isinstance(e, (int, float, str)) for e in v)})
        attrs.update(status=self.status, message=self.message, Conventions="CF-1.10",
                     units_system="d = 1 (mean grain diameter), m = 1 (mean grain mass), P_w = 1 (wall pressure)")
        return xr.Dataset(data, coords={"r": ("r", self.r, {"units": "d", "long_name": where})}, attrs=attrs)

    @property
    def V(self):
        """The flow's speed [d/time]: the moving wall's, ``v[0]`` (annulus) or ``v[-1]`` (planar,
        gravity shear); for the chute the centre's, ``v[n // 2]`` (the largest)."""
        geometry = self.info.get("geometry")
        if geometry == "annular":
            return float(self.v[0])
        if geometry == "chute":
            return float(self.v[self.v.size // 2])
        return float(self.v[-1])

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


def check_bc(bc, name="bc", *, values=True):
    """Return ``bc`` checked: a string of :data:`BCS` or a pair ``(bc_at_x0, bc_at_x_end)``.

    Each entry of a pair is ``"dirichlet"`` (``g = g_loc`` at that wall),
    ``"neumann"`` (``g' = 0``) or, with ``values=True``, a number >= 0: Dirichlet
    with that fluidity [1/time].  A pair comes back as a tuple (numbers as
    floats); a string unchanged.

    Raises
    ------
    ngf.errors.ParameterError
        Naming ``name``, the value and the allowed values.
    """
    allowed = "'dirichlet', 'neumann'"
    pair = "a pair (bc_at_x0, bc_at_x_end) of those"
    if values:
        pair += " or of wall fluidities >= 0 [1/time]"
    if isinstance(bc, str):
        if bc not in BCS:
            raise ParameterError(f"{name} = {bc!r}: allowed values are {allowed}, or {pair}")
        return bc
    if not isinstance(bc, (tuple, list)) or len(bc) != 2:
        raise ParameterError(f"{name} = {bc!r}: allowed values are {allowed}, or {pair}")
    out = []
    for wall, entry in zip(("x0", "x_end"), bc):
        if isinstance(entry, str):
            if entry not in BCS:
                raise ParameterError(f"{name} = {tuple(bc)!r}: {entry!r} at {wall} is not one of {allowed}"
                                     + (" or a number >= 0" if values else ""))
            out.append(entry)
        elif values and not isinstance(entry, bool) and np.ndim(entry) == 0 and np.isreal(entry):
            try:
                out.append(check_number(name, entry, 0.0, None))
            except ParameterError:
                raise ParameterError(f"{name} = {tuple(bc)!r}: the wall fluidity {entry!r} at {wall} "
                                     "must be finite and >= 0") from None
        else:
            raise ParameterError(f"{name} = {tuple(bc)!r}: {entry!r} at {wall} is not one of {allowed}"
                                 + (" or a number >= 0" if values else ""))
    return tuple(out)


def wall_conditions(bc):
    """The two walls' kinds and prescribed values of a checked ``bc``.

    Returns
    -------
    kinds : (str, str)
        ``"dirichlet"`` or ``"neumann"`` (or the internal ``"symmetry"``, see
        :func:`assemble`) at ``x[0]`` and ``x[-1]``.
    values : (float or None, float or None)
        The prescribed wall fluidity where ``bc`` gave a number, else None.
    """
    if isinstance(bc, str):
        return (bc, bc), (None, None)
    kinds = tuple("dirichlet" if not isinstance(e, str) else e for e in bc)
    values = tuple(None if isinstance(e, str) else float(e) for e in bc)
    return kinds, values


def check_common(A, bc, d, P, m, *, P_callable=False):
    """Check the inputs every solver shares; a number ``P`` must be > 0 (arrays, and with
    ``P_callable`` functions, are left to the caller)."""
    A = check_number("A", A, 0.0, None, lo_open=True)
    bc = check_bc(bc)
    d = check_number("d", d, 0.0, None, lo_open=True)
    m = check_number("m", m, 0.0, None, lo_open=True)
    if np.ndim(P) == 0 and not (P_callable and callable(P)):
        P = check_number("P", P, 0.0, None, lo_open=True)
    return A, bc, d, P, m


def local_fluidity(mu, rheology, P, m):
    """``g_loc = sqrt(P/m) I_loc(|mu|)/|mu|`` [1/time], 0 where ``|mu| <= mu_s``."""
    amu = np.abs(mu)
    I = rheology.I(amu)
    with np.errstate(divide="ignore", invalid="ignore"):
        gl = np.where(I > 0, np.sqrt(P / m) * I / np.where(amu > 0, amu, 1.0), 0.0)
    return gl


def _conductances(x, geometry):
    """Face conductances ``a_{i+1/2} = w(x_{i+1/2}) / h`` (n-1,), the metric w at the nodes, h."""
    h = (x[-1] - x[0]) / (x.size - 1)
    if geometry == "annular":
        return 0.5 * (x[1:] + x[:-1]) / h, x, h
    return np.full(x.size - 1, 1.0 / h), np.ones_like(x), h


def assemble(x, k, g_loc, geometry="annular", bc="dirichlet", wall_values=None, wall_slopes=None):
    """Banded system ``M g = b`` of the discrete equation (``M`` = -operator).

    Returns ``(ab, rhs)`` with ``ab`` in the (2, 2)-banded layout of
    :func:`scipy.linalg.solve_banded` (``ab[2 + i - j, j] = M[i, j]``), over
    the unknown nodes: a Neumann wall's node is one, a Dirichlet wall's node is
    not (its value moved to ``rhs``).  Only the Neumann wall rows use the outer
    diagonals.

    The reaction ``F = w k (g - g_loc)`` is integrated over each control volume
    with the quadratic interpolant: ``h (F_{i-1} + 22 F_i + F_{i+1}) / 24`` over
    a full cell, ``h (8 F_0 + 5 F_1 - F_2) / 24`` over a wall half-cell.  The
    same weights act on ``g`` and on ``g_loc``, so ``g = g_loc`` solves the
    discrete equations exactly whenever ``g_loc`` is uniform (planar), and is
    recovered node by node as ``A -> 0`` (the reaction dominates).

    ``bc`` is a string (both walls) or a pair ``(bc_at_x0, bc_at_x_end)`` as
    :func:`check_bc` returns it; a pair may also name ``"symmetry"`` (planar
    metric only; not a public choice): a mirror plane, where the row is the
    full cell's with the mirror image of the neighbour folded in, halved
    (``g' = 0`` by symmetry; a half-width chute then solves the same
    equations as the whole one).  ``wall_values`` (used at Dirichlet walls) and
    ``wall_slopes`` (used at Neumann walls) are the prescribed ``g`` or
    ``dg/dx`` at ``(x[0], x[-1])``, an entry None meaning the default; defaults
    ``g_loc`` at the wall (or the number ``bc`` gave for it) and 0.
    """
    kinds = wall_conditions(bc)[0]
    a, w, h = _conductances(x, geometry)
    wk = w * k
    q = wk * g_loc
    c = h / 24.0
    ab, rhs = _interior_rows(a, wk, q, c)
    _wall_rows(ab, rhs, kinds, a, wk, q, c)
    _wall_fluxes(rhs, kinds, w, wall_slopes)
    _eliminate_dirichlet(ab, rhs, kinds, dirichlet_values(bc, g_loc, wall_values))
    n = x.size
    lo = 1 if kinds[0] == "dirichlet" else 0
    hi = n - 1 if kinds[1] == "dirichlet" else n
    return ab[:, lo:hi], rhs[lo:hi]


def _interior_rows(a, wk, q, c):
    """The (5, n) band and the right-hand side with the rows of the interior nodes i = 1..n-2
    filled (the wall rows are left to :func:`_wall_rows`): face conductances ``a``, reaction
    coefficients ``wk = w k`` and sources ``q = w k g_loc`` at the nodes, ``c = h/24``."""
    n = wk.size
    ab = np.zeros((5, n))
    rhs = np.empty(n)
    ab[2, 1:-1] = a[:-1] + a[1:] + 22.0 * c * wk[1:-1]   # M[i, i]
    ab[1, 2:] = -a[1:] + c * wk[2:]                       # M[i, i+1] at column i+1
    ab[3, :-2] = -a[:-1] + c * wk[:-2]                    # M[i, i-1] at column i-1
    rhs[1:-1] = c * (q[:-2] + 22.0 * q[1:-1] + q[2:])
    return ab, rhs


def _wall_rows(ab, rhs, kinds, a, wk, q, c):
    """Fill the rows of the Neumann and mirror-plane walls among ``kinds`` (in place)."""
    kind0, kind1 = kinds
    # a Neumann wall: the half cell's balance, zero flux through the wall face
    if kind0 == "neumann":
        ab[2, 0] = a[0] + 8.0 * c * wk[0]
        ab[1, 1] = -a[0] + 5.0 * c * wk[1]
        ab[0, 2] = -c * wk[2]
        rhs[0] = c * (8.0 * q[0] + 5.0 * q[1] - q[2])
    if kind1 == "neumann":
        ab[2, -1] = a[-1] + 8.0 * c * wk[-1]
        ab[3, -2] = -a[-1] + 5.0 * c * wk[-2]
        ab[4, -3] = -c * wk[-3]
        rhs[-1] = c * (8.0 * q[-1] + 5.0 * q[-2] - q[-3])
    # a mirror plane (planar metric): the full cell's row with the mirror image of the
    # neighbour folded in, halved -- the same equations as the whole symmetric problem
    if kind0 == "symmetry":
        ab[2, 0] = a[0] + 11.0 * c * wk[0]
        ab[1, 1] = -a[0] + c * wk[1]
        rhs[0] = c * (11.0 * q[0] + q[1])
    if kind1 == "symmetry":
        ab[2, -1] = a[-1] + 11.0 * c * wk[-1]
        ab[3, -2] = -a[-1] + c * wk[-2]
        rhs[-1] = c * (11.0 * q[-1] + q[-2])


def _wall_fluxes(rhs, kinds, w, wall_slopes):
    """Add a prescribed wall flux ``w g'`` to the half-cell balance of a Neumann wall (in place)."""
    slopes = (None, None) if wall_slopes is None else wall_slopes
    if kinds[0] == "neumann" and slopes[0] is not None:
        rhs[0] -= w[0] * slopes[0]
    if kinds[1] == "neumann" and slopes[1] is not None:
        rhs[-1] += w[-1] * slopes[1]


def _eliminate_dirichlet(ab, rhs, kinds, values):
    """Move the known values ``(g0, g1)`` of the Dirichlet walls to the right-hand side of the
    rows that reach them (in place; the walls' own rows are dropped by the caller)."""
    g0, g1 = values
    n = rhs.size
    if kinds[0] == "dirichlet":
        rhs[1] -= ab[3, 0] * g0
        if kinds[1] == "neumann" and n == 3:  # the Neumann row at x_end reaches node 0
            rhs[-1] -= ab[4, 0] * g0
    if kinds[1] == "dirichlet":
        rhs[-2] -= ab[1, -1] * g1
        if kinds[0] == "neumann" and n == 3:  # the Neumann row at x0 reaches node 2
            rhs[0] -= ab[0, 2] * g1


def dirichlet_values(bc, g_loc, wall_values=None):
    """The fluidity at the two walls where they are Dirichlet (None elsewhere) [1/time]."""
    kinds, given = wall_conditions(bc)
    values = (None, None) if wall_values is None else wall_values
    out = []
    for i, (kind, value, default) in enumerate(zip(kinds, values, given)):
        if kind != "dirichlet":
            out.append(None)
        elif value is not None:
            out.append(value)
        else:
            out.append(default if default is not None else g_loc[0 if i == 0 else -1])
    return tuple(out)


def _solve_banded(ab, rhs):
    """Solve the (2, 2)-banded system from :func:`assemble`; LAPACK info code."""
    n = rhs.size
    if n == 1:
        return (rhs / ab[2] if ab[2, 0] != 0 else np.full(1, np.nan)), int(ab[2, 0] == 0)
    if n >= 4 and (ab[0, 2] != 0 or ab[4, -3] != 0):
        # Neumann wall rows reach one node further; fold them into tridiagonal
        # form with the neighbouring row when that is well conditioned.
        f0 = ab[0, 2] / ab[1, 2] if ab[1, 2] != 0 else np.inf
        f1 = ab[4, -3] / ab[3, -3] if ab[3, -3] != 0 else np.inf
        if abs(f0) <= 0.5 and abs(f1) <= 0.5:
            ab = ab.copy()
            rhs = rhs.copy()
            # row 0 -= f0 * row 1
            ab[2, 0] -= f0 * ab[3, 0]
            ab[1, 1] -= f0 * ab[2, 1]
            rhs[0] -= f0 * rhs[1]
            ab[0, 2] = 0.0
            # row n-1 -= f1 * row n-2
            ab[2, -1] -= f1 * ab[1, -1]
            ab[3, -2] -= f1 * ab[2, -2]
            rhs[-1] -= f1 * rhs[-2]
            ab[4, -3] = 0.0
        else:
            from scipy.linalg import LinAlgError, solve_banded
            try:
                return solve_banded((2, 2), ab, rhs, check_finite=False), 0
            except (LinAlgError, ValueError):
                return np.full(n, np.nan), 1
    elif n < 4 and (ab[0, 2:].any() or ab[4, :-2].any()):
        M = np.zeros((n, n))
        for i in range(n):
            for j in range(max(0, i - 2), min(n, i + 3)):
                M[i, j] = ab[2 + i - j, j]
        try:
            return np.linalg.solve(M, rhs), 0
        except np.linalg.LinAlgError:
            return np.full(n, np.nan), 1
    _, _, _, g, info = lapack.dgtsv(ab[3, :-1], ab[2], ab[1, 1:], rhs)
    return g, info


def solve_fluidity(x, k, g_loc, geometry="annular", bc="dirichlet", *, wall_values=None,
                   wall_slopes=None):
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
    bc : {"dirichlet", "neumann"} or (bc_at_x0, bc_at_x_end)
        ``g = g_loc`` or ``g' = 0`` at both walls, or one condition per wall:
        each ``"dirichlet"``, ``"neumann"`` or a number (``g`` at that wall
        [1/time]); see :func:`check_bc` (not checked here).
    wall_values : (float or None, float or None), optional
        At Dirichlet walls: ``g`` at ``(x[0], x[-1])`` instead of ``g_loc`` there
        (an entry None, or at a Neumann wall: not used).
    wall_slopes : (float or None, float or None), optional
        At Neumann walls: ``dg/dx`` at ``(x[0], x[-1])`` instead of 0.  (These two
        generalisations serve the verification against exact solutions.)

    Returns
    -------
    g : ndarray, shape (n,)
        Fluidity [1/time] (NaN on failure).
    status : int
        0, or -1 (singular system) / -2 (non-finite result).
    """
    n = x.size
    kinds = wall_conditions(bc)[0]
    if "dirichlet" not in kinds and not np.any(k > 0):
        return np.full(n, np.nan), -1  # pure-Neumann Laplacian: g fixed up to a constant
    ab, rhs = assemble(x, k, g_loc, geometry, bc, wall_values, wall_slopes)
    sol, info = _solve_banded(ab, rhs)
    g0, g1 = dirichlet_values(bc, g_loc, wall_values)
    g = np.empty(n)
    lo = 0 if g0 is None else 1
    hi = n if g1 is None else n - 1
    g[lo:hi] = sol
    if g0 is not None:
        g[0] = g0
    if g1 is not None:
        g[-1] = g1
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


def solve_fields(x, mu, rheology, A, *, geometry, bc, d, P, m):
    """Solve on a prepared grid and derive the fields (inputs already checked).

    Returns
    -------
    fields : dict
        Arrays ``r, mu, P, g, g_loc, xi, gdot, I`` on the nodes ``x`` (no velocity).
    status : int
        As :func:`solve_fluidity`.
    """
    mu_s = rheology.mu_s
    P_arr = np.broadcast_to(np.asarray(P, dtype=float), x.shape)
    gl = local_fluidity(mu, rheology, P_arr, m)
    dmu = np.abs(np.abs(mu) - mu_s)
    k = dmu / (A * d) ** 2
    g, st = solve_fluidity(x, k, gl, geometry=geometry, bc=bc)
    gdot = g * np.abs(mu)
    I = gdot * np.sqrt(m / P_arr)
    with np.errstate(divide="ignore"):
        xi = np.where(dmu > 0, A * d / np.sqrt(dmu), np.inf)
    return dict(r=x, mu=mu, P=P_arr, g=g, g_loc=gl, xi=xi, gdot=gdot, I=I), st


def solution_info(info, *, geometry, bc, A, d, m, n, P):
    """The ``info`` of an :class:`NGFSolution`: the geometry's entries and the common ones."""
    info = dict(info, geometry=geometry, bc=bc, A=A, d=d, m=m, n=int(n))
    info["P"] = float(P) if np.ndim(P) == 0 else "profile"
    return info


def solve_on_grid(x, mu, rheology, A, *, geometry, bc, d, P, m, info, status_hint=0, flow=None):
    """Assemble, solve and post-process on a prepared grid (inputs already checked).

    ``geometry`` ("annular" or "planar") picks the metric and the velocity
    integration; ``flow`` (default ``geometry``) is what ``info["geometry"]``
    says, e.g. ``"gravity-shear"`` on the planar metric.
    """
    fields, st = solve_fields(x, mu, rheology, A, geometry=geometry, bc=bc, d=d, P=P, m=m)
    status = st if st != 0 else status_hint
    v = integrate_velocity(x, fields["gdot"], geometry)
    info = solution_info(info, geometry=flow or geometry, bc=bc, A=A, d=d, m=m, n=x.size, P=P)
    return NGFSolution(status, STATUS_MESSAGES[status], info, v=v, **fields)
