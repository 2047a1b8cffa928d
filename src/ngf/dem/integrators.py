"""The time-stepping kernels: velocity Verlet and Gear's 3rd-order predictor–corrector.

:func:`advance` runs up to ``nsteps`` whole steps inside one compiled call.
Order of work in one step:

``verlet``  1. v += a Δt/2, ω += α Δt/2 (flowing grains)   2. x += v Δt
            3. walls move (their velocity from the last wall loads)
            4. Verlet-list check → return REBUILD if some grain moved > skin/2
            5. forces (neighbour list, history update)      6. wall loads
            7. v += a Δt/2, ω += α Δt/2                      8. accumulate wall loads

``gear3``   1. predict x, v, a, b (b = da/dt) and ω, α, β
            2.–4. as above                                  5.–6. forces at the prediction
            7. correct with Δa = a(x_p, v_p) − a_p and the Gear coefficients for a
               second-order equation with four values (1/6, 5/6, 1, 1/3; Allen & Tildesley)
            8. accumulate.

When a call returns ``REBUILD`` it has stopped after step 4 of a step; the caller
rebuilds the list and calls again with ``start_at_forces=True``, which resumes
that step at 5.  The result is the same as if the list had been rebuilt inside
the step.  Counts returned are whole steps completed.

The loop is written once.  Its phases — :func:`_open` (1–2), :func:`_forces` (5),
:func:`_close` (the reactions left in slots by earlier blocks, 7, and inside a call already
1–2 of the next step) — are each compiled twice from one source (:func:`_twice`): serially,
where ``numba.prange`` is a plain loop, and with threads (``parallel=True``); ``advance(threaded,
…)`` calls one set or the other.  Every grain goes through the same operations either way, so
the numbers are the same, bit for bit, whatever the number of threads (the blocks of
:mod:`ngf.dem.blocks` make the force sums independent of the threads).  Step 6 (wall loads)
reads only the wall grains' forces, so it runs after the flowing grains' kick of step 7.

Accumulator array ``acc``: acc[0] += 1 per step, acc[1 + k] += W[W_F1X + k]
(wall loads), acc[ACC_NC] += number of touching pairs.
"""
from __future__ import annotations

import numba as nb

from ngf._compile import specialise
from ngf.dem.blocks import gather_cross, worker_blocks_nostore, worker_blocks_store
from ngf.dem.contact import P_DT, P_GEOM, P_GX, P_GY, P_SKIN
from ngf.dem.walls import W_F1X, move_walls, wall_loads
from ngf.dem.workshare import COUNT, reset

VERLET = 0
GEAR3 = 1
INTEGRATORS = {"verlet": VERLET, "gear3": GEAR3}

DONE = 0
REBUILD = 1

N_ACC_LOADS = 7            # W_F1X .. W_P2
ACC_NC = 1 + N_ACC_LOADS
N_ACC = ACC_NC + 1

G0 = 1.0 / 6.0
G1 = 5.0 / 6.0
G2 = 1.0
G3 = 1.0 / 3.0


@nb.njit(cache=True, inline="always")
def _gear_predict(i, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by, bw):
    axi = ax[i]
    ayi = ay[i]
    awi = aw[i]
    bxi = bx[i]
    byi = by[i]
    bwi = bw[i]
    x[i] += dt * vx[i] + dt2 * axi + dt3 * bxi
    y[i] += dt * vy[i] + dt2 * ayi + dt3 * byi
    vx[i] += dt * axi + dt2 * bxi
    vy[i] += dt * ayi + dt2 * byi
    w[i] += dt * awi + dt2 * bwi
    ax[i] = axi + dt * bxi
    ay[i] = ayi + dt * byi
    aw[i] = awi + dt * bwi


@nb.njit(cache=True, inline="always")
def _gear_correct(i, c0, c1, c3, gx, gy, x, y, vx, vy, w, ax, ay, aw, bx, by, bw, fx, fy, tq,
                  inv_m, inv_i):
    # Δ in units of a: x += G0 Δa dt²/2, v += G1 Δa dt/2, a += G2 Δa, b += G3 Δa 3/dt
    dax = fx[i] * inv_m[i] + gx - ax[i]
    day = fy[i] * inv_m[i] + gy - ay[i]
    daw = tq[i] * inv_i[i] - aw[i]
    x[i] += c0 * dax
    y[i] += c0 * day
    vx[i] += c1 * dax
    vy[i] += c1 * day
    w[i] += c1 * daw
    ax[i] += G2 * dax
    ay[i] += G2 * day
    aw[i] += G2 * daw
    bx[i] += c3 * dax
    by[i] += c3 * day
    bw[i] += c3 * daw


