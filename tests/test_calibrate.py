"""Calibration of A: synthetic profiles from the solver with a known A."""
import json
import math

import numpy as np
import pytest

from ngf.calibrate import FitStatus, fit_A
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


# --- a calibration that says when it cannot be trusted --------------------------------------

def test_a_good_fit_is_called_reliable():
    res = fit_A(LOC, synth(0.8, seed=11), n_boot=40, seed=3)
    v = res.assess(steady=[("R = 25", True), ("R = 50", True), ("R = 100", True)], A_ref=0.8)
    assert v["verdict"] == "reliable", v["reasons"]
    assert "steady" in v["summary"] and "inside" in v["summary"]
    assert [p["R"] for p in res.per_profile] == [25.0, 50.0, 100.0]
    assert all(p["rms"] < 0.1 and abs(p["bias"]) < 0.05 for p in res.per_profile)


def test_geometries_that_one_A_cannot_fit_are_named():
    """R = 25 made with A = 0.4, the others with A = 2: the per-geometry residuals say so."""
    lo = synth(0.4, sig_I=0.0, sig_mu=0.0)
    hi = synth(2.0, sig_I=0.0, sig_mu=0.0)
    res = fit_A(LOC, [lo[0], hi[1], hi[2]], n_boot=0)
    v = res.assess()
    assert v["verdict"] in ("caution", "unreliable")
    assert any("R = 25" in r and "one A does not fit" in r for r in v["reasons"]), v["reasons"]
    bias = {p["R"]: p["bias"] for p in res.per_profile}
    assert bias[25.0] < -math.log(2) < 0 < bias[50.0]


def test_a_large_misfit_says_do_not_use():
    prof = synth(0.8, seed=1, sig_I=0.0, sig_mu=0.0)
    rng = np.random.default_rng(0)
    for p in prof:            # a factor e² scatter in I, as from a far too short window
        p["I"] = p["I"] * np.exp(2.0 * rng.standard_normal(p["I"].size))
    v = fit_A(LOC, prof, n_boot=0).assess()
    assert v["verdict"] == "unreliable"
    assert any("misfit is large" in r for r in v["reasons"])
    assert v["summary"].startswith("A = ") and "do not use" in v["summary"]


def test_points_below_the_noise_floor_are_left_out_and_counted():
    prof = synth(0.8, seed=6)
    for p in prof:            # a floor that swallows the slowest third of each profile
        p["I_floor"] = np.full(p["I"].shape, np.quantile(p["I"][(p["I"] > 5e-4) & (p["I"] < 5e-2)], 0.33))
    res = fit_A(LOC, prof, n_boot=0)
    kept = []
    for p in prof:
        q = dict(p)
        ok = p["I"] > p["I_floor"]
        q.update(r=p["r"][ok], mu=p["mu"][ok], I=p["I"][ok], I_err=p["I_err"][ok],
                 mu_blocks=p["mu_blocks"][:, ok], I_blocks=p["I_blocks"][:, ok])
        q.pop("I_floor")
        kept.append(q)
    ref = fit_A(LOC, kept, n_boot=0)
    assert res.A == pytest.approx(ref.A, rel=1e-9) and res.n_points == ref.n_points
    assert all(n > 5 for n in res.n_below_floor)
    assert all(0.5 < p["resolved"] < 0.8 for p in res.per_profile)
    # a floor above most points is reported in words
    for p in prof:
        p["I_floor"] = np.full(p["I"].shape, np.quantile(p["I"][(p["I"] > 5e-4) & (p["I"] < 5e-2)], 0.7))
    v = fit_A(LOC, prof, n_boot=0).assess()
    assert any("below the noise floor" in r for r in v["reasons"])


def test_an_unsteady_run_and_an_edge_minimum_are_reported():
    res = fit_A(LOC, synth(0.8, seed=11), n_boot=20, seed=3)
    v = res.assess(steady=[("the annulus R = 50", False)])
    assert v["verdict"] == "caution"
    assert any("R = 50 did not pass its stationarity test" in r for r in v["reasons"])
    edge = fit_A(LOC, synth(0.8, sig_I=0.0, sig_mu=0.0), A_bounds=(1.5, 4.0), n_boot=0)
    assert edge.assess()["verdict"] == "unreliable"


def test_supplied_bootstrap_replicates_are_used():
    """Replicate profiles (as the measurement gives them, from resampled blocks) drive the
    interval: their spread sets its width, and their count is n_boot."""
    prof = synth(0.8, seed=11)
    rng = np.random.default_rng(5)
    for p in prof:
        k = rng.integers(0, 8, (30, 8))
        p["mu_boot"] = p["mu_blocks"][k].mean(axis=1)
        p["I_boot"] = p["I_blocks"][k].mean(axis=1)
        p["n_blocks"] = 8
    res = fit_A(LOC, prof, n_boot=500)
    assert res.n_boot == 30 and res.bootstrap.size + res.n_boot_failed == 30
    lo, hi = res.interval
    assert lo < res.A < hi
    own = fit_A(LOC, [{k: v for k, v in p.items() if k not in ("mu_boot", "I_boot")} for p in prof],
                n_boot=30, seed=5)
    assert 0.5 < (hi - lo) / (own.interval[1] - own.interval[0]) < 2.0


