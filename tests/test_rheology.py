"""Local rheology (Eq. 5): evaluation, inverse, fit with standard errors."""
import math
import warnings

import numpy as np
import pytest

from ngf.errors import ParameterError
from ngf.rheology import LinearRheology, LocalRheology, NonMonotonicRheologyWarning

TABLE2_LIKE = [
    (0.290, 0.300, 1.50, 0.014),
    (0.265, 0.270, 1.45, 0.025),
    (0.106, 0.160, 1.25, 0.011),
]


def test_mu_formula_and_limits():
    loc = LocalRheology(0.2, 0.25, 1.3, 0.02)
    I = np.array([0.0, 0.01, 0.1, 1.0])
    expect = 0.25 + 1.3 * I + (0.2 - 0.25) * np.exp(-I / 0.02)
    np.testing.assert_allclose(loc.mu(I), expect, rtol=1e-15)
    assert loc.mu(0.0) == pytest.approx(0.2, abs=1e-15)
    assert math.isnan(loc.mu(-1e-3))
    # large-I asymptote mu0 + b I
    assert loc.mu(10.0) == pytest.approx(0.25 + 13.0, rel=1e-14)


@pytest.mark.parametrize("p", TABLE2_LIKE + [(0.3, 0.2, 1.0, 0.02), (0.3, 0.3, 1.0, 0.05)])
def test_inverse_roundtrip(p):
    loc = LocalRheology(*p)
    mu = np.linspace(0.0, 2.0, 5001)
    I = loc.I(mu)
    below = mu <= loc.mu_s
    assert np.all(I[below] == 0.0)
    above = ~below
    assert np.all(I[above] > 0)
    np.testing.assert_allclose(loc.mu(I[above]), mu[above], rtol=2e-15, atol=0)
    if loc.is_monotonic:
        assert np.all(np.diff(I[above]) > 0)
    else:
        # increasing branch: the slope at the returned root is positive
        assert np.all(loc.dmu_dI(I[above]) > 0)


def test_inverse_accurate_close_to_yield():
    loc = LocalRheology(0.265, 0.27, 1.45, 0.025)
    slope0 = loc.dmu_dI(0.0)
    for eps in (1e-12, 1e-10, 1e-8):
        mu = loc.mu_s + eps
        assert loc.I(mu) == pytest.approx(eps / slope0, rel=1e-6)


def test_inverse_shapes_and_nan():
    loc = LocalRheology(0.265, 0.27, 1.45, 0.025)
    assert isinstance(loc.I(0.4), float)
    out = loc.I(np.array([[0.1, np.nan], [0.4, 0.265]]))
    assert out.shape == (2, 2)
    assert out[0, 0] == 0 and math.isnan(out[0, 1]) and out[1, 1] == 0 and out[1, 0] > 0


def test_beyond_range_policy():
    loc = LocalRheology(0.265, 0.27, 1.45, 0.025, I_max=0.1)
    mu_hi = loc.mu(0.2)
    assert loc.I(mu_hi) == pytest.approx(0.2, rel=1e-13)  # default: extrapolate
    assert math.isnan(loc.I(mu_hi, beyond="nan"))
    assert loc.I(loc.mu(0.05), beyond="nan") == pytest.approx(0.05, rel=1e-13)
    with pytest.raises(ParameterError, match="I_max"):
        loc.I([0.3, mu_hi], beyond="raise")
    with pytest.raises(ParameterError, match="beyond"):
        loc.I(0.3, beyond="clip")


def test_non_monotonic_detection():
    mono = LocalRheology(0.3, 0.2, 10.0, 0.02)  # b C = 0.2 > mu_s - mu0 = 0.1
    assert mono.is_monotonic and mono.non_monotonic_range() is None
    loc = LocalRheology(0.3, 0.2, 1.0, 0.02)
    lo, hi = loc.non_monotonic_range()
    assert lo == 0 and hi == pytest.approx(0.02 * math.log(0.1 / 0.02))
    I = np.linspace(0, hi, 50)
    assert np.all(np.diff(loc.mu(I)) < 0)
    assert loc.dmu_dI(hi) == pytest.approx(0, abs=1e-12)


@pytest.mark.parametrize("bad", [
    dict(mu_s=-0.1, mu0=0.2, b=1, C=0.1), dict(mu_s=0.1, mu0=0.2, b=0, C=0.1),
    dict(mu_s=0.1, mu0=0.2, b=1, C=-1), dict(mu_s=float("nan"), mu0=0.2, b=1, C=0.1),
    dict(mu_s=0.1, mu0=float("inf"), b=1, C=0.1)])
def test_bad_parameters(bad):
    with pytest.raises(ParameterError) as exc:
        LocalRheology(**bad)
    assert "\n" not in str(exc.value)


def _synthetic(true, seed, sigma, I):
    rng = np.random.default_rng(seed)
    return LocalRheology(**true).mu(I) + sigma * rng.standard_normal(I.size)


def test_fit_recovers_parameters_within_errors():
    true = dict(mu_s=0.106, mu0=0.16, b=1.25, C=0.011)
    I = np.geomspace(1e-4, 0.3, 40)
    sigma = 0.002
    fit = LocalRheology.fit(I, _synthetic(true, 1, sigma, I), sigma=np.full(I.size, sigma))
    assert fit.fit_info["success"]
    assert fit.I_max == pytest.approx(0.3)
    for k, v in true.items():
        assert abs(fit.params[k] - v) < 3 * fit.stderr[k], k
        assert fit.stderr[k] < 0.2 * v, k  # the errors are informative
    assert fit.fit_info["chi2"] / fit.fit_info["dof"] == pytest.approx(1, abs=0.5)


