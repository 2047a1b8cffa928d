"""A's jackknife interval over batches (ngf.calibrate, interval_method="jackknife"):
synthetic runs with a known A whose blocks are independent or correlated in time."""
import math

import numpy as np
import pytest
from scipy.stats import binom

from ngf.calibrate import fit_A, profile_of_batches
from ngf.continuum import solve_annular
from ngf.errors import ParameterError
from ngf.rheology import LocalRheology

LOC = LocalRheology(0.265, 0.27, 1.45, 0.025)  # Table 2, mu_surf = 0.4
A_TRUE = 0.8
#: a fixed solver grid: the tests fit hundreds of times (the answer moves by < 1e-4)
GRID = dict(n=601, n_scan=13)


def run_blocks(n_blocks, seed, rho=0.0, R=25.0, mu_wall=0.6, sig_burst=0.3, sig_point=0.1, sig_wall=0.02):
    """The block records of a synthetic annular run at A_TRUE: per block the signed shear rate
    s(r) = I(r) times a lognormal burst common to the whole profile and point noise, the wall
    stress S_w with its own noise, sigma_rt from torque balance with that block's S_w, P = 1.
    The bursts and the wall noise are AR(1) in time with lag-1 correlation ``rho``."""
    rng = np.random.default_rng(seed)
    sol = solve_annular(R, 3 * R, mu_wall, LOC, A_TRUE)
    r = np.arange(R + 1.0, 3 * R - 1.0, 0.5)
    I = np.exp(np.interp(r, sol.r, np.log(np.maximum(sol.I, 1e-300))))

    def ar1(sig):
        x = np.empty(n_blocks)
        x[0] = rng.standard_normal()
        for i in range(1, n_blocks):
            x[i] = rho * x[i - 1] + math.sqrt(1 - rho ** 2) * rng.standard_normal()
        return sig * x

    burst, wall = ar1(sig_burst), ar1(sig_wall)
    s = I * np.exp(burst[:, None] + sig_point * rng.standard_normal((n_blocks, r.size))
                   - (sig_burst ** 2 + sig_point ** 2) / 2)
    S_w = mu_wall * (1 + wall)
    return {"R": R, "r": r, "s": s, "sigma_rt": S_w[:, None] * (R / r) ** 2, "P": np.ones_like(s),
            "S_w": S_w, "Ro": np.full(n_blocks, 3 * R)}


def profile(blocks, k):
    """The calibration profile of a run's blocks merged into k batches."""
    n = blocks["s"].shape[0]
    m = n // k
    batches = {key: blocks[key].reshape((k, m) + blocks[key].shape[1:]).mean(axis=1)
               for key in ("s", "sigma_rt", "P", "S_w", "Ro")}
    batches["P_w"] = 1.0
    p = profile_of_batches({"R": blocks["R"], "r": blocks["r"], "batches": batches})
    p["batches"] = batches
    return p


def coverage(n_runs, n_blocks, k, rho, first_seed=100):
    hits = 0
    for j in range(n_runs):
        res = fit_A(LOC, [profile(run_blocks(n_blocks, first_seed + j, rho), k)],
                    interval_method="jackknife", **GRID)
        assert res.success, res.message
        hits += res.interval[0] <= A_TRUE <= res.interval[1]
    return hits


#: runs per coverage test, and the fewest inside that a 95 % interval gives with probability
#: 0.99 (binomial); an interval of half its true width (coverage ~75 % at 5 degrees of
#: freedom) reaches it with probability < 0.01
N_RUNS = 60
MIN_INSIDE = int(binom.ppf(0.01, N_RUNS, 0.95))
#: fewer runs show an interval that under-covers: at most this many of N_SHORT inside happens
#: to a 95 % interval with probability < 0.02
N_SHORT = 20
MAX_INSIDE_SHORT = 16


def test_the_thresholds_tell_right_from_half_width():
    assert binom.cdf(MIN_INSIDE - 1, N_RUNS, 0.95) < 0.01
    assert binom.sf(MIN_INSIDE - 1, N_RUNS, 0.75) < 0.01
    assert binom.cdf(MAX_INSIDE_SHORT, N_SHORT, 0.95) < 0.02


def test_independent_batches_cover_at_the_stated_level():
    assert coverage(N_RUNS, 6, 6, rho=0.0) >= MIN_INSIDE


def test_correlated_blocks_cover_only_in_batches_longer_than_their_correlation():
    """Blocks with lag-1 correlation 0.8 (integrated time (1 + 0.8)/(1 - 0.8) = 9 blocks): the
    jackknife over 24 such blocks themselves under-covers; over 4 batches of 24 blocks (2.7
    integrated times: the batch means' lag-1 correlation is 0.11) it covers."""
    assert coverage(N_SHORT, 24, 24, rho=0.8) <= MAX_INSIDE_SHORT
    assert coverage(N_RUNS, 96, 4, rho=0.8) >= MIN_INSIDE


def test_the_jackknife_refits_every_batch_of_every_annulus():
    """Three annuli of 5, 6 and 4 batches: 15 refits, each annulus' leave-one-out A recorded,
    the interval about the fit's A, and the same numbers twice."""
    runs = [run_blocks(n, 7 + n, R=R, mu_wall=w) for n, R, w in ((5, 25.0, 0.6), (6, 50.0, 0.5), (4, 100.0, 0.42))]
    profs = [profile(b, b["s"].shape[0]) for b in runs]
    res = fit_A(LOC, profs, interval_method="jackknife", **GRID)
    assert res.success and [j.size for j in res.jackknife] == [5, 6, 4] and res.n_boot == 15
    assert res.interval[0] < res.A < res.interval[1]
    assert res.interval_method == "jackknife" and np.all(np.isfinite(np.concatenate(res.jackknife)))
    again = fit_A(LOC, profs, interval_method="jackknife", **GRID)
    assert again.interval == res.interval


def test_a_profile_without_batches_or_with_too_few_is_refused():
    p = profile(run_blocks(6, 1), 6)
    bare = {k: v for k, v in p.items() if k != "batches"}
    with pytest.raises(ParameterError, match=r"profiles \[1\] carry no batches"):
        fit_A(LOC, [p, bare], interval_method="jackknife", **GRID)
    with pytest.raises(ParameterError, match="2 batches; the jackknife needs at least 3"):
        fit_A(LOC, [profile(run_blocks(6, 1), 2)], interval_method="jackknife", **GRID)
    with pytest.raises(ParameterError, match="interval_method"):
        fit_A(LOC, [p], interval_method="seeds")


def test_a_jackknife_value_is_the_refit_without_that_batch():
    profs = [profile(run_blocks(4, 3), 4)]
    res = fit_A(LOC, profs, interval_method="jackknife", **GRID)
    refit = fit_A(LOC, [profile_of_batches(profs[0], [0, 1, 3])], n_boot=0, **GRID)
    assert res.n_boot == 4 and res.jackknife[0][2] == refit.A
