"""The stationarity test of a run's window, recorded in every run, and the protocol that
extends the transient until it passes (issue: a calibrated A you can trust)."""
import json

import numpy as np
import pytest

from ngf.measure import stationarity as stmod
from ngf.measure.stationarity import block_correlation_time, steadiness


def ar1(rng, n, rho, size=1):
    x = np.zeros((size, n))
    e = rng.standard_normal((size, n)) * np.sqrt(1 - rho ** 2)
    x[:, 0] = rng.standard_normal(size)
    for k in range(1, n):
        x[:, k] = rho * x[:, k - 1] + e[:, k]
    return x


def test_block_correlation_time_of_ar1_noise():
    """τ of short AR(1) series, on average over many: near (1 + ρ)/(1 − ρ), erring high."""
    rng = np.random.default_rng(0)
    for rho in (0.0, 0.5):
        taus = [block_correlation_time(x) for x in ar1(rng, 16, rho, 2000)]
        exact = (1 + rho) / (1 - rho)
        assert exact <= np.mean(taus) < 1.6 * exact


def test_steady_noise_seldom_fails_even_when_correlated():
    """Four steady series of 8 + 8 blocks, correlated from block to block (the bursts of the
    creeping zone): the test calls them drifting at about its level α = 0.05, not always."""
    rng = np.random.default_rng(1)
    fails = 0
    trials = 400
    for _ in range(trials):
        s = ar1(rng, 16, 0.3, 4)
        series = {f"q{i}": 1.0 + 0.1 * s[i] for i in range(4)}
        fails += not steadiness(series, 8, 8)["steady"]
    assert fails / trials < 0.15


def test_a_drift_is_detected_and_named():
    rng = np.random.default_rng(2)
    series = {"S_w": 1.0 + 0.01 * rng.standard_normal(16),          # steady
              # the creep of the window is half that of the stretch before it
              "creep": np.r_[np.full(8, 2.0), np.full(8, 1.0)] * (1 + 0.1 * rng.standard_normal(16))}
    res = steadiness(series, 8, 8, {"creep": 0.25})
    assert not res["steady"] and res["failed"] == ["creep"]
    assert res["quantities"]["creep"]["delta"] < -0.5


def test_a_significant_drift_below_the_tolerance_passes():
    """A real but immaterial drift (S_w up by 1 %, measured very precisely) is not a failure."""
    series = {"S_w": np.r_[np.full(8, 1.0), np.full(8, 1.01)] + 1e-5 * np.arange(16) % 2}
    strict = steadiness(series, 8, 8)
    assert not strict["steady"]
    assert steadiness(series, 8, 8, {"S_w": 0.02})["steady"]


def test_without_a_previous_stretch_the_window_halves_are_compared():
    series = {"q": np.r_[np.ones(4), 2 * np.ones(4)] + 0.01 * np.arange(8) % 3}
    res = steadiness(series, 8, 0)
    assert res["method"] == "window halves" and not res["steady"]


def small_planar(**kw):
    from ngf.dem import PlanarCell

    args = dict(V=1.0, gap=10, width=10, exclude=2, travel_steady=4.0, travel_average=4.0,
                n_snapshots=16, n_blocks=4, grow_time=0.5)
    args.update(kw)
    return PlanarCell(**args)


def test_every_run_records_the_test_of_its_window():
    from ngf.dem import run
    from ngf.material import Material

    ds = run(small_planar(), Material(mu_surf=0.4), seed=1)
    test = json.loads(ds.attrs["stationarity"])
    assert set(test["quantities"]) == {"wall_mu", "wall_y", "gamma_dot", "P"}
    assert int(ds["steady"]) == int(test["steady"])
    assert ds.sizes["block"] == 4 and ds.sizes["transient_block"] >= 3
    assert ds.attrs["window_start_travel"] == pytest.approx(4.0, abs=1e-3)
    # the transient's blocks end where the window's start, one block length apart
    ends = np.r_[ds["transient_block_travel_end"].values, ds["block_travel_end"].values]
    assert np.allclose(np.diff(ends), 1.0, atol=1e-3)


def test_an_extended_run_is_a_fixed_run_with_the_longer_transient(monkeypatch):
    """steady = 'test' with a window that fails twice: the run goes on twice by half a window,
    and its window is, bit for bit, that of a fixed run whose transient is that much longer."""
    from ngf.dem import run, schedule
    from ngf.material import Material

    mat = Material(mu_surf=0.4)
    calls = {"n": 0}
    real = stmod.stationarity

    def fail_twice(ds, **kw):
        calls["n"] += 1
        out = real(ds, **kw)
        forced = calls["n"] <= 2
        return dict(out, steady=not forced, failed=["forced"] if forced else [])

    monkeypatch.setattr(stmod, "stationarity", fail_twice)
    cell = small_planar(steady="test", travel_max=40.0, travel_steady=8.0)
    ext = run(cell, mat, seed=1)
    assert 0 < ext.attrs["growth_end_step"] < schedule(cell, mat.time_step(0.01)).n_steady
    monkeypatch.setattr(stmod, "stationarity", real)
    assert ext.attrs["transient_extensions"] == 2
    decisions = json.loads(ext.attrs["transient_tests"])
    assert [d["failed"] for d in decisions] == [["forced"], ["forced"]]
    sch = schedule(cell, mat.time_step(0.01))
    n_start = sch.n_steady + 2 * sch.extend_steps
    fixed_cell = small_planar(travel_steady=n_start * mat.time_step(0.01) * cell.V - 1e-9)
    assert schedule(fixed_cell, mat.time_step(0.01)).n_steady == n_start
    fixed = run(fixed_cell, mat, seed=1)
    assert ext.attrs["window_start_travel"] == pytest.approx(fixed.attrs["window_start_travel"])
    for name in ("v_x", "v_x_disp", "sigma_xy", "sigma_yy", "phi", "block_wall_y",
                 "block_wall_shear_force", "final_x"):
        np.testing.assert_array_equal(ext[name].values, fixed[name].values, err_msg=name)


def test_the_extension_stops_at_the_cap(monkeypatch):
    from ngf.dem import run
    from ngf.material import Material

    real = stmod.stationarity
    monkeypatch.setattr(stmod, "stationarity",
                        lambda ds, **kw: dict(real(ds, **kw), steady=False, failed=["forced"]))
    ds = run(small_planar(steady="test", travel_max=12.0), Material(mu_surf=0.4), seed=1)
    assert ds.attrs["transient_extensions"] == 2           # 8 → 10 → the last whole block before 12
    end = ds["block_travel_end"].values[-1]
    assert 12.0 - 1.0 - 0.01 <= end <= 12.0                # never past the cap, less than a block short
    assert int(ds["steady"]) == 0


def test_protocol_options_are_checked():
    from ngf.errors import ParameterError

    with pytest.raises(ParameterError, match="steady"):
        small_planar(steady="maybe")
    with pytest.raises(ParameterError, match="travel_max"):
        small_planar(steady="test", travel_max=5.0)
    with pytest.raises(ParameterError, match="multiple of n_blocks"):
        small_planar(n_snapshots=18)
    with pytest.raises(ParameterError, match="half the period"):
        small_planar(travel_average=40.0, n_snapshots=4)
