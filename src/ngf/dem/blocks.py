"""Scheduling the force kernels' blocks: serially, or shared among threads.

The pair loops of one block are :func:`ngf.dem.pairs.block_rows` and
:func:`~ngf.dem.pairs.block_pairs`.  A force evaluation runs every block (:func:`block_work`),
then adds to each grain the reactions that rows of earlier blocks left in its slots
(:func:`gather_cross`).  The blocks depend on the number of grains only, and the slots are
gathered in increasing pair order, so :func:`block_forces_threaded` (blocks shared among
threads by :mod:`ngf.dem.workshare`: each worker its own run of blocks, then stealing from the
others') gives the numbers of :func:`block_forces`, bit for bit, whatever the number of
threads; with one block both are :func:`ngf.dem.pairs.list_forces`.
"""
from __future__ import annotations

import numba as nb

from ngf.dem.pairs import block_pairs, block_rows
from ngf.dem.workshare import COUNT, claim, reset
from ngf.periodic import P_GEOM


@nb.njit(cache=True, inline="always")
def block_work(j, compact, store, bs, x, y, vx, vy, w, rad, start, row, nbr, img, rsum, gnp, hist,
               fn_out, ft_out, fx, fy, tq, geom, p, colpos, col, tl, racc):
    """Block j by :func:`block_pairs` (``compact``) or :func:`block_rows`.

    ``store`` (write F_n, F_t) applies to :func:`block_pairs`; :func:`block_rows` always writes
    them: without those stores its compiled loop ran 10-20 % slower.
    """
    if compact:
        return block_pairs(j, bs, x, y, vx, vy, w, rad, start, row, nbr, img, rsum, gnp, hist,
                           fn_out, ft_out, fx, fy, tq, geom, p, colpos, col, tl, racc, store)
    return block_rows(j, bs, x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out,
                      ft_out, fx, fy, tq, geom, p, colpos, col)


@nb.njit(cache=True, inline="always")
def worker_blocks(t, nblk, ctr, compact, store, bs, x, y, vx, vy, w, rad, start, row, nbr, img,
                  rsum, gnp, hist, fn_out, ft_out, fx, fy, tq, geom, p, colpos, col, tl, racc):
    """Worker t's share of the blocks (:func:`ngf.dem.workshare.claim`, own run first, then
    the others'), each by :func:`block_work`; returns its number of touching pairs."""
    nct = 0
    j = claim(t, nblk, ctr)
    while j >= 0:
        nct += block_work(j, compact, store, bs, x, y, vx, vy, w, rad, start, row, nbr, img, rsum,
                          gnp, hist, fn_out, ft_out, fx, fy, tq, geom, p, colpos, col, tl, racc)
        j = claim(t, nblk, ctr)
    return nct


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
def _rows(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out, fx, fy, tq, p,
          bs, cstart, colpos, col):
    geom = int(p[P_GEOM])
    nc = 0
    for j in range(bs.shape[0] - 1):
        nc += block_rows(j, bs, x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out,
                         ft_out, fx, fy, tq, geom, p, colpos, col)
    for i in range(x.shape[0]):
        gather_cross(i, cstart, col, fx, fy, tq)
    return nc


@nb.njit(cache=True, inline="always")
def _pair_blocks(store, x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out,
                 fx, fy, tq, p, bs, cstart, colpos, col, row, tl, racc):
    geom = int(p[P_GEOM])
    nc = 0
    for j in range(bs.shape[0] - 1):
        nc += block_pairs(j, bs, x, y, vx, vy, w, rad, start, row, nbr, img, rsum, gnp, hist,
                          fn_out, ft_out, fx, fy, tq, geom, p, colpos, col, tl, racc, store)
    for i in range(x.shape[0]):
        gather_cross(i, cstart, col, fx, fy, tq)
    return nc


@nb.njit(cache=True)
def _pairs(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out, fx, fy, tq, p,
           bs, cstart, colpos, col, row, tl, racc):
    return _pair_blocks(False, x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out,
                        ft_out, fx, fy, tq, p, bs, cstart, colpos, col, row, tl, racc)


@nb.njit(cache=True)
def _pairs_store(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out, fx, fy,
                 tq, p, bs, cstart, colpos, col, row, tl, racc):
    return _pair_blocks(True, x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out,
                        ft_out, fx, fy, tq, p, bs, cstart, colpos, col, row, tl, racc)


@nb.njit(cache=True)
def block_forces(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out,
                 fx, fy, tq, p, bs, cstart, colpos, col, row, tl, racc, compact, store):
    """Forces in blocks of grains, serially: the numbers of :func:`block_forces_threaded`.

    With one block this is :func:`list_forces` exactly; ``compact`` (:func:`block_pairs`) or
    not (:func:`block_rows`) gives the same numbers too.  ``store``: :func:`block_pairs` also
    writes the per-pair F_n, F_t (the time loop asks for it in the last step of a call only;
    nothing reads them in between); :func:`block_rows` always writes them.  The order of the
    additions on a grain depends on the blocks (a function of the number of grains), never on
    the threads.
    """
    if compact:
        if store:
            return _pairs_store(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out,
                                ft_out, fx, fy, tq, p, bs, cstart, colpos, col, row, tl, racc)
        return _pairs(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out, fx,
                      fy, tq, p, bs, cstart, colpos, col, row, tl, racc)
    return _rows(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out, fx, fy,
                 tq, p, bs, cstart, colpos, col)


@nb.njit(cache=True, parallel=True)
def block_forces_threaded(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out,
                          ft_out, fx, fy, tq, p, bs, cstart, colpos, col, row, tl, racc, compact,
                          store, ctr):
    """:func:`block_forces` with threads: the blocks shared among ``ctr.shape[0]`` workers
    (:mod:`ngf.dem.workshare`), then the grains in parallel."""
    geom = int(p[P_GEOM])
    nblk = bs.shape[0] - 1
    reset(ctr)
    if store:
        for t in nb.prange(ctr.shape[0]):
            ctr[t, COUNT] = worker_blocks(t, nblk, ctr, compact, True, bs, x, y, vx, vy, w, rad,
                                          start, row, nbr, img, rsum, gnp, hist, fn_out, ft_out,
                                          fx, fy, tq, geom, p, colpos, col, tl, racc)
    else:
        for t in nb.prange(ctr.shape[0]):
            ctr[t, COUNT] = worker_blocks(t, nblk, ctr, compact, False, bs, x, y, vx, vy, w, rad,
                                          start, row, nbr, img, rsum, gnp, hist, fn_out, ft_out,
                                          fx, fy, tq, geom, p, colpos, col, tl, racc)
    for i in nb.prange(x.shape[0]):
        gather_cross(i, cstart, col, fx, fy, tq)
    return ctr[:, COUNT].sum()
