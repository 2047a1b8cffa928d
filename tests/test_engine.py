"""Engine-level physics: conservation laws, neighbour list vs the all-pairs oracle,
wall loads, integrator agreement, determinism."""
import math

import numpy as np
import pytest

from ngf.dem.pairs import all_pairs_forces, list_forces
from ngf.dem.state import place_without_overlap
from ngf.material import Material


def random_packing(n, L, H, seed, frac=1.0, p=None):
    """Non-overlapping random disks in a strip [0, L) × [0, H], periodic in x."""
    from ngf.dem.contact import GEOM_PLANAR, pack_params

    rng = np.random.default_rng(seed)
    d = rng.uniform(0.8, 1.2, n)
    r = 0.5 * d * frac
    pp = pack_params(Material(), 1e-4, 0.3, GEOM_PLANAR, L=L)
    u = rng.random((400 * n, 2))
    x, y, placed = place_without_overlap(r, u, GEOM_PLANAR, np.array([L, 0.0, H]),
                                         np.array([0.0, L, 0.0, H]), np.zeros(0), np.zeros(0),
                                         np.zeros(0), pp)
    assert placed == n
    return x, y, 0.5 * d, rng


def dense_sim(sim_factory, mat, n=120, L=12.0, seed=3, integrator="verlet", skin=0.3,
              dt_fraction=0.01, vscale=0.5):
    """Disks placed at 80 % size then given full size: many overlaps, across the seam too."""
    H = n * 0.796 / (L * 0.8)        # packing fraction 0.8 at full size
    x, y, r, rng = random_packing(n, L, H, seed, frac=0.75)
    vx = rng.normal(0, vscale, n)
    vy = rng.normal(0, vscale, n)
    w = rng.normal(0, vscale, n)
    return sim_factory(x, y, vx, vy, w, r, mat, integrator=integrator, skin=skin, L=L,
                       dt_fraction=dt_fraction)


def momenta(st):
    m = st.mass
    inertia = m * (2 * st.rad_final) ** 2 / 8
    return (np.sum(m * st.vx), np.sum(m * st.vy),
            np.sum(m * (st.x * st.vy - st.y * st.vx) + inertia * st.w))


@pytest.mark.parametrize("integrator", ["verlet", "gear3"])
def test_linear_momentum_conserved_in_periodic_box(sim_factory, integrator):
    sim = dense_sim(sim_factory, Material(mu_surf=0.4), integrator=integrator)
    px0, py0, _ = momenta(sim.st)
    sim.advance(2000)
    assert sim.nl.builds > 2
    px1, py1, _ = momenta(sim.st)
    scale = np.sum(sim.st.mass * np.hypot(sim.st.vx, sim.st.vy))
    assert abs(px1 - px0) < 1e-12 * scale * 100
    assert abs(py1 - py0) < 1e-12 * scale * 100


def angular_momentum_drift(sim_factory, integrator, dt_fraction, t_end=0.1):
    # a free cluster far from any periodic image: rotations are a symmetry
    n = 60
    x, y, r, rng = random_packing(n, 8.0, 7.5, 7, frac=0.75)
    x = x + 100.0
    sim = sim_factory(x, y, rng.normal(0, .5, n), rng.normal(0, .5, n), rng.normal(0, 2, n), r,
                      Material(mu_surf=0.4), integrator=integrator, L=1e6, dt_fraction=dt_fraction)
    _, _, L0 = momenta(sim.st)
    sim.advance(int(round(t_end / sim.dt)))
    _, _, L1 = momenta(sim.st)
    scale = np.sum(sim.st.mass * np.hypot(sim.st.x, sim.st.y) * np.hypot(sim.st.vx, sim.st.vy))
    return abs(L1 - L0) / scale


def test_angular_momentum_conserved_exactly_by_verlet(sim_factory):
    """Kicks change Σ(x × F + τ) = 0 and drifts leave Σ m x × v unchanged: exact."""
    assert angular_momentum_drift(sim_factory, "verlet", 0.01, t_end=0.5) < 1e-13


