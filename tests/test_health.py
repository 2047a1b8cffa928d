"""Numerical health checks: each one provoked, each one stops the run with a clear message."""
import numpy as np
import pytest

from ngf.cli import main
from ngf.dem import AnnularCell, PlanarCell, run
from ngf.dem.health import NumericalError, check
from ngf.dem.run import Simulation
from ngf.dem.walls import W_TOP_Y
from ngf.errors import ParameterError
from ngf.material import Material

SMALL = dict(V=1.0, gap=10, width=10, travel_steady=2, travel_average=2, n_snapshots=8, n_blocks=4, exclude=2)


@pytest.fixture
def sim():
    s = Simulation(PlanarCell(**SMALL), Material(), seed=0)
    s.advance(50)
    return s


def test_healthy_state_passes(sim):
    check(sim, sim.cell.wall_position(sim.W))


@pytest.mark.parametrize("name", ["x", "vy", "w"])
def test_non_finite_value(sim, name):
    getattr(sim.st, name)[7] = np.nan
    with pytest.raises(NumericalError, match=rf"step 50: grain 7 has a non-finite {name}"):
        check(sim, sim.cell.wall_position(sim.W))


def test_excessive_overlap(sim):
    st = sim.st
    st.rad[:] = st.rad_final
    st.x[1], st.y[1] = st.x[0] + 0.3, st.y[0]       # grains 0 and 1 deeply inside each other
    sim.rebuild()
    with pytest.raises(NumericalError, match=r"overlap by .* of their mean diameter"):
        check(sim, sim.cell.wall_position(sim.W))


def test_grain_outside_the_cell(sim):
    sim.st.y[4] = -3.0
    with pytest.raises(NumericalError, match=r"grain 4 is outside the cell"):
        check(sim, sim.cell.wall_position(sim.W))


def test_runaway_wall(sim):
    y0 = sim.cell.wall_position(sim.W)
    sim.W[W_TOP_Y] = 10 * y0
    with pytest.raises(NumericalError, match=r"the controlled wall ran away"):
        check(sim, y0)


def test_annular_grain_outside(sim):
    s = Simulation(AnnularCell(R=10, sector=0.25), Material(), seed=0)
    s.st.x[2], s.st.y[2] = 3.0, 3.0                 # inside the inner wall circle
    with pytest.raises(NumericalError, match=r"grain 2 is outside the cell"):
        check(s, s.cell.wall_position(s.W))


def test_time_step_too_large_for_the_stiffness():
    with pytest.raises(ParameterError, match=r"dt = .* too large for the stiffness"):
        Simulation(PlanarCell(**SMALL), Material(), dt_fraction=0.15)


def test_blow_up_stops_the_run_and_writes_nothing(tmp_path, capsys):
    """A wall pressure of 3000 P_w squeezes the grains by far more than 5 % of d."""
    with pytest.raises(NumericalError):
        run(PlanarCell(**SMALL, P_w=3000.0), Material())
    out = tmp_path / "run.nc"
    args = ["dem", "planar", "--V", "1", "--gap", "10", "--width", "10", "--exclude", "2",
            "--travel-steady", "2", "--travel-average", "2", "--n-snapshots", "8", "--n-blocks", "4",
            "--dt-fraction", "0.15", "--out", str(out), "--quiet"]
    assert main(args) == 2
    assert "too large for the stiffness" in capsys.readouterr().err
    assert not out.exists()