def test_fit_error_bars_have_nominal_coverage():
    """Over many noise realisations about 68 % of the fits lie within 1 stderr."""
    true = dict(mu_s=0.106, mu0=0.16, b=1.25, C=0.011)
    I = np.geomspace(1e-4, 0.3, 40)
    sigma = 0.002
    n = 120
    hits = {k: 0 for k in true}
    for seed in range(n):
        fit = LocalRheology.fit(I, _synthetic(true, seed, sigma, I), sigma=sigma)
        for k in true:
            hits[k] += abs(fit.params[k] - true[k]) < fit.stderr[k]
    for k in true:
        # binomial std at n = 120 is 0.043: 3.5 sigma band around 0.683
        assert abs(hits[k] / n - 0.683) < 0.15, (k, hits[k] / n)


def test_fit_unweighted_rescales_by_residuals():
    true = dict(mu_s=0.265, mu0=0.27, b=1.45, C=0.025)
    I = np.geomspace(1e-3, 0.3, 60)
    mu = _synthetic(true, 3, 0.001, I)
    a = LocalRheology.fit(I, mu)
    b = LocalRheology.fit(I, mu, sigma=0.001, absolute_sigma=False)
    for k in ("mu_s", "b"):
        assert a.params[k] == pytest.approx(b.params[k], rel=1e-6)
        assert a.stderr[k] == pytest.approx(b.stderr[k], rel=1e-4)
    assert abs(a.mu_s - true["mu_s"]) < 3 * a.stderr["mu_s"]


def test_fit_warns_when_not_monotonic():
    true = dict(mu_s=0.3, mu0=0.2, b=1.0, C=0.02)
    I = np.geomspace(1e-4, 0.5, 50)
    mu = _synthetic(true, 0, 1e-4, I)
    with pytest.warns(NonMonotonicRheologyWarning, match="not monotonic"):
        fit = LocalRheology.fit(I, mu, sigma=1e-4)
    assert not fit.is_monotonic


def test_fit_monotonic_does_not_warn():
    true = dict(mu_s=0.265, mu0=0.27, b=1.45, C=0.025)
    I = np.geomspace(1e-3, 0.3, 30)
    with warnings.catch_warnings():
        warnings.simplefilter("error", NonMonotonicRheologyWarning)
        LocalRheology.fit(I, LocalRheology(**true).mu(I))


def test_fit_warns_when_the_points_do_not_determine_a_parameter():
    """Eight points on a straight line (no curvature at small I, as at mu_surf = 0.05 in the
    study): the exponential's amplitude and scale are free, and the fit says so in words."""
    from ngf.rheology import UndeterminedParameterWarning

    I = np.geomspace(8e-4, 0.16, 8)
    mu = _synthetic(dict(mu_s=0.17, mu0=0.17, b=1.2, C=0.02), 4, 0.004, I)
    with pytest.warns(UndeterminedParameterWarning, match="not determined by these 8 points") as rec:
        fit = LocalRheology.fit(I, mu, sigma=0.004)
    loose = [k for k in ("mu_s", "mu0", "b", "C") if fit.stderr[k] >= abs(fit.params[k])]
    assert loose and all(f"{k} = " in str(rec[0].message) for k in loose)
    # forty well-spread points of a curved law determine all four: no such warning
    true = dict(mu_s=0.106, mu0=0.16, b=1.25, C=0.011)
    I = np.geomspace(1e-4, 0.3, 40)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UndeterminedParameterWarning)
        LocalRheology.fit(I, _synthetic(true, 1, 0.002, I), sigma=0.002)


def test_fit_bad_input():
    with pytest.raises(ParameterError, match="sigma"):
        LocalRheology.fit([0.1, 0.2, 0.3, 0.4], [0.3] * 4, sigma=[0.1, 0, 0.1, 0.1])
    with pytest.raises(ParameterError, match="at least 4"):
        LocalRheology.fit([0.1, 0.2], [0.3, 0.4])
    with pytest.raises(ParameterError, match="non-finite"):
        LocalRheology.fit([0.1, 0.2, np.nan, 0.3], [0.3, 0.4, 0.5, 0.6])


def test_linear_law():
    lin = LocalRheology.linear(0.2, 1.5)
    assert isinstance(lin, LinearRheology) and lin.kind == "linear"
    I = np.array([0.0, 0.01, 0.3])
    np.testing.assert_allclose(lin.mu(I), 0.2 + 1.5 * I, rtol=1e-15)
    np.testing.assert_allclose(lin.I([0.1, 0.2, 0.5]), [0.0, 0.0, 0.2], rtol=1e-14)
    rng = np.random.default_rng(5)
    Ii = np.linspace(0.001, 0.3, 30)
    mu = 0.2 + 1.5 * Ii + 0.003 * rng.standard_normal(Ii.size)
    fit = LinearRheology.fit(Ii, mu, sigma=0.003)
    # compare against numpy's weighted polyfit with its covariance
    coef, cov = np.polyfit(Ii, mu, 1, w=np.full(Ii.size, 1 / 0.003), cov="unscaled")
    assert fit.b == pytest.approx(coef[0], rel=1e-10)
    assert fit.mu_s == pytest.approx(coef[1], rel=1e-10)
    assert fit.stderr["b"] == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-8)
    assert abs(fit.b - 1.5) < 3 * fit.stderr["b"]
