"""Calibration of A: synthetic profiles from the solver with a known A."""
import math

import numpy as np
import pytest

from ngf.calibrate import fit_A
from ngf.continuum import solve_annular
from ngf.errors import ParameterError
from ngf.rheology import LocalRheology

LOC = LocalRheology(0.265, 0.27, 1.45, 0.025)  # Table 2, mu_surf = 0.4
GEOMS = ((25.0, 0.6), (50.0, 0.5), (100.0, 0.42))  # (R, mu_wall)


def synth(A, seed=0, sig_I=0.15, sig_mu=5e-4, n_blocks=8, bc="dirichlet", blocks=True):
    """DEM-like profiles: NGF at A sampled every d/2, per-block noise, block means.

    Per-block I carries lognormal noise of unit mean (each block is an unbiased
    estimate of I, as a DEM block average is); mu carries Gaussian noise.
    """
    rng = np.random.default_rng(seed)
    out = []
    for R, muw in GEOMS:
        s = solve_annular(R, 3 * R, muw, LOC, A, bc=bc)
        r = np.arange(R + 1.0, 3 * R - 1.0, 0.5)
        mu = muw * (R / r) ** 2
        I = np.exp(np.interp(r, s.r, np.log(np.maximum(s.I, 1e-300))))
        Ib = I * np.exp(sig_I * rng.standard_normal((n_blocks, r.size)) - sig_I ** 2 / 2)
        mb = mu + sig_mu * rng.standard_normal((n_blocks, r.size))
        p = dict(R=R, Ro=3 * R, mu_wall=muw, r=r, mu=mb.mean(0), I=Ib.mean(0),
                 I_err=Ib.std(0, ddof=1) / math.sqrt(n_blocks))
        if blocks:
            p.update(mu_blocks=mb, I_blocks=Ib)
        out.append(p)
    return out


@pytest.mark.parametrize("A,bc", [(0.5, "dirichlet"), (0.8, "dirichlet"), (1.2, "dirichlet"),
                                  (0.8, "neumann")])
def test_noise_free_recovery(A, bc):
    res = fit_A(LOC, synth(A, sig_I=0.0, sig_mu=0.0, bc=bc), bc=bc, n_boot=0)
    assert res.status == 0 and res.success
    assert res.A == pytest.approx(A, rel=1e-3)
    assert res.objective < 1e-8
    assert res.n_points == sum(res.n_points_per_profile) > 60
    assert all(c > 10 for c in res.n_points_per_profile)
    assert all(math.isnan(v) for v in res.interval)


@pytest.mark.parametrize("A", [0.5, 0.8, 1.2])
def test_noisy_recovery_within_interval(A):
    res = fit_A(LOC, synth(A, seed=11), n_boot=40, seed=3)
    assert res.success, res.message
    lo, hi = res.interval
    assert lo < A < hi, (res.A, res.interval)
    assert lo <= res.A <= hi
    assert hi - lo < 0.1 * A  # informative
    # noise of ln I per point is about sig_I / sqrt(n_blocks)
    assert res.rms_log_I == pytest.approx(0.15 / math.sqrt(8), rel=0.3)


def test_interval_coverage():
    """The 95 % interval holds the true A in most noise realisations."""
    hits = 0
    trials = 8
    for seed in range(trials):
        res = fit_A(LOC, synth(0.8, seed=100 + seed), n_boot=30, seed=seed)
        lo, hi = res.interval
        hits += lo <= 0.8 <= hi
    assert hits >= 6, hits


def test_point_bootstrap_without_blocks_and_weighting():
    prof = synth(0.8, seed=5, blocks=False)
    res = fit_A(LOC, prof, n_boot=30)
    assert res.success and res.interval[0] < 0.8 < res.interval[1]
    w = fit_A(LOC, prof, n_boot=0, weighted=True)
    assert w.success and w.A == pytest.approx(0.8, rel=0.03)


