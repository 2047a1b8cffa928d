"""ngf.dem.neighbors (and workshare): the Verlet list against brute force, serial and threaded,
the carry-over of the tangential history, the sharing of blocks among threads."""
import numba
import numpy as np
import pytest

from ngf.dem import AnnularCell, PlanarCell
from ngf.dem.contact import GEOM_PLANAR, P_COS, P_G0, P_G1, P_GEOM, P_L, P_SIN
from ngf.dem.neighbors import (NeighborList, build_verlet_list, build_verlet_list_threaded,
                               cross_index, cross_index_threaded, spatial_keys,
                               spatial_keys_threaded)
from ngf.dem.run import Simulation
from ngf.dem.state import gather_threaded
from ngf.dem.workshare import claim, counters, reset
from ngf.material import Material


def brute_force_pairs(st, p, skin):
    """Every (a, b, s), a < b, not both walls, with the image s of b within r_a + r_b + skin."""
    x, y, r, body = st.x, st.y, st.rad, st.body
    out = set()
    for s in (-1, 0, 1):
        if int(p[P_GEOM]) == GEOM_PLANAR:
            xb, yb = x + s * p[P_L], y
        else:
            c, sn = (p[P_COS], s * p[P_SIN]) if s else (1.0, 0.0)
            xb, yb = c * x - sn * y, sn * x + c * y
        d2 = (x[:, None] - xb[None, :]) ** 2 + (y[:, None] - yb[None, :]) ** 2
        cut = r[:, None] + r[None, :] + skin
        a, b = np.nonzero((d2 < cut ** 2) & np.triu(np.ones_like(d2, bool), 1))
        keep = (body[a] == 0) | (body[b] == 0)
        out |= {(int(i), int(j), s) for i, j in zip(a[keep], b[keep])}
    return out


def listed(start, nbr, img):
    return {(a, int(nbr[k]), int(img[k])) for a in range(start.shape[0] - 1)
            for k in range(start[a], start[a + 1])}


CELLS = [PlanarCell(V=1.0, gap=10, width=12, exclude=2), AnnularCell(R=10.0, sector=0.25, V=1.0)]


@pytest.mark.parametrize("cell", CELLS, ids=["planar", "annular"])
def test_list_is_the_brute_force_list_serial_and_threaded(cell):
    sim = Simulation(cell, Material(), seed=3)
    sim.set_contact_radii(1.0)      # the loose start at full size: a dense packing
    sim.advance(1500)
    st, skin = sim.st, sim.skin
    want = brute_force_pairs(st, sim.p, skin)
    assert any(s != 0 for _, _, s in want) and len(want) > st.n
    lists = []
    for nseg in (None, 1, 2, 3, 7):
        start = np.zeros(st.n + 1, np.int64)
        nbr = np.zeros(4 * len(want), np.int64)
        img = np.zeros(4 * len(want), np.int8)
        if nseg is None:
            npairs = build_verlet_list(st.x, st.y, st.rad, st.body, skin, sim.p, start, nbr, img)
        else:
            npairs = build_verlet_list_threaded(st.x, st.y, st.rad, st.body, skin, sim.p, start,
                                                nbr, img, nseg)
        assert npairs == len(want) == start[-1]
        assert listed(start, nbr, img) == want
        for a in range(st.n):       # rows sorted by b
            assert np.all(np.diff(nbr[start[a]:start[a + 1]]) >= 0)
        lists.append((start.copy(), nbr[:npairs].copy(), img[:npairs].copy()))
    for other in lists[1:]:
        for u, v in zip(lists[0], other):
            np.testing.assert_array_equal(u, v)



