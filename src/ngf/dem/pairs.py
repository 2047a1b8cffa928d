"""The loops over pairs that apply the contact law (:mod:`ngf.dem.contact`).

* :func:`all_pairs_forces`: every pair and every periodic image, O(N²), with a dense history:
  the test oracle (:func:`ngf.dem.contact.contact_law` per pair).
* :func:`list_pair`: one pair of the neighbour list (:mod:`ngf.dem.neighbors`), with its
  per-pair constants r_a + r_b and g_n (filled at each rebuild) — :func:`ngf.dem.contact.frame`,
  :func:`~ngf.dem.contact.law` and :func:`~ngf.dem.contact.forces`, arranged for speed.
* :func:`list_rows` / :func:`list_forces`: the whole list, row by row, serially (the
  initial forces of a run; the reference of the block kernels).
* :func:`block_rows` and :func:`block_pairs`: the rows of one block of grains, the second
  without data-dependent branches (cells of 3,000 grains or more); the same numbers.  The
  grains (renumbered along a Hilbert curve) are cut into fixed blocks of consecutive numbers;
  each block's rows add reactions on its own grains at once and leave those on later blocks'
  grains in per-pair slots, gathered afterwards in increasing pair order
  (:func:`ngf.dem.blocks.gather_cross`).  How blocks are scheduled, serially or on threads:
  :mod:`ngf.dem.blocks`.

The list kernels take the state as its named parts (:mod:`ngf.dem.parts`): the grains ``g``,
the list ``pr`` and the block plan ``bk``; each unpacks the fields it uses into local names
first, so its loops are the loops over plain arrays they were.
"""
from __future__ import annotations

import numba as nb

from ngf.dem.contact import contact_law, forces, frame, law
from ngf.periodic import GEOM_PLANAR, P_COS, P_GEOM, P_L, P_SIN, force_back, image_of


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
                gx, gy, ta, tb = forces(fn, ft, nx, ny, la, lb)
                fx[a] += gx
                fy[a] += gy
                tq[a] += ta
                gbx, gby = force_back(geom, s, gx, gy, p)
                fx[b] -= gbx
                fy[b] -= gby
                tq[b] += tb



@nb.njit(cache=True, inline="always")
def list_pair(k, xa, ya, vxa, vya, wa, ra, x, y, vx, vy, w, rad, nbr, img, rsum, gn, hist,
              fn_out, ft_out, geom, p, store):
    """Pair k of the list for the row grain a: the arrays of the grains (``x … rad``) and of
    the list (``nbr … ft_out``), which its callers unpack from the parts once per block.
    Updates hist (and, if ``store``, fn_out, ft_out) at k.

    Returns (touching, gx, gy, ta, gbx, gby, tb): the force (gx, gy) and torque ta on a;
    b receives the force −(gbx, gby) (rotated back to b's frame) and the torque tb.
    r_a + r_b and g_n are the list's per-pair constants ``rsum[k]``, ``gn[k]``; the
    velocities and spin of b are loaded for touching pairs only, and the image is applied only
    where the image code is not 0 (its position here; its velocity, in the annulus, after the
    test).

    The arrays come one by one, not as the parts: a field of a NamedTuple read in a per-pair
    helper is a new reference to its array each time, and numba's reference counts on them
    (twice the increments of the loose arrays in the compiled block loops) made the step 4-14 %
    slower (measured 22 Dec, ``benchmarks/engine_ab.py``; docs/performance.md section 12).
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
    nx, ny, delta, la, lb, vn, vt = frame(dx, dy, r2, rs, vxa - vxb, vya - vyb, wa, w[b], ra, rad[b])
    fn, ft, xi = law(delta, vn, vt, gn[k], hist[k], p)
    hist[k] = xi
    if store:
        fn_out[k] = fn
        ft_out[k] = ft
    gx, gy, ta, tb = forces(fn, ft, nx, ny, la, lb)
    gbx, gby = force_back(geom, s, gx, gy, p)
    return True, gx, gy, ta, gbx, gby, tb


@nb.njit(cache=True, inline="always")
def list_rows(g, pr, p, store):
    """The row loop of :func:`list_forces`; ``store``: write each pair's F_n, F_t (a constant
    of the caller, so the branch folds away)."""
    x, y, vx, vy, w, rad, fx, fy, tq = g.x, g.y, g.vx, g.vy, g.w, g.rad, g.fx, g.fy, g.tq
    start, nbr, img, rsum, gn, hist, fn_out, ft_out = (pr.start, pr.nbr, pr.img, pr.rsum, pr.gn,
                                                       pr.hist, pr.fn, pr.ft)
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
                k, xa, ya, vxa, vya, wa, ra, x, y, vx, vy, w, rad, nbr, img, rsum, gn, hist,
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
def list_forces(g, pr, p):
    """Forces and torques of the grains ``g`` from the list ``pr`` (serial), the per-pair F_n, F_t
    stored.  Returns the number of touching pairs."""
    return list_rows(g, pr, p, True)


@nb.njit(cache=True, inline="always")
def block_rows(j, g, pr, bk, geom, p):
    """The rows of block j of the plan ``bk`` (:class:`ngf.dem.parts.Blocks`; grains bs[j] …
    bs[j+1]−1), as :func:`list_forces` does them.

    Reactions on grains of the same block are added at once; those on grains of later blocks
    go to their slot ``colpos[k]`` of ``col`` (zeros for open pairs), for :func:`gather_cross`.
    Only this block's grains are written, so blocks can run in parallel.
    """
    x, y, vx, vy, w, rad, fx, fy, tq = g.x, g.y, g.vx, g.vy, g.w, g.rad, g.fx, g.fy, g.tq
    start, nbr, img, rsum, gn, hist, fn_out, ft_out = (pr.start, pr.nbr, pr.img, pr.rsum, pr.gn,
                                                       pr.hist, pr.fn, pr.ft)
    bs, colpos, col = bk.bs, bk.colpos, bk.col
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
                k, xa, ya, vxa, vya, wa, ra, x, y, vx, vy, w, rad, nbr, img, rsum, gn, hist,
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
def block_pairs(j, g, pr, bk, geom, p, store):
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
    x, y, vx, vy, w, rad, fx, fy, tq = g.x, g.y, g.vx, g.vy, g.w, g.rad, g.fx, g.fy, g.tq
    start, row, nbr, img, rsum, gn, hist, fn_out, ft_out = (pr.start, pr.row, pr.nbr, pr.img,
                                                            pr.rsum, pr.gn, pr.hist, pr.fn, pr.ft)
    bs, colpos, col, tl, racc = bk.bs, bk.colpos, bk.col, bk.tl, bk.racc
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
            k, x[a], y[a], vx[a], vy[a], w[a], rad[a], x, y, vx, vy, w, rad, nbr, img, rsum, gn,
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