def test_deterministic():
    prof = synth(0.8, seed=2)
    a = fit_A(LOC, prof, n_boot=15, seed=7)
    b = fit_A(LOC, prof, n_boot=15, seed=7)
    assert a.A == b.A and a.interval == b.interval
    np.testing.assert_array_equal(a.bootstrap, b.bootstrap)
    c = fit_A(LOC, prof, n_boot=15, seed=8)
    assert c.A == a.A and c.interval != a.interval


def test_objective_is_mean_squared_log_difference():
    """Recompute J(A) independently at the fitted A on the same fixed grid."""
    prof = synth(0.8, seed=4)
    n = 6001
    res = fit_A(LOC, prof, n_boot=0, n=n)
    num, cnt = 0.0, 0
    for p in prof:
        s = solve_annular(p["R"], p["Ro"], p["mu_wall"], LOC, res.A, n=n)
        sel = (p["I"] >= 5e-4) & (p["I"] <= 5e-2) & (p["mu"] <= p["mu_wall"])
        sel &= p["mu"] >= s.mu[-1]
        pred = np.interp(p["mu"][sel], s.mu[::-1], np.log(np.maximum(s.I[::-1], 1e-300)))
        num += np.sum((np.log(p["I"][sel]) - pred) ** 2)
        cnt += sel.sum()
    assert cnt == res.n_points
    assert res.objective == pytest.approx(num / cnt, rel=1e-9)
    # and it is a minimum
    for f in (0.98, 1.02):
        other = 0.0
        for p in prof:
            s = solve_annular(p["R"], p["Ro"], p["mu_wall"], LOC, res.A * f, n=n)
            sel = (p["I"] >= 5e-4) & (p["I"] <= 5e-2) & (p["mu"] <= p["mu_wall"]) & (p["mu"] >= s.mu[-1])
            pred = np.interp(p["mu"][sel], s.mu[::-1], np.log(np.maximum(s.I[::-1], 1e-300)))
            other += np.sum((np.log(p["I"][sel]) - pred) ** 2)
        assert other / cnt > res.objective


def test_edge_of_bounds_reported():
    res = fit_A(LOC, synth(0.8, sig_I=0.0, sig_mu=0.0), A_bounds=(1.5, 4.0), n_boot=0)
    assert res.status == 2 and not res.success and "edge" in res.message
    assert res.A == pytest.approx(1.5)


def test_no_points_in_range():
    res = fit_A(LOC, synth(0.8), I_range=(10.0, 20.0), n_boot=5)
    assert res.status == 3 and res.n_points == 0 and not res.success


@pytest.mark.parametrize("kw,match", [
    (dict(I_range=(0.1, 0.01)), "I_range"), (dict(I_range=(0, 0.1)), "I_range"),
    (dict(A_bounds=(-1, 2)), "A_bounds"), (dict(bc="x"), "bc"), (dict(level=1.5), "level"),
    (dict(n_boot=-1), "n_boot"),
])
def test_bad_options(kw, match):
    with pytest.raises(ParameterError, match=match):
        fit_A(LOC, synth(0.8, sig_I=0, sig_mu=0), **kw)


def test_bad_profiles():
    good = synth(0.8, sig_I=0, sig_mu=0)[0]
    with pytest.raises(ParameterError, match="mu_wall"):
        fit_A(LOC, [{k: v for k, v in good.items() if k != "mu_wall"}])
    with pytest.raises(ParameterError, match="Ro"):
        fit_A(LOC, [dict(good, Ro=good["R"])])
    with pytest.raises(ParameterError, match="mu_wall"):
        fit_A(LOC, [dict(good, mu_wall=-0.3)])
    with pytest.raises(ParameterError, match="shapes"):
        fit_A(LOC, [dict(good, I=good["I"][:-1])])
    with pytest.raises(ParameterError, match="profiles"):
        fit_A(LOC, [])
