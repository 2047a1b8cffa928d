"""Scheduling the force kernels' blocks: serially, or shared among threads.

The pair loops of one block are :func:`ngf.dem.pairs.block_rows` and
:func:`~ngf.dem.pairs.block_pairs`.  A force evaluation runs every block (:func:`block_work`),
then adds to each grain the reactions that rows of earlier blocks left in its slots
(:func:`gather_cross`).  The blocks depend on the number of grains only, and the slots are
gathered in increasing pair order, so :func:`block_forces_threaded` (blocks shared among
threads by :mod:`ngf.dem.workshare`: each worker its own run of blocks, then stealing from the
others') gives the numbers of :func:`block_forces`, bit for bit, whatever the number of
threads; with one block both are :func:`ngf.dem.pairs.list_forces`.

:class:`BlockPlan` holds the plan between rebuilds (the blocks, the slots of the crossing pairs,
the compact kernel's scratch and choice); its :meth:`~BlockPlan.parts` are the kernels' view
(:class:`ngf.dem.parts.Blocks`).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ngf.dem.neighbors import cross_index, cross_index_threaded
from ngf.dem.pairs import block_pairs, block_rows
from ngf.dem.parts import Blocks
from ngf.dem.workshare import COUNT, claim, counters, reset
from ngf.periodic import P_GEOM


@nb.njit(cache=True, inline="always")
def block_work(j, store, g, pr, bk, geom, p):
    """Block j by :func:`block_pairs` (``bk.compact``) or :func:`block_rows`.

    ``store`` (write F_n, F_t) applies to :func:`block_pairs`; :func:`block_rows` always writes
    them: without those stores its compiled loop ran 10-20 % slower.
    """
    if bk.compact:
        return block_pairs(j, g, pr, bk, geom, p, store)
    return block_rows(j, g, pr, bk, geom, p)


@nb.njit(cache=True, inline="always")
def worker_blocks(t, nblk, store, g, pr, bk, geom, p):
    """Worker t's share of the blocks (:func:`ngf.dem.workshare.claim` on the counters
    ``bk.ctr``, own run first, then the others'), each by :func:`block_work`; returns its
    number of touching pairs."""
    ctr = bk.ctr
    nct = 0
    j = claim(t, nblk, ctr)
    while j >= 0:
        nct += block_work(j, store, g, pr, bk, geom, p)
        j = claim(t, nblk, ctr)
    return nct


# Two compiled workers, one per store flag (a constant inside each, so the branches on it fold
# away), each called — not inlined — inside the threads' loops: numba (0.68 and before, its issues 5872
# and 7135) loses the writes to an array reached through a NamedTuple's field inside a
# ``prange`` loop's own body; inside a called function they are kept.  The threaded time loop
# and block_forces_threaded reach the parts' fields only through these calls or outside their
# ``prange`` loops (tests/test_blocks.py: one and two threads agree bit for bit).
@nb.njit(cache=True)
def worker_blocks_store(t, nblk, g, pr, bk, geom, p):
    """:func:`worker_blocks` writing the per-pair F_n, F_t."""
    return worker_blocks(t, nblk, True, g, pr, bk, geom, p)


@nb.njit(cache=True)
def worker_blocks_nostore(t, nblk, g, pr, bk, geom, p):
    """:func:`worker_blocks` without the per-pair F_n, F_t (the compact kernel)."""
    return worker_blocks(t, nblk, False, g, pr, bk, geom, p)


@nb.njit(cache=True, inline="always")
def gather_cross(i, cstart, col, fx, fy, tq):
    """Add to grain i the reactions of the pairs from earlier blocks, in increasing pair order.

    Each slot is cleared once read, so that the slots of open pairs are zero at the next
    evaluation without being written (the list's slots start at zero after each rebuild).
    """
    sx = fx[i]
    sy = fy[i]
    st = tq[i]
    for q in range(cstart[i], cstart[i + 1]):
        sx -= col[q, 0]
        sy -= col[q, 1]
        st += col[q, 2]
        col[q, 0] = 0.0
        col[q, 1] = 0.0
        col[q, 2] = 0.0
    fx[i] = sx
    fy[i] = sy
    tq[i] = st


# one compiled function per kernel and store flag, each inlining only its own kernel (compiled
# through block_work, each would compile both kernels: ~5 s each on a cold cache)
@nb.njit(cache=True)
def _rows(g, pr, bk, p):
    geom = int(p[P_GEOM])
    nc = 0
    for j in range(bk.bs.shape[0] - 1):
        nc += block_rows(j, g, pr, bk, geom, p)
    _gather_all(g, bk)
    return nc


@nb.njit(cache=True, inline="always")
def _gather_all(g, bk):
    """:func:`gather_cross` of every grain, serially (the fields read once, outside the loop:
    see :func:`ngf.dem.pairs.list_pair`)."""
    cstart, col, fx, fy, tq = bk.cstart, bk.col, g.fx, g.fy, g.tq
    for i in range(fx.shape[0]):
        gather_cross(i, cstart, col, fx, fy, tq)


@nb.njit(cache=True, inline="always")
def _pair_blocks(store, g, pr, bk, p):
    geom = int(p[P_GEOM])
    nc = 0
    for j in range(bk.bs.shape[0] - 1):
        nc += block_pairs(j, g, pr, bk, geom, p, store)
    _gather_all(g, bk)
    return nc


@nb.njit(cache=True)
def _pairs(g, pr, bk, p):
    return _pair_blocks(False, g, pr, bk, p)


@nb.njit(cache=True)
def _pairs_store(g, pr, bk, p):
    return _pair_blocks(True, g, pr, bk, p)


@nb.njit(cache=True)
def block_forces(g, pr, bk, p, store):
    """Forces in blocks of grains, serially: the numbers of :func:`block_forces_threaded`.

    ``g, pr, bk``: the grains, the list and the block plan (:mod:`ngf.dem.parts`).  With one
    block this is :func:`list_forces` exactly; ``bk.compact`` (:func:`block_pairs`) or not
    (:func:`block_rows`) gives the same numbers too.  ``store``: :func:`block_pairs` also
    writes the per-pair F_n, F_t (the time loop asks for it in the last step of a call only;
    nothing reads them in between); :func:`block_rows` always writes them.  The order of the
    additions on a grain depends on the blocks (a function of the number of grains), never on
    the threads.
    """
    if bk.compact:
        if store:
            return _pairs_store(g, pr, bk, p)
        return _pairs(g, pr, bk, p)
    return _rows(g, pr, bk, p)


@nb.njit(cache=True, parallel=True)
def block_forces_threaded(g, pr, bk, p, store):
    """:func:`block_forces` with threads: the blocks shared among ``bk.ctr.shape[0]`` workers
    (:mod:`ngf.dem.workshare`), then the grains in parallel."""
    geom = int(p[P_GEOM])
    ctr = bk.ctr
    nblk = bk.bs.shape[0] - 1
    cstart, col, fx, fy, tq = bk.cstart, bk.col, g.fx, g.fy, g.tq
    reset(ctr)
    if store:
        for t in nb.prange(ctr.shape[0]):
            ctr[t, COUNT] = worker_blocks_store(t, nblk, g, pr, bk, geom, p)
    else:
        for t in nb.prange(ctr.shape[0]):
            ctr[t, COUNT] = worker_blocks_nostore(t, nblk, g, pr, bk, geom, p)
    for i in nb.prange(fx.shape[0]):
        gather_cross(i, cstart, col, fx, fy, tq)
    return ctr[:, COUNT].sum()


class BlockPlan:
    """The blocks of grains of the force loop and what goes with them between rebuilds.

    ``bs``: the block boundaries (``n_blocks`` blocks of consecutive grain numbers, a function
    of the number of grains only); after each build of the list (:meth:`update`) ``cstart,
    colpos, nslots``, the slots of the pairs that cross blocks (:func:`cross_index`), ``col``
    the slots themselves (zero between force evaluations), ``tl, racc`` the compact kernel's
    scratch; ``compact`` the kernel choice (:func:`ngf.dem.pairs.block_pairs` or
    :func:`~ngf.dem.pairs.block_rows`; the same numbers).
    """

    def __init__(self, n, n_blocks, compact):
        self.bs = np.array([j * n // n_blocks for j in range(n_blocks + 1)], np.int64)
        self.compact = bool(compact)
        self.cstart = np.zeros(n + 1, np.int64)
        self.colpos = np.zeros(0, np.int64)
        self.tl = np.zeros(0, np.int64)
        self.racc = np.zeros((n, 3))
        self.col = np.zeros((0, 3))
        self.nslots = 0

    @property
    def n_blocks(self):
        return self.bs.shape[0] - 1

    def update(self, nl, threads=1):
        """The slots of the list ``nl`` (:class:`ngf.dem.neighbors.NeighborList`) just built,
        every slot zero; ``threads`` > 1: with threads (:func:`cross_index_threaded`, the same
        slots)."""
        cap = nl.capacity
        if self.colpos.shape[0] != cap:
            self.colpos = np.zeros(cap, np.int64)
            self.tl = np.zeros(cap, np.int64)
        if threads > 1:
            self.nslots = cross_index_threaded(nl.start, nl.nbr, self.bs, self.cstart,
                                               self.colpos, min(int(threads), self.n_blocks))
        else:
            self.nslots = cross_index(nl.start, nl.nbr, self.bs, self.cstart, self.colpos)
        if self.col.shape[0] < self.nslots:
            self.col = np.zeros((int(self.nslots * 1.25) + 16, 3))
        self.col[:self.nslots] = 0.0     # the kernels keep the slots of open pairs at zero

    def parts(self, threads=1):
        """The kernels' view (:class:`ngf.dem.parts.Blocks`), with work-sharing counters for
        ``threads`` workers (at most one per block)."""
        return Blocks(self.bs, self.cstart, self.colpos, self.col, self.tl, self.racc,
                      counters(min(int(threads), self.n_blocks)), self.compact)
