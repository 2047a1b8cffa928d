"""Cell lists, Verlet lists with a skin, and carry-over of contact history.

The Verlet list is a CSR *half* list: row ``a`` holds the grains ``b > a``
within ``r_a + r_b + skin`` of a, each with an image code ``s`` (the periodic
image of b that is close to a: a shift by ``s L`` along x in the planar cell, a
rotation by ``s Θ`` in the annular sector).  Pairs of two wall grains are never
listed.  Periodic images are found through ghost copies of the grains near the
two seams (image +1 of those near the seam at 0, image −1 of those near L or Θ),
so that every pair is found once, among the candidates of its row's grain a.

Buffers have a fixed capacity; :func:`build_verlet_list` reports the number of
pairs it needed, and :class:`NeighborList` grows the buffers and rebuilds when
it overflowed, never truncating.  The list is rebuilt when some grain has moved
more than skin/2 since the last build (checked every step by the time loop).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ngf._compile import specialise
from ngf.dem.contact import damping
from ngf.dem.parts import Pairs
from ngf.periodic import GEOM_PLANAR, P_COS, P_GEOM, P_L, P_SIN


@nb.njit(cache=True, inline="always")
def _put_ghost(k, i, s, x, y, geom, p, px, py, pid, ps):
    """Point k: the image s of grain i (a shift by s L, or a rotation by s Θ)."""
    if geom == GEOM_PLANAR:
        px[k] = x[i] + s * p[P_L]
        py[k] = y[i]
    else:
        px[k] = p[P_COS] * x[i] - s * p[P_SIN] * y[i]
        py[k] = s * p[P_SIN] * x[i] + p[P_COS] * y[i]
    pid[k] = i
    ps[k] = s


@nb.njit(cache=True)
def _ghosts(x, y, band, geom, p):
    """Real points plus ghost copies of the grains near the two seams: image +1 of those
    within ``band`` of the seam at 0, image −1 of those within ``band`` of the seam at L
    (at Θ).  The band is the cut-off plus half the skin, so that a grain that has left the
    cell by up to skin/2 since the last wrap still finds its partners across the seam;
    for wrapped grains the extra ghosts are beyond every cut-off."""
    n = x.shape[0]
    up = np.zeros(n, np.bool_)
    down = np.zeros(n, np.bool_)
    for i in range(n):
        if geom == GEOM_PLANAR:
            up[i] = x[i] < band
            down[i] = x[i] > p[P_L] - band
        else:       # distances to the rays θ = 0 and θ = Θ (sector narrower than π)
            up[i] = y[i] < band
            down[i] = p[P_SIN] * x[i] - p[P_COS] * y[i] < band
    m = n + up.sum() + down.sum()
    px = np.empty(m)
    py = np.empty(m)
    pid = np.empty(m, np.int64)
    ps = np.zeros(m, np.int8)
    for i in range(n):
        px[i] = x[i]
        py[i] = y[i]
        pid[i] = i
    k = n
    for i in range(n):
        if up[i]:
            _put_ghost(k, i, 1, x, y, geom, p, px, py, pid, ps)
            k += 1
        if down[i]:
            _put_ghost(k, i, -1, x, y, geom, p, px, py, pid, ps)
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
    px, py, pid, ps = _ghosts(x, y, rc + 0.5 * skin, geom, p)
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
    ss = np.empty(m, np.int8)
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
def _candidates(i0, i1, x, y, rad, body, h, xmin, ymin, nxc, nyc, counts, sx, sy, sr, sid,
                sfree, found, off, seg, start):
    """The partners of grains i0 … i1−1 in their rows: the points (grains b > a, any image)
    within the cut-off, written to ``found`` from ``off`` on, grain after grain; grain a's
    count goes to ``start[a + 1]``.  Returns the segment's total (it holds seg − 1).

    With ghosts on both seams every pair (a, b, s) is found from a's own candidates, as the
    image s of b, so the rows come out in place.  Branch-free: every candidate is written at
    the next free place, which advances only for a partner (at most the segment's last
    place, so that an overflowing segment writes in its own last place and the count says
    how many it needed).  A pair of two wall grains is never kept.
    """
    cnt = 0
    last = seg - 1
    for i in range(i0, i1):
        first = cnt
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
                dx = xi - sx[q]
                dy = yi - sy[q]
                cut = ri + sr[q]
                ok = (dx * dx + dy * dy < cut * cut) & (sid[q] > i) & (fi | sfree[q])
                found[off + (cnt if cnt < last else last)] = q
                cnt += ok
        start[i + 1] = cnt - first
    return cnt


@nb.njit(cache=True, inline="always")
def _fill_rows(i0, i1, off, found, sid, ss, start, nbr, img):
    """Rows i0 … i1−1 from their segment's points (``found`` from ``off`` on), each sorted
    by (b, image code) (insertion sort: the rows are short)."""
    u = off
    for a in range(i0, i1):
        lo = start[a]
        for k in range(lo, start[a + 1]):
            q = found[u]
            u += 1
            kb = sid[q]
            ks = ss[q]
            v = k - 1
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


@nb.njit(cache=True, inline="always")
def _row_starts(start):
    """The row starts from the row lengths in start[1:]."""
    start[0] = 0
    for a in range(start.shape[0] - 1):
        start[a + 1] += start[a]


def _build_verlet_list(x, y, rad, body, skin, p, start, nbr, img, nseg=1):
    """Fill the CSR half list; return the number of pairs needed.

    If the return value exceeds ``nbr.shape[0]`` the list is incomplete (``start`` too) and
    the caller must grow the buffers and call again.  Rows are sorted by (b, image code), so
    the list does not depend on the order in which candidates are visited.  ``nseg``: the rows
    of that many runs of grains, each run's partners in its own segment of the buffer (with
    threads, in parallel); the same list.
    """
    n = x.shape[0]
    h, xmin, ymin, nxc, nyc, counts, sx, sy, sr, sid, ss, sfree = _binned_points(
        x, y, rad, body, skin, p)
    cap = nbr.shape[0]
    seg = cap // nseg
    found = np.empty(cap, np.int32)
    cnt = np.zeros(nseg, np.int64)
    for t in nb.prange(nseg):
        cnt[t] = _candidates(t * n // nseg, (t + 1) * n // nseg, x, y, rad, body, h, xmin, ymin,
                             nxc, nyc, counts, sx, sy, sr, sid, sfree, found, t * seg, seg, start)
    need = _segments_needed(nseg, seg, cnt)
    if need > 0:
        return need
    _row_starts(start)
    for t in nb.prange(nseg):
        _fill_rows(t * n // nseg, (t + 1) * n // nseg, t * seg, found, sid, ss, start, nbr, img)
    return cnt.sum()


@nb.njit(cache=True, inline="always")
def _pair_data(a0, a1, old_start, old_nbr, old_hist, start, nbr, hist, perm, rad, inv_m, p, rsum,
               gn, row):
    """The per-pair arrays of rows a0 … a1−1 of a new list.

    ``hist``: the tangential history carried over from the old list, across a renumbering
    (new grain i was old grain ``perm[i]``): the new pair (a, b) is looked up in the old
    row of min(perm[a], perm[b]).  A pair is identified by its two grains, not its image
    code, so a contact whose grain crossed the periodic seam keeps its history; a new pair
    starts at 0.  ``rsum, gn``: the constants of the contact law between rebuilds,
    r_a + r_b and g_n(m_eff).  ``row``: the row of each pair (the flat pass of the compact
    kernel).
    """
    for a in range(a0, a1):
        oa = perm[a]
        ra = rad[a]
        ima = inv_m[a]
        for k in range(start[a], start[a + 1]):
            b = nbr[k]
            ob = perm[b]
            lo = oa if oa < ob else ob
            hi = ob if oa < ob else oa
            h = 0.0
            for u in range(old_start[lo], old_start[lo + 1]):
                if old_nbr[u] == hi:
                    h = old_hist[u]
                    break
            hist[k] = h
            rsum[k] = ra + rad[b]
            gn[k] = damping(ima, inv_m[b], p)
            row[k] = a


def _pair_data_all(old_start, old_nbr, old_hist, start, nbr, hist, perm, rad, inv_m, p, rsum,
                   gn, row, nseg=1):
    """Carry the history over and fill the per-pair constants of a new list (:func:`_pair_data`),
    on ``nseg`` runs of rows (with threads, in parallel); the same arrays."""
    n = start.shape[0] - 1
    for t in nb.prange(nseg):
        _pair_data(t * n // nseg, (t + 1) * n // nseg, old_start, old_nbr, old_hist, start, nbr,
                   hist, perm, rad, inv_m, p, rsum, gn, row)


@nb.njit(cache=True, inline="always")
def _count_crossing(j0, j1, start, nbr, bs, cnt):
    """cnt[b + 1] += the number of pairs (a, b) of blocks j0 … j1−1 that cross to b's block."""
    for j in range(j0, j1):
        hi = bs[j + 1]
        for a in range(bs[j], hi):
            for k in range(start[a], start[a + 1]):
                if nbr[k] >= hi:
                    cnt[nbr[k] + 1] += 1


