"""ngf.measure.cg: the weights against quadrature, the profile sums against exact identities
(contact sums, rigid motions, momenta), the displacement flow, and old checkpoints' rows."""
import math
import pickle

import numpy as np
import pytest

from conftest import CELL, forces, packed
from ngf.dem import AnnularCell, PlanarCell
from ngf.measure import cg
from ngf.measure.cg import (ANNULAR, FLOW, K_AA, K_AF, K_FF, K_MA, K_MF, K_RHO, PHI, PLANAR, T_AA, T_AF,
                            T_FF, WEIGHT)
from ngf.measure.profiles import grain_stress, kinetic_stress
from ngf.measure.radial import shear_rate_polar

H = 0.002


# -- the weights: moments of the intercept against quadrature -------------------------------
def quad_chord(q, qi, R, n=200001):
    """The chord's moments by the midpoint rule along the line y = q (δ ≡ 0)."""
    half = math.sqrt(max(R * R - (q - qi) ** 2, 0.0))
    s = (np.arange(n) + 0.5) / n * 2 * half - half
    ds = 2 * half / n
    lever = -(q - qi) * np.ones_like(s)             # (ẑ × (x − x_i))·x̂ = −(y − y_i)
    return 2 * half, 2 * half, 2 * half, 0.0, lever.sum() * ds


def quad_arc(q, qi, R, n=200001):
    """The arc's moments by the midpoint rule over the angle, the points inside the disk."""
    span = math.pi if qi <= R else 1.1 * math.asin(R / qi)           # the disk's angular extent
    phi = (np.arange(n) + 0.5) / n * 2 * span - span                # δ, from the grain's direction
    inside = (q * np.cos(phi) - qi) ** 2 + (q * np.sin(phi)) ** 2 < R * R
    d = phi[inside]
    dphi = 2 * span / n
    lever = q - qi * np.cos(d)                      # (x − x_i)·e_r(φ)
    return (inside.sum() * dphi, np.cos(d).sum() * dphi, (np.cos(d) ** 2).sum() * dphi,
            (np.sin(d) ** 2).sum() * dphi, lever.sum() * dphi)


@pytest.mark.parametrize("weight, quad, cases", [
    (cg.chord, quad_chord, [(3.0, 3.2, 0.5), (1.0, 0.55, 0.45), (7.0, 7.0, 0.6)]),
    (cg.arc, quad_arc, [(12.0, 12.3, 0.5), (10.2, 10.6, 0.45), (25.0, 25.0, 0.6), (0.4, 0.3, 0.5)]),
])
def test_weights_are_the_moments_of_the_intercept(weight, quad, cases):
    for q, qi, R in cases:
        got = np.array(weight(q, qi, R))
        ref = np.array(quad(q, qi, R))
        assert got[0] > 0
        np.testing.assert_allclose(got, ref, rtol=1e-4, atol=1e-6 * got[0])
    assert weight(5.0, 5.0 + 0.51, 0.5) == (0.0, 0.0, 0.0, 0.0, 0.0)          # the line misses


def test_frames_are_orthonormal_and_right_handed_or_the_planar_reflection():
    for frame, x, y in ((cg.annular_frame, 3.0, 4.0), (cg.annular_frame, -1.0, 0.2), (cg.planar_frame, 2.0, 5.0)):
        q, ax, ay, fx, fy = frame(x, y)
        assert ax * ax + ay * ay == pytest.approx(1) and fx * fx + fy * fy == pytest.approx(1)
        assert ax * fx + ay * fy == pytest.approx(0, abs=1e-15)
    assert cg.annular_frame(3.0, 4.0)[:3] == pytest.approx((5.0, 0.6, 0.8))   # q = r, e_a = e_r
    assert cg.annular_frame(3.0, 4.0)[1] * cg.annular_frame(3.0, 4.0)[4] > 0   # e_r × e_θ = +ẑ
    assert cg.planar_frame(2.0, 5.0) == (5.0, 0.0, 1.0, 1.0, 0.0)             # q = y, e_a = ŷ, e_f = x̂


# -- the profile sums: exact identities ---------------------------------------------------------
def touching(sim):
    """(a, b, slot) of every pair of the list that carries a force."""
    nl = sim.nl
    for a in range(sim.st.n):
        for k in range(nl.start[a], nl.start[a + 1]):
            if nl.fn[k] != 0 or nl.ft[k] != 0:
                yield a, nl.nbr[k], k


