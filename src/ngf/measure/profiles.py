"""Per-grain stress and line-weighted profiles.

Per-grain contact stress (compression positive), for grain a in contact with b
through the unit normal n (from b to a), lever ``l_a`` and force ``F`` on a::

    σ^a_{αβ} = -(1/A^a) Σ_b F_α r_β,   r = -l_a n   ⇒   σ^a_{αβ} = (l_a/A^a) Σ_b F_α n_β

with ``A^a = π r_a²``.  Profiles follow the paper's Appendix.  In the planar
cell the weight of disk i at height y is its chord ``c_i(y) = 2 sqrt(r_i² −
(y − y_i)²)``, the planar form of the intercepted angle ψ_i(r)::

    φ(y)     = Σ_i c_i(y) / L                       (packing fraction)
    v_x(y)   = Σ_i c_i(y) v_i / Σ_i c_i(y)            (Eq. 7, planar)
    σ_αβ(y)  = Σ_i c_i(y) σ^i_αβ / L                 (Eq. 9, planar)

so that ∫ σ_αβ(y) dy · L = Σ_i A^i σ^i_αβ = Σ_contacts F ⊗ (branch vector).

In the annular cell the weight is the angle ψ_i(r) that the circle of radius r
subtends inside disk i, ``cos(ψ_i/2) = (r² + r_i² − R_i²)/(2 r_i r)`` (R_i the
grain radius, r_i the distance of its centre), and (Eq. 7, Eq. 9)::

    φ(r)     = Σ_i ψ_i / Θ
    v_θ(r)   = Σ_i ∫_{θ_i−ψ_i/2}^{θ_i+ψ_i/2} u_i(r, φ)·e_θ(φ) dφ / Σ_i ψ_i
    σ_αβ(r)  = (1/Θ) Σ_i ∫ e_α(φ)·σ^i·e_β(φ) dφ

with the angular integrals done in closed form.  The velocity ``u_i`` on the
arc is by default the grain's rigid-body field ``v_i + ω_i ẑ × (x − x_i)``
(``velocity_field="rigid"``): a rigidly rotating packing then gives
v_θ = ω r exactly.  ``velocity_field="centre"`` uses the centre velocity v_i
as the paper's Eq. 7 is written.  The planar profiles use the same choice.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ngf.periodic import force_back, image_of, P_GEOM

# per-grain stress components
S_XX, S_XY, S_YX, S_YY = 0, 1, 2, 3


# The rows of the profile sums.  strip_profiles (planar, along y): Σc/L (packing fraction),
# Σc u_x (the flow), Σc v_y, Σc (the weight of the velocity mean), the contact stress
# Σc σ_xx/L, Σc σ_xy/L, Σc σ_yy/L.  radial_sums (annular, along r): Σψ/Θ, Σ∫u·e_θ dφ (the
# flow), Σψ (the weight), σ_rr, σ_θθ, σ_rθ (each Σ∫…dφ/Θ), and Σψ·1 again (counts).  Both:
# the velocity profile is row FLOW / row WEIGHT, and rows K_RHO … K_22 hold the sums of the
# kinetic stress (ρ, ρ v_1, ρ v_2, ρ v_1 v_1, ρ v_1 v_2, ρ v_2 v_2 in the cell's axes).
S_PHI, S_FLOW, S_VY, S_WEIGHT, S_XX, S_XY, S_YY = range(7)
R_PHI, R_FLOW, R_WEIGHT, R_RR, R_TT, R_RT, R_COUNT = range(7)
K_RHO, K_M1, K_M2, K_11, K_12, K_22 = range(7, 13)
N_ROWS = 13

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


@nb.njit(cache=True)
def strip_profiles(yg, nf, y, rad, vx, vy, w, sig, mass, length, rigid):
    """Chord-weighted profiles on the grid ``yg`` (uniform spacing) over grains 0..nf-1.

    Returns an array (13, len(yg)): Σc/L (packing fraction), Σc v_x, Σc v_y, Σc
    (for the velocity mean), and Σc σ_xx/L, Σc σ_xy_sym/L, Σc σ_yy/L; then the
    sums for the kinetic stress (rows ``K_RHO..K_YY``): Σc ρ_i/L, Σc ρ_i v_x/L,
    Σc ρ_i v_y/L, Σc ρ_i v_x²/L, Σc ρ_i v_x v_y/L, Σc ρ_i v_y²/L with
    ρ_i = m_i/A^i and v the centre velocity.  The velocity profile is row1/row3;
    sums over snapshots stay additive.
    """
    m = yg.shape[0]
    h = yg[1] - yg[0]
    out = np.zeros((N_ROWS, m))
    for i in range(nf):
        r = rad[i]
        rho = mass[i] / (math.pi * r * r * length)
        lo, hi = grid_range(y[i], r, yg[0], h, m)
        sxy = 0.5 * (sig[i, 1] + sig[i, 2])
        for k in range(lo, hi + 1):
            dy = yg[k] - y[i]
            c2 = r * r - dy * dy
            if c2 <= 0.0:
                continue
            c = 2.0 * math.sqrt(c2)
            out[S_PHI, k] += c / length
            # rigid-body field along the chord: u_x = v_x − ω (y − y_i)
            out[S_FLOW, k] += c * (vx[i] - w[i] * dy) if rigid else c * vx[i]
            out[S_VY, k] += c * vy[i]
            out[S_WEIGHT, k] += c
            out[S_XX, k] += c * sig[i, 0] / length
            out[S_XY, k] += c * sxy / length
            out[S_YY, k] += c * sig[i, 3] / length
            cr = c * rho
            out[K_RHO, k] += cr
            out[K_M1, k] += cr * vx[i]
            out[K_M2, k] += cr * vy[i]
            out[K_11, k] += cr * vx[i] * vx[i]
            out[K_12, k] += cr * vx[i] * vy[i]
            out[K_22, k] += cr * vy[i] * vy[i]
    return out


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


@nb.njit(cache=True, inline="always")
def grid_range(centre, half, g0, h, m):
    """Indices [lo, hi] of the grid points g0 + k h (0 ≤ k < m) within ``half`` of ``centre``."""
    lo = int(math.ceil((centre - half - g0) / h))
    hi = int(math.floor((centre + half - g0) / h))
    return max(lo, 0), min(hi, m - 1)


@nb.njit(cache=True, inline="always")
def intercept_angle(r, ri, Ri):
    """ψ: the angle the circle of radius r subtends inside a disk of radius Ri whose centre is
    at distance ri from the axis (Appendix, Fig. 7); 0 where the circle misses the disk."""
    if r <= 0.0:
        return 0.0
    cs = (r * r + ri * ri - Ri * Ri) / (2.0 * ri * r)
    if cs >= 1.0:
        return 0.0
    if cs <= -1.0:
        return 2.0 * math.pi
    return 2.0 * math.acos(cs)


@nb.njit(cache=True)
def radial_sums(rg, nf, x, y, rad, vx, vy, w, sig, mass, theta, rigid):
    """ψ-weighted sums on the radial grid ``rg`` (uniform) over grains 0..nf-1.

    Returns (13, len(rg)): Σψ/Θ, Σ∫u·e_θ dφ, Σψ, σ_rr, σ_θθ, σ_rθ (each Σ∫…dφ/Θ),
    and Σψ·1 again for counts; velocity profile = row1/row2.  Rows ``K_RHO..K_YY``
    hold the sums for the kinetic stress, with ρ_i = m_i/A^i and the centre
    velocity v_i, each Σ∫…dφ/Θ like the contact stress: ρ_i, ρ_i v_i·e_r,
    ρ_i v_i·e_θ, and the rr, rθ, θθ components of ρ_i v_i ⊗ v_i.
    """
    m = rg.shape[0]
    h = rg[1] - rg[0]
    out = np.zeros((N_ROWS, m))
    for i in range(nf):
        ri = math.sqrt(x[i] * x[i] + y[i] * y[i])
        th = math.atan2(y[i], x[i])
        Ri = rad[i]
        vth = -vx[i] * math.sin(th) + vy[i] * math.cos(th)
        vr = vx[i] * math.cos(th) + vy[i] * math.sin(th)
        rho = mass[i] / (math.pi * Ri * Ri)
        kxx = rho * vx[i] * vx[i]
        kxy = rho * vx[i] * vy[i]
        kyy = rho * vy[i] * vy[i]
        sxx = sig[i, 0]
        sxy = 0.5 * (sig[i, 1] + sig[i, 2])
        syy = sig[i, 3]
        c2t = math.cos(2 * th)
        s2t = math.sin(2 * th)
        lo, hi = grid_range(ri, Ri, rg[0], h, m)
        for k in range(lo, hi + 1):
            r = rg[k]
            psi = intercept_angle(r, ri, Ri)
            if psi == 0.0:
                continue
            sh = math.sin(0.5 * psi)
            sp = math.sin(psi)
            # ∫ v_i·e_θ dφ = 2 sin(ψ/2) v_θ,i ;  spin part ∫ ω (r − r_i cos(φ−θ_i)) dφ
            vint = 2.0 * sh * vth
            if rigid:
                vint += w[i] * (r * psi - 2.0 * ri * sh)
            cc = 0.5 * psi + 0.5 * c2t * sp        # ∫ cos²φ
            ss = 0.5 * psi - 0.5 * c2t * sp        # ∫ sin²φ
            sc = 0.5 * s2t * sp                     # ∫ sin φ cos φ
            out[R_PHI, k] += psi / theta
            out[R_FLOW, k] += vint
            out[R_WEIGHT, k] += psi
            out[R_RR, k] += (sxx * cc + 2.0 * sxy * sc + syy * ss) / theta
            out[R_TT, k] += (sxx * ss - 2.0 * sxy * sc + syy * cc) / theta
            out[R_RT, k] += ((syy - sxx) * sc + sxy * (cc - ss)) / theta
            out[R_COUNT, k] += 1.0
            out[K_RHO, k] += rho * psi / theta
            out[K_M1, k] += rho * 2.0 * sh * vr / theta
            out[K_M2, k] += rho * 2.0 * sh * vth / theta
            out[K_11, k] += (kxx * cc + 2.0 * kxy * sc + kyy * ss) / theta
            out[K_12, k] += ((kyy - kxx) * sc + kxy * (cc - ss)) / theta
            out[K_22, k] += (kxx * ss - 2.0 * kxy * sc + kyy * cc) / theta
    return out


@nb.njit(cache=True)
def radial_displacement_sums(rg, nf, x, y, gid, px, py, rad, theta, out):
    """Add one snapshot interval of the displacement flow to ``out`` (2, len(rg)).

    For each flowing grain i (grain number ``gid[i]`` in the previous positions ``px, py``):
    its turn Δθ_i about the axis since the previous snapshot, unwrapped across the seam (the
    multiple of Θ nearest to the raw turn is removed, so |Δθ_i| < Θ/2 is required), and its
    mean distance r̄_i = (r_prev + r_now)/2 from the axis; with ψ_i(r) at r̄_i::

        out[0] += ψ_i(r),    out[1] += 2 sin(ψ_i/2) r̄_i Δθ_i

    Over the intervals of a block, ``Σ out[1] / (Δt Σ out[0])`` is the time mean of Eq. 7
    with the centre velocity, in which each grain's velocity is integrated exactly (its
    displacement) instead of sampled at the snapshots.  ``px, py`` are then set to the
    current positions.
    """
    m = rg.shape[0]
    h = rg[1] - rg[0]
    for i in range(nf):
        g = gid[i]
        xa, ya = px[g], py[g]
        xb, yb = x[i], y[i]
        dth = math.atan2(xa * yb - ya * xb, xa * xb + ya * yb)
        dth -= theta * math.floor(dth / theta + 0.5)
        ri = 0.5 * (math.sqrt(xa * xa + ya * ya) + math.sqrt(xb * xb + yb * yb))
        px[g] = xb
        py[g] = yb
        Ri = rad[i]
        lo, hi = grid_range(ri, Ri, rg[0], h, m)
        for k in range(lo, hi + 1):
            psi = intercept_angle(rg[k], ri, Ri)
            if psi == 0.0:
                continue
            out[0, k] += psi
            out[1, k] += 2.0 * math.sin(0.5 * psi) * ri * dth


@nb.njit(cache=True)
def strip_displacement_sums(yg, nf, x, y, gid, px, py, rad, length, out):
    """Add one snapshot interval of the displacement flow to ``out`` (2, len(yg)).

    The planar form of :func:`radial_displacement_sums`: each flowing grain's displacement
    Δx_i along the flow since the previous snapshot (less the multiple of the period
    ``length`` nearest to it, so |Δx_i| < length/2 is required) and its chord c_i(y) at the
    mean height ȳ_i::

        out[0] += c_i(y),    out[1] += c_i(y) Δx_i

    ``Σ out[1] / (Δt Σ out[0])`` over a block is the time mean of v_x(y) (centre velocity).
    ``px, py`` are then set to the current positions.
    """
    m = yg.shape[0]
    h = yg[1] - yg[0]
    for i in range(nf):
        g = gid[i]
        dx = x[i] - px[g]
        dx -= length * math.floor(dx / length + 0.5)
        yi = 0.5 * (y[i] + py[g])
        px[g] = x[i]
        py[g] = y[i]
        r = rad[i]
        lo, hi = grid_range(yi, r, yg[0], h, m)
        for k in range(lo, hi + 1):
            dy = yg[k] - yi
            c2 = r * r - dy * dy
            if c2 <= 0.0:
                continue
            c = 2.0 * math.sqrt(c2)
            out[0, k] += c
            out[1, k] += c * dx




def kinetic_stress(sums):
    """Kinetic (streaming) stress from summed rows ``K_RHO..K_22`` (any leading axes).

    σ^k_αβ = ⟨ρ v_α v_β⟩ − ⟨ρ v_α⟩⟨ρ v_β⟩/⟨ρ⟩, the momentum flux of the velocity
    fluctuations about the mass-weighted mean flow of the same sums (compression
    positive, like the contact stress).  The sums may run over any number of
    snapshots: the common factor cancels in the ratio and is divided out by the
    caller.  Returns (k11, k12, k22); NaN-free (0 where no grain is).
    """
    s = np.asarray(sums, float)
    rho = s[..., K_RHO, :]
    safe = np.where(rho > 0, rho, 1.0)
    m1, m2 = s[..., K_M1, :], s[..., K_M2, :]
    k11 = np.where(rho > 0, s[..., K_11, :] - m1 * m1 / safe, 0.0)
    k12 = np.where(rho > 0, s[..., K_12, :] - m1 * m2 / safe, 0.0)
    k22 = np.where(rho > 0, s[..., K_22, :] - m2 * m2 / safe, 0.0)
    return k11, k12, k22