def test_the_status_is_named_and_written_as_the_number():
    """FitStatus: the numbers result files have always recorded, in JSON and in the repr."""
    edge = fit_A(LOC, synth(0.8, sig_I=0.0, sig_mu=0.0)[:1], A_bounds=(1.5, 4.0), n_boot=0, n=601, n_scan=13)
    none = fit_A(LOC, synth(0.8)[:1], I_range=(10.0, 20.0), n_boot=0)
    assert edge.status is FitStatus.EDGE and none.status is FitStatus.NO_POINTS
    assert json.dumps({"status": edge.status}) == '{"status": 2}' and repr(edge).endswith("status=2)")
    # the numbers of the fits unchanged; 5 and 6 are a campaign material's where no fit was made
    assert {s.name: int(s) for s in FitStatus} == {"CONVERGED": 0, "EDGE": 2, "NO_POINTS": 3, "NOT_CONVERGED": 4,
                                                   "SKIPPED": 5, "FAILED": 6}
    assert none.jackknife is None and none.interval_method == "t"


def test_a_bootstrap_replicate_is_the_fit_of_the_resampled_blocks():
    """Replicate b: every profile's blocks drawn with replacement (one stream, profile after
    profile), averaged and fitted (the replicates' tolerance, 1e-4 in ln A): the same A."""
    prof = synth(0.8, seed=11)[:2]
    grid = dict(n=601, n_scan=13)
    res = fit_A(LOC, prof, n_boot=2, seed=7, **grid)
    rng = np.random.default_rng(7)
    by_hand = []
    for _ in range(2):
        rep = []
        for p in prof:
            k = rng.integers(0, 8, 8)
            rep.append({**{key: p[key] for key in ("R", "Ro", "mu_wall", "r")},
                        "mu": p["mu_blocks"][k].mean(axis=0), "I": p["I_blocks"][k].mean(axis=0)})
        by_hand.append(fit_A(LOC, rep, n_boot=0, xatol=1e-4, **grid).A)
    assert res.n_boot_failed == 0 and res.bootstrap.tolist() == by_hand


def test_calibration_result_json_round_trip():
    """A CalibrationResult's record survives JSON (NaN as null) and reads back to the same
    record, status as its FitStatus; a LocalRheology likewise."""
    import json

    from ngf.calibrate import CalibrationResult, FitStatus
    from ngf.io import jsonable
    from ngf.rheology import LocalRheology

    res = CalibrationResult(A=0.7, interval=(0.6, float("nan")), objective=0.04, status=2, message="edge",
                            n_points=12, n_below_floor=[1, 0],
                            per_profile=[{"R": 25.0, "n_points": 7, "rms": 0.2, "bias": float("nan"),
                                          "resolved": 1.0, "mu": np.zeros(7)}], n_boot=200, n_boot_failed=3)
    assert res.status is FitStatus.EDGE and not res.success
    d = json.loads(json.dumps(jsonable(res.to_dict())))
    back = CalibrationResult.from_dict(d)
    assert back.status is FitStatus.EDGE and back.n_boot_failed == 3 and np.isnan(back.interval[1])
    assert json.dumps(jsonable(back.to_dict()), sort_keys=True) == json.dumps(jsonable(res.to_dict()), sort_keys=True)
    assert d["status"] == 2 and d["per_geometry"] == [{"R": 25.0, "n_points": 7, "rms": 0.2, "bias": None,
                                                       "resolved": 1.0}]
    loc = LocalRheology(0.265, 0.27, 1.45, 0.025)
    again = LocalRheology.from_dict(json.loads(json.dumps(loc.to_dict())))
    assert again.params == loc.params
    with pytest.raises(ParameterError, match="C: missing"):
        LocalRheology.from_dict({"mu_s": 0.2, "mu0": 0.3, "b": 1.0})


def test_batches_too_short_to_cover_are_warned_of():
    """An interval from batches shorter than THRESHOLDS["batch_travel"] is named in words (the
    paper's blocks of 25 under-cover by a factor 1.9 on the steady reference); from batches
    of that length or longer it is not."""
    res = fit_A(LOC, synth(0.8, seed=11), n_boot=40, seed=3)
    steady = [("R = 25", True), ("R = 50", True), ("R = 100", True)]
    ok = res.assess(steady=steady, batch_travel=[("R = 25", 100.0), ("R = 50", 50.0), ("R = 100", 75.0)])
    assert ok["verdict"] == "reliable", ok["reasons"]
    short = res.assess(steady=steady, batch_travel=[("R = 25", 100.0), ("R = 50", 25.0), ("R = 100", 12.5)])
    assert short["verdict"] == "caution"
    (reason,) = short["reasons"]
    assert "shorter than a wall travel of 50" in reason and "R = 50 (25)" in reason and "R = 100 (12.5)" in reason
    assert "R = 25 (" not in reason and reason in short["summary"]


def test_batch_travel_is_the_wall_travel_of_the_unit_resampled():
    import xarray as xr

    from ngf.calibrate import batch_travel

    ds = xr.Dataset({"block_duration": ("block", np.full(12, 20.0))}, attrs={"cell_V": 2.5})
    assert batch_travel(ds) == pytest.approx(50.0)                  # the blocks themselves
    assert batch_travel(ds, 6) == pytest.approx(100.0)
    assert batch_travel(ds, 5) == pytest.approx(100.0)              # 2 blocks each, 2 dropped
    assert batch_travel(ds, 12) == batch_travel(ds, 0) == pytest.approx(50.0)
    assert batch_travel(ds, 1) == pytest.approx(600.0)
