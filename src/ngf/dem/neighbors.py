"""Cell lists, Verlet lists with a skin, and carry-over of contact history.

The Verlet list is a CSR *half* list: row ``a`` holds the grains ``b > a``
within ``r_a + r_b + skin`` of a, each with an image code ``s`` (the periodic
image of b that is close to a: a shift by ``s L`` along x in the planar cell, a
rotation by ``s Θ`` in the annular sector).  Pairs of two wall grains are never
listed.  Periodic images are found through ghost copies of the grains near the
seam at 0 (shifted or rotated by +1 period), so every pair is found once.

Buffers have a fixed capacity; :func:`build_verlet_list` reports the number of
pairs it needed, and :class:`NeighborList` grows the buffers and rebuilds when
it overflowed, never truncating.  The list is rebuilt when some grain has moved
more than skin/2 since the last build (checked every step by the time loop).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ngf.dem.contact import GEOM_PLANAR, P_COS, P_G0, P_G1, P_GEOM, P_L, P_SIN


@nb.njit(cache=True)
def _ghosts(x, y, rc, geom, p):
    """Real points plus ghost copies (image +1) of grains within rc of the seam at 0."""
    n = x.shape[0]
    cnt = 0
    for i in range(n):
        if geom == GEOM_PLANAR:
            if x[i] < rc:
                cnt += 1
        else:
            if y[i] < rc:   # distance to the ray θ = 0 (sector narrower than π)
                cnt += 1
    m = n + cnt
    px = np.empty(m)
    py = np.empty(m)
    pid = np.empty(m, np.int64)
    ps = np.zeros(m, np.int8)
    for i in range(n):
        px[i] = x[i]
        py[i] = y[i]
        pid[i] = i
    k = n
    c = p[P_COS]
    sn = p[P_SIN]
    for i in range(n):
        if geom == GEOM_PLANAR:
            if x[i] < rc:
                px[k] = x[i] + p[P_L]
                py[k] = y[i]
                pid[k] = i
                ps[k] = 1
                k += 1
        else:
            if y[i] < rc:
                px[k] = c * x[i] - sn * y[i]
                py[k] = sn * x[i] + c * y[i]
                pid[k] = i
                ps[k] = 1
                k += 1
    return px, py, pid, ps


@nb.njit(cache=True, inline="always")
def _binned_points(x, y, rad, body, skin, p):
    """The points (grains and ghosts) sorted into square cells of half the cut-off.

    Returns the grid (h, xmin, ymin, nxc, nyc), the first point of each cell (``counts``,
    cells row by row) and the points in cell order: position, radius + skin, grain, image
    code, and whether the grain is flowing.  With cells of half the cut-off, the
    candidates of a grain are the 5 × 5 cells around it, and each of the 5 rows of cells
    is one contiguous run of points (22 candidates per grain in a dense packing, against 33
    with cells of the full cut-off).
    """
    n = x.shape[0]
    geom = int(p[P_GEOM])
    rmax = 0.0
    rmax_flow = 0.0
    for i in range(n):
        if rad[i] > rmax:
            rmax = rad[i]
        if body[i] == 0 and rad[i] > rmax_flow:
            rmax_flow = rad[i]
    rc = max(rmax_flow + rmax, 2.0 * rmax_flow) + skin
    px, py, pid, ps = _ghosts(x, y, rc, geom, p)
    m = px.shape[0]
    h = 0.5 * rc
    xmin = px.min()
    ymin = py.min()
    nxc = max(1, int((px.max() - xmin) / h) + 1)
    nyc = max(1, int((py.max() - ymin) / h) + 1)
    ncell = nxc * nyc
    cell_of = np.empty(m, np.int64)
    counts = np.zeros(ncell + 1, np.int64)
    for k in range(m):
        c = int((py[k] - ymin) / h) * nxc + int((px[k] - xmin) / h)
        cell_of[k] = c
        counts[c + 1] += 1
    for c in range(ncell):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    sx = np.empty(m)
    sy = np.empty(m)
    sr = np.empty(m)
    sid = np.empty(m, np.int64)
    ss = np.empty(m, np.int64)
    sfree = np.empty(m, np.bool_)
    for k in range(m):
        c = cell_of[k]
        q = fill[c]
        fill[c] += 1
        j = pid[k]
        sx[q] = px[k]
        sy[q] = py[k]
        sr[q] = rad[j] + skin
        sid[q] = j
        ss[q] = ps[k]
        sfree[q] = body[j] == 0
    return h, xmin, ymin, nxc, nyc, counts, sx, sy, sr, sid, ss, sfree


@nb.njit(cache=True, inline="always")
def _candidates(i0, i1, x, y, rad, body, h, xmin, ymin, nxc, nyc, counts, sx, sy, sr, sid, ss,
                sfree, pa, pb, psd, off, seg):
    """The pairs of grains i0 … i1−1 with the points near them, written to pa, pb, psd from
    ``off`` on; returns how many there are (the segment holds seg − 1 of them).

    Branch-free: every candidate is written at the next free place, which advances only
    for a pair within the cut-off (at most the segment's last place, so that an
    overflowing segment writes in its own last place and the count says how many it
    needed).  A pair of two grains is kept once (b > a, or through a ghost); a pair of two
    wall grains never.
    """
    cnt = 0
    last = seg - 1
    for i in range(i0, i1):
        xi = x[i]
        yi = y[i]
        ri = rad[i]
        fi = body[i] == 0
        cx = int((xi - xmin) / h)
        cy = int((yi - ymin) / h)
        c0 = max(cx - 2, 0)
        c1 = min(cx + 2, nxc - 1) + 1
        for yy in range(max(cy - 2, 0), min(cy + 2, nyc - 1) + 1):
            for q in range(counts[yy * nxc + c0], counts[yy * nxc + c1]):
                j = sid[q]
                s = ss[q]
                dx = xi - sx[q]
                dy = yi - sy[q]
                cut = ri + sr[q]
                ok = ((dx * dx + dy * dy < cut * cut) & (j != i) & ((s != 0) | (j > i))
                      & (fi | sfree[q]))
                w = off + (cnt if cnt < last else last)
                below = i < j
                pa[w] = i if below else j
                pb[w] = j if below else i
                psd[w] = s if below else -s
                cnt += ok
    return cnt


@nb.njit(cache=True, inline="always")
def _csr_rows(n, nseg, seg, cnt, pa, pb, psd, start, nbr, img):
    """The CSR rows from the segments of pairs, in segment order (the order of the grains)."""
    for a in range(n + 1):
        start[a] = 0
    for t in range(nseg):
        for q in range(t * seg, t * seg + cnt[t]):
            start[pa[q] + 1] += 1
    for a in range(n):
        start[a + 1] += start[a]
    pos = start[:-1].copy()
    for t in range(nseg):
        for q in range(t * seg, t * seg + cnt[t]):
            a = pa[q]
            nbr[pos[a]] = pb[q]
            img[pos[a]] = psd[q]
            pos[a] += 1


@nb.njit(cache=True, inline="always")
def _sort_row(a, start, nbr, img):
    """Row a sorted by (b, image code): insertion sort, the rows are short."""
    lo = start[a]
    hi = start[a + 1]
    for u in range(lo + 1, hi):
        kb = nbr[u]
        ks = img[u]
        v = u - 1
        while v >= lo and (nbr[v] > kb or (nbr[v] == kb and img[v] > ks)):
            nbr[v + 1] = nbr[v]
            img[v + 1] = img[v]
            v -= 1
        nbr[v + 1] = kb
        img[v + 1] = ks


@nb.njit(cache=True, inline="always")
def _segments_needed(nseg, seg, cnt):
    """0 if every segment held its pairs, else the capacity that would hold them."""
    top = 0
    for t in range(nseg):
        top = max(top, cnt[t])
    if top <= seg - 1:
        return 0
    return nseg * (top + 1)


@nb.njit(cache=True)
def build_verlet_list(x, y, rad, body, skin, p, start, nbr, img):
    """Fill the CSR half list; return the number of pairs needed.

    If the return value exceeds ``nbr.shape[0]`` the list is incomplete and the
    caller must grow the buffers and call again.  Rows are sorted by (b, image code), so
    the list does not depend on the order in which candidates are visited.
    """
    n = x.shape[0]
    h, xmin, ymin, nxc, nyc, counts, sx, sy, sr, sid, ss, sfree = _binned_points(
        x, y, rad, body, skin, p)
    cap = nbr.shape[0]
    pa = np.empty(cap, np.int64)
    pb = np.empty(cap, np.int64)
    psd = np.empty(cap, np.int8)
    cnt = np.zeros(1, np.int64)
    cnt[0] = _candidates(0, n, x, y, rad, body, h, xmin, ymin, nxc, nyc, counts, sx, sy, sr, sid,
                         ss, sfree, pa, pb, psd, 0, cap)
    need = _segments_needed(1, cap, cnt)
    if need > 0:
        return need
    _csr_rows(n, 1, cap, cnt, pa, pb, psd, start, nbr, img)
    for a in range(n):
        _sort_row(a, start, nbr, img)
    return cnt[0]


@nb.njit(cache=True, parallel=True)
def build_verlet_list_threaded(x, y, rad, body, skin, p, start, nbr, img, nseg):
    """:func:`build_verlet_list` with threads: the candidates of ``nseg`` runs of grains in
    parallel, each in its own segment of the pair buffers, then the rows; the same list."""
    n = x.shape[0]
    h, xmin, ymin, nxc, nyc, counts, sx, sy, sr, sid, ss, sfree = _binned_points(
        x, y, rad, body, skin, p)
    cap = nbr.shape[0]
    seg = cap // nseg
    pa = np.empty(cap, np.int64)
    pb = np.empty(cap, np.int64)
    psd = np.empty(cap, np.int8)
    cnt = np.zeros(nseg, np.int64)
    for t in nb.prange(nseg):
        cnt[t] = _candidates(t * n // nseg, (t + 1) * n // nseg, x, y, rad, body, h, xmin, ymin,
                             nxc, nyc, counts, sx, sy, sr, sid, ss, sfree, pa, pb, psd, t * seg,
                             seg)
    need = _segments_needed(nseg, seg, cnt)
    if need > 0:
        return need
    _csr_rows(n, nseg, seg, cnt, pa, pb, psd, start, nbr, img)
    for a in nb.prange(n):
        _sort_row(a, start, nbr, img)
    return cnt.sum()


@nb.njit(cache=True)
def carry_history(old_start, old_nbr, old_hist, new_start, new_nbr, new_hist):
    """Copy the tangential history of pairs present in both lists (merge per row).

    A pair is identified by its two grains, not its image code, so a contact
    whose grain crossed the periodic seam keeps its history.
    """
    n = new_start.shape[0] - 1
    for a in range(n):
        u = old_start[a]
        ue = old_start[a + 1]
        for k in range(new_start[a], new_start[a + 1]):
            b = new_nbr[k]
            while u < ue and old_nbr[u] < b:
                u += 1
            if u < ue and old_nbr[u] == b:
                new_hist[k] = old_hist[u]
            else:
                new_hist[k] = 0.0


@nb.njit(cache=True)
def carry_history_permuted(old_start, old_nbr, old_hist, new_start, new_nbr, new_hist, perm):
    """:func:`carry_history` across a renumbering: new grain i was old grain ``perm[i]``.

    The new pair (a, b) is looked up in the old row of min(perm[a], perm[b]).
    """
    n = new_start.shape[0] - 1
    for a in range(n):
        oa = perm[a]
        for k in range(new_start[a], new_start[a + 1]):
            ob = perm[new_nbr[k]]
            lo = oa if oa < ob else ob
            hi = ob if oa < ob else oa
            h = 0.0
            for u in range(old_start[lo], old_start[lo + 1]):
                if old_nbr[u] == hi:
                    h = old_hist[u]
                    break
            new_hist[k] = h


@nb.njit(cache=True)
def pair_constants(start, nbr, rad, inv_m, p, rsum, gnp):
    """Per-pair constants of the contact law between rebuilds: r_a + r_b and g_n(m_eff)."""
    n = start.shape[0] - 1
    g0 = p[P_G0]
    g1 = p[P_G1]
    for a in range(n):
        ra = rad[a]
        ima = inv_m[a]
        for k in range(start[a], start[a + 1]):
            b = nbr[k]
            rsum[k] = ra + rad[b]
            m_eff = 1.0 / (ima + inv_m[b])
            gnp[k] = g0 + g1 * math.sqrt(m_eff)


@nb.njit(cache=True)
def cross_index(start, nbr, bs, cstart, colpos):
    """Slots of the pairs that cross blocks (row a in an earlier block than b).

    Grain b's slots are cstart[b] … cstart[b+1]−1, one per crossing pair with nbr[k] = b, in
    increasing k; ``colpos[k]`` is the slot of pair k (−1 for a pair inside a block).
    Returns the number of slots.
    """
    n = start.shape[0] - 1
    for i in range(n + 1):
        cstart[i] = 0
    for j in range(bs.shape[0] - 1):
        hi = bs[j + 1]
        for a in range(bs[j], hi):
            for k in range(start[a], start[a + 1]):
                if nbr[k] >= hi:
                    cstart[nbr[k] + 1] += 1
    for i in range(n):
        cstart[i + 1] += cstart[i]
    fill = cstart[:-1].copy()
    for j in range(bs.shape[0] - 1):
        hi = bs[j + 1]
        for a in range(bs[j], hi):
            for k in range(start[a], start[a + 1]):
                b = nbr[k]
                if b >= hi:
                    colpos[k] = fill[b]
                    fill[b] += 1
                else:
                    colpos[k] = -1
    return cstart[n]


@nb.njit(cache=True)
def pair_rows(start, row):
    """row[k] = a for every pair k of row a (the flat pass of the compact kernel)."""
    for a in range(start.shape[0] - 1):
        for k in range(start[a], start[a + 1]):
            row[k] = a


@nb.njit(cache=True)
def _hilbert_key(ix, iy, order):
    """Index of cell (ix, iy) along the Hilbert curve of a 2^order × 2^order grid."""
    d = 0
    s = 1 << (order - 1)
    x = ix
    y = iy
    while s > 0:
        rx = 1 if (x & s) > 0 else 0
        ry = 1 if (y & s) > 0 else 0
        d += s * s * ((3 * rx) ^ ry)
        if ry == 0:
            if rx == 1:
                x = s - 1 - x
                y = s - 1 - y
            x, y = y, x
        s >>= 1
    return d


@nb.njit(cache=True)
def spatial_keys(x, y, nf, h):
    """Hilbert-curve keys of the flowing grains on a grid of spacing h (cache-friendly order)."""
    xmin = x[0]
    ymin = y[0]
    xmax = x[0]
    ymax = y[0]
    for i in range(nf):
        xmin = min(xmin, x[i])
        xmax = max(xmax, x[i])
        ymin = min(ymin, y[i])
        ymax = max(ymax, y[i])
    m = max(int((xmax - xmin) / h), int((ymax - ymin) / h)) + 1
    order = 1
    while (1 << order) < m:
        order += 1
    keys = np.empty(nf, np.int64)
    for i in range(nf):
        keys[i] = _hilbert_key(int((x[i] - xmin) / h), int((y[i] - ymin) / h), order)
    return keys


@nb.njit(cache=True)
def max_displacement2(x, y, xref, yref):
    m = 0.0
    for i in range(x.shape[0]):
        dx = x[i] - xref[i]
        dy = y[i] - yref[i]
        d2 = dx * dx + dy * dy
        if d2 > m:
            m = d2
    return m


class NeighborList:
    """Verlet list buffers, their growth, and history carry-over.

    Attributes ``start, nbr, img, hist, fn, ft`` are the arrays the kernels use;
    ``rsum, gn`` per-pair constants (r_a + r_b, damping g_n) when the list was built
    with the inverse masses; ``bs, cstart, colpos`` the blocks of grains and the slots of the pairs that cross
    them (:func:`cross_index`); ``row`` the row of each pair and ``tl, racc`` scratch of the
    compact kernel (:func:`ngf.dem.contact.block_pairs`);
    ``xref, yref`` the positions at the last build; ``builds`` counts rebuilds.
    """

    def __init__(self, n, skin, capacity=None):
        self.skin = float(skin)
        self.n = n
        cap = capacity or max(64, 6 * n)
        self.start = np.zeros(n + 1, np.int64)
        self._alloc(cap)
        self.npairs = 0
        self.builds = 0
        self.xref = np.zeros(n)
        self.yref = np.zeros(n)
        self.cstart = np.zeros(n + 1, np.int64)
        self.bs = np.array([0, n], np.int64)
        self.colpos = np.zeros(0, np.int64)
        self.nslots = 0
        self.row = np.zeros(0, np.int64)
        self.tl = np.zeros(0, np.int64)
        self.racc = np.zeros((n, 3))

    def _alloc(self, cap):
        self.nbr = np.zeros(cap, np.int64)
        self.img = np.zeros(cap, np.int8)
        self.hist = np.zeros(cap)
        self.fn = np.zeros(cap)
        self.ft = np.zeros(cap)
        self.rsum = np.zeros(cap)
        self.gn = np.zeros(cap)

    @property
    def capacity(self):
        return self.nbr.shape[0]

    def build(self, x, y, rad, body, p, inv_m=None, perm=None, blocks=None, threads=1):
        """Rebuild from the current positions, carrying over tangential history.

        ``perm``: the grains were renumbered since the last build (new i = old perm[i]);
        history is carried by the old numbers.  ``inv_m``: also fill the per-pair
        constants ``rsum, gn``.  ``blocks``: block boundaries (grain numbers, from 0 to n)
        for :func:`ngf.dem.contact.block_forces`; also build the slots of crossing pairs.
        ``threads`` > 1: find the pairs with :func:`build_verlet_list_threaded` (the same
        list).
        """
        old_start = self.start
        old_nbr = self.nbr
        old_hist = self.hist
        start = np.zeros_like(self.start)
        nbr = np.zeros_like(self.nbr)
        img = np.zeros_like(self.img)

        def fill(nbr, img):
            if threads > 1:
                return build_verlet_list_threaded(x, y, rad, body, self.skin, p, start, nbr, img,
                                                  int(threads))
            return build_verlet_list(x, y, rad, body, self.skin, p, start, nbr, img)

        need = fill(nbr, img)
        if need > nbr.shape[0]:
            cap = int(math.ceil(need * 1.25)) + 16
            nbr = np.zeros(cap, np.int64)
            img = np.zeros(cap, np.int8)
            need = fill(nbr, img)
            assert need <= cap
        hist = np.zeros(nbr.shape[0])
        if perm is None:
            carry_history(old_start, old_nbr, old_hist, start, nbr, hist)
        else:
            carry_history_permuted(old_start, old_nbr, old_hist, start, nbr, hist,
                                   np.ascontiguousarray(perm, np.int64))
        self.start, self.nbr, self.img, self.hist = start, nbr, img, hist
        if self.fn.shape[0] != nbr.shape[0]:
            self.fn = np.zeros(nbr.shape[0])
            self.ft = np.zeros(nbr.shape[0])
            self.rsum = np.zeros(nbr.shape[0])
            self.gn = np.zeros(nbr.shape[0])
        if inv_m is not None:
            pair_constants(start, nbr, rad, inv_m, p, self.rsum, self.gn)
        if blocks is not None:
            self.bs = np.ascontiguousarray(blocks, np.int64)
            if self.colpos.shape[0] != nbr.shape[0]:
                self.colpos = np.zeros(nbr.shape[0], np.int64)
                self.row = np.zeros(nbr.shape[0], np.int64)
                self.tl = np.zeros(nbr.shape[0], np.int64)
            self.nslots = cross_index(start, nbr, self.bs, self.cstart, self.colpos)
            pair_rows(start, self.row)
        self.npairs = need
        self.builds += 1
        self.xref[:] = x
        self.yref[:] = y

    def needs_rebuild(self, x, y):
        return max_displacement2(x, y, self.xref, self.yref) > (0.5 * self.skin) ** 2
