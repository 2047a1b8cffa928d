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

:func:`advance_threaded` is the same loop with threads (``numba.prange`` over grains and
over the rows of the list): it gives the same numbers, bit for bit, whatever the number of
threads, and the same as :func:`advance` (see :func:`ngf.dem.blocks.block_forces_threaded`).

Accumulator array ``acc``: acc[0] += 1 per step, acc[1 + k] += W[W_F1X + k]
(wall loads), acc[ACC_NC] += number of touching pairs.
"""
from __future__ import annotations

import numba as nb

from ngf.dem.blocks import block_forces, gather_cross, worker_blocks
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


@nb.njit(cache=True)
def _over_skin(x, y, xref, yref, lim2):
    for i in range(x.shape[0]):
        dx = x[i] - xref[i]
        dy = y[i] - yref[i]
        if dx * dx + dy * dy > lim2:
            return True
    return False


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


@nb.njit(cache=True)
def _over_skin_from(x, y, xref, yref, lim2, lo):
    for i in range(lo, x.shape[0]):
        dx = x[i] - xref[i]
        dy = y[i] - yref[i]
        if dx * dx + dy * dy > lim2:
            return True
    return False


@nb.njit(cache=True)
def _kick_drift(nf, hdt, dt, gx, gy, x, y, vx, vy, w, ax, ay, aw, fx, fy, tq, inv_m, inv_i,
                xref, yref, lim2):
    """The kick of this step and the drift of the next in one pass; returns the number of
    flowing grains past skin/2 (the same operations per grain as the two passes)."""
    over = 0
    for i in range(nf):
        _verlet_kick(i, hdt, gx, gy, vx, vy, w, ax, ay, aw, fx, fy, tq, inv_m, inv_i)
        _verlet_drift(i, hdt, dt, x, y, vx, vy, w, ax, ay, aw)
        ddx = x[i] - xref[i]
        ddy = y[i] - yref[i]
        over += ddx * ddx + ddy * ddy > lim2
    return over


@nb.njit(cache=True)
def _correct_predict(nf, c0, c1, c3, gx, gy, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by,
                     bw, fx, fy, tq, inv_m, inv_i, xref, yref, lim2):
    """The correction of this step and the prediction of the next in one pass (gear3)."""
    over = 0
    for i in range(nf):
        _gear_correct(i, c0, c1, c3, gx, gy, x, y, vx, vy, w, ax, ay, aw, bx, by, bw, fx, fy, tq,
                      inv_m, inv_i)
        _gear_predict(i, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by, bw)
        ddx = x[i] - xref[i]
        ddy = y[i] - yref[i]
        over += ddx * ddx + ddy * ddy > lim2
    return over


@nb.njit(cache=True)
def advance(integ, nsteps, start_at_forces,
            x, y, vx, vy, w, ax, ay, aw, bx, by, bw, fx, fy, tq,
            rad, inv_m, inv_i, ranges,
            start, nbr, img, rsum, gnp, hist, fn, ft, xref, yref,
            p, W, wp, acc, bs, cstart, colpos, col, row, tl, racc, compact):
    """Advance the state by up to ``nsteps`` steps. Returns (steps_done, status).

    ``bs, cstart, colpos, col, row, tl, racc, compact``: the blocks and the kernel choice of
    :func:`ngf.dem.blocks.block_forces`.  With ``compact``, the per-pair F_n, F_t (``fn, ft``)
    are written in the last step of the call only (the state a caller sees); nothing in the
    step reads them.  Except in the last step, the kick (correction) of a step and the drift
    (prediction) of the next, with its displacement check, are one pass over the grains.
    """
    dt, hdt, dt2, dt3, c0, c1, c3, lim2, gx, gy = _constants(p)
    geom = int(p[P_GEOM])
    nf = ranges[0]
    done = 0
    resume = start_at_forces
    drifted = False     # the drift (prediction) of this step was done with the last kick
    over = 0
    for _ in range(nsteps):
        if not resume:
            if not drifted:
                if integ == VERLET:
                    for i in range(nf):
                        _verlet_drift(i, hdt, dt, x, y, vx, vy, w, ax, ay, aw)
                else:
                    for i in range(nf):
                        _gear_predict(i, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by, bw)
            move_walls(geom, x, y, vx, vy, w, ranges, W, wp, dt)
            if drifted:
                if over > 0 or _over_skin_from(x, y, xref, yref, lim2, nf):
                    return done, REBUILD
            elif _over_skin(x, y, xref, yref, lim2):
                return done, REBUILD
        resume = False
        more = done + 1 < nsteps
        nc = block_forces(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn, ft,
                          fx, fy, tq, p, bs, cstart, colpos, col, row, tl, racc, compact,
                          not more)
        wall_loads(geom, x, y, fx, fy, ranges, W)
        drifted = more
        if integ == VERLET:
            if more:
                over = _kick_drift(nf, hdt, dt, gx, gy, x, y, vx, vy, w, ax, ay, aw, fx, fy, tq,
                                   inv_m, inv_i, xref, yref, lim2)
            else:
                for i in range(nf):
                    _verlet_kick(i, hdt, gx, gy, vx, vy, w, ax, ay, aw, fx, fy, tq, inv_m, inv_i)
        else:
            if more:
                over = _correct_predict(nf, c0, c1, c3, gx, gy, dt, dt2, dt3, x, y, vx, vy, w, ax,
                                        ay, aw, bx, by, bw, fx, fy, tq, inv_m, inv_i, xref, yref,
                                        lim2)
            else:
                for i in range(nf):
                    _gear_correct(i, c0, c1, c3, gx, gy, x, y, vx, vy, w, ax, ay, aw, bx, by, bw,
                                  fx, fy, tq, inv_m, inv_i)
        acc[0] += 1.0
        for k in range(N_ACC_LOADS):
            acc[1 + k] += W[W_F1X + k]
        acc[ACC_NC] += nc
        done += 1
    return done, DONE


@nb.njit(cache=True, parallel=True)
def advance_threaded(integ, nsteps, start_at_forces,
                     x, y, vx, vy, w, ax, ay, aw, bx, by, bw, fx, fy, tq,
                     rad, inv_m, inv_i, ranges,
                     start, nbr, img, rsum, gnp, hist, fn, ft, xref, yref,
                     p, W, wp, acc, bs, cstart, colpos, col, row, tl, racc, compact, ctr):
    """:func:`advance` with threads (the same arguments and numbers, and ``ctr``).

    Two parallel regions per step: (1) the blocks of rows, shared among ``ctr.shape[0]``
    workers by :mod:`ngf.dem.workshare` (each its own run of blocks, then stealing from the
    others' runs); (2) per grain: the reactions from earlier blocks, the kick or correction,
    and already the drift or prediction of the next step with its displacement check.
    Every grain goes through the same operations as in :func:`advance`, so the numbers are
    the same, bit for bit, whatever the number of threads and whoever computes a block.
    """
    dt, hdt, dt2, dt3, c0, c1, c3, lim2, gx, gy = _constants(p)
    geom = int(p[P_GEOM])
    n = x.shape[0]
    nf = ranges[0]
    nblk = bs.shape[0] - 1
    nw = ctr.shape[0]
    done = 0
    resume = start_at_forces
    drifted = False
    over = 0
    for _ in range(nsteps):
        if not resume:
            if not drifted:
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
        # (1) blocks of rows, shared by the workers (ngf.dem.workshare)
        more = done + 1 < nsteps
        reset(ctr)
        if more:
            for t in nb.prange(nw):
                ctr[t, COUNT] = worker_blocks(t, nblk, ctr, compact, False, bs, x, y, vx, vy, w,
                                              rad, start, row, nbr, img, rsum, gnp, hist, fn, ft,
                                              fx, fy, tq, geom, p, colpos, col, tl, racc)
        else:
            for t in nb.prange(nw):
                ctr[t, COUNT] = worker_blocks(t, nblk, ctr, compact, True, bs, x, y, vx, vy, w,
                                              rad, start, row, nbr, img, rsum, gnp, hist, fn, ft,
                                              fx, fy, tq, geom, p, colpos, col, tl, racc)
        nc = 0
        for t in range(nw):
            nc += ctr[t, COUNT]
        # (2) per grain: reactions from earlier blocks, integration, next drift
        over = 0
        for i in nb.prange(n):
            gather_cross(i, cstart, col, fx, fy, tq)
            if i < nf:
                if integ == VERLET:
                    _verlet_kick(i, hdt, gx, gy, vx, vy, w, ax, ay, aw, fx, fy, tq, inv_m, inv_i)
                    if more:
                        _verlet_drift(i, hdt, dt, x, y, vx, vy, w, ax, ay, aw)
                else:
                    _gear_correct(i, c0, c1, c3, gx, gy, x, y, vx, vy, w, ax, ay, aw, bx, by, bw,
                                  fx, fy, tq, inv_m, inv_i)
                    if more:
                        _gear_predict(i, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by, bw)
                if more:
                    ddx = x[i] - xref[i]
                    ddy = y[i] - yref[i]
                    if ddx * ddx + ddy * ddy > lim2:
                        over += 1
        drifted = more
        wall_loads(geom, x, y, fx, fy, ranges, W)
        acc[0] += 1.0
        for k in range(N_ACC_LOADS):
            acc[1 + k] += W[W_F1X + k]
        acc[ACC_NC] += nc
        done += 1
    return done, DONE
