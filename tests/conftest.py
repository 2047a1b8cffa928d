import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


def make_sim(x, y, vx, vy, w, r, material, integrator="verlet", dt_fraction=0.01, skin=0.3,
             L=1.0e6, gravity=(0.0, 0.0), mass=None):
    from ngf.dem.cells.free import FreeCell, free_state
    from ngf.dem.run import Simulation

    st, walls = free_state(x, y, vx, vy, w, r, mass=mass, L=L)
    return Simulation(FreeCell(L=L), material, integrator=integrator, dt_fraction=dt_fraction,
                      skin=skin, state=st, walls=walls, gravity=gravity)


@pytest.fixture
def sim_factory():
    return make_sim


# counts of hostile-input cases tried, printed in the terminal summary
HOSTILE_COUNTS = {}


def pytest_terminal_summary(terminalreporter):
    if HOSTILE_COUNTS:
        terminalreporter.write_sep("-", "hostile input cases tried")
        for k, v in sorted(HOSTILE_COUNTS.items()):
            terminalreporter.write_line(f"{k}: {v}")


def random_packing(n, L, H, seed, frac=1.0, p=None):
    """Non-overlapping random disks in a strip [0, L) × [0, H], periodic in x."""
    from ngf.dem.contact import GEOM_PLANAR, pack_params
    from ngf.dem.state import place_without_overlap
    from ngf.material import Material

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


CELL = dict(R=10.0, sector=0.25)      # a small annulus


def packed(cell, seed=2):
    """The cell's random start with full-size radii: a packing with many contacts."""
    from ngf.dem.run import Simulation
    from ngf.material import Material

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
    """(fx, fy, tq) of the sim's state from its list, with fresh tangential springs."""
    from ngf.dem.pairs import list_forces

    st, nl = sim.st, sim.nl
    fx, fy, tq = np.zeros(st.n), np.zeros(st.n), np.zeros(st.n)
    h = np.zeros_like(nl.hist)
    list_forces(st.grains()._replace(fx=fx, fy=fy, tq=tq), nl.pairs()._replace(hist=h), sim.p)
    return fx, fy, tq


def window_mean(ds, name, t_steady):
    """Time mean of an interval-mean series over the window t > t_steady (intervals weighted
    by the part of their length inside it)."""
    t = ds["t"].values
    start = np.concatenate([[0.0], t[:-1]])
    w = np.clip(t - np.maximum(start, t_steady), 0.0, None)
    return float(np.sum(w * ds[name].values) / np.sum(w)), float(np.sum(w))