def test_angular_momentum_drift_of_gear3_is_second_order(sim_factory):
    """The Gear corrector is not exactly conservative; its drift shrinks as Δt²."""
    errs = [angular_momentum_drift(sim_factory, "gear3", f) for f in (0.02, 0.01, 0.005)]
    assert errs[-1] < 1e-9
    assert min(math.log2(errs[i] / errs[i + 1]) for i in range(2)) > 1.7, errs


def test_neighbor_list_forces_equal_all_pairs_forces(sim_factory):
    mat = Material(mu_surf=0.4)
    sim = dense_sim(sim_factory, mat)
    st, nl = sim.st, sim.nl
    n = st.n
    # seam pairs are present
    assert np.any(nl.img[: nl.npairs] != 0)
    fx, fy, tq = np.zeros(n), np.zeros(n), np.zeros(n)
    hist = np.zeros((n, n, 3))
    all_pairs_forces(st.x, st.y, st.vx, st.vy, st.w, st.rad, st.inv_m, st.body, hist, fx, fy, tq, sim.p)
    gx, gy, gt = np.zeros(n), np.zeros(n), np.zeros(n)
    h = np.zeros_like(nl.hist)
    list_forces(st.x, st.y, st.vx, st.vy, st.w, st.rad, nl.start, nl.nbr, nl.img, nl.rsum, nl.gn,
                h, nl.fn, nl.ft, gx, gy, gt, sim.p)
    assert np.max(np.abs(fx)) > 10
    np.testing.assert_allclose(gx, fx, rtol=0, atol=1e-9)
    np.testing.assert_allclose(gy, fy, rtol=0, atol=1e-9)
    np.testing.assert_allclose(gt, tq, rtol=0, atol=1e-9)


def oracle_verlet(sim, nsteps):
    """Velocity Verlet with the all-pairs forces and a dense history (the oracle)."""
    st = sim.st
    n = st.n
    p = sim.p
    L = p[7]
    dt = sim.dt
    x, y, vx, vy, w = st.x.copy(), st.y.copy(), st.vx.copy(), st.vy.copy(), st.w.copy()
    hist = np.zeros((n, n, 3))
    fx, fy, tq = np.zeros(n), np.zeros(n), np.zeros(n)
    all_pairs_forces(x, y, vx, vy, w, st.rad, st.inv_m, st.body, hist.copy(), fx, fy, tq, p)
    for _ in range(nsteps):
        vx += 0.5 * dt * fx * st.inv_m
        vy += 0.5 * dt * fy * st.inv_m
        w += 0.5 * dt * tq * st.inv_i
        x += dt * vx
        y += dt * vy
        all_pairs_forces(x, y, vx, vy, w, st.rad, st.inv_m, st.body, hist, fx, fy, tq, p)
        vx += 0.5 * dt * fx * st.inv_m
        vy += 0.5 * dt * fy * st.inv_m
        w += 0.5 * dt * tq * st.inv_i
    return np.mod(x, L), y, vx, vy, w


@pytest.mark.parametrize("skin", [0.05, 0.3])
def test_neighbor_list_trajectory_equals_all_pairs_with_history(sim_factory, skin):
    """With rebuilds (small skin: many) and tangential history carried over, the
    engine follows the all-pairs oracle, across the periodic seam."""
    mat = Material(mu_surf=0.4)
    sim = dense_sim(sim_factory, mat, n=80, L=10.0, skin=skin, vscale=1.0)
    ref = oracle_verlet(sim, 600)
    sim.advance(600)
    assert sim.nl.builds >= 3
    x = np.mod(sim.st.x, sim.p[7])
    dx = np.abs(x - ref[0])
    dx = np.minimum(dx, sim.p[7] - dx)
    assert np.max(dx) < 1e-8
    np.testing.assert_allclose(sim.st.y, ref[1], atol=1e-8)
    np.testing.assert_allclose(sim.st.vx, ref[2], atol=1e-6)
    np.testing.assert_allclose(sim.st.w, ref[4], atol=1e-5)


