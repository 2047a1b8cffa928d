"""ngf.dem.blocks and the threaded time loop: the same numbers as the serial ones, to the last bit,
for any thread count and either block kernel."""
import numba
import numpy as np
import pytest

from ngf.dem import AnnularCell, PlanarCell
from ngf.dem.run import Simulation
from ngf.material import Material

pytestmark = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                reason="numba has fewer than 2 threads here")

STATE = ("x", "y", "vx", "vy", "w", "ax", "ay", "aw", "bx", "by", "bw", "fx", "fy", "tq", "gid")


def stepped(cell, integrator, threads, steps=1500, seed=1, compact=False):
    # blocks of 64 grains: several blocks, many pairs across them (the default is 1,024)
    sim = Simulation(cell, Material(mu_surf=0.4), seed=seed, integrator=integrator,
                     threads=threads, sort=True, block_grains=64, compact=compact)
    sim.advance(steps // 3)
    sim.set_contact_radii(0.9)      # a rebuild with new radii mid-run
    sim.advance(steps - steps // 3)
    return sim


CELLS = [PlanarCell(V=1.0, gap=10, width=12, exclude=2), AnnularCell(R=10.0, sector=0.25, V=1.0)]


@pytest.mark.parametrize("compact", [False, True], ids=["rows", "compact"])
@pytest.mark.parametrize("integrator", ["verlet", "gear3"])
@pytest.mark.parametrize("cell", CELLS, ids=["planar", "annular"])
def test_one_and_two_threads_agree_bitwise(cell, integrator, compact):
    a = stepped(cell, integrator, 1, compact=compact)
    b = stepped(cell, integrator, 2, compact=compact)
    assert a.threads == 1 and b.threads == 2
    assert a.nl.builds > 3 and a.nl.builds == b.nl.builds
    assert a.plan.n_blocks > 1 and a.plan.nslots > 10
    for name in STATE:
        np.testing.assert_array_equal(getattr(a.st, name), getattr(b.st, name), err_msg=name)
    np.testing.assert_array_equal(a.W, b.W)
    np.testing.assert_array_equal(a.acc, b.acc)
    n = a.nl.npairs
    for name in ("nbr", "hist", "fn", "ft"):
        np.testing.assert_array_equal(getattr(a.nl, name)[:n], getattr(b.nl, name)[:n], err_msg=name)


@pytest.mark.parametrize("integrator", ["verlet", "gear3"])
@pytest.mark.parametrize("cell", CELLS, ids=["planar", "annular"])
def test_compact_and_row_kernels_agree_bitwise(cell, integrator):
    """The branch-free kernel of large cells (block_pairs) gives the row kernel's numbers."""
    a = stepped(cell, integrator, 1, compact=False)
    b = stepped(cell, integrator, 1, compact=True)
    assert not a.compact and b.compact
    assert a.nl.builds > 3 and a.plan.n_blocks > 1 and a.plan.nslots > 10
    for name in STATE:
        np.testing.assert_array_equal(getattr(a.st, name), getattr(b.st, name), err_msg=name)
    np.testing.assert_array_equal(a.acc, b.acc)
    n = a.nl.npairs
    assert np.count_nonzero(a.nl.fn[:n]) > 10
    for name in ("hist", "fn", "ft"):
        np.testing.assert_array_equal(getattr(a.nl, name)[:n], getattr(b.nl, name)[:n], err_msg=name)


def test_run_with_two_threads_gives_the_same_dataset():
    from ngf.dem import run

    cell = PlanarCell(V=1.0, gap=10, width=10, travel_steady=4, travel_average=4, n_snapshots=16,
                      n_blocks=4, exclude=2)
    a = run(cell, Material(), seed=2, threads=1)
    b = run(cell, Material(), seed=2, threads=2)
    for k in a.data_vars:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)


def test_sorting_renumbers_consistently():
    """Renumbering along the Hilbert curve changes only the order of summation."""
    cell = AnnularCell(R=10.0, sector=0.25, V=1.0)
    a = Simulation(cell, Material(mu_surf=0.4), seed=4, sort=False)
    b = Simulation(cell, Material(mu_surf=0.4), seed=4, sort=True)
    a.advance(3000)
    b.advance(3000)
    assert b.nl.builds > 3
    assert np.any(b.st.gid != np.arange(b.st.n))
    ia, ib = np.argsort(a.st.gid), np.argsort(b.st.gid)
    for name in ("x", "y", "vx", "vy", "w"):
        np.testing.assert_allclose(getattr(a.st, name)[ia], getattr(b.st, name)[ib], rtol=0,
                                   atol=1e-9, err_msg=name)
    nf = b.st.n_flow
    assert np.array_equal(b.st.body[:nf], np.zeros(nf)) and np.all(b.st.body[nf:] > 0)


def test_one_block_is_the_plain_list_kernel():
    """block_forces with one block gives list_forces' numbers exactly."""
    from ngf.dem.pairs import list_forces

    cell = AnnularCell(R=10.0, sector=0.25, V=1.0)
    sim = Simulation(cell, Material(mu_surf=0.4), seed=3, sort=True)
    sim.advance(500)
    assert sim.plan.n_blocks == 1
    st, nl = sim.st, sim.nl
    h = nl.hist.copy()
    f = np.zeros((3, st.n))
    list_forces(st.grains()._replace(fx=f[0], fy=f[1], tq=f[2]),
                nl.pairs()._replace(hist=h, fn=nl.fn.copy(), ft=nl.ft.copy()), sim.p)
    sim.compute_forces()
    np.testing.assert_array_equal(f[0], st.fx)
    np.testing.assert_array_equal(f[1], st.fy)
    np.testing.assert_array_equal(f[2], st.tq)
    np.testing.assert_array_equal(h[:nl.npairs], nl.hist[:nl.npairs])


def test_threads_parameter_is_checked():
    from ngf.errors import ParameterError

    cell = PlanarCell(V=1.0, gap=10, width=10, exclude=2)
    with pytest.raises(ParameterError):
        Simulation(cell, Material(), threads=0)
    with pytest.raises(ParameterError):
        Simulation(cell, Material(), threads=numba.config.NUMBA_NUM_THREADS + 1)
    assert Simulation(cell, Material(), threads="auto").threads == 1    # small cell