@pytest.mark.parametrize("cell", CELLS, ids=["planar", "annular"])
def test_list_finds_the_partners_of_grains_that_left_the_cell_since_the_wrap(cell):
    """Between wraps a grain may be up to skin/2 outside the cell (past either seam): the
    list must still hold all its pairs, through every image."""
    sim = Simulation(cell, Material(), seed=3)
    sim.set_contact_radii(1.0)
    sim.advance(1500)
    st, skin = sim.st, sim.skin
    st.rad[:] = 0.5     # every pair's cut-off the largest one: the seam's ghost band is tight
    nf = st.n_flow
    rng = np.random.default_rng(8)
    if int(sim.p[P_GEOM]) == GEOM_PLANAR:
        L = sim.p[P_L]
        low, high = st.x[:nf] < 1.0, st.x[:nf] > L - 1.0
        st.x[:nf][low] -= rng.uniform(0, 0.49 * skin, low.sum()) + st.x[:nf][low]
        st.x[:nf][high] += rng.uniform(0, 0.49 * skin, high.sum()) + (L - st.x[:nf][high])
    else:
        theta = cell.theta
        r = np.hypot(st.x[:nf], st.y[:nf])
        phi = np.arctan2(st.y[:nf], st.x[:nf])
        low, high = r * phi < 1.0, r * (theta - phi) < 1.0
        phi[low] = -rng.uniform(0, 0.49 * skin, low.sum()) / r[low]
        phi[high] = theta + rng.uniform(0, 0.49 * skin, high.sum()) / r[high]
        st.x[:nf], st.y[:nf] = r * np.cos(phi), r * np.sin(phi)
    assert low.sum() > 3 and high.sum() > 3
    want = brute_force_pairs(st, sim.p, skin)
    for threads in (1, 2):
        nl = NeighborList(st.n, skin)
        nl.build(st.x, st.y, st.rad, st.body, sim.p, st.inv_m, threads=threads)
        assert listed(nl.start, nl.nbr, nl.img) == want