@nb.njit(cache=True, inline="always")
def _verlet_kick(i, hdt, gx, gy, vx, vy, w, ax, ay, aw, fx, fy, tq, inv_m, inv_i):
    ax[i] = fx[i] * inv_m[i] + gx
    ay[i] = fy[i] * inv_m[i] + gy
    aw[i] = tq[i] * inv_i[i]
    vx[i] += hdt * ax[i]
    vy[i] += hdt * ay[i]
    w[i] += hdt * aw[i]


@nb.njit(cache=True, inline="always")
def _verlet_drift(i, hdt, dt, x, y, vx, vy, w, ax, ay, aw):
    """The half kick that opens a verlet step and the drift."""
    vx[i] += hdt * ax[i]
    vy[i] += hdt * ay[i]
    w[i] += hdt * aw[i]
    x[i] += dt * vx[i]
    y[i] += dt * vy[i]


@nb.njit(cache=True, inline="always")
def _constants(p):
    """(dt, hdt, dt2, dt3, c0, c1, c3, lim2, gx, gy) of a step: verlet's half step, Gear's
    predictor and corrector coefficients (c0, c1, c3 in units of Δa), the skin/2 test."""
    dt = p[P_DT]
    hdt = 0.5 * dt
    dt2 = 0.5 * dt * dt
    return (dt, hdt, dt2, dt * dt * dt / 6.0, G0 * dt2, G1 * hdt, G3 * 3.0 / dt,
            (0.5 * p[P_SKIN]) ** 2, p[P_GX], p[P_GY])


def _twice(f):
    """Compile the phase ``f`` twice: serially (``<name>_serial``, where ``prange`` is a plain
    loop) and with threads (``<name>_threaded``, ``parallel=True``), each its own kernel
    (:func:`ngf._compile.specialise`)."""
    return [specialise(f, f"{f.__name__}_{tag}", parallel=parallel)
            for parallel, tag in ((False, "serial"), (True, "threaded"))]


def _open(integ, kc, g, pr):
    """Steps 1–2 of every flowing grain (verlet: half kick and drift; gear3: prediction);
    returns how many are now farther than skin/2 from where the list was built.  ``kc``: the
    step's constants (:func:`_constants`); ``g``, ``pr``: the grains and the list
    (:mod:`ngf.dem.parts`)."""
    dt, hdt, dt2, dt3, c0, c1, c3, lim2, gx, gy = kc
    x, y, vx, vy, w, ax, ay, aw, bx, by, bw = g.x, g.y, g.vx, g.vy, g.w, g.ax, g.ay, g.aw, g.bx, g.by, g.bw
    xref, yref = pr.xref, pr.yref
    nf = g.ranges[0]
    over = 0
    for i in nb.prange(nf):
        if integ == VERLET:
            _verlet_drift(i, hdt, dt, x, y, vx, vy, w, ax, ay, aw)
        else:
            _gear_predict(i, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by, bw)
        ddx = x[i] - xref[i]
        ddy = y[i] - yref[i]
        if ddx * ddx + ddy * ddy > lim2:
            over += 1
    return over


def _forces(more, g, pr, bk, geom, p):
    """Step 5: every block of rows of the plan ``bk``, shared among the ``bk.ctr.shape[0]``
    workers (:func:`ngf.dem.blocks.worker_blocks`); the per-pair F_n, F_t are written only when
    the call ends after this step (``not more``).  Returns the number of touching pairs.

    The phases read the parts' fields outside their ``prange`` loops or in called functions
    only (numba loses writes through a NamedTuple's field inside a ``prange`` body:
    :mod:`ngf.dem.blocks`)."""
    ctr = bk.ctr
    nblk = bk.bs.shape[0] - 1
    nw = ctr.shape[0]
    reset(ctr)
    if more:
        for t in nb.prange(nw):
            ctr[t, COUNT] = worker_blocks_nostore(t, nblk, g, pr, bk, geom, p)
    else:
        for t in nb.prange(nw):
            ctr[t, COUNT] = worker_blocks_store(t, nblk, g, pr, bk, geom, p)
    nc = 0
    for t in range(nw):
        nc += ctr[t, COUNT]
    return nc


