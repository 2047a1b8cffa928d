"""ngf.dem.integrators (through Simulation.advance and run): conservation laws, the order of
both integrators, their agreement, determinism."""
import math

import numpy as np
import pytest

from conftest import dense_sim, random_packing
from ngf.material import Material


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
