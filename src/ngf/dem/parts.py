"""The engine's state as its kernels see it: three named parts, one argument each.

The compiled kernels (:mod:`ngf.dem.integrators`, :mod:`ngf.dem.blocks`, :mod:`ngf.dem.pairs`)
take the state as three NamedTuples of arrays, which numba passes as one argument each (the
fields are the arrays themselves, not copies) and whose fields the kernels read by name:

* :class:`Grains` — one entry per grain: positions, velocities, spins, the accelerations and
  Gear's derivatives, forces and torques, radii, inverse masses and moments, and the ranges of
  flowing and wall grains (:class:`ngf.dem.state.State`, :meth:`~ngf.dem.state.State.grains`);
* :class:`Pairs` — the Verlet list: rows, neighbours, image codes, the per-pair constants
  r_a + r_b and damping g_n, the tangential springs, the last F_n and F_t, and the positions
  at the build (:class:`ngf.dem.neighbors.NeighborList`, :meth:`~ngf.dem.neighbors.NeighborList.pairs`);
* :class:`Blocks` — the block plan of the force loop: the blocks of grains, the slots of the
  pairs that cross them, the compact kernel's scratch, the work-sharing counters of the
  threads and the kernel choice (:class:`ngf.dem.blocks.BlockPlan`).

A field added to a part is one line here, one where the part is made and the lines that use
it; no signature between the time loop and the block kernels changes.  Two arrays of a part
cannot be swapped by position.  Two places take plain arrays on purpose: the per-pair helper
:func:`ngf.dem.pairs.list_pair` (a field read per pair costs time) and the per-grain helpers of
the integration, which run inside ``prange`` loops, where numba loses writes made through a
NamedTuple's field (:mod:`ngf.dem.blocks`); a new field they use joins their arguments.

Passing three NamedTuples instead of 44 arrays costs a few microseconds of dispatch per call of
the time loop (measured 22 Dec: 6 µs against 2.4 µs for 18 arrays), against milliseconds of
work per call (about 100 steps of 600 grains or more); ``docs/performance.md`` section 12 has
the A/B of the whole engine.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Grains(NamedTuple):
    """Per-grain arrays (flowing grains first, then wall 1, then wall 2)."""
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    w: np.ndarray          # spin
    ax: np.ndarray         # accelerations (verlet: of the last force evaluation)
    ay: np.ndarray
    aw: np.ndarray
    bx: np.ndarray         # gear3: da/dt
    by: np.ndarray
    bw: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    tq: np.ndarray
    rad: np.ndarray        # contact radius
    inv_m: np.ndarray      # 0 for wall grains
    inv_i: np.ndarray
    ranges: np.ndarray     # [n_flow, end of wall 1, n]


class Pairs(NamedTuple):
    """The Verlet list (a CSR half list) and its per-pair arrays."""
    start: np.ndarray      # row a is start[a] … start[a+1]−1
    row: np.ndarray        # the row of each pair
    nbr: np.ndarray        # grain b > a
    img: np.ndarray        # image code of b (int8)
    rsum: np.ndarray       # r_a + r_b
    gn: np.ndarray         # normal damping g_n(m_eff)
    hist: np.ndarray       # tangential spring ξ
    fn: np.ndarray         # F_n, F_t of the last evaluation that stored them
    ft: np.ndarray
    xref: np.ndarray       # per grain: the position at the build
    yref: np.ndarray


class Blocks(NamedTuple):
    """The block plan of the force loop (:mod:`ngf.dem.blocks`)."""
    bs: np.ndarray         # block boundaries (grain numbers, 0 … n)
    cstart: np.ndarray     # grain b's slots cstart[b] … cstart[b+1]−1
    colpos: np.ndarray     # the slot of each crossing pair (−1 inside a block)
    col: np.ndarray        # the slots: (F_x, F_y, torque) left for a later block's grain
    tl: np.ndarray         # compact kernel: the touching pairs of a block
    racc: np.ndarray       # compact kernel: the reaction summed on each row grain
    ctr: np.ndarray        # work-sharing counters, one row per worker (ngf.dem.workshare)
    compact: bool          # the branch-free kernel (ngf.dem.pairs.block_pairs)
