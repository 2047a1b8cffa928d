"""Per-grain contact stress, the kinetic stress of profile sums, and smoothing.

Per-grain contact stress (compression positive), for grain a in contact with b
through the unit normal n (from b to a), lever ``l_a`` and force ``F`` on a::

    σ^a_{αβ} = -(1/A^a) Σ_b F_α r_β,   r = -l_a n   ⇒   σ^a_{αβ} = (l_a/A^a) Σ_b F_α n_β

with ``A^a = π r_a²``.  The profiles of the paper's Appendix (Eq. 7, Eq. 9) are sums of
these and of the grains' velocities over lines of the cell, composed in
:mod:`ngf.measure.cg` from a geometry (planar strips, annular rings), the grain's weight
on a line (its chord, its angle ψ) and the fields; :func:`kinetic_stress` turns their
momentum rows into the kinetic stress, :func:`moving_average` smooths a profile.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ngf.measure.cg import K_AA, K_AF, K_FF, K_MA, K_MF, K_RHO
from ngf.periodic import force_back, image_of, P_GEOM

# per-grain stress components
S_XX, S_XY, S_YX, S_YY = 0, 1, 2, 3


@nb.njit(cache=True)
def grain_stress(x, y, rad_contact, rad_area, start, nbr, img, fn, ft, p):
    """Contact stress of every grain, shape (n, 4): xx, xy, yx, yy (compression > 0).

    ``rad_contact`` are the radii the contact law used (lever arms), ``rad_area``
    those that give the grain area ``π r²``.  Uses the pair forces ``fn, ft``
    stored by the last force evaluation.
    """
    n = x.shape[0]
    geom = int(p[P_GEOM])
    sig = np.zeros((n, 4))
    for a in range(n):
        for k in range(start[a], start[a + 1]):
            if fn[k] == 0.0 and ft[k] == 0.0:
                continue
            b = nbr[k]
            s = img[k]
            xb, yb, _, _ = image_of(geom, s, x[b], y[b], 0.0, 0.0, p)
            dx = x[a] - xb
            dy = y[a] - yb
            dist = math.sqrt(dx * dx + dy * dy)
            nx = dx / dist
            ny = dy / dist
            delta = rad_contact[a] + rad_contact[b] - dist
            la = rad_contact[a] - 0.5 * delta
            lb = rad_contact[b] - 0.5 * delta
            gx = fn[k] * nx - ft[k] * ny
            gy = fn[k] * ny + ft[k] * nx
            ca = la / (math.pi * rad_area[a] ** 2)
            sig[a, 0] += ca * gx * nx
            sig[a, 1] += ca * gx * ny
            sig[a, 2] += ca * gy * nx
            sig[a, 3] += ca * gy * ny
            # grain b: force -F, branch +l_b n; in b's own frame (rotate back)
            gbx, gby = force_back(geom, s, gx, gy, p)
            nbx, nby = force_back(geom, s, nx, ny, p)
            cb = lb / (math.pi * rad_area[b] ** 2)
            sig[b, 0] += cb * gbx * nbx
            sig[b, 1] += cb * gbx * nby
            sig[b, 2] += cb * gby * nbx
            sig[b, 3] += cb * gby * nby
    return sig


def moving_average(f, h, width=1.0, axis=-1):
    """Central moving average of width ``width`` on a uniform grid of spacing ``h``.

    Near the ends the window is truncated to the points available; NaN values
    (no grain there) are left out of the windows, and a window with no valid
    value gives NaN.
    """
    k = max(1, int(round(width / h)))
    if k % 2 == 0:
        k += 1
    f = np.moveaxis(np.asarray(f, float), axis, -1)
    valid = np.isfinite(f)
    pad = k // 2
    padw = [(0, 0)] * (f.ndim - 1) + [(1, 0)]
    c = np.cumsum(np.pad(np.where(valid, f, 0.0), padw), axis=-1)
    cn = np.cumsum(np.pad(valid.astype(float), padw), axis=-1)
    n = f.shape[-1]
    idx = np.arange(n)
    lo = np.clip(idx - pad, 0, n)
    hi = np.clip(idx + pad + 1, 0, n)
    cnt = cn[..., hi] - cn[..., lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(cnt > 0, (c[..., hi] - c[..., lo]) / np.where(cnt > 0, cnt, 1), np.nan)
    return np.moveaxis(out, -1, axis)


def kinetic_stress(sums):
    """Kinetic (streaming) stress from the summed rows ``K_RHO..K_FF`` of :mod:`ngf.measure.cg`
    (any leading axes), in the cell's frame: returns (k_aa, k_af, k_ff), a across the lines
    (planar y, annular r), f along them (planar x, annular θ).

    σ^k_ab = ⟨ρ v_a v_b⟩ − ⟨ρ v_a⟩⟨ρ v_b⟩/⟨ρ⟩, the momentum flux of the velocity
    fluctuations about the mass-weighted mean flow of the same sums (compression
    positive, like the contact stress).  The sums may run over any number of
    snapshots: the common factor cancels in the ratio and is divided out by the
    caller.  NaN-free (0 where no grain is).
    """
    s = np.asarray(sums, float)
    rho = s[..., K_RHO, :]
    safe = np.where(rho > 0, rho, 1.0)
    ma, mf = s[..., K_MA, :], s[..., K_MF, :]
    kaa = np.where(rho > 0, s[..., K_AA, :] - ma * ma / safe, 0.0)
    kaf = np.where(rho > 0, s[..., K_AF, :] - ma * mf / safe, 0.0)
    kff = np.where(rho > 0, s[..., K_FF, :] - mf * mf / safe, 0.0)
    return kaa, kaf, kff
