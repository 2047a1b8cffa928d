"""Calibration of the nonlocal amplitude A against annular profiles (SPEC section 8).

For a trial ``A`` the NGF equation is solved in every annulus with its own
measured inner-wall stress ratio ``mu_wall = S_w/P_w`` (torque-balance stress
``mu(r) = mu_wall (R/r)^2``, :func:`ngf.continuum.solve_annular`).  Each
solution is a curve ``I_NGF(mu)`` (``mu`` decreases monotonically with ``r``).
The DEM points ``(mu_k, I_k)`` whose ``I_k`` lies in ``I_range`` (all
geometries together) are compared with that curve at equal ``mu``:

.. math::

    J(A) = \\frac{\\sum_k w_k \\,[\\ln I_k - \\ln I_{NGF}(\\mu_k; A)]^2}{\\sum_k w_k}

(``w_k = 1`` by default: the mean squared difference of ``ln I``; with
``weighted=True`` and ``I_err`` given, ``w_k = (I_k/I_err,k)^2``).
``I_NGF(mu_k)`` is the linear interpolation of ``ln I`` in ``mu`` between
solver nodes.  Points whose ``mu_k`` lies outside the annulus' NGF range
``[mu_wall (R/Ro)^2, mu_wall]`` are left out (this does not depend on A).

Minimisation: ``J`` is evaluated on a logarithmic scan of ``A`` over
``A_bounds``; the best scan point and its neighbours bracket a bounded Brent
minimisation in ``ln A`` (:func:`scipy.optimize.minimize_scalar`).  A minimum
at the edge of the scan is reported (``status = 2``, :attr:`FitStatus.EDGE`), not extrapolated.

Noise floor: a profile may carry ``I_floor`` (per point, from
:func:`ngf.measure.radial_profiles`); points with ``I <= I_floor`` are measured no
better than zero creep and are left out (counted in ``n_below_floor``), so noise is
never fitted as creep.

Interval: bootstrap over the DEM block averages.  With replicate profiles
``mu_boot``, ``I_boot`` (shape ``(n_boot, n_r)``: the profiles recomputed from the
blocks resampled with replacement, as :func:`ngf.measure.radial_profiles` gives them
with ``n_boot > 0``) the k-th replicate of every profile is fitted together; with
per-block arrays ``mu_blocks`` and ``I_blocks`` (shape ``(n_blocks, n_r)``) each
replicate resamples the blocks of every profile with replacement, averages them, and
refits; without either it resamples the selected points.  The interval is
``A exp(-/+ t s)`` from the spread ``s`` of ln A over the replicate fits with a small-sample
(Student t, ``n_blocks - 1`` degrees of freedom) correction, or optionally the
percentile interval (see :func:`fit_A`).  The random stream is
``numpy.random.default_rng(seed)``: same inputs and seed, same result.

Note that ``ln`` of a block mean is biased low by about ``var(ln I)/(2
n_blocks)``; with 8 blocks of 15 % scatter that is 0.0014 in ``ln I``, well
inside the interval.

Reliability: :meth:`CalibrationResult.assess` turns the fit's diagnostics — the
misfit per geometry, the fraction of points above the noise floor, the failed
bootstrap replicates, the width of the interval, and (given by the caller) the
stationarity of the runs — into a verdict with reasons in words; the thresholds are
``THRESHOLDS`` (see :func:`assess`).

From run files: :func:`planar_point` (:func:`point_of_run`) gives a planar run's bulk point,
the input of :meth:`ngf.rheology.LocalRheology.fit`; :func:`annular_profile`
(:func:`profile_of_run`) an annular run's profile, the input of :func:`fit_A`; both with the
stationarity of the run's window (:func:`ngf.measure.stationarity.steady_summary`).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ngf.errors import ParameterError, check_choice, check_number
from ngf.continuum import solve_annular
from ngf.continuum.annular import annulus_scales, default_points
from ngf.continuum.fluidity import BCS, check_rheology
from ngf.measure import planar_bulk, radial_profiles
from ngf.measure.blocks import rebin
from ngf.measure.bulk import Z_FLOOR
from ngf.measure.radial import shear_rate_signed, wall_stress_blocks
from ngf.measure.stationarity import steady_summary
from ngf.published import I_WINDOW

__all__ = ["fit_A", "CalibrationResult", "FitStatus", "objective", "assess", "THRESHOLDS", "profile_of_run",
           "point_of_run", "planar_point", "annular_profile"]

#: The thresholds of :func:`assess`, in ln I where they are misfits: ``ln 2`` is a factor 2 in
#: I (the level at which NGF describes DEM creep in the literature), ``ln 3`` a factor 3.
THRESHOLDS = {
    "rms_good": math.log(2.0),      # overall rms misfit of ln I: fine at or below
    "rms_poor": math.log(3.0),      # above: do not use A
    "bias": math.log(2.0),          # |mean residual| of one geometry: one A does not fit them all
    "resolved": 0.5,                # fraction of the points in the I range above the noise floor
    "boot_failed": 0.1,             # fraction of failed bootstrap replicates: the interval is doubtful
    "boot_failed_poor": 0.5,        # ... the interval is meaningless
    "width": 0.5,                   # relative half-width of the interval: A is poorly constrained
    "width_poor": 1.0,              # ... A is not constrained at all
    "points": 10,                   # fewest points of one geometry
    # shortest batch [wall travel d] an interval is trusted from: on independent seeds the
    # study's batches of 100 and blocks of 50 cover (F = 1.04 [0.78, 1.54] and 1.00 [0.76,
    # 1.49] for single annuli), the paper's blocks of 25 do not (F = 1.86 [1.16, 4.56] on the
    # steady reference's windows of 200): validation/intervals/README.md
    "batch_travel": 50.0,
}

#: the ways :func:`fit_A` makes its interval (see there)
INTERVAL_METHODS = ("t", "percentile", "jackknife")

_LOG_FLOOR = -700.0  # ln of the smallest I considered (NGF I = 0 maps here)


class FitStatus(enum.IntEnum):
    """How a fit of A ended (:attr:`CalibrationResult.status`); the values are the numbers
    result files record."""
    CONVERGED = 0       #: the minimiser converged inside A_bounds
    EDGE = 2            #: the minimum lies at the edge of A_bounds (reported, not extrapolated)
    NO_POINTS = 3       #: no usable points (or the objective is not finite anywhere on the scan)
    NOT_CONVERGED = 4   #: the minimiser did not converge
    SKIPPED = 5         #: no fit attempted (a campaign material without a local law or a usable profile)
    FAILED = 6          #: the fit refused its input (a campaign material's ParameterError; message says why)


@dataclass(frozen=True, eq=False, repr=False)
class CalibrationResult:
    """Outcome of :func:`fit_A`.

    Attributes
    ----------
    A : float
        Best nonlocal amplitude [-].
    interval : tuple of float
        ``(low, high)`` bootstrap interval at confidence ``level`` (NaN if
        ``n_boot = 0`` or no replicate succeeded).
    objective : float
        ``J(A)``, mean squared difference of ``ln I`` at the optimum.
    status : FitStatus
        An int: 0 converged; 2 minimum at the edge of ``A_bounds``; 3 no usable
        points; 4 the minimiser did not converge.  (5 and 6 are never a fit's: a
        campaign material's ``A`` records them where no fit was made.)
    message : str
        Explanation of ``status`` (and of failed bootstrap replicates).
    success : bool
        ``status == 0`` (a property).
    n_points : int
        DEM points used (all profiles).
    n_points_per_profile : list of int
    n_below_floor : list of int
        Points per profile in the I range and the NGF μ range whose I is at or below
        the noise floor (left out).
    per_profile : list of dict
        Per geometry at the optimum: ``n_points``, ``rms`` and ``bias`` (root mean square
        and mean of ``ln I_DEM − ln I_NGF``), ``resolved`` (fraction of its points in
        range that lie above the noise floor), and the arrays ``mu``, ``residual``.
    n_boot_failed : int
        Bootstrap replicates that failed (edge of ``A_bounds``, no points, no convergence).
    scan_A, scan_objective : ndarray
        The coarse scan.
    bootstrap : ndarray
        ``A`` of each successful bootstrap replicate.
    n_boot : int
        Bootstrap replicates made (jackknife: refits made).
    jackknife : list of ndarray or None
        The leave-one-batch-out A of each profile (NaN: a failed refit), with
        ``interval_method = "jackknife"``.
    level : float
    interval_method : str
    """

    A: float
    interval: tuple
    objective: float
    status: FitStatus
    message: str
    n_points: int
    n_points_per_profile: list = field(default_factory=list)
    n_below_floor: list = field(default_factory=list)
    per_profile: list = field(default_factory=list)
    scan_A: np.ndarray = field(default_factory=lambda: np.array([]))
    scan_objective: np.ndarray = field(default_factory=lambda: np.array([]))
    bootstrap: np.ndarray = field(default_factory=lambda: np.array([]))
    level: float = 0.95
    n_boot: int = 0
    n_boot_failed: int = 0
    jackknife: list | None = None
    interval_method: str = "t"

    def __post_init__(self):
        object.__setattr__(self, "status", FitStatus(int(self.status)))

    @property
    def success(self):
        """``status == CONVERGED``."""
        return self.status == FitStatus.CONVERGED

    #: the per-geometry keys a result file keeps (the arrays stay out)
    GEOMETRY_KEYS = ("R", "n_points", "rms", "bias", "resolved")

    def to_dict(self):
        """The result as a result file records it (JSON-ready scalars and lists; the scan,
        the replicates and the per-geometry arrays stay out): ``A``, ``interval``,
        ``objective``, ``rms_log_I``, ``status`` (its number), ``message``, ``n_points``,
        ``n_below_floor``, ``n_boot``, ``n_boot_failed``, ``per_geometry``."""
        return {"A": self.A, "interval": list(self.interval), "objective": self.objective,
                "rms_log_I": self.rms_log_I, "status": int(self.status), "message": self.message,
                "n_points": int(self.n_points), "n_below_floor": list(self.n_below_floor),
                "n_boot": int(self.n_boot), "n_boot_failed": int(self.n_boot_failed),
                "per_geometry": [{k: p[k] for k in self.GEOMETRY_KEYS} for p in self.per_profile]}

    @classmethod
    def from_dict(cls, d):
        """A result from its :meth:`to_dict` (or a result file's ``A`` record; JSON's null
        read as NaN): what the file keeps, the arrays empty."""
        num = lambda v: math.nan if v is None else float(v)  # noqa: E731
        return cls(A=num(d["A"]), interval=tuple(num(v) for v in d["interval"]), objective=num(d["objective"]),
                   status=FitStatus(int(d["status"])), message=d["message"], n_points=int(d["n_points"]),
                   n_below_floor=list(d["n_below_floor"]), n_boot=int(d["n_boot"]),
                   n_boot_failed=int(d["n_boot_failed"]),
                   per_profile=[{k: (num(v) if k in ("rms", "bias", "resolved") else v) for k, v in p.items()}
                                for p in d["per_geometry"]])

    @property
    def rms_log_I(self):
        """Root-mean-square ``ln I`` misfit at the optimum."""
        return math.sqrt(self.objective) if np.isfinite(self.objective) else math.nan

    def assess(self, steady=None, A_ref=None, batch_travel=None):
        """Verdict on this calibration (see :func:`assess`)."""
        return assess(self, steady=steady, A_ref=A_ref, batch_travel=batch_travel)

    def __repr__(self):
        lo, hi = self.interval
        return (f"CalibrationResult(A={self.A:.4g}, interval=({lo:.4g}, {hi:.4g}), "
                f"objective={self.objective:.4g}, n_points={self.n_points}, status={self.status})")


def _pair(p, idx, what, n_r):
    """The arrays ``mu_<what>``, ``I_<what>`` of a profile (equal shapes (≥ 2, n_r)), or None."""
    if p.get(f"mu_{what}") is None and p.get(f"I_{what}") is None:
        return None
    mb = np.asarray(p.get(f"mu_{what}"), dtype=float)
    ib = np.asarray(p.get(f"I_{what}"), dtype=float)
    if not (mb.ndim == 2 and mb.shape == ib.shape and mb.shape[1] == n_r and mb.shape[0] >= 2):
        raise ParameterError(f"profiles[{idx}]: mu_{what}, I_{what} shapes {mb.shape}, {ib.shape}; "
                             f"expected equal (n >= 2, {n_r})")
    return mb, ib


class _Profile:
    """One annulus: geometry, its NGF curve cache, and its DEM data."""

    def __init__(self, idx, p, rheology, bc, *, d, P, m, n):
        try:
            R, Ro, mu_wall = p["R"], p["Ro"], p["mu_wall"]
            r, mu, I = (np.asarray(p[k], dtype=float) for k in ("r", "mu", "I"))
        except KeyError as exc:
            raise ParameterError(f"profiles[{idx}]: missing key {exc.args[0]!r}; "
                                 "expected R, Ro, mu_wall, r, mu, I") from None
        except TypeError:
            raise ParameterError(f"profiles[{idx}] = {type(p).__name__}: expected a mapping") from None
        self.R = check_number(f"profiles[{idx}].R", R, 0.0, None, lo_open=True)
        self.Ro = check_number(f"profiles[{idx}].Ro", Ro, self.R, None, lo_open=True)
        self.mu_wall = check_number(f"profiles[{idx}].mu_wall", mu_wall, 0.0, None, lo_open=True)
        if not (r.ndim == 1 and r.shape == mu.shape == I.shape):
            raise ParameterError(f"profiles[{idx}]: r, mu, I shapes {r.shape}, {mu.shape}, {I.shape}; "
                                 "expected equal 1-D arrays")
        self.mu, self.I = mu, I
        self.I_err = None
        if p.get("I_err") is not None:
            self.I_err = np.broadcast_to(np.asarray(p["I_err"], dtype=float), I.shape)
        self.floor = None
        if p.get("I_floor") is not None:
            self.floor = np.broadcast_to(np.asarray(p["I_floor"], dtype=float), I.shape)
        self.boot = _pair(p, idx, "boot", r.size)
        self.n_units = p.get("n_blocks")
        self.blocks = _pair(p, idx, "blocks", r.size)
        self.idx = idx
        self.args = (rheology, bc, d, P, m)
        self.n_fixed = n
        self.mu_lo = self.mu_wall * (self.R / self.Ro) ** 2
        self._cache = {}

    def grid_n(self, A):
        if self.n_fixed is not None:
            return self.n_fixed
        rheology, _, d, _, _ = self.args
        return default_points(self.Ro - self.R, A, d,
                              *annulus_scales(self.R, self.Ro, self.mu_wall, rheology.mu_s))[0]

    def curve(self, A, n=None, keep=False):
        """(mu ascending, ln I) of the NGF solution at A (cached when keep)."""
        key = (A, n)
        if key in self._cache:
            return self._cache[key]
        rheology, bc, d, P, m = self.args
        sol = solve_annular(self.R, self.Ro, self.mu_wall, rheology, A, bc=bc, d=d, P=P, m=m,
                            n=self.grid_n(A) if n is None else n)
        if not sol.success:
            out = None
        else:
            with np.errstate(divide="ignore"):
                lnI = np.log(np.where(sol.I > 0, sol.I, 0.0))
            out = (sol.mu[::-1].copy(), np.maximum(lnI, _LOG_FLOOR)[::-1].copy())
        if keep:
            self._cache[key] = out
        return out

    def in_range(self, mu, I, I_range):
        """Finite points with I in I_range and mu inside the NGF range."""
        ok = np.isfinite(mu) & np.isfinite(I) & (I >= I_range[0]) & (I <= I_range[1])
        return ok & (mu >= self.mu_lo) & (mu <= self.mu_wall)

    def above_floor(self, I):
        return np.ones(I.shape, bool) if self.floor is None else ~(I <= self.floor)

    def select(self, mu, I, I_range, weighted, I_err=None):
        """Points used: in range (:meth:`in_range`) and above the noise floor of the measured
        profile; their weights."""
        ok = self.in_range(mu, I, I_range) & self.above_floor(self.I)
        w = np.ones(int(ok.sum()))
        if weighted and I_err is not None:
            e = I_err[ok]
            good = np.isfinite(e) & (e > 0)
            w = np.where(good, (I[ok] / np.where(good, e, 1.0)) ** 2, 0.0)
        return mu[ok], np.log(I[ok]), w


def _sq_misfit(curve, mu, lnI):
    if curve is None:
        return None
    x, y = curve
    return (lnI - np.interp(mu, x, y)) ** 2


def objective(A, profiles_data, n_grid=None, keep=False):
    """J(A) for prepared data: list of (profile, mu, ln I, w)."""
    num = 0.0
    den = 0.0
    for prof, mu, lnI, w in profiles_data:
        if mu.size == 0:
            continue
        sq = _sq_misfit(prof.curve(A, None if n_grid is None else n_grid[prof.idx], keep=keep), mu, lnI)
        if sq is None:
            return math.inf
        num += float(np.dot(w, sq))
        den += float(w.sum())
    return num / den if den > 0 else math.nan


class _Fit(NamedTuple):
    """The outcome of :func:`_minimise`."""
    A: float
    J: float
    status: FitStatus
    message: str
    scan_J: np.ndarray


def _minimise(data, scan_A, scan_keep, xatol):
    """Scan + bracketed Brent in ln A.  Returns a :class:`_Fit` (A, J, status, message, scan_J)."""
    from scipy.optimize import minimize_scalar

    scan_J = np.array([objective(a, data, keep=scan_keep) for a in scan_A])
    if not np.any(np.isfinite(scan_J)):
        return _Fit(math.nan, math.nan, FitStatus.NO_POINTS, "objective not finite anywhere on the scan", scan_J)
    j = int(np.nanargmin(np.where(np.isfinite(scan_J), scan_J, np.nan)))
    if j == 0 or j == scan_A.size - 1:
        return _Fit(float(scan_A[j]), float(scan_J[j]), FitStatus.EDGE,
                    f"minimum at the edge of A_bounds (A = {scan_A[j]:.4g}); widen A_bounds", scan_J)
    lo, hi = scan_A[j - 1], scan_A[j + 1]
    # one fixed grid per profile inside the bracket (the finest one, at its low end),
    # so that the objective is smooth in A during the refinement
    n_grid = {prof.idx: prof.grid_n(lo) for prof, *_ in data}
    res = minimize_scalar(lambda t: objective(math.exp(t), data, n_grid), method="bounded",
                          bounds=(math.log(lo), math.log(hi)), options={"xatol": xatol})
    A = math.exp(res.x)
    if res.success:
        return _Fit(A, float(res.fun), FitStatus.CONVERGED, "converged", scan_J)
    return _Fit(A, float(res.fun), FitStatus.NOT_CONVERGED, f"minimiser: {res.message}", scan_J)


def _fit_points(data, scan_A, xatol):
    """The statistic the bootstrap resamples: A fitted to the points ``data`` (one
    ``(profile, mu, ln I, w)`` per profile) by :func:`_minimise`, or NaN where that fit does
    not converge inside the scan (no points, an edge minimum, no convergence)."""
    fit = _minimise(data, scan_A, True, xatol)
    return fit.A if fit.status == FitStatus.CONVERGED else math.nan


def _interval(A, boots, level, method, n_units):
    """Bootstrap interval: t (default) or percentile; (nan, nan) without replicates."""
    if boots.size < 2:
        return (math.nan, math.nan)
    if method == "percentile":
        q = 100 * np.array([(1 - level) / 2, (1 + level) / 2])
        lo, hi = np.percentile(boots, q)
        return (float(lo), float(hi))
    from scipy.stats import t as student_t

    # resampling n units with replacement gives a variance (n-1)/n of the true one,
    # and n units carry n - 1 degrees of freedom.  The spread is taken in ln A (the
    # variable of the minimisation), so the interval stays positive however noisy
    # the data; for small spreads it is A -/+ t s as in linear terms.
    boots = boots[boots > 0]
    if boots.size < 2:
        return (math.nan, math.nan)
    se = float(np.std(np.log(boots), ddof=1)) * math.sqrt(n_units / (n_units - 1))
    half = float(student_t.ppf((1 + level) / 2, n_units - 1)) * se
    return (A * math.exp(-half), A * math.exp(half))


def fit_A(rheology, profiles, I_range=I_WINDOW, bc="dirichlet", *, A_bounds=(0.05, 5.0),
          n_scan=25, n_boot=200, level=0.95, seed=0, weighted=False, d=1.0, P=1.0, m=1.0, n=None,
          xatol=1e-5, interval_method="t"):
    """Fit the nonlocal amplitude A to DEM annular profiles (see module notes).

    Parameters
    ----------
    rheology : LocalRheology
        The local law fitted on planar shear.
    profiles : sequence of mapping
        One per annulus, with ``R``, ``Ro`` [d] and ``mu_wall`` (= S_w/P_w)
        and 1-D arrays ``r`` [d], ``mu`` [-], ``I`` [-] of equal length;
        optional ``I_err`` [-] (used with ``weighted=True``), per-block arrays
        ``mu_blocks``, ``I_blocks`` of shape ``(n_blocks, len(r))`` or replicates
        ``mu_boot``, ``I_boot`` for the bootstrap, ``batches`` for the jackknife.
    I_range : (float, float), optional
        DEM points with ``I_range[0] <= I <= I_range[1]`` are compared.
    bc : {"dirichlet", "neumann"}, optional
        Fluidity boundary condition of the NGF solves.
    A_bounds : (float, float), optional
        Search range for A, ``0 < low < high``.
    n_scan : int, optional
        Points of the logarithmic coarse scan (>= 3).
    n_boot : int, optional
        Bootstrap replicates (0: no bootstrap interval).
    level : float, optional
        Confidence level of the interval, in (0, 1).
    seed : int, optional
        Seed of the bootstrap resampling.
    weighted : bool, optional
        Weight points by ``(I/I_err)^2`` (needs ``I_err``).
    d, P, m : float, optional
        Grain diameter, pressure, grain mass (units of the solves).
    n : int, optional
        Fixed solver grid for every solve (default: converged default grids).
    xatol : float, optional
        Tolerance on ``ln A`` of the bounded minimisation.
    interval_method : {"t", "percentile", "jackknife"}, optional
        ``"t"`` (default): ``A exp(-/+ t_{n-1} s_boot sqrt(n/(n-1)))``, ``s_boot`` the
        standard deviation of ln A over the bootstrap fits, ``n`` the resampled units
        (blocks; the fewest over the profiles): this corrects the under-coverage of
        the bootstrap with few blocks (with 8 the percentile interval covers about
        89 % instead of 95 %).  ``"percentile"``: the central ``level`` range of the
        bootstrap fits.  ``"jackknife"``: delete-one-batch (:func:`_jackknife_interval`).

    Returns
    -------
    CalibrationResult
        ``.A``, ``.interval``, ``.objective``, ``.status`` (a :class:`FitStatus`),
        ``.message``, ``.success``, ``.n_points`` and diagnostics.  Numerical trouble is
        reported in ``status``; invalid input raises ``ParameterError``.
    """
    problem = _prepare(rheology, profiles, I_range, bc, A_bounds=A_bounds, n_scan=n_scan, n_boot=n_boot,
                       level=level, seed=seed, weighted=weighted, d=d, P=P, m=m, n=n, xatol=xatol,
                       interval_method=interval_method)
    if sum(problem.counts) == 0:
        return _result(problem, *_no_points(problem))
    fit = _minimise(problem.data, problem.scan_A, True, xatol)
    return _result(problem, fit, _spread(problem, fit))


class _Problem:
    """One call of :func:`fit_A`, validated and prepared (:func:`_prepare`)."""

    def __init__(self, rheology, profiles, profs, data, scan_A, options):
        self.rheology = rheology
        self.profiles = profiles          # as given (the jackknife remakes them)
        self.profs = profs                # each as a _Profile
        self.data = data                  # (profile, mu, ln I, w) of the points each fits
        self.counts = [int(t[1].size) for t in data]
        self.scan_A = scan_A              # the coarse logarithmic scan of A
        self.options = options            # fit_A's keyword options, validated


def _check_pair(name, pair):
    """``(low, high)`` from ``pair``: two numbers with ``0 < low < high``, else ParameterError."""
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {pair!r}: expected two numbers (low, high)") from None
    lo = check_number(f"{name}[0]", lo, 0.0, None, lo_open=True)
    hi = check_number(f"{name}[1]", hi, lo, None, lo_open=True)
    return lo, hi


def _prepare(rheology, profiles, I_range, bc, *, A_bounds, n_scan, n_boot, level, seed, weighted, d, P, m, n,
             xatol, interval_method):
    """Validate the arguments of :func:`fit_A` (ParameterError on the first bad one) and
    prepare its fit: a :class:`_Problem` with each profile as a :class:`_Profile`, the points
    it fits (:meth:`_Profile.select`) and the logarithmic scan of A over ``A_bounds``."""
    check_rheology(rheology)
    bc = check_choice("bc", bc, BCS)
    I_range = _check_pair("I_range", I_range)
    A_bounds = _check_pair("A_bounds", A_bounds)
    n_scan = check_number("n_scan", n_scan, 3, None, integer=True)
    n_boot = check_number("n_boot", n_boot, 0, None, integer=True)
    level = check_number("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
    interval_method = check_choice("interval_method", interval_method, INTERVAL_METHODS)
    seed = check_number("seed", seed, 0, None, integer=True)
    check_number("d", d, 0.0, None, lo_open=True)
    check_number("P", P, 0.0, None, lo_open=True)
    check_number("m", m, 0.0, None, lo_open=True)
    if n is not None:
        n = check_number("n", n, 3, None, integer=True)
    if isinstance(profiles, dict) or not hasattr(profiles, "__len__") or len(profiles) == 0:
        raise ParameterError("profiles: expected a non-empty sequence of profile mappings")
    profs = [_Profile(i, p, rheology, bc, d=d, P=P, m=m, n=n) for i, p in enumerate(profiles)]
    data = [(pr, *pr.select(pr.mu, pr.I, I_range, weighted, pr.I_err)) for pr in profs]
    options = dict(I_range=I_range, bc=bc, A_bounds=A_bounds, n_scan=n_scan, n_boot=n_boot, level=level,
                   seed=seed, weighted=weighted, d=d, P=P, m=m, n=n, xatol=xatol, interval_method=interval_method)
    return _Problem(rheology, profiles, profs, data, np.geomspace(*A_bounds, n_scan), options)


class _Spread(NamedTuple):
    """A's interval and what it was made from."""
    interval: tuple
    bootstrap: np.ndarray       # A of each successful bootstrap replicate
    jackknife: list | None      # the leave-one-batch-out A per profile (jackknife only)
    n_boot: int                 # the replicates (bootstrap) or refits (jackknife) made
    n_failed: int


def _no_points(problem):
    """The fit and the interval of a problem without any point to fit."""
    fit = _Fit(math.nan, math.nan, FitStatus.NO_POINTS,
               f"no DEM points with I in {problem.options['I_range']} inside the NGF mu range",
               np.full(problem.options["n_scan"], np.nan))
    return fit, _Spread((math.nan, math.nan), np.array([]), None, problem.options["n_boot"], 0)


def _spread(problem, fit):
    """A's interval by the problem's ``interval_method`` around the fit (a :class:`_Spread`):
    the bootstrap (:func:`_bootstrap` of :func:`_fit_points` on :func:`_replicate`) or the
    jackknife (:func:`_jackknife` of :func:`_refit_statistic`); none unless the fit converged
    or stopped at the edge of ``A_bounds``."""
    o, profs = problem.options, problem.profs
    given = all(pr.boot is not None for pr in profs)
    if not given and any(pr.boot is not None for pr in profs):
        raise ParameterError("profiles: mu_boot/I_boot given for some profiles only; give them for all or none")
    n_boot = min(o["n_boot"], min(pr.boot[0].shape[0] for pr in profs)) if given else o["n_boot"]
    usable = fit.status in (FitStatus.CONVERGED, FitStatus.EDGE)
    if o["interval_method"] == "jackknife":
        if not usable:
            return _Spread((math.nan, math.nan), np.array([]), None, n_boot, 0)
        jack = _jackknife(problem.profiles, _refit_statistic(problem))
        n_fail = sum(int(np.sum(~np.isfinite(loo))) for loo in jack)
        return _Spread(_jackknife_interval(fit.A, jack, n_fail, o["level"]), np.array([]), jack,
                       sum(loo.size for loo in jack), n_fail)
    boots, n_fail = np.array([]), 0
    if n_boot > 0 and usable:
        xatol = max(o["xatol"], 1e-4)
        boots, n_fail = _bootstrap(lambda b, rng: _replicate(problem, b, rng),
                                   lambda data: _fit_points(data, problem.scan_A, xatol),
                                   n_boot, np.random.default_rng(o["seed"]))
    n_units = min(_units(pr, c) for pr, c in zip(profs, problem.counts) if c > 0)
    return _Spread(_interval(fit.A, boots, o["level"], o["interval_method"], n_units), boots, None, n_boot, n_fail)


def _bootstrap(resample, statistic, n_boot, rng):
    """Bootstrap replicates of a statistic: ``statistic(resample(b, rng))`` for
    ``b = 0 … n_boot − 1`` in turn.  Returns (the values that are not NaN, in order, as an
    array; the number of NaN values: the failed replicates)."""
    values, n_fail = [], 0
    for b in range(n_boot):
        value = statistic(resample(b, rng))
        if math.isnan(value):
            n_fail += 1
        else:
            values.append(value)
    return np.array(values), n_fail


def _replicate(problem, b, rng):
    """The ``b``-th bootstrap replicate of the points a problem fits, one ``(profile, mu,
    ln I, w)`` per profile, from the profile's ``b``-th given replicate (``mu_boot``,
    ``I_boot``), else from its blocks drawn with replacement and averaged, else from its
    own points drawn with replacement (unweighted but in the last case; the draws come
    from ``rng``, profile by profile)."""
    I_range = problem.options["I_range"]
    rep = []
    for pr, mu, lnI, w in problem.data:
        if pr.boot is not None:
            mb, ib = pr.boot
            rep.append((pr, *pr.select(mb[b], ib[b], I_range, False)))
        elif pr.blocks is not None:
            mb, ib = pr.blocks
            k = rng.integers(0, mb.shape[0], mb.shape[0])
            rep.append((pr, *pr.select(mb[k].mean(axis=0), ib[k].mean(axis=0), I_range, False)))
        else:
            k = rng.integers(0, mu.size, mu.size) if mu.size else np.array([], int)
            rep.append((pr, mu[k], lnI[k], w[k]))
    return rep


def profile_of_batches(profile, sel=None):
    """The calibration profile of the batches ``sel`` (indices; default all) of
    ``profile["batches"]``: every quantity the fit uses recomputed from those batches alone,
    as :func:`ngf.measure.radial_profiles` makes them from a window's blocks — ``mu = |σ_rθ|/P``
    and ``I = |s|/sqrt(P)`` from the batches' means of the signed shear rate ``s``, ``σ_rθ`` and
    ``P`` (d = m = 1), the noise floor ``I_floor`` from their scatter, and the annulus' own
    ``mu_wall = <S_w>/P_w`` and ``Ro = <Ro>``.

    ``profile["batches"]`` holds arrays ``s, sigma_rt, P`` (shape (k, n_r), on the profile's
    points) and ``S_w, Ro`` (shape (k,)), and the scalar ``P_w``; the batches are consecutive
    stretches of the run's window (:func:`annular_profile` with ``batches``).  Returns a new
    profile without ``batches`` or bootstrap replicates.
    """
    b = profile["batches"]
    k = np.asarray(b["s"]).shape[0]
    sel = np.arange(k) if sel is None else np.asarray(sel, int)
    s, srt, Pm = (np.asarray(b[key], float)[sel] for key in ("s", "sigma_rt", "P"))
    with np.errstate(invalid="ignore", divide="ignore"):
        s_mean, Pbar = s.mean(axis=0), Pm.mean(axis=0)
        se_s = s.std(axis=0, ddof=1) / math.sqrt(sel.size) if sel.size > 1 else np.full(s_mean.shape, np.nan)
        out = {key: v for key, v in profile.items()
               if key not in ("batches", "mu_boot", "I_boot", "mu_blocks", "I_blocks", "I_err")}
        out.update(mu=np.abs(srt.mean(axis=0)) / Pbar, I=np.abs(s_mean) / np.sqrt(Pbar),
                   I_floor=Z_FLOOR * se_s / np.sqrt(Pbar),
                   mu_wall=float(np.mean(np.asarray(b["S_w"], float)[sel])) / float(b.get("P_w", 1.0)),
                   Ro=float(np.mean(np.asarray(b["Ro"], float)[sel])), n_blocks=int(sel.size))
    return out


def _refit_statistic(problem):
    """The statistic the jackknife resamples: a function of a list of profile mappings
    giving A of :func:`fit_A` on them with the problem's options (no interval), or NaN
    where that fit did not converge inside ``A_bounds``."""
    options = {k: v for k, v in problem.options.items() if k not in ("seed", "interval_method")}
    options["n_boot"] = 0

    def statistic(profiles):
        r = fit_A(problem.rheology, profiles, **options)
        return r.A if r.status == FitStatus.CONVERGED and r.A > 0 else math.nan
    return statistic


def _jackknife(profiles, statistic):
    """The delete-one-batch jackknife values of ``statistic`` (a function of a list of
    profile mappings): for each profile j and each of its k_j batches i, the statistic of
    the profiles with profile j remade from its other batches (:func:`profile_of_batches`:
    the wall stress, the outer radius and the noise floor included) and the others as
    given.  Returns one array of k_j values per profile."""
    missing = [i for i, p in enumerate(profiles) if p.get("batches") is None]
    if missing:
        raise ParameterError(f"interval_method = 'jackknife': profiles {missing} carry no batches "
                             "(give each profile its 'batches', see profile_of_batches)")
    jack = []
    for j, p in enumerate(profiles):
        k = int(np.asarray(p["batches"]["s"]).shape[0])
        if k < 3:
            raise ParameterError(f"profiles[{j}]: {k} batches; the jackknife needs at least 3")
        loo = []
        for i in range(k):
            sub = list(profiles)
            sub[j] = profile_of_batches(p, np.delete(np.arange(k), i))
            loo.append(statistic(sub))
        jack.append(np.array(loo))
    return jack


def _jackknife_interval(A, jack, n_fail, level):
    """The delete-one-batch jackknife interval of ``A`` (``interval_method="jackknife"``) from
    the leave-one-out values ``jack`` of :func:`_jackknife` (NaN: a failed refit, ``n_fail``
    of them).  The annuli are independent runs, so the variances add (a stratified
    jackknife): ``s² = Σ_j (k_j − 1)/k_j Σ_i (ln A_(j,i) − mean_i ln A_(j,i))²`` over the
    refits that succeeded, and the interval is ``A exp(∓ t s)`` with ``t`` Student's at
    ``min_j k_j − 1`` degrees of freedom; (NaN, NaN) when more than half the refits failed."""
    from scipy.stats import t as student_t

    ks = [loo.size for loo in jack]
    if n_fail > sum(ks) // 2:
        return (math.nan, math.nan)
    var = 0.0
    for loo in jack:
        ln = np.log(loo[np.isfinite(loo)])
        if ln.size >= 2:
            var += (ln.size - 1) / ln.size * float(np.sum((ln - ln.mean()) ** 2))
    half = float(student_t.ppf((1 + level) / 2, min(ks) - 1)) * math.sqrt(var)
    return (A * math.exp(-half), A * math.exp(half))


def _units(pr, count):
    """Resampled units of a profile for the t interval: its blocks, else its points."""
    if pr.n_units is not None:
        return int(pr.n_units)
    if pr.blocks is not None:
        return pr.blocks[0].shape[0]
    return max(count, 2)


def _per_profile(data, profs, A, I_range):
    """Misfit of each geometry at the optimum (see CalibrationResult.per_profile)."""
    out = []
    for (pr, mu, lnI, _), p in zip(data, profs):
        n_range = int(np.sum(pr.in_range(pr.mu, pr.I, I_range)))
        row = {"R": pr.R, "n_points": int(mu.size), "resolved": (mu.size / n_range) if n_range else math.nan,
               "rms": math.nan, "bias": math.nan, "mu": mu, "residual": np.zeros(0)}
        curve = pr.curve(A)
        if mu.size and curve is not None:
            res = lnI - np.interp(mu, *curve)
            row.update(rms=float(np.sqrt(np.mean(res ** 2))), bias=float(np.mean(res)), residual=res)
        out.append(row)
    return out


def _result(problem, fit, spread):
    """The :class:`CalibrationResult` of a problem's fit (a :class:`_Fit`) and its interval
    (a :class:`_Spread`): the one place it is made."""
    I_range, counts = problem.options["I_range"], problem.counts
    message = fit.message
    if spread.n_failed:
        message += (f"; {spread.n_failed} of {spread.n_boot} bootstrap replicates failed "
                    "(edge of A_bounds or no points)")
    return CalibrationResult(
        A=float(fit.A), interval=spread.interval, objective=float(fit.J), status=fit.status, message=message,
        n_points=int(sum(counts)), n_points_per_profile=counts,
        n_below_floor=[int(np.sum(pr.in_range(pr.mu, pr.I, I_range) & ~pr.above_floor(pr.I)))
                       for pr in problem.profs],
        per_profile=_per_profile(problem.data, problem.profs, fit.A, I_range) if np.isfinite(fit.A) else [],
        scan_A=problem.scan_A, scan_objective=fit.scan_J, bootstrap=spread.bootstrap,
        level=problem.options["level"], n_boot=spread.n_boot, n_boot_failed=int(spread.n_failed),
        jackknife=spread.jackknife, interval_method=problem.options["interval_method"])


def assess(result, steady=None, A_ref=None, thresholds=None, batch_travel=None):
    """A verdict on a calibration: ``{"verdict", "reasons", "summary", "checks"}``.

    ``verdict`` is ``"reliable"``, ``"caution"`` (use with the stated reservations) or
    ``"unreliable"`` (do not use A); ``reasons`` lists each failed check in words.  The
    checks, with ``THRESHOLDS``: the minimiser converged inside ``A_bounds``; the overall
    rms misfit of ln I (≤ ln 2 good, > ln 3 unreliable); each geometry's mean residual (a
    bias beyond ln 2: one A does not describe every geometry) and number of points; the
    fraction of points above the noise floor; the failed bootstrap replicates; the
    relative half-width of the interval; when the caller passes ``steady`` (a list of
    (name, bool) for the runs), that every run passed its stationarity test; and, with
    ``batch_travel`` (a list of (name, wall travel of one batch, :func:`batch_travel`) for
    the annuli), that the interval was made from batches of at least
    ``THRESHOLDS["batch_travel"]``, the shortest shown to cover (shorter ones are correlated
    by the creep's bursts and give intervals too narrow by up to a factor 2).  ``summary``
    is one line: A, its interval, the verdict and, with ``A_ref`` (e.g. the paper's value),
    whether it lies inside the interval.
    """
    th = dict(THRESHOLDS)
    th.update(thresholds or {})
    bad, warn = [], []
    for check in (_check_fit, _check_geometries, _check_interval):
        b, w = check(result, th)
        bad += b
        warn += w
    for name, ok in (steady or []):
        if not ok:
            warn.append(f"{name} did not pass its stationarity test: A may still move with a longer transient")
    warn += _check_batches(batch_travel or [], th)
    verdict = "unreliable" if bad else ("caution" if warn else "reliable")
    reasons = bad + warn
    return {"verdict": verdict, "reasons": reasons, "summary": _summary(result, verdict, reasons, steady, A_ref),
            "checks": {"rms_log_I": result.rms_log_I, "boot_failed": int(result.n_boot_failed),
                       "n_boot": int(result.n_boot)}}


def _check_fit(result, th):
    """The checks of :func:`assess` on the fit itself (convergence, overall misfit):
    (reasons it is unreliable, reasons for caution)."""
    bad, warn = [], []
    if result.status != FitStatus.CONVERGED or not np.isfinite(result.A):
        bad.append(f"the fit did not converge inside A_bounds ({result.message})")
    rms = result.rms_log_I
    if np.isfinite(rms):
        if rms > th["rms_poor"]:
            bad.append(f"the misfit is large: rms of ln I = {rms:.2f} (a factor {math.exp(rms):.1f} in I; "
                       f"above ln 3 = {th['rms_poor']:.2f})")
        elif rms > th["rms_good"]:
            warn.append(f"the misfit is moderate: rms of ln I = {rms:.2f} (a factor {math.exp(rms):.1f} in I; "
                        f"above ln 2 = {th['rms_good']:.2f})")
    return bad, warn


def _check_geometries(result, th):
    """The checks of :func:`assess` on each geometry (points, bias, points above the noise
    floor): (reasons it is unreliable: none, reasons for caution)."""
    warn = []
    for p in result.per_profile:
        name = f"R = {p['R']:g}"
        if p["n_points"] < th["points"]:
            warn.append(f"{name}: only {p['n_points']} points above the noise floor in the I range")
        if np.isfinite(p["bias"]) and abs(p["bias"]) > th["bias"]:
            warn.append(f"{name}: the DEM creep is {'above' if p['bias'] > 0 else 'below'} the NGF curve by a "
                        f"factor {math.exp(abs(p['bias'])):.1f} on average (one A does not fit every geometry)")
        if np.isfinite(p["resolved"]) and p["resolved"] < th["resolved"]:
            warn.append(f"{name}: {100 * (1 - p['resolved']):.0f} % of its points in the I range are below the "
                        "noise floor")
    return [], warn


def _check_interval(result, th):
    """The checks of :func:`assess` on the interval (failed replicates, width): (reasons it
    is unreliable, reasons for caution)."""
    bad, warn = [], []
    A = result.A
    lo, hi = result.interval
    nb = int(result.n_boot)
    nf = int(result.n_boot_failed)
    if nb:
        frac = nf / nb
        if frac > th["boot_failed_poor"]:
            bad.append(f"{nf} of {nb} bootstrap replicates failed: the interval means nothing")
        elif frac > th["boot_failed"]:
            warn.append(f"{nf} of {nb} bootstrap replicates failed: the interval is doubtful")
    if np.isfinite(lo) and np.isfinite(hi) and A > 0:
        half = 0.5 * (hi - lo) / A
        if half > th["width_poor"]:
            bad.append(f"A is not constrained by the data: the interval spans ±{100 * half:.0f} %")
        elif half > th["width"]:
            warn.append(f"A is poorly constrained: the interval spans ±{100 * half:.0f} %")
    elif nb:
        warn.append("no interval (no successful bootstrap replicate)")
    return bad, warn


def _check_batches(batch_travel, th):
    """The check of :func:`assess` on the batches the interval resampled: reasons for
    caution, one for all the annuli whose batches are shorter than ``th["batch_travel"]``."""
    short = [(name, L) for name, L in batch_travel if np.isfinite(L) and L < th["batch_travel"]]
    if not short:
        return []
    names = ", ".join(f"{name} ({L:.3g})" for name, L in short)
    return [f"the interval is made from batches shorter than a wall travel of {th['batch_travel']:.0f}, "
            f"the shortest shown to cover: {names}; it may be too narrow by up to a factor 2 "
            "(merge the blocks into fewer batches, or average longer)"]


def annulus_name(R):
    """How a verdict of :func:`assess` names the annulus of inner radius ``R`` (its runs'
    stationarity and batches)."""
    return f"the annulus R = {R:g}"


def batch_travel(ds, batches=0):
    """The wall travel [d] of one batch of an annular run's window, the unit its interval
    resamples: its blocks, or, with ``0 < batches <`` its blocks, the batches
    :func:`ngf.measure.blocks.rebin` merges them into (the leftover earliest blocks dropped)."""
    nb = int(ds.sizes["block"])
    per_block = float(np.mean(ds["block_duration"].values)) * float(ds.attrs["cell_V"])
    return per_block * (nb // batches if 0 < batches < nb else 1)


def _summary(result, verdict, reasons, steady, A_ref):
    """The one-line summary of :func:`assess`."""
    A, rms = result.A, result.rms_log_I
    lo, hi = result.interval
    iv = f" [{lo:.2f}, {hi:.2f}]" if np.isfinite(lo) and np.isfinite(hi) else ""
    line = f"A = {A:.2f}{iv}" if np.isfinite(A) else "A: no value"
    words = {"reliable": "reliable", "caution": "use with caution", "unreliable": "do not use"}[verdict]
    line += f", {words}"
    if steady is not None and all(ok for _, ok in steady):
        line += ", steady"
    if np.isfinite(rms):
        line += f", rms ln I {rms:.2f}"
    if A_ref is not None and np.isfinite(lo) and np.isfinite(hi):
        inside = lo <= A_ref <= hi
        line += f"; the paper's {A_ref:.2f} is {'inside' if inside else 'outside'} the interval"
    if reasons:
        line += " (" + "; ".join(reasons) + ")"
    return line


def profile_of_run(ds, stress="contact", average="area", n_boot=200, seed=0, batches=0):
    """The calibration input of one annular run (a run file opened with xarray, or the
    Dataset :func:`ngf.dem.run` returns): the profile dict :func:`fit_A` takes — ``r, mu, I,
    I_err, I_floor`` over the gap 2 d or more from either wall, ``R``, the mean ``Ro``,
    ``mu_wall = S_w/P_w``, ``n_blocks`` and, with ``n_boot > 0``, the bootstrap replicates
    (blocks resampled, seeded: give each annulus its own ``seed``, e.g. from
    ``numpy.random.SeedSequence(0).spawn(n)``).  ``stress``, ``average``, ``batches`` as in
    a campaign's ``[calibration]`` (docs/campaigns.md)."""
    return annular_profile(ds, stress=stress, average=average, n_boot=n_boot, seed=seed, batches=batches)[0]


def point_of_run(ds, stress="contact", average="area"):
    """The (μ, I) point of one planar run, with its errors, pressure, packing and the
    stationarity of its window: a dict of ``V, I, I_err, mu, mu_err, P, phi, gamma_dot,
    I_floor, steady, ...``; a list of them is the input of
    :meth:`ngf.rheology.LocalRheology.fit` (``I``, ``mu``, ``sigma = mu_err``)."""
    return planar_point(ds, stress=stress, average=average)


def planar_point(ds, stress="contact", average="area"):
    """The bulk point of one planar run (:func:`point_of_run`): ``V``, the bulk values of
    :func:`ngf.measure.planar_bulk` (``I, I_err, mu, mu_err, P, phi, gamma_dot, I_floor``),
    ``n_grains`` and the stationarity of its window (:func:`ngf.measure.stationarity.steady_summary`)."""
    b = planar_bulk(ds, stress=stress, average=average)
    keys = ("I", "I_err", "mu", "mu_err", "P", "phi", "gamma_dot", "I_floor")
    return {"V": float(ds.attrs["cell_V"]), **{k: float(b[k]) for k in keys}, "n_grains": int(ds.attrs["n_grains"]),
            **steady_summary(ds)}


def annular_profile(ds, stress="contact", average="area", n_boot=0, seed=0, batches=0):
    """The calibration input of one annular run (a profile for :func:`fit_A`), its summary
    numbers, and the full radial profiles (:func:`profile_of_run` gives the profile alone).

    The profile holds the points 2 d or more from either wall: ``r, mu, I, I_err,
    I_floor`` (the noise floor: points at or below it are not fitted), the run's ``R``,
    mean ``Ro`` and ``mu_wall = S_w/P_w``, its ``n_blocks``, and with ``n_boot > 0`` the
    bootstrap replicates ``mu_boot, I_boot`` (blocks resampled with replacement, seeded),
    and the ``batches`` :func:`profile_of_batches` remakes it from.
    ``batches > 0``: the window's blocks are merged into that many batches of consecutive
    blocks first (:func:`ngf.measure.blocks.rebin`), so that the jackknife errors and the
    bootstrap resample stretches longer than the creep's correlation time; the stationarity
    test still sees every block.
    """
    nb = int(ds.sizes["block"])
    prof_ds = rebin(ds, batches) if 0 < batches < nb else ds
    pr = radial_profiles(prof_ds, stress=stress, average=average, n_boot=n_boot, seed=seed)
    R = float(ds.attrs["cell_R"])
    r = pr["r"]
    inner = (r > r[0] + 2.0) & (r < r[-1] - 2.0) & np.isfinite(pr["mu"])
    # Eq. 6 fit: μ(r) = K / r² by least squares over the gap (2 d from the walls)
    x = 1.0 / r[inner] ** 2
    K = float(np.sum(x * pr["mu"][inner]) / np.sum(x * x)) if inner.any() else float("nan")
    prof = {"R": R, "Ro": pr["Ro_mean"], "mu_wall": pr["mu_wall"], "r": r[inner], "mu": pr["mu"][inner],
            "I": pr["I"][inner], "I_err": pr["I_err"][inner], "I_floor": pr["I_floor"][inner],
            "n_blocks": pr["n_blocks"]}
    if n_boot > 0:
        prof.update(mu_boot=pr["mu_boot"][:, inner], I_boot=pr["I_boot"][:, inner])
    prof["batches"] = {"s": shear_rate_signed(r, pr["v_theta_blocks"])[:, inner],
                       "sigma_rt": pr["sigma_rt_blocks"][:, inner], "P": pr["P_blocks"][:, inner],
                       "S_w": wall_stress_blocks(prof_ds),
                       "Ro": np.asarray(prof_ds["block_Ro"].values, float),
                       "P_w": float(ds.attrs.get("cell_P_w", 1.0))}
    summary = {"R": R, "sector": float(ds.attrs["cell_sector"]), "V": float(ds.attrs["cell_V"]),
               "Ro": pr["Ro_mean"], "S_w": pr["S_w"], "S_w_err": pr["S_w_err"], "mu_wall": pr["mu_wall"],
               "mu_wall_eq6_fit": K / R ** 2, "P_outer": pr["P_outer"], "P_outer_err": pr["P_outer_err"],
               "n_grains": int(ds.attrs["n_grains"]), **steady_summary(ds)}
    return prof, summary, pr
