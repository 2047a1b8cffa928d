"""Annular cell: coarse-graining identities, seam invisibility, torque balance."""
import math

import numpy as np
import pytest

from ngf.dem import AnnularCell, PlanarCell
from ngf.dem.cells.annular import wrap_sector
from ngf.dem.pairs import all_pairs_forces, list_forces
from ngf.dem.run import Simulation
from ngf.material import Material
from ngf.measure.profiles import (R_FLOW, R_RR, R_RT, R_TT, R_WEIGHT, S_XX, S_XY, S_YY, grain_stress,
                                  radial_sums, strip_profiles)
from ngf.measure.radial import shear_rate_polar


def packed(cell, seed=2):
    """The cell's random start with full-size radii: a packing with many contacts."""
    sim = Simulation(cell, Material(mu_surf=0.4), seed=seed)
    st = sim.st
    st.rad[:] = st.rad_final * 1.0
    sim.rebuild()
    rng = np.random.default_rng(seed)
    st.vx[: st.n_flow] = rng.normal(0, 0.3, st.n_flow)
    st.vy[: st.n_flow] = rng.normal(0, 0.3, st.n_flow)
    st.w[: st.n_flow] = rng.normal(0, 0.3, st.n_flow)
    return sim


def forces(sim):
    st, nl = sim.st, sim.nl
    fx, fy, tq = np.zeros(st.n), np.zeros(st.n), np.zeros(st.n)
    h = np.zeros_like(nl.hist)
    list_forces(st.x, st.y, st.vx, st.vy, st.w, st.rad, nl.start, nl.nbr, nl.img, nl.rsum, nl.gn,
                h, nl.fn, nl.ft, fx, fy, tq, sim.p)
    return fx, fy, tq


CELL = dict(R=10.0, sector=0.25)


def test_rigid_rotation_gives_omega_r_and_no_shear():
    sim = packed(AnnularCell(**CELL))
    st = sim.st
    om = 0.37
    st.vx[:] = -om * st.y
    st.vy[:] = om * st.x
    st.w[:] = om
    rg = np.arange(10.0, 32.0, 0.05)
    s = radial_sums(rg, st.n_flow, st.x, st.y, st.rad_final, st.vx, st.vy, st.w,
                    np.zeros((st.n, 4)), st.mass, sim.cell.theta, True)
    has = s[R_WEIGHT] > 1e-6
    assert has.sum() > 300
    v = s[R_FLOW][has] / s[R_WEIGHT][has]
    np.testing.assert_allclose(v, om * rg[has], rtol=1e-10)
    inner = slice(5, -5)
    gd = shear_rate_polar(rg[has], v)
    assert np.max(np.abs(gd[inner])) < 1e-9


def test_grain_stresses_sum_to_contact_dyadics_planar():
    cell = PlanarCell(V=1.0, gap=12, width=12, exclude=2)
    sim = packed(cell)
    st, nl = sim.st, sim.nl
    forces(sim)
    sig = grain_stress(st.x, st.y, st.rad, st.rad_final, nl.start, nl.nbr, nl.img, nl.fn, nl.ft, sim.p)
    area = math.pi * st.rad_final ** 2
    tot = (area[:, None] * sig).sum(0)
    # Σ_contacts F ⊗ (x_a − x_b), F on a
    ref = np.zeros(4)
    seam = 0
    for a in range(st.n):
        for k in range(nl.start[a], nl.start[a + 1]):
            if nl.fn[k] == 0 and nl.ft[k] == 0:
                continue
            b = nl.nbr[k]
            dx = st.x[a] - (st.x[b] + nl.img[k] * cell.width)
            dy = st.y[a] - st.y[b]
            seam += nl.img[k] != 0
            dist = math.hypot(dx, dy)
            nx, ny = dx / dist, dy / dist
            Fx = nl.fn[k] * nx - nl.ft[k] * ny
            Fy = nl.fn[k] * ny + nl.ft[k] * nx
            ref += [Fx * dx, Fx * dy, Fy * dx, Fy * dy]
    assert seam > 0
    np.testing.assert_allclose(tot, ref, rtol=1e-12, atol=1e-9)
    # and the chord-weighted profiles integrate back to it
    h = 0.002
    yg = np.arange(-2.0, st.y.max() + 2.0, h)
    prof = strip_profiles(yg, st.n, st.y, st.rad_final, st.vx, st.vy, st.w, sig, st.mass, cell.width, True)
    # wall grains carry stress too here (all grains are summed), so include them
    integ = prof[[S_XX, S_XY, S_YY]].sum(axis=1) * h * cell.width
    np.testing.assert_allclose(integ, [tot[0], 0.5 * (tot[1] + tot[2]), tot[3]], rtol=2e-4)


