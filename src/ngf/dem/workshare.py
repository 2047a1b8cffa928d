"""Sharing the blocks of a step among threads: each thread its own run of blocks, then stealing.

The blocks of the force loop are independent (each writes only its own grains, pairs and
slots, see :func:`ngf.dem.pairs.block_rows`), so the numbers do not depend on which thread
computes a block, only the time does.  A static split leaves one thread waiting whenever the
other's half costs more: in the annulus the inner blocks, with more touching pairs, cost
~20 % more than the outer ones, and a core that the host slows for a while holds up the
whole step.  So each worker ``t`` of ``nw`` takes the blocks of its own run
``[t·nblk/nw, (t+1)·nblk/nw)`` from the front, and once that is empty takes the blocks of the
other runs from their back.

Counters (one row of ``ctr`` per run, padded to 128 bytes against false sharing):
``ctr[u, CLAIMED]`` counts the claims on run u (by anyone; a claim succeeds while it is
below the run's length), ``ctr[u, OWN]`` the blocks its owner took from the front (only the
owner touches it), ``ctr[u, STOLEN]`` the blocks others took from the back.  Every
successful claim is followed by exactly one front or back take, so front + back never
exceed the run's length: no block is taken twice and none is left out.

:func:`fetch_add` is an atomic add on an int64 array element (LLVM ``atomicrmw``), the one
primitive this needs; it works under every numba threading layer and has the same form on
a GPU.
"""
from __future__ import annotations

import numba as nb
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

CLAIMED = 0
OWN = 1
STOLEN = 2
COUNT = 3                   # a per-worker result (touching pairs) kept beside its counters
ROW = 16                    # int64 per row: 128 bytes


@intrinsic
def fetch_add(typingctx, ary, row, col):
    """Atomically add 1 to ``ary[row, col]`` (a 2D int64 array) and return the old value."""
    if not (isinstance(ary, types.Array) and ary.ndim == 2 and ary.dtype == types.int64):
        return None
    sig = types.int64(ary, row, col)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        a = context.make_array(aryty)(context, builder, args[0])
        idx = [context.cast(builder, args[k], signature.args[k], types.intp) for k in (1, 2)]
        ptr = cgutils.get_item_pointer(context, builder, aryty, a, idx)
        one = context.get_constant(types.int64, 1)
        return builder.atomic_rmw("add", ptr, one, "monotonic")

    return sig, codegen


def counters(nw):
    """The counter array for ``nw`` workers (zeroed by :func:`reset` before each loop)."""
    return np.zeros((nw, ROW), np.int64)


@nb.njit(cache=True, inline="always")
def reset(ctr):
    for u in range(ctr.shape[0]):
        for c in range(COUNT + 1):
            ctr[u, c] = 0


@nb.njit(cache=True, inline="always")
def claim(t, nblk, ctr):
    """The next block for worker ``t``, or -1 when every block has been taken."""
    nw = ctr.shape[0]
    for d in range(nw):
        u = t + d
        if u >= nw:
            u -= nw
        lo = u * nblk // nw
        hi = (u + 1) * nblk // nw
        if fetch_add(ctr, u, CLAIMED) < hi - lo:
            if d == 0:
                j = lo + ctr[t, OWN]
                ctr[t, OWN] += 1
                return j
            return hi - 1 - fetch_add(ctr, u, STOLEN)
    return -1
