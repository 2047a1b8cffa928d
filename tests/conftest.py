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