def sums(geometry, sim, vx, vy, w, sig, grid):
    st = sim.st
    norm = sim.cell.width if geometry is PLANAR else sim.cell.theta
    return geometry.sums(grid, st.n_flow, st.x, st.y, st.rad_final, vx, vy, w, sig, st.mass, norm, True)


def test_rigid_rotation_gives_omega_r_and_no_shear():
    sim = packed(AnnularCell(**CELL))
    st = sim.st
    om = 0.37
    rg = np.arange(10.0, 32.0, 0.05)
    s = sums(ANNULAR, sim, -om * st.y, om * st.x, np.full(st.n, om), np.zeros((st.n, 4)), rg)
    has = s[WEIGHT] > 1e-6
    assert has.sum() > 300
    v = s[FLOW][has] / s[WEIGHT][has]
    np.testing.assert_allclose(v, om * rg[has], rtol=1e-10)
    gd = shear_rate_polar(rg[has], v)
    assert np.max(np.abs(gd[5:-5])) < 1e-9


def test_planar_rigid_motion_and_uniform_flow():
    """Centre velocities and spins of a translation plus a rigid rotation Ω about y_0,
    v_x = U − Ω (y − y_0), ω = Ω: the rigid-body field along every chord is that motion's,
    so v_x(y) = U − Ω (y − y_0) exactly."""
    sim = packed(PlanarCell(V=1.0, gap=12, width=12, exclude=2))
    st = sim.st
    U, om, y0 = 0.7, 0.05, 6.0
    vx = U - om * (st.y - y0)
    yg = np.arange(0.0, 14.0, 0.05)
    s = sums(PLANAR, sim, vx, np.zeros(st.n), np.full(st.n, om), np.zeros((st.n, 4)), yg)
    has = s[WEIGHT] > 1e-6
    np.testing.assert_allclose(s[FLOW][has] / s[WEIGHT][has], U - om * (yg[has] - y0), rtol=1e-10)
    np.testing.assert_allclose(s[PHI], s[WEIGHT] / sim.cell.width, rtol=1e-15)


def test_grain_stresses_sum_to_contact_dyadics_planar():
    cell = PlanarCell(V=1.0, gap=12, width=12, exclude=2)
    sim = packed(cell)
    st, nl = sim.st, sim.nl
    forces(sim)
    sig = grain_stress(st.x, st.y, st.rad, st.rad_final, nl.start, nl.nbr, nl.img, nl.fn, nl.ft, sim.p)
    area = math.pi * st.rad_final ** 2
    tot = (area[:, None] * sig).sum(0)
    # Σ_contacts F ⊗ (x_a − x_b), F on a
    ref = np.zeros(4)
    seam = 0
    for a, b, k in touching(sim):
        dx = st.x[a] - (st.x[b] + nl.img[k] * cell.width)
        dy = st.y[a] - st.y[b]
        seam += nl.img[k] != 0
        dist = math.hypot(dx, dy)
        nx, ny = dx / dist, dy / dist
        Fx = nl.fn[k] * nx - nl.ft[k] * ny
        Fy = nl.fn[k] * ny + nl.ft[k] * nx
        ref += [Fx * dx, Fx * dy, Fy * dx, Fy * dy]
    assert seam > 0
    np.testing.assert_allclose(tot, ref, rtol=1e-12, atol=1e-9)
    # and the chord-weighted profiles integrate back to it (wall grains carry stress too: all summed)
    yg = np.arange(-2.0, st.y.max() + 2.0, H)
    prof = PLANAR.sums(yg, st.n, st.x, st.y, st.rad_final, st.vx, st.vy, st.w, sig, st.mass, cell.width, True)
    integ = prof[[T_FF, T_AF, T_AA]].sum(axis=1) * H * cell.width          # xx, xy, yy
    np.testing.assert_allclose(integ, [tot[0], 0.5 * (tot[1] + tot[2]), tot[3]], rtol=2e-4)