def test_annular_stress_trace_integrates_to_contact_sum():
    cell = AnnularCell(**CELL)
    sim = packed(cell)
    st, nl = sim.st, sim.nl
    forces(sim)
    sig = grain_stress(st.x, st.y, st.rad, st.rad_final, nl.start, nl.nbr, nl.img, nl.fn, nl.ft, sim.p)
    area = math.pi * st.rad_final ** 2
    nf = st.n_flow
    tr = np.sum(area[:nf] * (sig[:nf, 0] + sig[:nf, 3]))
    h = 0.002
    rg = np.arange(8.0, 35.0, h)
    s = radial_sums(rg, nf, st.x, st.y, st.rad_final, st.vx, st.vy, st.w, sig, st.mass, cell.theta, True)
    integ = cell.theta * np.sum((s[R_RR] + s[R_TT]) * rg) * h
    assert integ == pytest.approx(tr, rel=2e-4)
    # ... and the grain sum is the contact sum F·l (a rotation invariant), seam pairs included
    ref = 0.0
    for a in range(st.n):
        for k in range(nl.start[a], nl.start[a + 1]):
            if nl.fn[k] == 0 and nl.ft[k] == 0:
                continue
            b = nl.nbr[k]
            ang = nl.img[k] * cell.theta
            xb = math.cos(ang) * st.x[b] - math.sin(ang) * st.y[b]
            yb = math.sin(ang) * st.x[b] + math.cos(ang) * st.y[b]
            dx, dy = st.x[a] - xb, st.y[a] - yb
            dist = math.hypot(dx, dy)
            ref += nl.fn[k] * dist      # F·(x_a − x_b) = F_n |x_a − x_b|
    tr_all = np.sum(area * (sig[:, 0] + sig[:, 3]))
    assert tr_all == pytest.approx(ref, rel=1e-12)


def test_isotropic_grain_stress_gives_equal_radial_and_hoop_stress():
    cell = AnnularCell(**CELL)
    sim = packed(cell)
    st = sim.st
    rng = np.random.default_rng(0)
    p = rng.uniform(0.5, 2.0, st.n)
    sig = np.zeros((st.n, 4))
    sig[:, 0] = p
    sig[:, 3] = p
    rg = np.arange(10.0, 32.0, 0.05)
    s = radial_sums(rg, st.n_flow, st.x, st.y, st.rad_final, st.vx, st.vy, st.w, sig, st.mass, cell.theta, True)
    assert s[R_RR].max() > 0.5
    np.testing.assert_allclose(s[R_RR], s[R_TT], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(s[R_RT], 0.0, atol=1e-13)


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


def window_mean(ds, name, t_steady):
    """Time mean of an interval-mean series over the window t > t_steady (intervals weighted
    by the part of their length inside it)."""
    t = ds["t"].values
    start = np.concatenate([[0.0], t[:-1]])
    w = np.clip(t - np.maximum(start, t_steady), 0.0, None)
    return float(np.sum(w * ds[name].values) / np.sum(w)), float(np.sum(w))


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