@pytest.mark.parametrize("threads", [1, 2])
def test_list_overflow_grows_the_buffers_and_gives_the_same_list(threads):
    sim = Simulation(CELLS[1], Material(), seed=5)
    sim.set_contact_radii(1.0)
    sim.advance(500)
    st = sim.st
    want = brute_force_pairs(st, sim.p, sim.skin)
    # the pair count of a too-small buffer says what is needed, never a truncated list
    small = np.zeros(len(want) // 3, np.int64), np.zeros(len(want) // 3, np.int8)
    start = np.zeros(st.n + 1, np.int64)
    need = (build_verlet_list(st.x, st.y, st.rad, st.body, sim.skin, sim.p, start, *small)
            if threads == 1 else
            build_verlet_list_threaded(st.x, st.y, st.rad, st.body, sim.skin, sim.p, start,
                                       *small, 3))
    assert need > small[0].shape[0] and need >= len(want)
    nl = NeighborList(st.n, sim.skin, capacity=16)
    nl.build(st.x, st.y, st.rad, st.body, sim.p, st.inv_m, threads=threads)
    assert nl.capacity >= nl.npairs == len(want)
    assert listed(nl.start, nl.nbr, nl.img) == want


@numba.njit
def _claims(order, nw, nblk):
    """Blocks handed out when the workers ask in the given order (−1: nothing left)."""
    ctr = np.zeros((nw, 16), np.int64)
    reset(ctr)
    got = np.empty(order.shape[0], np.int64)
    for u in range(order.shape[0]):
        got[u] = claim(order[u], nblk, ctr)
    return got


@pytest.mark.parametrize("nw, nblk", [(1, 5), (2, 20), (3, 10), (4, 4), (5, 3)])
def test_work_sharing_hands_out_every_block_once(nw, nblk):
    rng = np.random.default_rng(nw * 100 + nblk)
    for _ in range(50):
        order = rng.integers(0, nw, 3 * nblk + 2 * nw)
        got = _claims(order, nw, nblk)
        blocks = got[got >= 0]
        assert sorted(blocks.tolist()) == list(range(nblk))
        first_empty = np.argmax(got < 0) if np.any(got < 0) else len(got)
        assert np.all(got[first_empty:] < 0)        # once empty, always empty
        for t in range(nw):     # a worker takes its own run from the front, in order
            lo, hi = t * nblk // nw, (t + 1) * nblk // nw
            own = [b for b, w in zip(got, order) if w == t and lo <= b < hi]
            assert own == list(range(lo, lo + len(own)))


def test_a_lone_worker_takes_its_run_then_steals_the_others_from_the_back():
    got = _claims(np.zeros(12, np.int64), 3, 9)
    assert got.tolist() == [0, 1, 2, 5, 4, 3, 8, 7, 6, -1, -1, -1]


def test_counters_have_a_row_per_worker():
    c = counters(3)
    assert c.shape == (3, 16) and c.dtype == np.int64 and not c.any()


def test_threaded_rebuild_kernels_give_the_serial_arrays():
    """Crossing slots, Hilbert keys and the renumbering gather, with threads: the same arrays."""
    sim = Simulation(AnnularCell(R=25.0, V=1.0), Material(), seed=4, block_grains=400)
    sim.set_contact_radii(1.0)
    sim.advance(300)
    st, nl, plan = sim.st, sim.nl, sim.plan
    assert plan.n_blocks >= 5
    want_c, want_p = np.zeros_like(plan.cstart), np.zeros_like(plan.colpos)
    nslots = cross_index(nl.start, nl.nbr, plan.bs, want_c, want_p)
    crossing = want_p[:nl.npairs] >= 0
    assert 0 < nslots == crossing.sum()
    # each b's slots are its crossing pairs in increasing k
    b = nl.nbr[:nl.npairs][crossing]
    slots = want_p[:nl.npairs][crossing]
    for g in np.unique(b)[:200]:
        assert slots[b == g].tolist() == list(range(want_c[g], want_c[g + 1]))
    for nseg in (1, 2, 3, 5):
        c, p = np.zeros_like(want_c), np.full_like(want_p, 7)
        assert cross_index_threaded(nl.start, nl.nbr, plan.bs, c, p, nseg) == nslots
        np.testing.assert_array_equal(c, want_c)
        np.testing.assert_array_equal(p[:nl.npairs], want_p[:nl.npairs])
    nf = st.n_flow
    keys = spatial_keys(st.x, st.y, nf, 1.0)
    assert len(np.unique(keys)) > nf // 2
    np.testing.assert_array_equal(spatial_keys_threaded(st.x, st.y, nf, 1.0), keys)
    perm = np.concatenate([np.random.default_rng(1).permutation(nf), np.arange(nf, st.n)])
    for a in (st.x, st.body):
        b = a.copy()
        gather_threaded(b, perm, np.empty_like(b))
        np.testing.assert_array_equal(b, a[perm])


@pytest.mark.parametrize("threads", [1, 2])
def test_history_follows_each_pair_of_grains_across_a_renumbering(threads):
    sim = Simulation(CELLS[1], Material(), seed=6)
    sim.set_contact_radii(1.0)
    sim.advance(800)
    st, nl = sim.st, sim.nl
    rng = np.random.default_rng(threads)
    nl.hist[:nl.npairs] = rng.uniform(-1, 1, nl.npairs)
    old = {}
    for a in range(st.n):
        for k in range(nl.start[a], nl.start[a + 1]):
            old.setdefault((a, int(nl.nbr[k])), nl.hist[k])   # the first image of a pair
    nf = st.n_flow
    perm = np.concatenate([rng.permutation(nf), np.arange(nf, st.n)])
    st.permute(perm)
    nl.build(st.x, st.y, st.rad, st.body, sim.p, st.inv_m, perm=perm, threads=threads)
    kept = 0
    g0, g1 = sim.p[P_G0], sim.p[P_G1]
    for a in range(st.n):
        for k in range(nl.start[a], nl.start[a + 1]):
            b = int(nl.nbr[k])
            pa, pb = sorted((int(perm[a]), int(perm[b])))
            assert nl.hist[k] == old.get((pa, pb), 0.0)
            kept += (pa, pb) in old
            assert nl.row[k] == a
            assert nl.rsum[k] == st.rad[a] + st.rad[b]
            assert nl.gn[k] == pytest.approx(g0 + g1 * np.sqrt(1 / (st.inv_m[a] + st.inv_m[b])),
                                             rel=1e-14)
    assert kept > 0.9 * nl.npairs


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
