"""The contact law of SPEC §2 as numba kernels.

Three layers, as in jax-md: the pointwise law :func:`contact_law` for one pair,
the neighbour-list loop :func:`pair_forces` used by the time loop, and the
O(N²) all-pairs loop :func:`all_pairs_forces` kept as the test oracle.

Conventions (2D).  For a pair (a, b) the unit normal ``n`` points from b to a,
the tangent is ``t = (-n_y, n_x)``, the overlap is ``δ = r_a + r_b - |x_a - x_b|``.
The contact point sits at distance ``l_a = r_a - δ/2`` from the centre of a and
``l_b = r_b - δ/2`` from b, so ``l_a + l_b = |x_a - x_b|``: equal and opposite
forces through it conserve angular momentum exactly.

* Normal: ``F_n = k_n δ + g_n δ̇`` with ``δ̇ = -(v_a - v_b)·n``, applied while
  δ ≥ 0 and (by default) clamped at ``F_n ≥ 0``.  ``g_n = g0 + g1 sqrt(m_eff)``
  (see :meth:`ngf.material.Material.damping_law`).
* Tangential: ``ξ += v_t Δt`` with ``v_t`` the relative tangential velocity of
  the contact points (rotation included), ``F_t = -k_t ξ``, capped by Coulomb
  on the *elastic* normal part, ``|k_t ξ| ≤ μ k_n δ``; at the cap ξ is truncated
  to it (slip).  ξ is kept per contact and dropped when the contact opens.
* Force on a: ``F_n n + F_t t``, torque on a: ``-l_a F_t``; on b: the opposite
  force and torque ``-l_b F_t``.

Parameters are packed in a float64 array indexed by the ``P_*`` constants.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ngf.dem.workshare import COUNT, claim, reset
from ngf.periodic import (GEOM_ANNULAR, GEOM_PLANAR, P_COS, P_GEOM, P_L, P_SIN,  # noqa: F401
                          force_back, image_of)

# indices into the parameter array
P_KN = 0      # normal stiffness
P_KT = 1      # tangential stiffness
P_MU = 2      # Coulomb coefficient
P_G0 = 3      # damping: constant part
P_G1 = 4      # damping: coefficient of sqrt(m_eff)
P_CLAMP = 5   # 1.0: clamp F_n >= 0
P_DT = 6      # time step
# P_L = 7, P_COS = 8, P_SIN = 9: the periodic cell (ngf.periodic)
P_SKIN = 10   # Verlet skin
# P_GEOM = 11: geometry code (ngf.periodic)
P_GX = 12     # body acceleration (gravity) on flowing grains, x
P_GY = 13     # body acceleration, y
P_CLAMP_FLOOR = 14   # lower bound of F_n: 0 with the clamp, -inf without
P_KT_SAFE = 15       # k_t, or inf where k_t = 0 (so that a slip sets ξ = 0)
N_PARAMS = 16



def pack_params(material, dt, skin, geom, L=0.0, theta=0.0, gravity=(0.0, 0.0)):
    """Build the kernel parameter array from a Material and run settings."""
    p = np.zeros(N_PARAMS)
    g0, g1 = material.damping_law()
    p[P_KN] = material.kn
    p[P_KT] = material.kt
    p[P_MU] = material.mu_surf
    p[P_G0] = g0
    p[P_G1] = g1
    p[P_CLAMP] = 1.0 if material.clamp else 0.0
    p[P_DT] = dt
    p[P_L] = L
    p[P_COS] = math.cos(theta)
    p[P_SIN] = math.sin(theta)
    p[P_SKIN] = skin
    p[P_GEOM] = geom
    p[P_GX] = gravity[0]
    p[P_GY] = gravity[1]
    p[P_CLAMP_FLOOR] = 0.0 if material.clamp else -math.inf
    p[P_KT_SAFE] = material.kt if material.kt > 0 else math.inf
    return p


@nb.njit(cache=True, inline="always")
def contact_law(dx, dy, dvx, dvy, wa, wb, ra, rb, inv_ma, inv_mb, xi, p):
    """One pair.  Returns (overlapping, F_n, F_t, ξ_new, n_x, n_y, l_a, l_b).

    ``dx, dy`` = x_a - x_b; ``dvx, dvy`` = v_a - v_b; ``wa, wb`` spins;
    ``xi`` the stored tangential displacement.  ``inv_m`` = 0 for wall grains.
    """
    r2 = dx * dx + dy * dy
    rs = ra + rb
    if r2 >= rs * rs:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dist = math.sqrt(r2)
    inv = 1.0 / dist
    nx = dx * inv
    ny = dy * inv
    delta = rs - dist
    la = ra - 0.5 * delta
    lb = rb - 0.5 * delta
    vn = dvx * nx + dvy * ny                     # > 0 separating
    vt = -dvx * ny + dvy * nx - (wa * la + wb * lb)
    m_eff = 1.0 / (inv_ma + inv_mb)
    gn = p[P_G0] + p[P_G1] * math.sqrt(m_eff)
    fel = p[P_KN] * delta
    fn = fel - gn * vn
    if p[P_CLAMP] != 0.0 and fn < 0.0:
        fn = 0.0
    kt = p[P_KT]
    xi_new = xi + vt * p[P_DT]
    ft = -kt * xi_new
    ftmax = p[P_MU] * fel
    if abs(ft) > ftmax:
        ft = ftmax if ft > 0.0 else -ftmax
        xi_new = -ft / kt if kt > 0.0 else 0.0
    return True, fn, ft, xi_new, nx, ny, la, lb


@nb.njit(cache=True)
def pair_forces(x, y, vx, vy, w, rad, inv_m, start, nbr, img, hist, fn_out, ft_out,
                fx, fy, tq, p):
    """Forces and torques from the neighbour list (CSR half list).

    Pair k of row a is (a, nbr[k]) with image code img[k] applied to nbr[k].
    Updates ``hist`` (tangential displacement), stores F_n, F_t per pair in
    ``fn_out``/``ft_out``, and overwrites ``fx, fy, tq`` for every grain.
    Returns the number of touching pairs.
    """
    n = x.shape[0]
    geom = int(p[P_GEOM])
    for i in range(n):
        fx[i] = 0.0
        fy[i] = 0.0
        tq[i] = 0.0
    ncontact = 0
    for a in range(n):
        xa = x[a]
        ya = y[a]
        vxa = vx[a]
        vya = vy[a]
        wa = w[a]
        ra = rad[a]
        ima = inv_m[a]
        fxa = 0.0
        fya = 0.0
        tqa = 0.0
        for k in range(start[a], start[a + 1]):
            b = nbr[k]
            s = img[k]
            xb, yb, vxb, vyb = image_of(geom, s, x[b], y[b], vx[b], vy[b], p)
            ok, fn, ft, xi, nx, ny, la, lb = contact_law(
                xa - xb, ya - yb, vxa - vxb, vya - vyb, wa, w[b], ra, rad[b], ima, inv_m[b],
                hist[k], p)
            if not ok:
                hist[k] = 0.0
                fn_out[k] = 0.0
                ft_out[k] = 0.0
                continue
            ncontact += 1
            hist[k] = xi
            fn_out[k] = fn
            ft_out[k] = ft
            gx = fn * nx - ft * ny
            gy = fn * ny + ft * nx
            fxa += gx
            fya += gy
            tqa -= la * ft
            gbx, gby = force_back(geom, s, gx, gy, p)
            fx[b] -= gbx
            fy[b] -= gby
            tq[b] -= lb * ft
        fx[a] += fxa
        fy[a] += fya
        tq[a] += tqa
    return ncontact


@nb.njit(cache=True)
def all_pairs_forces(x, y, vx, vy, w, rad, inv_m, body, hist, fx, fy, tq, p):
    """O(N²) oracle: every pair (a < b), every image s ∈ {-1, 0, 1}.

    ``hist`` is a dense (n, n, 3) array of tangential displacements indexed by
    (a, b, s+1).  Pairs of two wall grains (body > 0 for both) are skipped, as in
    the neighbour list.
    """
    n = x.shape[0]
    geom = int(p[P_GEOM])
    for i in range(n):
        fx[i] = 0.0
        fy[i] = 0.0
        tq[i] = 0.0
    for a in range(n):
        for b in range(a + 1, n):
            if body[a] > 0 and body[b] > 0:
                continue
            for s in (-1, 0, 1):
                xb, yb, vxb, vyb = image_of(geom, s, x[b], y[b], vx[b], vy[b], p)
                ok, fn, ft, xi, nx, ny, la, lb = contact_law(
                    x[a] - xb, y[a] - yb, vx[a] - vxb, vy[a] - vyb, w[a], w[b], rad[a],
                    rad[b], inv_m[a], inv_m[b], hist[a, b, s + 1], p)
                if not ok:
                    hist[a, b, s + 1] = 0.0
                    continue
                hist[a, b, s + 1] = xi
                gx = fn * nx - ft * ny
                gy = fn * ny + ft * nx
                fx[a] += gx
                fy[a] += gy
                tq[a] -= la * ft
                gbx, gby = force_back(geom, s, gx, gy, p)
                fx[b] -= gbx
                fy[b] -= gby
                tq[b] -= lb * ft


# ---- the time loop's force kernels -------------------------------------------------------
#
# The same law as :func:`contact_law`, arranged for speed: r_a + r_b and g_n come from the
# per-pair constants of the list (``rsum``, ``gnp``, filled at each rebuild), the velocities
# and spin of b are loaded only for touching pairs, and the periodic image is applied only
# where the image code is not 0.  :func:`list_forces` is the serial kernel.  The time loop
# uses :func:`block_forces`: the grains (renumbered along a Hilbert curve) are cut into
# fixed blocks of consecutive numbers; each block's rows add reactions on its own grains at
# once and leave those on later blocks' grains in per-pair slots, gathered afterwards in
# increasing pair order.  The blocks depend on the number of grains only, so
# :func:`block_forces_threaded` (blocks on threads) gives the same numbers, bit for bit,
# whatever the number of threads; with one block both are :func:`list_forces`.


@nb.njit(cache=True, inline="always")
def list_pair(k, xa, ya, vxa, vya, wa, ra, x, y, vx, vy, w, rad, nbr, img, rsum, gnp, hist,
              fn_out, ft_out, geom, p, store):
    """Pair k of the list for the row grain a.  Updates hist (and, if ``store``, fn_out, ft_out) at k.

    Returns (touching, gx, gy, ta, gbx, gby, tb): the force (gx, gy) and torque ta on a;
    b receives the force −(gbx, gby) (rotated back to b's frame) and the torque tb.
    """
    b = nbr[k]
    s = img[k]
    xb = x[b]
    yb = y[b]
    if s != 0:
        if geom == GEOM_PLANAR:
            xb = xb + s * p[P_L]
        else:
            c = p[P_COS]
            sn = p[P_SIN] if s > 0 else -p[P_SIN]
            xb, yb = c * xb - sn * yb, sn * xb + c * yb
    dx = xa - xb
    dy = ya - yb
    r2 = dx * dx + dy * dy
    rs = rsum[k]
    if r2 >= rs * rs:
        hist[k] = 0.0
        if store:
            fn_out[k] = 0.0
            ft_out[k] = 0.0
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    vxb = vx[b]
    vyb = vy[b]
    if s != 0 and geom != GEOM_PLANAR:
        c = p[P_COS]
        sn = p[P_SIN] if s > 0 else -p[P_SIN]
        vxb, vyb = c * vxb - sn * vyb, sn * vxb + c * vyb
    dvx = vxa - vxb
    dvy = vya - vyb
    dist = math.sqrt(r2)
    inv = 1.0 / dist
    nx = dx * inv
    ny = dy * inv
    delta = rs - dist
    la = ra - 0.5 * delta
    lb = rad[b] - 0.5 * delta
    vn = dvx * nx + dvy * ny
    vt = -dvx * ny + dvy * nx - (wa * la + w[b] * lb)
    fel = p[P_KN] * delta
    fn = fel - gnp[k] * vn
    # branch-free clamp and Coulomb cap (the same numbers as contact_law's branches)
    fn = max(fn, p[P_CLAMP_FLOOR])
    kt = p[P_KT]
    xi = hist[k] + vt * p[P_DT]
    ft = -kt * xi
    ftmax = p[P_MU] * fel
    ftc = min(max(ft, -ftmax), ftmax)
    xs = -ftc / p[P_KT_SAFE]
    slip = ftc != ft
    xi = xs if slip else xi
    ft = ftc
    hist[k] = xi
    if store:
        fn_out[k] = fn
        ft_out[k] = ft
    gx = fn * nx - ft * ny
    gy = fn * ny + ft * nx
    gbx, gby = force_back(geom, s, gx, gy, p)
    return True, gx, gy, -(la * ft), gbx, gby, -(lb * ft)


@nb.njit(cache=True, inline="always")
def list_rows(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out, fx, fy, tq,
              p, store):
    """The row loop of :func:`list_forces`; ``store``: write each pair's F_n, F_t (a constant
    of the caller, so the branch folds away)."""
    n = x.shape[0]
    geom = int(p[P_GEOM])
    for i in range(n):
        fx[i] = 0.0
        fy[i] = 0.0
        tq[i] = 0.0
    ncontact = 0
    for a in range(n):
        xa = x[a]
        ya = y[a]
        vxa = vx[a]
        vya = vy[a]
        wa = w[a]
        ra = rad[a]
        fxa = 0.0
        fya = 0.0
        tqa = 0.0
        for k in range(start[a], start[a + 1]):
            ok, gx, gy, ta, gbx, gby, tb = list_pair(
                k, xa, ya, vxa, vya, wa, ra, x, y, vx, vy, w, rad, nbr, img, rsum, gnp, hist,
                fn_out, ft_out, geom, p, store)
            if ok:
                ncontact += 1
                b = nbr[k]
                fxa += gx
                fya += gy
                tqa += ta
                fx[b] -= gbx
                fy[b] -= gby
                tq[b] += tb
        fx[a] += fxa
        fy[a] += fya
        tq[a] += tqa
    return ncontact


@nb.njit(cache=True)
def list_forces(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out,
                fx, fy, tq, p):
    """Forces and torques from the list (serial).  Returns the number of touching pairs."""
    return list_rows(x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out, fx,
                     fy, tq, p, True)


@nb.njit(cache=True, inline="always")
def block_rows(j, bs, x, y, vx, vy, w, rad, start, nbr, img, rsum, gnp, hist, fn_out, ft_out,
               fx, fy, tq, geom, p, colpos, col):
    """The rows of block j (grains bs[j] … bs[j+1]−1), as :func:`list_forces` does them.

    Reactions on grains of the same block are added at once; those on grains of later blocks
    go to their slot ``colpos[k]`` of ``col`` (zeros for open pairs), for :func:`gather_cross`.
    Only this block's grains are written, so blocks can run in parallel.
    """
    lo = bs[j]
    hi = bs[j + 1]
    for i in range(lo, hi):
        fx[i] = 0.0
        fy[i] = 0.0
        tq[i] = 0.0
    nc = 0
    for a in range(lo, hi):
        xa = x[a]
        ya = y[a]
        vxa = vx[a]
        vya = vy[a]
        wa = w[a]
        ra = rad[a]
        fxa = 0.0
        fya = 0.0
        tqa = 0.0
        for k in range(start[a], start[a + 1]):
            ok, gx, gy, ta, gbx, gby, tb = list_pair(
                k, xa, ya, vxa, vya, wa, ra, x, y, vx, vy, w, rad, nbr, img, rsum, gnp, hist,
                fn_out, ft_out, geom, p, True)
            b = nbr[k]
            if ok:
                nc += 1
                fxa += gx
                fya += gy
                tqa += ta
                if b < hi:
                    fx[b] -= gbx
                    fy[b] -= gby
                    tq[b] += tb
            if b >= hi:
                q = colpos[k]
                col[q, 0] = gbx
                col[q, 1] = gby
                col[q, 2] = tb
        fx[a] += fxa
        fy[a] += fya
        tq[a] += tqa
    return nc


@nb.njit(cache=True, inline="always")
def block_pairs(j, bs, x, y, vx, vy, w, rad, start, row, nbr, img, rsum, gnp, hist, fn_out, ft_out,
                fx, fy, tq, geom, p, colpos, col, tl, racc, store):
    """:func:`block_rows` for large cells: the same numbers, without data-dependent branches.

    Pass 1 runs over the block's pairs in one flat loop (``row[k]`` is the row of pair k) and
    writes the touching ones to ``tl`` (branch-free: every pair is written, the count advances
    only for touching ones); open pairs get zero history.  Pass 2 runs the law over the
    touching pairs only, in increasing k, and fills the slots of the touching crossing pairs
    (the others are zero: :func:`gather_cross` clears each slot it reads); the reaction on a is
    summed from 0 in ``racc[a]`` and added to ``fx[a]`` (after the reactions from earlier rows)
    at the end, which is the order of :func:`block_rows`, so every sum is the same, bit for bit.
    In the row kernel the end of each short row and the touching test are branches that the
    predictor learns only for a few thousand pairs; here neither is a branch.
    """
    lo = bs[j]
    hi = bs[j + 1]
    for i in range(lo, hi):
        fx[i] = 0.0
        fy[i] = 0.0
        tq[i] = 0.0
        racc[i, 0] = 0.0
        racc[i, 1] = 0.0
        racc[i, 2] = 0.0
    k0 = start[lo]
    k1 = start[hi]
    m = k0
    for k in range(k0, k1):
        a = row[k]
        b = nbr[k]
        s = img[k]
        xb = x[b]
        yb = y[b]
        # the image code of list_pair, written out: a shared inline helper returning (xb, yb)
        # made the compiled step 13x slower (LLVM no longer if-converts these loops)
        if s != 0:
            if geom == GEOM_PLANAR:
                xb = xb + s * p[P_L]
            else:
                c = p[P_COS]
                sn = p[P_SIN] if s > 0 else -p[P_SIN]
                xb, yb = c * xb - sn * yb, sn * xb + c * yb
        dx = x[a] - xb
        dy = y[a] - yb
        rs = rsum[k]
        t = dx * dx + dy * dy < rs * rs
        tl[m] = k
        m += t
        h = hist[k]
        hist[k] = h if t else 0.0
        if store:
            fn_out[k] = 0.0
            ft_out[k] = 0.0
    for u in range(k0, m):
        k = tl[u]
        a = row[k]
        ok, gx, gy, ta, gbx, gby, tb = list_pair(
            k, x[a], y[a], vx[a], vy[a], w[a], rad[a], x, y, vx, vy, w, rad, nbr, img, rsum, gnp,
            hist, fn_out, ft_out, geom, p, store)
        racc[a, 0] += gx
        racc[a, 1] += gy
        racc[a, 2] += ta
        b = nbr[k]
        if b < hi:
            fx[b] -= gbx
            fy[b] -= gby
            tq[b] += tb
        else:
            q = colpos[k]
            col[q, 0] = gbx
            col[q, 1] = gby
            col[q, 2] = tb
    for i in range(lo, hi):
        fx[i] += racc[i, 0]
        fy[i] += racc[i, 1]
        tq[i] += racc[i, 2]
    return m - k0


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
