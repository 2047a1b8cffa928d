"""Creep measured without bias: window-mean profiles, jackknife errors, the noise floor of I
(issue: a calibrated A you can trust); the displacement sums themselves are tested in test_cg."""
import math

import numpy as np
import pytest
import xarray as xr

from ngf.measure import planar_bulk, radial_profiles

R, V, LAM, MU_W = 25.0, 2.5, 3.0, 0.5


def synthetic_annulus(sigma_v, n_blocks=8, seed=0, dr=0.1):
    """A run-like Dataset of a known creeping flow, v(r) = V exp(−(r − R)/λ), P = 1 and
    σ_rθ = μ_w R²/r², with Gaussian noise of ``sigma_v`` on each block's velocity (as the
    block means of a DEM run carry).  The exact I is v (1/λ + 1/r)."""
    rng = np.random.default_rng(seed)
    r = np.arange(R, 3 * R + 2.0, dr)
    v = V * np.exp(-(r - R) / LAM)
    vb = v + sigma_v * rng.standard_normal((n_blocks, r.size))
    one = np.ones((n_blocks, r.size))
    theta = 2 * math.pi / 4
    dims = ("block", "r")
    ds = xr.Dataset({
        "v_theta_disp": (dims, vb), "v_theta": (dims, vb),
        "sigma_rr": (dims, one), "sigma_tt": (dims, one), "sigma_rt": (dims, MU_W * R ** 2 / r ** 2 * one),
        "phi": (dims, 0.8 * one),
        "block_Ro": (("block",), np.full(n_blocks, 3 * R + 1.0)),
        "block_torque": (("block",), np.full(n_blocks, MU_W * R * R * theta)),
        "block_radial_load": (("block",), np.full(n_blocks, (3 * R + 1.0) * theta)),
    }, coords={"r": r}, attrs={"cell_R": R, "cell_theta": theta, "cell_smooth": 1.0,
                               "cell_wall_radius": 1.0, "cell_P_w": 1.0, "cell_kind": "annular"})
    return ds, r


def exact_I(r):
    return V * np.exp(-(r - R) / LAM) * (1 / LAM + 1 / r)


def old_estimator(ds):
    """The estimator before this change: |dv/dr − v/r| per block, then the mean over blocks."""
    from ngf.measure.profiles import moving_average
    from ngf.measure.radial import shear_rate_polar

    r = ds["r"].values
    v = moving_average(ds["v_theta"].values, r[1] - r[0], 1.0)
    return shear_rate_polar(r, v).mean(axis=0)


def test_noise_free_profile_is_exact():
    ds, _ = synthetic_annulus(0.0)
    p = radial_profiles(ds)
    I_true = exact_I(p["r"])
    ok = (p["r"] > R + 3) & (p["r"] < 3 * R - 3)
    # the moving average of width d and central differences are second order in d/λ
    np.testing.assert_allclose(p["I"][ok], I_true[ok], rtol=0.02)
    # the moving average of width d shifts a 1/r² profile by (d²/24)(6/r²) ≤ 4e-4
    np.testing.assert_allclose(p["mu"][ok], MU_W * R ** 2 / p["r"][ok] ** 2, rtol=5e-4)