def test_annular_stress_trace_integrates_to_contact_sum():
    cell = AnnularCell(**CELL)
    sim = packed(cell)
    st, nl = sim.st, sim.nl
    forces(sim)
    sig = grain_stress(st.x, st.y, st.rad, st.rad_final, nl.start, nl.nbr, nl.img, nl.fn, nl.ft, sim.p)
    area = math.pi * st.rad_final ** 2
    nf = st.n_flow
    tr = np.sum(area[:nf] * (sig[:nf, 0] + sig[:nf, 3]))
    rg = np.arange(8.0, 35.0, H)
    s = sums(ANNULAR, sim, st.vx, st.vy, st.w, sig, rg)
    integ = cell.theta * np.sum((s[T_AA] + s[T_FF]) * rg) * H
    assert integ == pytest.approx(tr, rel=2e-4)
    # ... and the grain sum is the contact sum F·l (a rotation invariant), seam pairs included
    ref = 0.0
    for a, b, k in touching(sim):
        ang = nl.img[k] * cell.theta
        xb = math.cos(ang) * st.x[b] - math.sin(ang) * st.y[b]
        yb = math.sin(ang) * st.x[b] + math.cos(ang) * st.y[b]
        ref += nl.fn[k] * math.hypot(st.x[a] - xb, st.y[a] - yb)     # F·(x_a − x_b) = F_n |x_a − x_b|
    assert np.sum(area * (sig[:, 0] + sig[:, 3])) == pytest.approx(ref, rel=1e-12)


