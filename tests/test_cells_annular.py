"""ngf.dem.cells.annular: the seam is invisible, forces are rotation invariant, the torque
balances in steady shear, the block wall loads are time means, grains wrap into the sector."""
import math

import numpy as np
import pytest

from conftest import CELL, forces, packed, window_mean
from ngf.dem import AnnularCell
from ngf.dem.cells.annular import wrap_sector
from ngf.dem.pairs import all_pairs_forces
from ngf.material import Material


def rot(a, x, y):
    return np.cos(a) * x - np.sin(a) * y, np.sin(a) * x + np.cos(a) * y


def test_seam_is_invisible():
    """Forces on a packing equal those on the same packing turned by Θ/3 and
    wrapped back into the sector, with images and lists recomputed."""
    cell = AnnularCell(**CELL)
    sim = packed(cell)
    st = sim.st
    fx, fy, tq = forces(sim)
    assert np.any(sim.nl.img[: sim.nl.npairs] != 0)
    a = cell.theta / 3
    x0, y0 = st.x.copy(), st.y.copy()
    st.x, st.y = rot(a, x0, y0)
    st.vx, st.vy = rot(a, st.vx, st.vy)
    turned = a - cell.theta * np.floor(np.arctan2(st.y, st.x) / cell.theta)
    wrap_sector(st.x, st.y, st.vx, st.vy, st.ax, st.ay, st.bx, st.by, st.n, cell.theta)
    sim.nl.build(st.x, st.y, st.rad, st.body, sim.p, st.inv_m)
    gx, gy, gt = forces(sim)
    bx, by = rot(-turned, gx, gy)
    assert np.max(np.abs(fx)) > 10
    np.testing.assert_allclose(bx, fx, atol=1e-8)
    np.testing.assert_allclose(by, fy, atol=1e-8)
    np.testing.assert_allclose(gt, tq, atol=1e-8)


@pytest.mark.parametrize("alpha", [0.3, 1.7, -2.2])
def test_rotating_the_whole_system_leaves_forces_unchanged(alpha):
    cell = AnnularCell(**CELL)
    sim = packed(cell)
    st = sim.st
    fx, fy, tq = forces(sim)
    n = st.n
    x, y = rot(alpha, st.x, st.y)
    vx, vy = rot(alpha, st.vx, st.vy)
    gx, gy, gt = np.zeros(n), np.zeros(n), np.zeros(n)
    all_pairs_forces(x, y, vx, vy, st.w, st.rad, st.inv_m, st.body, np.zeros((n, n, 3)), gx, gy, gt, sim.p)
    bx, by = rot(-alpha, gx, gy)
    np.testing.assert_allclose(bx, fx, atol=1e-8)
    np.testing.assert_allclose(by, fy, atol=1e-8)
    np.testing.assert_allclose(gt, tq, atol=1e-8)


@pytest.fixture(scope="module")
def steady_run():
    from ngf.dem import run

    cell = AnnularCell(R=10.0, sector=0.25, V=1.0, travel_steady=60, travel_average=60, n_snapshots=120)
    return run(cell, Material(mu_surf=0.4), seed=4)


def test_torque_balance_in_steady_shear(steady_run):
    """r² |σ_rθ(r)| is constant across the gap, within its error bar, and equals S_w R²."""
    from ngf.measure import radial_profiles

    pr = radial_profiles(steady_run)
    r = pr["r"]
    inner = (r > r[0] + 2) & (r < r[-1] - 2)        # 2 d from the wall surfaces
    m = r[inner] ** 2 * pr["tau"][inner]
    e = r[inner] ** 2 * pr["tau_err"][inner]
    target = pr["S_w"] * 100.0
    assert pr["S_w"] > 0.05
    z = (m - target) / np.hypot(e, pr["S_w_err"] * 100.0)
    assert np.mean(np.abs(z) < 3) > 0.9, z
    assert np.mean(m) == pytest.approx(target, rel=0.1)
    assert 0.9 < np.mean(pr["P"][inner]) < 1.1
    assert abs(pr["P_outer"] - 1.0) < 0.1


def test_block_wall_loads_are_time_means_over_the_whole_window(steady_run):
    """Each block's torque and outer load are the time means of every step of its stretch, so
    together they give the window mean of the recorded series, and the stretches fill the window."""
    ds = steady_run
    V = float(ds.attrs["cell_V"])
    dt = float(ds.attrs["dt"])
    t_steady = round(float(ds.attrs["cell_travel_steady"]) / V / dt) * dt     # on the step grid
    dur = ds["block_duration"].values
    assert np.all(dur > 0)
    T, span = window_mean(ds, "inner_torque", t_steady)
    assert span == pytest.approx(float(ds.attrs["cell_travel_average"]) / V, rel=1e-3)
    assert np.sum(dur) == pytest.approx(span, rel=1e-9)
    assert np.sum(dur * ds["block_torque"].values) / np.sum(dur) == pytest.approx(T, rel=1e-9)
    P2 = np.sum(dur * ds["block_radial_load"].values) / np.sum(dur)
    Po, _ = window_mean(ds, "outer_pressure", t_steady)
    # outer_pressure is the load over the arc R_o Θ of each interval; R_o moves little
    assert P2 / (float(ds["Ro_mean"]) * float(ds.attrs["cell_theta"])) == pytest.approx(Po, rel=0.02)
    # blocks of equal snapshot counts span equal times
    np.testing.assert_allclose(dur, dur.mean(), rtol=0.02)


def test_wrap_brings_every_grain_into_the_sector_as_the_angle_says():
    """Grains far inside, on and within 10⁻¹² of the seams, and one or two sectors out: each
    turned by the multiple of Θ that floor(atan2(y, x)/Θ) gives (the fast path for grains
    clearly inside must not change that)."""
    theta = 2 * math.pi * 0.25 * 0.4
    rng = np.random.default_rng(3)
    phi = np.concatenate([rng.uniform(-2 * theta, 3 * theta, 400),
                          (np.array([0.0, theta, 2 * theta, -theta])
                           + rng.uniform(-1e-12, 1e-12, (50, 4))).ravel()])
    r = rng.uniform(5, 20, phi.size)
    x, y = r * np.cos(phi), r * np.sin(phi)
    vx, vy = rng.normal(size=phi.size), rng.normal(size=phi.size)
    k = np.floor(np.arctan2(y, x) / theta)
    assert (k == 0).sum() > 100 and (k != 0).sum() > 100
    args = [a.copy() for a in (x, y, vx, vy, vx, vy, vx, vy)]
    wrap_sector(*args, phi.size, theta)
    c, s = np.cos(-k * theta), np.sin(-k * theta)
    inside = k == 0
    np.testing.assert_array_equal(args[0][inside], x[inside])
    np.testing.assert_array_equal(args[3][inside], vy[inside])
    np.testing.assert_allclose(args[0], c * x - s * y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(args[1], s * x + c * y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(args[2], c * vx - s * vy, rtol=0, atol=1e-12)
    ang = np.arctan2(args[1], args[0])
    assert np.all((ang > -1e-9) & (ang < theta + 1e-9))
