"""The local inertial rheology mu_loc(I) (paper Eq. 5, SPEC section 7).

.. math::

    \\mu_{loc}(I) = \\mu_0 + b I + (\\mu_s - \\mu_0) e^{-I/C}

``mu_loc(0) = mu_s`` (the yield friction), and for large ``I`` the law tends to
the straight line ``mu0 + b I``.  Everything is dimensionless: ``I = gdot
sqrt(m/P)`` is the inertial number, ``mu = tau/P`` the stress ratio.

Monotonicity
    ``mu_loc'(I) = b + (mu0 - mu_s)/C e^{-I/C}``.  If ``mu0 >= mu_s`` the law is
    concave and increasing for every ``I`` (every row of the paper's Table 2).
    If ``mu0 < mu_s`` it is convex, and it *decreases* on ``0 <= I < I_min``,
    ``I_min = C ln((mu_s - mu0)/(b C))``, whenever ``b C < mu_s - mu0``: such a
    law is reported as not monotonic (:attr:`LocalRheology.is_monotonic`,
    :meth:`LocalRheology.non_monotonic_range`, and a warning from
    :meth:`LocalRheology.fit`).

Inverse and its range policy (:meth:`LocalRheology.I`)
    * ``mu <= mu_s`` gives ``I = 0`` (no local flow below yield);
    * ``mu > mu_s`` gives the unique root on the branch where ``mu_loc``
      increases (for a non-monotonic law this is the largest root, so the
      inverse jumps from 0 to ``I > I_min`` at ``mu_s``);
    * NaN in gives NaN out;
    * above the fitted range (a root ``I > I_max``, where ``I_max`` is the
      largest ``I`` of the fit data, or the value given to the constructor):
      ``beyond="extrapolate"`` (the default) returns the formula's root,
      ``beyond="nan"`` returns NaN there, ``beyond="raise"`` raises
      :class:`ngf.errors.ParameterError`.  With ``I_max = None`` nothing is
      beyond range.  The continuum solvers always extrapolate.

The inverse is a vectorised Newton iteration that converges monotonically
(from the left for the concave law, from the right for the convex one, both
started from closed-form bounds of the root), typically in 4-8 iterations to
machine precision.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ngf.errors import ParameterError, check_choice, check_number

__all__ = [
    "LocalRheology",
    "LinearRheology",
    "NonMonotonicRheologyWarning",
]

PARAM_NAMES = ("mu_s", "mu0", "b", "C")
BEYOND_POLICIES = ("extrapolate", "nan", "raise")


class NonMonotonicRheologyWarning(RuntimeWarning):
    """A fitted mu_loc(I) decreases somewhere (its inverse is not single-valued)."""


class UndeterminedParameterWarning(UserWarning):
    """A fitted parameter is not determined by the points: its standard error is at least
    its value (or it sits on its bound).  The fitted curve over the points still is."""


def _check_params(mu_s, mu0, b, C):
    mu_s = check_number("mu_s", mu_s, 0.0, None)
    mu0 = check_number("mu0", mu0, 0.0, None)
    b = check_number("b", b, 0.0, None, lo_open=True)
    C = check_number("C", C, 0.0, None, lo_open=True)
    return mu_s, mu0, b, C


class LocalRheology:
    """Local inertial rheology ``mu_loc(I) = mu0 + b I + (mu_s - mu0) exp(-I/C)``.

    Parameters
    ----------
    mu_s : float
        Yield (static) friction, ``mu_loc(0)`` [-], in ``[0, inf)``.
    mu0 : float
        Intercept of the large-``I`` asymptote ``mu0 + b I`` [-], in ``[0, inf)``.
    b : float
        Slope of the asymptote [-], in ``(0, inf)``.
    C : float
        Inertial number over which the exponential correction decays [-],
        in ``(0, inf)``.
    I_max : float or None, optional
        Upper end of the range of ``I`` over which the law was fitted; used by
        the ``beyond`` policy of :meth:`I`.  ``None``: no limit.

    Attributes
    ----------
    stderr : dict or None
        Standard errors of ``mu_s, mu0, b, C`` after :meth:`fit`, else ``None``.
    cov : ndarray, shape (4, 4) or None
        Parameter covariance after :meth:`fit` (order ``mu_s, mu0, b, C``).
    fit_info : dict or None
        ``status``, ``message``, ``success``, ``cost``, ``chi2``, ``dof``,
        ``nfev`` of the least-squares fit.

    Raises
    ------
    ngf.errors.ParameterError
        If a parameter is non-finite or outside its range.

    Examples
    --------
    >>> loc = LocalRheology(mu_s=0.265, mu0=0.27, b=1.45, C=0.025)
    >>> float(loc.mu(0.0))
    0.265
    >>> I = loc.I([0.2, 0.3, 0.4])
    >>> bool(I[0] == 0.0 and np.allclose(loc.mu(I[1:]), [0.3, 0.4]))
    True
    """

    kind = "exponential"

    def __init__(self, mu_s, mu0, b, C, *, I_max=None):
        self.mu_s, self.mu0, self.b, self.C = _check_params(mu_s, mu0, b, C)
        self.I_max = None if I_max is None else check_number("I_max", I_max, 0.0, None, lo_open=True)
        self.stderr = None
        self.cov = None
        self.fit_info = None

    # ------------------------------------------------------------------ basics
    @property
    def params(self):
        """dict: the four parameters ``mu_s, mu0, b, C``."""
        return {"mu_s": self.mu_s, "mu0": self.mu0, "b": self.b, "C": self.C}

    #: the names of the four parameters, in the constructor's order
    PARAMS = ("mu_s", "mu0", "b", "C")

    def to_dict(self):
        """The law as plain data: ``{"mu_s", "mu0", "b", "C"}`` as floats (what
        :meth:`from_dict` reads; a fit's errors and ``I_max`` are the fit's, not the law's)."""
        return {k: float(v) for k, v in self.params.items()}

    @classmethod
    def from_dict(cls, d, *, I_max=None):
        """The law of a record holding ``mu_s, mu0, b, C`` (a fit's ``local`` record, a Table 2
        row, the JSON of ``ngf fit local``; other keys are ignored): the one place a record
        becomes a law.  ``I_max``: the top of the range it was fitted on, where the caller
        wants it enforced (:meth:`I`).  ParameterError naming a missing parameter."""
        missing = [k for k in cls.PARAMS if not isinstance(d, dict) or k not in d]
        if missing:
            raise ParameterError(f"{missing[0]}: missing from the local law's record (it needs "
                                 f"{', '.join(cls.PARAMS)})")
        return cls(*(d[k] for k in cls.PARAMS), I_max=I_max)

    def __repr__(self):
        p = ", ".join(f"{k}={v:.6g}" for k, v in self.params.items())
        return f"{type(self).__name__}({p})"

    @classmethod
    def linear(cls, mu_s, b, **kw):
        """The linear law ``mu = mu_s + b I`` (a :class:`LinearRheology`)."""
        return LinearRheology(mu_s, b, **kw)

    @property
    def is_monotonic(self):
        """bool: ``mu_loc`` is non-decreasing on ``I >= 0``."""
        return self.non_monotonic_range() is None

    def non_monotonic_range(self):
        """Range of ``I`` where ``mu_loc`` decreases.

        Returns
        -------
        tuple of float or None
            ``(0, I_min)`` with ``I_min = C ln((mu_s - mu0)/(b C))`` where
            ``mu_loc' < 0``; ``None`` if the law is monotonic.
        """
        a = self.mu_s - self.mu0
        if a <= 0 or self.b * self.C >= a:
            return None
        return (0.0, self.C * math.log(a / (self.b * self.C)))

    # ------------------------------------------------------------ evaluation
    def mu(self, I):
        """Local stress ratio ``mu_loc(I)``.

        Parameters
        ----------
        I : array_like
            Inertial number(s) [-].  Negative values give NaN.

        Returns
        -------
        ndarray or float
            ``mu_loc(I)`` [-], same shape as ``I``.
        """
        I = np.asarray(I, dtype=float)
        with np.errstate(invalid="ignore"):
            out = self.mu0 + self.b * I + (self.mu_s - self.mu0) * np.exp(-I / self.C)
        out = np.where(I < 0, np.nan, out)
        return out if out.ndim else float(out)

    def dmu_dI(self, I):
        """Derivative ``d mu_loc / dI`` [-] (vectorised)."""
        I = np.asarray(I, dtype=float)
        out = self.b - (self.mu_s - self.mu0) / self.C * np.exp(-I / self.C)
        return out if out.ndim else float(out)

    def _invert(self, x):
        """Roots of ``mu_loc(I) = x`` for ``x > mu_s`` (1-D array)."""
        a = self.mu_s - self.mu0
        b, C = self.b, self.C
        if a == 0.0:
            return (x - self.mu_s) / b
        if a < 0:  # concave: start from two lower bounds, Newton climbs from the left
            s0 = b - a / C  # slope at 0; tangent at 0 lies above the curve
            I = np.maximum((x - self.mu0) / b, (x - self.mu_s) / s0)
        else:  # convex: mu_loc >= mu0 + b I, so (x - mu0)/b lies right of the root
            I = (x - self.mu0) / b
        dx = self.mu_s - x
        # residual noise floor: |f| below a few ulps of x cannot be improved
        ftol = 4.0 * np.finfo(float).eps * x
        idx = np.arange(x.size)
        Ia, dxa, fa = I, dx, ftol
        for _ in range(60):
            # residual written with expm1: exact cancellation of mu0 + a = mu_s
            em1 = np.expm1(-Ia / C)
            f = dxa + b * Ia + a * em1
            step = f / (b - a / C * (em1 + 1.0))
            Ia = Ia - step
            I[idx] = Ia
            done = (np.abs(step) <= 1e-15 * Ia) | (np.abs(f) <= fa)
            if np.all(done):
                break
            if np.any(done):
                keep = ~done
                idx, Ia, dxa, fa = idx[keep], Ia[keep], dxa[keep], fa[keep]
        return I

    def I(self, mu, beyond="extrapolate"):
        """Inverse ``I_loc(mu)`` of the local law (vectorised).

        Parameters
        ----------
        mu : array_like
            Stress ratio(s) [-].
        beyond : {"extrapolate", "nan", "raise"}, optional
            What to return where the root exceeds :attr:`I_max` (the fitted
            range): the root itself, NaN, or raise ``ParameterError``.

        Returns
        -------
        ndarray or float
            ``I_loc(mu)`` [-]: 0 where ``mu <= mu_s``, NaN where ``mu`` is NaN,
            otherwise the root on the increasing branch (see module notes).
        """
        check_choice("beyond", beyond, BEYOND_POLICIES)
        mu = np.asarray(mu, dtype=float)
        out = np.zeros(mu.shape)
        flat = out.reshape(-1)
        m = mu.reshape(-1)
        flat[np.isnan(m)] = np.nan
        act = m > self.mu_s
        if np.any(act):
            flat[act] = self._invert(m[act])
        if self.I_max is not None and beyond != "extrapolate":
            over = flat > self.I_max
            if np.any(over):
                if beyond == "raise":
                    worst = float(np.max(m[over]))
                    raise ParameterError(
                        f"mu = {worst!r}: beyond the fitted range of the local rheology "
                        f"(I_loc(mu) > I_max = {self.I_max!r}; allowed mu <= {self.mu(self.I_max)!r})")
                flat[over] = np.nan
        return out if out.ndim else float(out)

    # ------------------------------------------------------------------ fit
    @staticmethod
    def _model(p, I):
        mu_s, mu0, b, C = p
        return mu0 + b * I + (mu_s - mu0) * np.exp(-I / C)

    @staticmethod
    def _jac(p, I):
        mu_s, mu0, b, C = p
        e = np.exp(-I / C)
        return np.column_stack([e, 1.0 - e, I, (mu_s - mu0) * e * I / C ** 2])

    @classmethod
    def fit(cls, I, mu, sigma=None, *, absolute_sigma=True, p0=None):
        """Fit Eq. 5 to ``(I, mu)`` points by bounded nonlinear least squares.

        Minimises ``sum(((mu_loc(I_k) - mu_k)/sigma_k)^2)`` with
        :func:`scipy.optimize.least_squares` (trust-region reflective, bounds
        ``mu_s, mu0 >= 0`` and ``b, C > 0``), started from several initial
        guesses (the best fit is kept).

        Parameters
        ----------
        I, mu : array_like, shape (N,)
            Inertial numbers [-] (>= 0) and stress ratios [-]; N >= 4.
        sigma : array_like, shape (N,), optional
            Standard errors of ``mu`` [-] (> 0).  ``None``: unweighted.
        absolute_sigma : bool, optional
            If True (default) and ``sigma`` is given, ``sigma`` is taken as the
            true standard deviation and the covariance is ``(J^T J)^-1`` of the
            weighted residuals; otherwise it is rescaled by the reduced
            chi-squared (as always when ``sigma`` is None).
        p0 : sequence of 4 floats, optional
            Initial guess ``(mu_s, mu0, b, C)``, tried first.

        Returns
        -------
        LocalRheology
            With :attr:`stderr`, :attr:`cov`, :attr:`fit_info` filled and
            :attr:`I_max` set to ``max(I)``.  A non-monotonic result issues a
            :class:`NonMonotonicRheologyWarning`.  A least-squares failure is
            reported in ``fit_info`` (``success`` False), not raised.
        """
        I, mu, w = _fit_arrays(I, mu, sigma, npar=4)
        guesses, (mu_lin, b_lin, Imed) = _starts(I, mu, w, p0)
        best = cls._best_of(I, mu, w, guesses)
        if best is None:  # every start failed: report, return the linear guess
            out = cls(mu_lin, mu_lin, b_lin, max(Imed, 1e-8), I_max=float(np.max(I)))
            out.fit_info = {"status": -1, "message": "least squares failed from every start",
                            "success": False, "cost": np.nan, "chi2": np.nan,
                            "dof": I.size - 4, "nfev": 0}
            return out
        out = cls(*best.x, I_max=float(np.max(I)))
        _record_fit(out, best, I.size, rescale=sigma is None or not absolute_sigma)
        _warn_about_fit(out, best.x, I.size)
        return out

    @classmethod
    def _best_of(cls, I, mu, w, guesses):
        """The least-squares fit of Eq. 5 to ``(I, mu)`` with weights ``w`` from each start in
        ``guesses`` (bounded, trust-region reflective); the one of least cost among those with
        finite parameters and ``b, C > 0``, or None if there is none."""
        from scipy.optimize import least_squares

        lower = [0.0, 0.0, 0.0, 0.0]
        upper = [np.inf] * 4

        def resid(p):
            return (cls._model(p, I) - mu) * w

        def jac(p):
            return cls._jac(p, I) * w[:, None]

        best = None
        for g in guesses:
            g = np.clip(g, [0, 0, 1e-12, 1e-12], None)
            g[:2] = np.maximum(g[:2], 1e-12)
            with np.errstate(over="ignore", invalid="ignore"):
                res = least_squares(resid, g, jac=jac, bounds=(lower, upper), method="trf",
                                    x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15,
                                    max_nfev=2000)
            if not np.all(np.isfinite(res.x)) or res.x[2] <= 0 or res.x[3] <= 0:
                continue
            if best is None or res.cost < best.cost:
                best = res
        return best


class LinearRheology(LocalRheology):
    """The linear law ``mu_loc(I) = mu_s + b I`` (Eq. 5 with ``mu0 = mu_s``).

    Parameters
    ----------
    mu_s : float
        Yield friction [-], in ``[0, inf)``.
    b : float
        Slope [-], in ``(0, inf)``.
    I_max : float or None, optional
        Upper end of the fitted range (see :meth:`LocalRheology.I`).

    Notes
    -----
    ``C`` is irrelevant (the exponential term vanishes); it is set to 1 so that
    the object is a valid :class:`LocalRheology`.  ``stderr`` after
    :meth:`fit` has the keys ``mu_s`` and ``b``.
    """

    kind = "linear"

    def __init__(self, mu_s, b, *, I_max=None):
        super().__init__(mu_s, mu_s, b, 1.0, I_max=I_max)

    @property
    def params(self):
        return {"mu_s": self.mu_s, "b": self.b}

    def _invert(self, x):
        return (x - self.mu_s) / self.b

    @classmethod
    def fit(cls, I, mu, sigma=None, *, absolute_sigma=True, p0=None):
        """Weighted linear least squares for ``mu = mu_s + b I``.

        Same arguments and conventions as :meth:`LocalRheology.fit`
        (``p0`` is ignored: the problem is linear).
        """
        I, mu, w = _fit_arrays(I, mu, sigma, npar=2)
        J = np.column_stack([np.ones_like(I), I]) * w[:, None]
        p, *_ = np.linalg.lstsq(J, mu * w, rcond=None)
        mu_s, b = float(p[0]), float(p[1])
        r = J @ p - mu * w
        chi2 = float(r @ r)
        dof = I.size - 2
        cov = _covariance(J)
        if sigma is None or not absolute_sigma:
            cov = cov * (chi2 / dof if dof > 0 else np.inf)
        if mu_s < 0 or b <= 0:
            raise ParameterError(
                f"linear fit gives mu_s = {mu_s!r}, b = {b!r}: allowed mu_s >= 0, b > 0")
        out = cls(mu_s, b, I_max=float(np.max(I)))
        out.cov = cov
        se = np.sqrt(np.clip(np.diag(cov), 0, None))
        out.stderr = {"mu_s": float(se[0]), "b": float(se[1])}
        out.fit_info = {"status": 0, "message": "linear least squares", "success": True,
                        "cost": chi2 / 2, "chi2": chi2, "dof": dof, "nfev": 1}
        return out


def _fit_arrays(I, mu, sigma, npar):
    I = np.asarray(I, dtype=float).ravel()
    mu = np.asarray(mu, dtype=float).ravel()
    if I.shape != mu.shape:
        raise ParameterError(f"I, mu: shapes {I.shape} and {mu.shape} differ; expected equal lengths")
    if I.size < npar:
        raise ParameterError(f"I: {I.size} points; at least {npar} needed for the fit")
    if not (np.all(np.isfinite(I)) and np.all(np.isfinite(mu))):
        raise ParameterError("I, mu: non-finite values; expected finite numbers")
    if np.any(I < 0):
        raise ParameterError(f"I = {float(np.min(I))!r}: allowed range is [0, inf)")
    if sigma is None:
        w = np.ones_like(I)
    else:
        s = np.broadcast_to(np.asarray(sigma, dtype=float), I.shape).ravel()
        if not np.all(np.isfinite(s)) or np.any(s <= 0):
            bad = s[~(np.isfinite(s) & (s > 0))][0]
            raise ParameterError(f"sigma = {float(bad)!r}: allowed range is (0, inf)")
        w = 1.0 / s
    return I, mu, w


def _covariance(J):
    """(J^T J)^-1 by SVD (as scipy's curve_fit); infinite if J is rank-deficient."""
    _, s, VT = np.linalg.svd(J, full_matrices=False)
    if s[0] == 0 or np.any(s <= np.finfo(float).eps * max(J.shape) * s[0]):
        return np.full((J.shape[1], J.shape[1]), np.inf)
    return (VT.T / s ** 2) @ VT


def _starts(I, mu, w, p0):
    """The starts of the Eq. 5 fit: ``p0`` (if given) and six guesses about the weighted
    straight line through the points, with ``C`` a tenth, one and ten times the median
    ``I``.  Returns (the starts, (the line's ``mu_s`` and ``b``, the median ``I``))."""
    lin = np.polyfit(I, mu, 1, w=w)
    b_lin = max(float(lin[0]), 1e-3)
    mu_lin = max(float(lin[1]), 0.0)
    Imed = float(np.median(I[I > 0])) if np.any(I > 0) else 1e-2
    guesses = []
    if p0 is not None:
        guesses.append(np.clip(np.asarray(p0, float), 1e-12, None))
    for Cg in (0.1 * Imed, Imed, 10 * Imed):
        for dmu in (-0.5, 0.5):
            spread = dmu * max(np.ptp(mu), 1e-3) * 0.5
            guesses.append(np.array([max(mu_lin + spread, 0.0), mu_lin, b_lin, max(Cg, 1e-8)]))
    return guesses, (mu_lin, b_lin, Imed)


def _record_fit(out, best, n, rescale):
    """Fill ``cov``, ``stderr`` and ``fit_info`` of the law ``out`` from the least-squares
    result ``best`` on ``n`` points; ``rescale``: the covariance scaled by the reduced
    chi-squared (no ``sigma``, or ``absolute_sigma=False``)."""
    chi2 = 2.0 * best.cost
    dof = n - 4
    cov = _covariance(best.jac)
    if rescale:
        cov = cov * (chi2 / dof if dof > 0 else np.inf)
    out.cov = cov
    out.stderr = dict(zip(PARAM_NAMES, np.sqrt(np.clip(np.diag(cov), 0, None)).tolist()))
    out.fit_info = {"status": int(best.status), "message": str(best.message),
                    "success": bool(best.success), "cost": float(best.cost),
                    "chi2": float(chi2), "dof": int(dof), "nfev": int(best.nfev)}


def _warn_about_fit(out, p, n):
    """The warnings of :meth:`LocalRheology.fit` on its result ``out`` (parameters ``p``, from
    ``n`` points): parameters the points do not determine, a law that is not monotonic.
    ``stacklevel=3``: they name the line that called ``fit``."""
    loose = [(k, v, e) for k, v, e in zip(PARAM_NAMES, p, (out.stderr[k] for k in PARAM_NAMES))
             if not np.isfinite(e) or e >= abs(v)]
    if loose:
        warnings.warn(
            "Eq. 5 fit: " + ", ".join(f"{k} = {v:.3g} ± {e:.2g}" for k, v, e in loose)
            + f" {'is' if len(loose) == 1 else 'are'} not determined by these {n} points "
            "(standard error at least the value): the fitted curve over the points is, "
            f"{'this parameter is' if len(loose) == 1 else 'these parameters are'} not; compare "
            "laws by mu_loc(I) over the points, not by this value", UndeterminedParameterWarning,
            stacklevel=3)
    rng = out.non_monotonic_range()
    if rng is not None:
        warnings.warn(
            f"fitted mu_loc(I) is not monotonic: it decreases for {rng[0]:.3g} <= I < {rng[1]:.3g} "
            f"(mu0 = {out.mu0:.4g} < mu_s = {out.mu_s:.4g} and b*C < mu_s - mu0); "
            "the inverse takes the increasing branch", NonMonotonicRheologyWarning, stacklevel=3)