def test_isotropic_grain_stress_gives_equal_radial_and_hoop_stress():
    sim = packed(AnnularCell(**CELL))
    st = sim.st
    p = np.random.default_rng(0).uniform(0.5, 2.0, st.n)
    sig = np.zeros((st.n, 4))
    sig[:, 0] = p
    sig[:, 3] = p
    s = sums(ANNULAR, sim, st.vx, st.vy, st.w, sig, np.arange(10.0, 32.0, 0.05))
    assert s[T_AA].max() > 0.5
    np.testing.assert_allclose(s[T_AA], s[T_FF], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(s[T_AF], 0.0, atol=1e-13)


def test_planar_kinetic_sums_integrate_to_grain_momenta():
    sim = packed(PlanarCell(V=1.0, gap=12, width=12, exclude=2))
    st = sim.st
    nf = st.n_flow
    s = sums(PLANAR, sim, st.vx, st.vy, st.w, np.zeros((st.n, 4)), np.arange(-2.0, st.y[:nf].max() + 2.0, H))
    integ = s.sum(axis=1) * H * sim.cell.width
    m, vx, vy = st.mass[:nf], st.vx[:nf], st.vy[:nf]
    ref = [m.sum(), (m * vx).sum(), (m * vy).sum(), (m * vx * vx).sum(), (m * vx * vy).sum(), (m * vy * vy).sum()]
    np.testing.assert_allclose(integ[[K_RHO, K_MF, K_MA, K_FF, K_AF, K_AA]], ref, rtol=2e-4)
    # one bin holding everything: Σ m (v − v_cm) ⊗ (v − v_cm), the kinetic stress of the centre of mass frame
    kyy, kxy, kxx = kinetic_stress(integ[:, None])
    vcx, vcy = (m * vx).sum() / m.sum(), (m * vy).sum() / m.sum()
    np.testing.assert_allclose([kxx[0], kxy[0], kyy[0]],
                               [(m * (vx - vcx) ** 2).sum(), (m * (vx - vcx) * (vy - vcy)).sum(),
                                (m * (vy - vcy) ** 2).sum()], rtol=1e-3)


def test_planar_kinetic_stress_is_galilean_invariant_and_zero_for_uniform_flow():
    sim = packed(PlanarCell(V=1.0, gap=12, width=12, exclude=2))
    st = sim.st
    yg = np.arange(-2.0, st.y[:st.n_flow].max() + 2.0, H)
    zero = np.zeros((st.n, 4))
    k = np.array(kinetic_stress(sums(PLANAR, sim, st.vx, st.vy, st.w, zero, yg)))
    k2 = np.array(kinetic_stress(sums(PLANAR, sim, st.vx + 3.7, st.vy - 1.1, st.w, zero, yg)))
    scale = np.abs(k).max()
    assert scale > 0.01
    np.testing.assert_allclose(k2, k, atol=1e-9 * 100 * scale)
    k0 = kinetic_stress(sums(PLANAR, sim, np.full(st.n, 2.5), np.full(st.n, -0.4), st.w, zero, yg))
    assert np.abs(np.array(k0)).max() < 1e-9
    assert (k[0] + k[2]).min() > -1e-12           # the trace is the kinetic energy density


def test_annular_kinetic_sums_integrate_to_mass_and_energy_in_the_right_components():
    cell = AnnularCell(**CELL)
    sim = packed(cell)
    st = sim.st
    nf = st.n_flow
    rg = np.arange(8.0, 35.0, H)
    zero = np.zeros((st.n, 4))
    s = sums(ANNULAR, sim, st.vx, st.vy, st.w, zero, rg)
    m = st.mass[:nf]
    integ = lambda row: cell.theta * np.sum(row * rg) * H  # noqa: E731
    assert integ(s[K_RHO]) == pytest.approx(m.sum(), rel=2e-4)
    assert integ(s[K_AA] + s[K_FF]) == pytest.approx((m * (st.vx[:nf] ** 2 + st.vy[:nf] ** 2)).sum(), rel=2e-4)
    # a purely radial velocity field puts its momentum and its flux in the radial components
    th = np.arctan2(st.y, st.x)
    u = 0.8
    s_r = sums(ANNULAR, sim, u * np.cos(th), u * np.sin(th), st.w * 0, zero, rg)
    assert integ(s_r[K_MA]) > 0.99 * u * m.sum() and abs(integ(s_r[K_MF])) < 1e-9
    assert integ(s_r[K_AA]) > 0.99 * u * u * m.sum()
    assert integ(s_r[K_FF]) < 0.01 * u * u * m.sum()


def test_a_thin_ring_far_out_is_a_strip():
    """Composition: the same grains, far from the axis in a thin sector, seen by the rings
    and by strips of the same packing unrolled (x = r θ, y = r): the fields agree to the
    curvature, O(d / r)."""
    rng = np.random.default_rng(4)
    n, r0, L = 300, 2000.0, 30.0
    s_ = rng.uniform(0, L, n)
    q = rng.uniform(r0 - 5, r0 + 5, n)
    rad = rng.uniform(0.4, 0.6, n)
    mass = np.pi * rad ** 2
    vf, va, w = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    sig = rng.normal(size=(n, 4))
    theta = L / r0
    th = s_ / r0
    c, sn = np.cos(th), np.sin(th)
    x, y = q * c, q * sn
    vx, vy = va * c - vf * sn, va * sn + vf * c                  # e_a = e_r, e_f = e_θ
    # the strips' tensor (xx, xy, yy) = (ff, af, aa); the ring's, T_aa e_r e_r + T_af (e_r e_θ + e_θ e_r) + T_ff e_θ e_θ
    sff, saf, saa = sig[:, 0], 0.5 * (sig[:, 1] + sig[:, 2]), sig[:, 3]
    gxx = saa * c * c - 2 * saf * c * sn + sff * sn * sn
    gxy = (saa - sff) * c * sn + saf * (c * c - sn * sn)
    gyy = saa * sn * sn + 2 * saf * c * sn + sff * c * c
    ring_sig = np.stack([gxx, gxy, gxy, gyy], axis=1)
    grid = np.arange(r0 - 4, r0 + 4, 0.05)
    a = ANNULAR.sums(grid, n, x, y, rad, vx, vy, w, ring_sig, mass, theta, True)
    b = PLANAR.sums(grid, n, s_, q, rad, vf, va, -w, sig, mass, L, True)
    # angle ψ and chord c: ψ r = c; per unit line the two agree
    scale = np.abs(b).max(axis=1, keepdims=True)
    a_per_length = a.copy()
    a_per_length[[WEIGHT, FLOW]] *= grid
    np.testing.assert_allclose(a_per_length / scale, b / scale, atol=5e-3)


# -- the displacement flow ----------------------------------------------------------------------
def test_displacement_flow_of_a_rigid_rotation_is_exact_across_the_seam():
    """Grains turning rigidly at Ω, some across the seam between snapshots: the displacement
    flow is Ω r to rounding, however the grains were wrapped."""
    rng = np.random.default_rng(0)
    theta = math.pi / 2
    n = 400
    rr = rng.uniform(12, 28, n)
    th = rng.uniform(0, theta, n)
    rad = rng.uniform(0.4, 0.6, n)
    om, dt = 0.01, 3.0
    x0, y0 = rr * np.cos(th), rr * np.sin(th)
    th1 = th + om * dt
    th1 = np.where(th1 >= theta, th1 - theta, th1)       # wrapped into the sector
    x1, y1 = rr * np.cos(th1), rr * np.sin(th1)
    gid = rng.permutation(n)                              # renumbered since the last snapshot
    px, py = np.empty(n), np.empty(n)
    px[gid], py[gid] = x0, y0
    rg = np.arange(14.0, 26.0, 0.1)
    out = np.zeros((cg.FLOW_ROWS, rg.size))
    ANNULAR.flow_sums(rg, n, x1, y1, gid, px, py, rad, theta, out)
    v = out[1] / (dt * out[0])
    # Eq. 7 with the centre velocity Ω r_i of each grain, written out independently
    cs = (rg[None, :] ** 2 + rr[:, None] ** 2 - rad[:, None] ** 2) / (2 * rr[:, None] * rg[None, :])
    psi = np.where(cs < 1, 2 * np.arccos(np.clip(cs, -1, 1)), 0.0)
    expect = (2 * np.sin(psi / 2) * om * rr[:, None]).sum(0) / psi.sum(0)
    ok = out[0] > 0.5
    np.testing.assert_allclose(v[ok], expect[ok], rtol=1e-9)
    np.testing.assert_allclose(v[ok], om * rg[ok], rtol=0.03)          # ≈ Ω r
    np.testing.assert_array_equal(px[gid], x1)            # reference positions now the current ones


def test_planar_displacement_flow_of_a_uniform_shear_is_exact_across_the_period():
    rng = np.random.default_rng(1)
    L, n, dt, gd = 20.0, 500, 2.0, 0.05
    y = rng.uniform(2, 28, n)
    x0 = rng.uniform(0, L, n)
    x1 = np.mod(x0 + gd * y * dt, L)
    rad = np.full(n, 0.5)
    px, py = x0.copy(), y.copy()
    yg = np.arange(4.0, 26.0, 0.1)
    out = np.zeros((cg.FLOW_ROWS, yg.size))
    PLANAR.flow_sums(yg, n, x1, y, np.arange(n), px, py, rad, L, out)
    v = out[1] / (dt * out[0])
    ok = out[0] > 1.0
    # chord-weighted mean of γ̇ y_i over the grains at height y: γ̇ y up to the width of a chord
    np.testing.assert_allclose(v[ok], gd * yg[ok], atol=gd * 0.5)
    assert np.polyfit(yg[ok], v[ok], 1)[0] == pytest.approx(gd, rel=0.02)


# -- checkpoints made before the composed coarse-graining ---------------------------------------
# the 13 rows of the samplers' sums before ngf.measure.cg, as they were documented
OLD_PLANAR = ("phi", "flow", "v_y", "weight", "xx", "xy", "yy", "rho", "rho v_x", "rho v_y", "kxx", "kxy", "kyy")
OLD_ANNULAR = ("phi", "flow", "weight", "rr", "tt", "rt", "count", "rho", "rho v_r", "rho v_t", "krr", "krt", "ktt")
NEW_NAMES = {"planar": {"phi": PHI, "flow": FLOW, "weight": WEIGHT, "xx": T_FF, "xy": T_AF, "yy": T_AA,
                        "rho": K_RHO, "rho v_x": K_MF, "rho v_y": K_MA, "kxx": K_FF, "kxy": K_AF, "kyy": K_AA},
             "annular": {"phi": PHI, "flow": FLOW, "weight": WEIGHT, "rr": T_AA, "tt": T_FF, "rt": T_AF,
                         "rho": K_RHO, "rho v_r": K_MA, "rho v_t": K_MF, "krr": K_AA, "krt": K_AF, "ktt": K_FF}}


@pytest.mark.parametrize("kind, old", [("planar", OLD_PLANAR), ("annular", OLD_ANNULAR)])
def test_old_checkpoints_block_sums_are_put_in_the_new_rows(kind, old):
    from ngf.dem.output import SAMPLERS, _Block

    smp = SAMPLERS[kind].__new__(SAMPLERS[kind])
    new = np.random.default_rng(0).normal(size=(cg.N_ROWS, 5))
    blk = _Block(13, 5, 2)
    for j, name in enumerate(old):
        blk.sums[j] = new[NEW_NAMES[kind][name]] if name in NEW_NAMES[kind] else np.nan
    cur = _Block(cg.N_ROWS, 5, 2)
    cur.sums[:] = new
    smp.__dict__.update({"blocks": [blk], "cur": cur, "sim": None})
    back = pickle.loads(pickle.dumps(smp))
    np.testing.assert_array_equal(back.blocks[0].sums, new)
    np.testing.assert_array_equal(back.cur.sums, new)               # already in the new rows
