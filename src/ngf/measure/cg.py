"""Coarse-graining that composes: geometry × weight × fields (paper Appendix, SPEC §6).

A profile is a set of sums on a uniform grid ``q_k`` of the cell's *across* coordinate q
(planar: the height y; annular: the radius r), each sum running over the grains that the
line q = q_k meets.  Three parts compose, each written once:

**Geometry** — the lines and their frame.  At every point of the line q = q_k the frame is
(e_a, e_f): e_a across the lines (the gradient direction), e_f along them (the flow).  A
geometry gives, for a grain centre, its coordinate q_i and the frame (e_a, e_f) there
(:func:`planar_frame`, :func:`annular_frame`), and, for one snapshot interval of a grain,
its mean coordinate and its displacement along the flow (:func:`planar_step`,
:func:`annular_step`).  Planar strips: the lines y = q, e_a = ŷ and e_f = x̂ everywhere,
measured in length (period L).  Annular rings: the circles r = q, e_a = e_r(φ) and
e_f = e_θ(φ) turning along the circle, measured in angle (period Θ).

**Weight** — how much of grain i lies on the line: the disk's intercept with it (the
paper's weight), as the moments of the frame's turn δ along the intercept, relative to the
frame at the grain's centre (:func:`chord`, :func:`arc`)::

    m0 = ∫ ds,  mc = ∫ cos δ ds,  mcc = ∫ cos² δ ds,  mss = ∫ sin² δ ds,
    spin = ∫ (ẑ × (x − x_i))·e_f ds

Strips: the chord c = 2 sqrt(R_i² − (q − q_i)²), δ ≡ 0, so m0 = mc = mcc = c, mss = 0
and spin = −c (q − q_i).  Rings: the intercepted angle ψ, cos(ψ/2) = (q² + q_i² −
R_i²)/(2 q_i q); m0 = ψ, mc = 2 sin(ψ/2), mcc, mss = (ψ ± sin ψ)/2, spin = q ψ − q_i mc.
The odd moments ∫ sin δ ds vanish, the intercept being symmetric about the grain's centre.

**Fields** — what is summed, from each grain's quantities resolved in the frame at its
centre (the centre velocity v, the spin ω, the contact stress σ^i, ρ_i = m_i/A^i).  A
vector's component along the turning frame integrates to ``v_f mc`` (``v_a mc``), a
symmetric tensor's to ``T_aa mcc + T_ff mss``, ``T_ff mcc + T_aa mss`` and
``T_af (mcc − mss)``.  The rows of the sums (``norm`` = L or Θ, the line's measure)::

    PHI    Σ m0 / norm                     packing fraction (Eq. 7's denominator / norm)
    WEIGHT Σ m0                            the weight of the velocity mean
    FLOW   Σ ∫ u·e_f ds                    u = v + ω ẑ × (x − x_i) (rigid) or v (centre)
    T_AA, T_AF, T_FF   Σ ∫ e·σ^i·e ds / norm          contact stress (Eq. 9)
    K_RHO  Σ ρ_i m0 / norm,   K_MA, K_MF  Σ ρ_i ∫ v·e ds / norm
    K_AA, K_AF, K_FF   Σ ρ_i ∫ (v·e)(v·e) ds / norm   second moments for the kinetic stress

so the velocity profile is FLOW / WEIGHT, and ∫ σ_ab dq · norm = Σ_i A^i σ^i_ab (planar).
The displacement flow (:data:`FLOW_ROWS`) sums, per snapshot interval, m0 and mc Δ_f with
the grain's flow displacement Δ_f at its mean coordinate: Σ mc Δ_f / (Δt Σ m0) over a block
is the time mean of Eq. 7 with the centre velocity, each grain's velocity integrated over
every step instead of sampled at the snapshots.

The loops over grains and grid points (:func:`_sums`, :func:`_flow_sums`) are written once
and compiled for each geometry (:func:`ngf._compile.specialise`), so a new geometry is a
frame, a step and a weight: :data:`PLANAR` and :data:`ANNULAR` are the two instances.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numba as nb
import numpy as np

from ngf._compile import specialise

# the rows of the sums
PHI, WEIGHT, FLOW, T_AA, T_AF, T_FF, K_RHO, K_MA, K_MF, K_AA, K_AF, K_FF = range(12)
N_ROWS = 12
FLOW_ROWS = 2          # the displacement flow: Σ m0, Σ mc Δ_f


@nb.njit(cache=True, inline="always")
def grid_range(centre, half, g0, h, m):
    """Indices [lo, hi] of the grid points g0 + k h (0 ≤ k < m) within ``half`` of ``centre``."""
    lo = int(math.ceil((centre - half - g0) / h))
    hi = int(math.floor((centre + half - g0) / h))
    return max(lo, 0), min(hi, m - 1)


# -- geometries: the coordinate and frame of a grain centre, the flow step --------------------
@nb.njit(cache=True, inline="always")
def planar_frame(x, y):
    """(q, e_a, e_f) of a planar grain centre: its height, ŷ and x̂."""
    return y, 0.0, 1.0, 1.0, 0.0


@nb.njit(cache=True, inline="always")
def annular_frame(x, y):
    """(q, e_a, e_f) of an annular grain centre: its distance r from the axis, e_r and e_θ."""
    r = math.sqrt(x * x + y * y)
    th = math.atan2(y, x)
    c = math.cos(th)
    s = math.sin(th)
    return r, c, s, -s, c


@nb.njit(cache=True, inline="always")
def planar_step(xa, ya, xb, yb, period):
    """Mean height and displacement along x from (xa, ya) to (xb, yb), less the multiple of
    the period nearest to it (so |Δx| < period/2 is required)."""
    dx = xb - xa
    dx -= period * math.floor(dx / period + 0.5)
    return 0.5 * (yb + ya), dx


@nb.njit(cache=True, inline="always")
def annular_step(xa, ya, xb, yb, period):
    """Mean distance r̄ from the axis and arc r̄ Δθ along e_θ from (xa, ya) to (xb, yb); the
    turn Δθ less the multiple of the sector angle ``period`` nearest to it (|Δθ| < Θ/2)."""
    dth = math.atan2(xa * yb - ya * xb, xa * xb + ya * yb)
    dth -= period * math.floor(dth / period + 0.5)
    r = 0.5 * (math.sqrt(xa * xa + ya * ya) + math.sqrt(xb * xb + yb * yb))
    return r, r * dth


# -- weights: the intercept of the line q with the disk (centre q_i, radius R) -----------------
@nb.njit(cache=True, inline="always")
def chord(q, qi, R):
    """(m0, mc, mcc, mss, spin) of the chord of the line y = q through the disk."""
    dq = q - qi
    c2 = R * R - dq * dq
    if c2 <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    c = 2.0 * math.sqrt(c2)
    return c, c, c, 0.0, -c * dq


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


@nb.njit(cache=True, inline="always")
def arc(q, qi, R):
    """(m0, mc, mcc, mss, spin) of the arc of the circle r = q inside the disk, in angle."""
    psi = intercept_angle(q, qi, R)
    if psi == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    mc = 2.0 * math.sin(0.5 * psi)
    sp = math.sin(psi)
    return psi, mc, 0.5 * (psi + sp), 0.5 * (psi - sp), q * psi - qi * mc


# -- the loops, written once; compiled per geometry below -------------------------------------
#: the loops compiled for each geometry by :func:`_geometry`, by the stem of their kernels' names
_LOOPS = {}


def _njit_per_geometry(stem):
    """Register the decorated loop to be compiled as a numba kernel for each geometry: the
    kernel ``<stem>_<geometry>``, the geometry's ``.<stem>`` (:func:`_geometry`, by
    :func:`ngf._compile.specialise`, ``cache=True``), with the geometry's frame, step and
    weight bound; the loop itself is returned as it is (it runs compiled only, as a kernel of
    ``@nb.njit``: so its parameters are positional, the recorder passing them in order)."""
    def register(f):
        _LOOPS[stem] = f
        return f

    return register


@nb.njit(cache=True, inline="always")
def _project(txx, txy, tyy, ax, ay, fx, fy):
    """(T_aa, T_af, T_ff) of the symmetric tensor (txx, txy, tyy) in the frame (e_a, e_f)."""
    taa = ax * (txx * ax + txy * ay) + ay * (txy * ax + tyy * ay)
    taf = ax * (txx * fx + txy * fy) + ay * (txy * fx + tyy * fy)
    tff = fx * (txx * fx + txy * fy) + fy * (txy * fx + tyy * fy)
    return taa, taf, tff


@_njit_per_geometry("sums")
def _sums(grid, nf, x, y, rad, vx, vy, w, sig, mass, norm, rigid):
    """The profile sums (N_ROWS, len(grid)) of grains 0..nf-1 on the uniform ``grid``.

    ``sig``: the grains' contact stress (n, 4: xx, xy, yx, yy; its symmetric part is used),
    ``norm``: the line's measure (L or Θ), ``rigid``: the rigid-body velocity field along the
    intercept (else the centre velocity).  Sums over snapshots stay additive."""
    m = grid.shape[0]
    h = grid[1] - grid[0]
    out = np.zeros((N_ROWS, m))
    for i in range(nf):
        qi, ax, ay, fx, fy = frame(x[i], y[i])
        R = rad[i]
        rho = mass[i] / (math.pi * R * R)
        va = vx[i] * ax + vy[i] * ay
        vf = vx[i] * fx + vy[i] * fy
        taa, taf, tff = _project(sig[i, 0], 0.5 * (sig[i, 1] + sig[i, 2]), sig[i, 3], ax, ay, fx, fy)
        spin = w[i] if rigid else 0.0
        lo, hi = grid_range(qi, R, grid[0], h, m)
        for k in range(lo, hi + 1):
            m0, mc, mcc, mss, lever = weight(grid[k], qi, R)
            if m0 == 0.0:
                continue
            out[PHI, k] += m0 / norm
            out[WEIGHT, k] += m0
            out[FLOW, k] += vf * mc + spin * lever
            out[T_AA, k] += (taa * mcc + tff * mss) / norm
            out[T_AF, k] += taf * (mcc - mss) / norm
            out[T_FF, k] += (tff * mcc + taa * mss) / norm
            rn = rho / norm
            out[K_RHO, k] += rn * m0
            out[K_MA, k] += rn * va * mc
            out[K_MF, k] += rn * vf * mc
            out[K_AA, k] += rn * (va * va * mcc + vf * vf * mss)
            out[K_AF, k] += rn * va * vf * (mcc - mss)
            out[K_FF, k] += rn * (vf * vf * mcc + va * va * mss)
    return out


@_njit_per_geometry("flow_sums")
def _flow_sums(grid, nf, x, y, gid, px, py, rad, period, out):
    """Add one snapshot interval of the displacement flow to ``out`` (FLOW_ROWS, len(grid)).

    Grain i is grain number ``gid[i]`` of the previous positions ``px, py``; with its mean
    coordinate and flow displacement Δ_f from the geometry's step, ``out[0] += m0`` and
    ``out[1] += mc Δ_f``.  ``px, py`` are then set to the current positions."""
    m = grid.shape[0]
    h = grid[1] - grid[0]
    for i in range(nf):
        g = gid[i]
        qi, d = step(px[g], py[g], x[i], y[i], period)
        px[g] = x[i]
        py[g] = y[i]
        R = rad[i]
        lo, hi = grid_range(qi, R, grid[0], h, m)
        for k in range(lo, hi + 1):
            m0, mc, _, _, _ = weight(grid[k], qi, R)
            if m0 == 0.0:
                continue
            out[0, k] += m0
            out[1, k] += mc * d


def _geometry(name, frame, step, weight):
    """The geometry ``name``: its parts and each loop of :data:`_LOOPS` compiled with them
    (``.sums``, ``.flow_sums``: the kernels ``sums_<name>``, ``flow_sums_<name>``)."""
    parts = {"frame": frame, "step": step, "weight": weight}
    loops = {stem: specialise(f, f"{stem}_{name}", **parts) for stem, f in _LOOPS.items()}
    return SimpleNamespace(name=name, **parts, **loops)


#: planar strips y = q with the chord weight; annular rings r = q with the ψ weight
PLANAR = _geometry("planar", planar_frame, planar_step, chord)
ANNULAR = _geometry("annular", annular_frame, annular_step, arc)
GEOMETRIES = {"planar": PLANAR, "annular": ANNULAR}