def test_creep_recovered_within_its_error_bar_down_to_1e_5():
    """Block noise of a size that puts the noise floor near 1e-5: between 1e-5 and 2e-5 the
    window-mean estimator is unbiased (normalised residuals of mean ~0, spread ~1, as a
    normal variable), while the per-block |·| estimator of before is biased upward there."""
    sigma = 1.5e-5
    z_new, z_old, ratio_new, ratio_old, floors = [], [], [], [], []
    for seed in range(10):
        ds, _ = synthetic_annulus(sigma, seed=seed)
        p = radial_profiles(ds)
        I_true = exact_I(p["r"])
        band = (I_true >= 1e-5) & (I_true <= 2e-5)
        assert band.sum() > 15
        old = old_estimator(ds)[np.isin(ds["r"].values, p["r"])]
        z_new.append((p["I"][band] - I_true[band]) / p["I_err"][band])
        z_old.append((old[band] - I_true[band]) / p["I_err"][band])
        ratio_new.append(p["I"][band] / I_true[band])
        ratio_old.append(old[band] / I_true[band])
        floors.append(np.median(p["I_floor"][band]))
    z_new, z_old = np.concatenate(z_new), np.concatenate(z_old)
    assert 0.6e-5 < np.median(floors) < 1e-5            # the floor lies just below 1e-5
    assert abs(np.mean(z_new)) < 0.2
    assert 0.8 < np.std(z_new) < 1.4
    assert np.mean(np.abs(z_new) < 2.0) > 0.85          # inside two error bars
    assert abs(np.mean(np.concatenate(ratio_new)) - 1) < 0.03
    assert np.mean(z_old) > 0.3                         # today's estimator: biased upward
    assert np.mean(np.concatenate(ratio_old)) > 1.06


def test_points_below_the_noise_floor_are_flagged_not_counted_as_creep():
    ds, _ = synthetic_annulus(1.5e-5, seed=3)
    p = radial_profiles(ds)
    I_true = exact_I(p["r"])
    deep = I_true < 0.2 * p["I_floor"]
    assert deep.sum() > 50
    assert np.mean(~p["creep_resolved"][deep]) > 0.85
    # the old estimator reports creep of the size of the noise where there is almost none
    old = old_estimator(ds)[np.isin(ds["r"].values, p["r"])]
    assert np.median(old[deep] / I_true[deep]) > 5


def test_jackknife_errors_match_the_scatter_of_independent_windows():
    I_est, err = [], []
    for seed in range(40):
        ds, _ = synthetic_annulus(1e-5, seed=seed)
        p = radial_profiles(ds)
        k = np.argmin(abs(p["r"] - (R + 20)))       # I ~ 1e-3, well above the floor
        I_est.append(p["I"][k])
        err.append(p["I_err"][k])
    spread = np.std(I_est, ddof=1)
    assert 0.75 < np.mean(err) / spread < 1.3


def test_bootstrap_replicates_are_profiles_of_resampled_blocks():
    ds, _ = synthetic_annulus(1e-5, seed=1)
    p = radial_profiles(ds, n_boot=50, seed=4)
    assert p["I_boot"].shape == (50, p["r"].size) == p["mu_boot"].shape
    q = radial_profiles(ds, n_boot=50, seed=4)
    np.testing.assert_array_equal(p["I_boot"], q["I_boot"])     # seeded
    k = np.argmin(abs(p["r"] - (R + 20)))
    assert 0.5 < np.std(p["I_boot"][:, k]) / p["I_err"][k] < 1.5


def test_planar_bulk_uses_window_means():
    """The bulk I of the window is |mean slope|/sqrt(mean P), not the mean of per-block |slopes|."""
    rng = np.random.default_rng(2)
    nb, y = 8, np.arange(0, 40, 0.1)
    slope = 1e-4
    vb = slope * y + 3e-3 * rng.standard_normal((nb, 1)) * (y - 20) / 20      # noisy slopes
    one = np.ones((nb, y.size))
    ds = xr.Dataset({"v_x_disp": (("block", "y"), vb), "v_x": (("block", "y"), vb),
                     "sigma_xx": (("block", "y"), one), "sigma_yy": (("block", "y"), one),
                     "sigma_xy": (("block", "y"), 0.3 * one), "phi": (("block", "y"), 0.8 * one),
                     "block_wall_y": (("block",), np.full(nb, 38.0))}, coords={"y": y},
                    attrs={"cell_exclude": 5.0, "cell_wall_radius": 1.0})
    b = planar_bulk(ds)
    slopes = np.array([blk["slope"] for blk in b["blocks"]])
    assert b["I"] == pytest.approx(abs(slopes.mean()))
    assert b["gamma_dot_err"] > 0 and b["I_floor"] == pytest.approx(2 * b["gamma_dot_err"])
    assert np.mean(np.abs(slopes)) > 1.4 * b["I"]     # what the old mean of |slope| would give