def _close(integ, more, kc, g, pr, bk):
    """Steps 7 and the next 1–2: add to every grain the reactions that rows of earlier blocks
    left in its slots (none with one block); then, for every flowing grain, the closing half
    kick (verlet) or the correction (gear3) and — if the call goes on (``more``) — already the
    next step's opening, as :func:`_open`.  Returns how many flowing grains that moved past
    skin/2.

    Measured serially (600 grains, 15 Dec): the reactions fused into the kick loop made it
    3–4× slower (the loop no longer vectorises), and the helpers called through one more inlined
    helper 12–30× slower (numba then calls them instead of inlining them): hence two loops, and
    the helpers called here directly."""
    dt, hdt, dt2, dt3, c0, c1, c3, lim2, gx, gy = kc
    x, y, vx, vy, w, ax, ay, aw, bx, by, bw = g.x, g.y, g.vx, g.vy, g.w, g.ax, g.ay, g.aw, g.bx, g.by, g.bw
    fx, fy, tq, inv_m, inv_i = g.fx, g.fy, g.tq, g.inv_m, g.inv_i
    xref, yref = pr.xref, pr.yref
    cstart, col = bk.cstart, bk.col
    nf = g.ranges[0]
    over = 0
    if cstart[x.shape[0]] > 0:
        for i in nb.prange(x.shape[0]):
            gather_cross(i, cstart, col, fx, fy, tq)
    for i in nb.prange(nf):
        if integ == VERLET:
            _verlet_kick(i, hdt, gx, gy, vx, vy, w, ax, ay, aw, fx, fy, tq, inv_m, inv_i)
            if more:
                _verlet_drift(i, hdt, dt, x, y, vx, vy, w, ax, ay, aw)
        else:
            _gear_correct(i, c0, c1, c3, gx, gy, x, y, vx, vy, w, ax, ay, aw, bx, by, bw, fx,
                          fy, tq, inv_m, inv_i)
            if more:
                _gear_predict(i, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by, bw)
        if more:
            ddx = x[i] - xref[i]
            ddy = y[i] - yref[i]
            if ddx * ddx + ddy * ddy > lim2:
                over += 1
    return over


_open_serial, _open_threaded = _twice(_open)
_forces_serial, _forces_threaded = _twice(_forces)
_close_serial, _close_threaded = _twice(_close)


@nb.njit(cache=True)
def advance(threaded, integ, nsteps, start_at_forces, g, pr, bk, p, W, wp, acc):
    """Advance the state by up to ``nsteps`` steps.  Returns (steps_done, status).

    ``g, pr, bk``: the grains, the Verlet list and the block plan (:mod:`ngf.dem.parts`);
    ``p``: the parameters (:mod:`ngf.dem.contact`); ``W, wp``: the wall state and its
    parameters (:mod:`ngf.dem.walls`); ``acc``: the accumulators of the module docstring.

    The order of work of the module docstring, one phase a compiled function: (1–2)
    :func:`_open` the flowing grains — unless the last step of this call already did it in its
    closing pass; (3) move the walls; (4) the list check: return REBUILD if a grain moved past
    skin/2; (5) :func:`_forces`; (6–7) :func:`_close` every grain: the reactions from earlier
    blocks, the closing kick or correction and, but in the call's last step, the next step's
    opening with its list check; the wall loads (of the wall grains' forces, which (6–7)
    completes; the flowing grains' kick does not touch them); (8) the accumulators.

    ``threaded``: the phases with threads (``numba.prange`` over the workers and the grains)
    or serially — the same phases, compiled twice (:func:`_twice`), so the numbers are the
    same, bit for bit, whatever the number of threads and whoever computes a block.  The
    blocks and the kernel choice are :class:`ngf.dem.blocks.BlockPlan`'s; ``bk.ctr``: the
    work-sharing counters, one row per worker (:func:`ngf.dem.workshare.counters`; a single
    worker takes every block in order).  With ``bk.compact`` the per-pair F_n, F_t are written
    in the last step of the call only (the state a caller sees); nothing in the step reads
    them.
    """
    kc = _constants(p)
    dt = kc[0]
    lim2 = kc[7]
    geom = int(p[P_GEOM])
    x, y, vx, vy, w, fx, fy, ranges = g.x, g.y, g.vx, g.vy, g.w, g.fx, g.fy, g.ranges
    xref, yref = pr.xref, pr.yref
    n = x.shape[0]
    nf = ranges[0]
    done = 0
    resume = start_at_forces
    opened = False      # steps 1-2 of this step were done by the last step's closing pass
    over = 0
    for _ in range(nsteps):
        if not resume:
            if not opened:
                if threaded:
                    over = _open_threaded(integ, kc, g, pr)
                else:
                    over = _open_serial(integ, kc, g, pr)
            move_walls(geom, x, y, vx, vy, w, ranges, W, wp, dt)
            if over == 0:
                for i in range(nf, n):
                    ddx = x[i] - xref[i]
                    ddy = y[i] - yref[i]
                    if ddx * ddx + ddy * ddy > lim2:
                        over += 1
            if over > 0:
                return done, REBUILD
        resume = False
        more = done + 1 < nsteps
        if threaded:
            nc = _forces_threaded(more, g, pr, bk, geom, p)
            over = _close_threaded(integ, more, kc, g, pr, bk)
        else:
            nc = _forces_serial(more, g, pr, bk, geom, p)
            over = _close_serial(integ, more, kc, g, pr, bk)
        opened = more
        wall_loads(geom, x, y, fx, fy, ranges, W)
        acc[0] += 1.0
        for k in range(N_ACC_LOADS):
            acc[1 + k] += W[W_F1X + k]
        acc[ACC_NC] += nc
        done += 1
    return done, DONE
