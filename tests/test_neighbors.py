"""The sharing of blocks among threads."""
import numba
import numpy as np
import pytest

from ngf.dem.workshare import claim, counters, reset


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
