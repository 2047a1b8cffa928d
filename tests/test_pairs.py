"""ngf.dem.pairs: the list kernels against the O(N²) all-pairs oracle, force by force and
trajectory by trajectory."""
import numpy as np
import pytest

from conftest import dense_sim
from ngf.dem.pairs import all_pairs_forces, list_forces
from ngf.material import Material
from ngf.periodic import P_L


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
    list_forces(st.grains()._replace(fx=gx, fy=gy, tq=gt), nl.pairs()._replace(hist=h), sim.p)
    assert np.max(np.abs(fx)) > 10
    np.testing.assert_allclose(gx, fx, rtol=0, atol=1e-9)
    np.testing.assert_allclose(gy, fy, rtol=0, atol=1e-9)
    np.testing.assert_allclose(gt, tq, rtol=0, atol=1e-9)


def oracle_verlet(sim, nsteps):
    """Velocity Verlet with the all-pairs forces and a dense history (the oracle)."""
    st = sim.st
    n = st.n
    p = sim.p
    L = p[P_L]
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
    x = np.mod(sim.st.x, sim.p[P_L])
    dx = np.abs(x - ref[0])
    dx = np.minimum(dx, sim.p[P_L] - dx)
    assert np.max(dx) < 1e-8
    np.testing.assert_allclose(sim.st.y, ref[1], atol=1e-8)
    np.testing.assert_allclose(sim.st.vx, ref[2], atol=1e-6)
    np.testing.assert_allclose(sim.st.w, ref[4], atol=1e-5)