@nb.njit(cache=True, inline="always")
def _place_crossing(j0, j1, start, nbr, bs, fill, colpos):
    """The slots of the crossing pairs of blocks j0 … j1−1, in increasing k for each b, from
    fill[b] on (−1 for a pair inside its block)."""
    for j in range(j0, j1):
        hi = bs[j + 1]
        for a in range(bs[j], hi):
            for k in range(start[a], start[a + 1]):
                b = nbr[k]
                if b >= hi:
                    colpos[k] = fill[b]
                    fill[b] += 1
                else:
                    colpos[k] = -1


def _cross_index(start, nbr, bs, cstart, colpos, nseg=1):
    """Slots of the pairs that cross blocks (row a in an earlier block than b).

    Grain b's slots are cstart[b] … cstart[b+1]−1, one per crossing pair with nbr[k] = b, in
    increasing k; ``colpos[k]`` is the slot of pair k (−1 for a pair inside a block).
    Returns the number of slots.  ``nseg``: that many runs of blocks (with threads, in
    parallel), each counting its crossing pairs per grain and placing them after those of the
    runs before; the same slots.
    """
    n = start.shape[0] - 1
    nblk = bs.shape[0] - 1
    cnt = np.zeros((nseg, n + 1), np.int64)
    for t in nb.prange(nseg):
        _count_crossing(t * nblk // nseg, (t + 1) * nblk // nseg, start, nbr, bs, cnt[t])
    fill = np.empty((nseg, n), np.int64)
    cstart[0] = 0
    for b in range(n):
        run = cstart[b]
        for t in range(nseg):
            fill[t, b] = run
            run += cnt[t, b + 1]
        cstart[b + 1] = run
    for t in nb.prange(nseg):
        _place_crossing(t * nblk // nseg, (t + 1) * nblk // nseg, start, nbr, bs, fill[t], colpos)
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


@nb.njit(cache=True, inline="always")
def _hilbert_grid(x, y, nf, h):
    """The corner and order of the Hilbert grid of spacing h over the flowing grains."""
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
    return xmin, ymin, order


def _spatial_keys(x, y, nf, h):
    """Hilbert-curve keys of the flowing grains on a grid of spacing h (cache-friendly order)."""
    xmin, ymin, order = _hilbert_grid(x, y, nf, h)
    keys = np.empty(nf, np.int64)
    for i in nb.prange(nf):
        keys[i] = _hilbert_key(int((x[i] - xmin) / h), int((y[i] - ymin) / h), order)
    return keys


def _twins(f, name):
    """``f`` compiled twice (:func:`ngf._compile.specialise`): serially as ``name``, where
    ``prange`` is a plain loop, and with threads as ``name_threaded``."""
    return (specialise(f, name), specialise(f, f"{name}_threaded", parallel=True))


#: the list, the history carried over, the crossing slots and the sort keys, each written once
#: and compiled serially and with threads (the threaded ones take the number of runs ``nseg``)
build_verlet_list, build_verlet_list_threaded = _twins(_build_verlet_list, "build_verlet_list")
pair_data, pair_data_threaded = _twins(_pair_data_all, "pair_data")
cross_index, cross_index_threaded = _twins(_cross_index, "cross_index")
spatial_keys, spatial_keys_threaded = _twins(_spatial_keys, "spatial_keys")


class NeighborList:
    """Verlet list buffers, their growth, and history carry-over.

    Attributes ``start, nbr, img, hist, fn, ft`` are the arrays the kernels use;
    ``rsum, gn`` per-pair constants (r_a + r_b, damping g_n); ``row`` the row of each pair;
    ``xref, yref`` the positions at the last build; ``builds`` counts rebuilds.
    :meth:`pairs` is the kernels' view (:class:`ngf.dem.parts.Pairs`).  The blocks of the
    force loop, which depend on the list, are :class:`ngf.dem.blocks.BlockPlan`'s.
    """

    def __init__(self, n, skin, capacity=None):
        self.skin = float(skin)
        self.n = n
        cap = capacity or max(64, 6 * n)
        self.start = np.zeros(n + 1, np.int64)
        self.nbr = np.zeros(cap, np.int64)
        self.img = np.zeros(cap, np.int8)
        self.hist = np.zeros(cap)
        self._alloc_pair_arrays(cap)
        self.npairs = 0
        self.builds = 0
        self.xref = np.zeros(n)
        self.yref = np.zeros(n)

    def _alloc_pair_arrays(self, cap):
        self.fn = np.zeros(cap)
        self.ft = np.zeros(cap)
        self.rsum = np.zeros(cap)
        self.gn = np.zeros(cap)
        self.row = np.zeros(cap, np.int64)

    @property
    def capacity(self):
        return self.nbr.shape[0]

    def pairs(self):
        """The kernels' view of the list (:class:`ngf.dem.parts.Pairs`)."""
        return Pairs(self.start, self.row, self.nbr, self.img, self.rsum, self.gn, self.hist,
                     self.fn, self.ft, self.xref, self.yref)

    def build(self, x, y, rad, body, p, inv_m, *, perm=None, threads=1):
        """Rebuild from the current positions, carrying over tangential history.

        ``inv_m``: the inverse masses (for the per-pair constants ``rsum, gn``).  ``perm``:
        the grains were renumbered since the last build (new i = old perm[i]); history is
        carried by the old numbers.  ``threads`` > 1: build with threads (:func:`build_verlet_list_threaded`,
        :func:`pair_data_threaded`; the same arrays).
        """
        n = x.shape[0]
        cap = self.nbr.shape[0]
        start = np.zeros(n + 1, np.int64)
        nbr = np.zeros(cap, np.int64)
        img = np.zeros(cap, np.int8)

        def fill(nbr, img):
            if threads > 1:
                return build_verlet_list_threaded(x, y, rad, body, self.skin, p, start, nbr, img,
                                                  int(threads))
            return build_verlet_list(x, y, rad, body, self.skin, p, start, nbr, img)

        need = fill(nbr, img)
        if need > cap:
            cap = int(math.ceil(need * 1.25)) + 16
            nbr = np.zeros(cap, np.int64)
            img = np.zeros(cap, np.int8)
            need = fill(nbr, img)
            assert need <= cap
        hist = np.zeros(cap)
        if self.fn.shape[0] != cap:
            self._alloc_pair_arrays(cap)
        perm = np.arange(n) if perm is None else np.ascontiguousarray(perm, np.int64)
        args = (self.start, self.nbr, self.hist, start, nbr, hist, perm, rad,
                np.ascontiguousarray(inv_m, np.float64), p, self.rsum, self.gn, self.row)
        if threads > 1:
            pair_data_threaded(*args, int(threads))
        else:
            pair_data(*args)
        self.start, self.nbr, self.img, self.hist = start, nbr, img, hist
        self.npairs = need
        self.builds += 1
        self.xref[:] = x
        self.yref[:] = y