def test_history_carried_over_rebuild(sim_factory):
    """A rebuild in the middle of a sticking contact keeps its tangential spring."""
    mat = Material(mu_surf=10.0)
    r = np.array([0.5, 0.5])
    sim = sim_factory([0.0, 0.99], [0.0, 0.0], [0.0, 0.0], [0.2, -0.2], [0.0, 0.0], r, mat)
    sim.advance(20)
    k = 0
    before = sim.nl.hist[k]
    assert before != 0.0
    sim.rebuild()
    assert sim.nl.hist[k] == before


def test_disk_resting_on_wall_feels_its_weight(sim_factory):
    """One disk under gravity on the bottom wall: the wall load equals m g."""
    from ngf.dem.cells.free import FreeCell
    from ngf.dem.run import Simulation
    from ngf.dem.state import State
    from ngf.dem.walls import N_W, N_WP, W_F1X, W_F1Y, WP_D, WP_GP, WP_L

    L = 20.0
    nw = 10
    wx = (np.arange(nw) + 0.5) * 2.0
    x = np.concatenate([[wx[4] + 0.3], wx])
    y = np.concatenate([[1.0 + 0.5 + 0.05], np.zeros(nw)])
    rad = np.concatenate([[0.5], np.ones(nw)])
    mass = np.concatenate([[1.0], np.full(nw, np.inf)])
    body = np.concatenate([[0], np.ones(nw, np.int64)])
    z = np.zeros(nw + 1)
    st = State(x=x, y=y, vx=z.copy(), vy=z.copy(), w=z.copy(), rad=rad.copy(), rad_final=rad.copy(),
               mass=mass, body=body, ranges=np.array([1, 1 + nw, 1 + nw]))
    W = np.zeros(N_W)
    wp = np.zeros(N_WP)
    wp[WP_L], wp[WP_GP], wp[WP_D] = L, 1.0, 1.0
    g = 0.5
    sim = Simulation(FreeCell(L=L), Material(mu_surf=0.4), state=st, walls=(W, wp), gravity=(0.0, -g))
    sim.advance(int(20.0 / sim.dt))
    assert abs(sim.st.vy[0]) < 1e-9 and abs(sim.st.vx[0]) < 1e-9   # at rest, in a notch
    assert sim.W[W_F1Y] == pytest.approx(-1.0 * g, rel=1e-9)
    assert sim.W[W_F1X] == pytest.approx(0.0, abs=1e-9)


def trajectory(sim_factory, mat, integrator, dt_fraction, t_end=0.02):
    sim = dense_sim(sim_factory, mat, n=60, L=9.0, seed=11, integrator=integrator,
                    dt_fraction=dt_fraction)
    sim.advance(int(round(t_end / sim.dt)))
    return sim.st


@pytest.mark.parametrize("mat,order", [(Material(mu_surf=0.0, e=1.0), 2), (Material(mu_surf=0.4), 1)])
def test_verlet_and_gear3_agree_to_their_order(sim_factory, mat, order):
    """Both are second order for position-only forces; with damping and friction
    the velocity-dependent forces (verlet uses half-step velocities) make the
    difference first order."""
    diffs = []
    for f in (0.02, 0.01, 0.005):
        a = trajectory(sim_factory, mat, "verlet", f)
        b = trajectory(sim_factory, mat, "gear3", f)
        diffs.append(np.max(np.hypot(a.x - b.x, a.y - b.y)))
    rates = [math.log2(diffs[i] / diffs[i + 1]) for i in range(2)]
    assert diffs[-1] < 2e-3          # a small fraction of a grain diameter
    assert min(rates) > order - 0.3, (diffs, rates)


def test_same_seed_same_run_and_different_seed_differs():
    from ngf.dem import PlanarCell, run

    cell = PlanarCell(V=1.0, gap=10, width=10, travel_steady=4, travel_average=4, n_snapshots=16,
                      n_blocks=4, exclude=2)
    a = run(cell, Material(), seed=5)
    b = run(cell, Material(), seed=5)
    c = run(cell, Material(), seed=6)
    for k in a.data_vars:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    assert not np.array_equal(a["final_x"].values, c["final_x"].values)
