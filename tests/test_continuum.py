"""NGF solvers: exact solutions, convergence order, limits, scipy reference, root-find."""
import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.special import i0, i1, k0, k1

from ngf.continuum import (solve_annular, solve_annular_profile, solve_annular_velocity,
                           solve_fluidity, solve_planar)
from ngf.errors import ParameterError
from ngf.rheology import LocalRheology

# Table 2 rows (mu_surf = 0.4, 0.8, 0): A, mu_s, mu0, b, C
ROW_04 = (0.80, 0.265, 0.270, 1.45, 0.025)
ROW_08 = (0.84, 0.290, 0.300, 1.50, 0.014)
ROW_00 = (1.05, 0.106, 0.160, 1.25, 0.011)


def rheo(row):
    return LocalRheology(*row[1:])


# ---------------------------------------------------------------- exact solutions
R, RO, XI, GL = 25.0, 75.0, 4.0, 0.3


def bessel_dirichlet(gR, gRo):
    M = np.array([[i0(R / XI), k0(R / XI)], [i0(RO / XI), k0(RO / XI)]])
    c = np.linalg.solve(M, [gR - GL, gRo - GL])
    return lambda r: GL + c[0] * i0(r / XI) + c[1] * k0(r / XI)


def bessel_neumann(sR, sRo):
    # d I0(r/xi)/dr = I1/xi, d K0(r/xi)/dr = -K1/xi
    M = np.array([[i1(R / XI), -k1(R / XI)], [i1(RO / XI), -k1(RO / XI)]]) / XI
    c = np.linalg.solve(M, [sR, sRo])
    return lambda r: GL + c[0] * i0(r / XI) + c[1] * k0(r / XI)


def _errors(bc, geometry, ns):
    errs = []
    for n in ns:
        x = np.linspace(R, RO, n)
        k = np.full(n, XI ** -2)
        gl = np.full(n, GL)
        if geometry == "annular":
            exact = bessel_dirichlet(1.0, 0.1) if bc == "dirichlet" else bessel_neumann(-0.2, -0.01)
        else:  # planar: g = GL + c1 cosh((x-R)/xi) + c2 sinh((x-R)/xi)
            L = RO - R
            if bc == "dirichlet":
                c1 = 1.0 - GL
                c2 = (0.1 - GL - c1 * np.cosh(L / XI)) / np.sinh(L / XI)
            else:
                c2 = -0.2 * XI
                c1 = (-0.01 * XI - c2 * np.cosh(L / XI)) / np.sinh(L / XI)
            exact = lambda r: GL + c1 * np.cosh((r - R) / XI) + c2 * np.sinh((r - R) / XI)  # noqa: E731
        if bc == "dirichlet":
            g, st = solve_fluidity(x, k, gl, geometry, bc, wall_values=(1.0, 0.1))
        else:
            g, st = solve_fluidity(x, k, gl, geometry, bc, wall_slopes=(-0.2, -0.01))
        assert st == 0
        errs.append(np.max(np.abs(g - exact(x))))
    return np.array(errs)


@pytest.mark.parametrize("geometry", ["annular", "planar"])
@pytest.mark.parametrize("bc", ["dirichlet", "neumann"])
def test_exact_solution_second_order(bc, geometry):
    """Constant g_loc and xi: g = g_loc + c1 I0(r/xi) + c2 K0(r/xi) (annulus)."""
    errs = _errors(bc, geometry, [51, 101, 201, 401, 801])
    order = np.log2(errs[:-1] / errs[1:])
    assert np.all(abs(order[-2:] - 2.0) < 0.1), order
    assert errs[-1] < 1e-5 * GL * 30


def test_exact_solution_default_walls_is_trivial():
    """With g_loc uniform and the default walls (g = g_loc / g' = 0) the solution is g_loc."""
    x = np.linspace(R, RO, 300)
    for bc in ("dirichlet", "neumann"):
        g, st = solve_fluidity(x, np.full(300, 0.1), np.full(300, GL), "annular", bc)
        np.testing.assert_allclose(g, GL, rtol=1e-12)


# ---------------------------------------------------------------- limits
@pytest.mark.parametrize("bc", ["dirichlet", "neumann"])
def test_A_to_zero_gives_local(bc):
    loc = rheo(ROW_04)
    devs = []
    for A in (1e-2, 1e-3, 1e-4, 1e-6):
        s = solve_annular(25, 75, 0.4, loc, A, bc=bc, n=2001)
        assert s.success
        devs.append(np.max(np.abs(s.g - s.g_loc)) / np.max(s.g_loc))
    assert np.all(np.diff(devs) < 0), devs
    assert devs[-1] < 1e-7
    # and the nonlocal effect is real at the published A
    s = solve_annular(25, 75, 0.4, loc, 0.8, bc=bc)
    assert np.max(np.abs(s.g - s.g_loc)) / np.max(s.g_loc) > 0.05


@pytest.mark.parametrize("bc", ["dirichlet", "neumann"])
@pytest.mark.parametrize("mu", [0.28, 0.35, 0.6])
def test_planar_uniform_mu_is_local(bc, mu):
    loc = rheo(ROW_04)
    s = solve_planar(50.0, mu, loc, 0.8, bc=bc)
    assert s.success
    gl = loc.I(mu) / mu
    np.testing.assert_allclose(s.g_loc, gl, rtol=1e-15)
    np.testing.assert_allclose(s.g, gl, rtol=1e-10)
    np.testing.assert_allclose(s.I, loc.I(mu), rtol=1e-10)
    # v = gdot y, v(0) = 0
    np.testing.assert_allclose(s.v, gl * mu * s.y, rtol=1e-9, atol=1e-14)


def test_planar_nonuniform_mu_spreads_fluidity():
    loc = rheo(ROW_04)
    s = solve_planar(50.0, lambda y: 0.3 + 0.002 * (y - 25.0), loc, 0.8)
    assert s.success and s.info["geometry"] == "planar"
    # below yield (y < 7.5) there is no local flow, but fluidity spreads in
    creep = (s.y > 3) & (s.y < 7.0)
    assert np.all(s.g_loc[creep] == 0) and np.all(s.g[creep] > 0)


def test_singular_neumann_reports_status():
    loc = rheo(ROW_04)
    s = solve_planar(50.0, loc.mu_s, loc, 0.8, bc="neumann")
    assert s.status == -1 and not s.success and "singular" in s.message


# ---------------------------------------------------------------- scipy reference
@pytest.mark.parametrize("bc", ["dirichlet", "neumann"])
def test_agrees_with_solve_bvp(bc):
    A, loc = ROW_04[0], rheo(ROW_04)
    Rr, Ro, muw = 25.0, 75.0, 0.4
    s = solve_annular(Rr, Ro, muw, loc, A, bc=bc)
    assert s.status == 0

    def coef(r):
        mu = muw * (Rr / r) ** 2
        I = loc.I(mu)
        return np.abs(mu - loc.mu_s) / A ** 2, np.where(I > 0, I / mu, 0.0)

    def fun(r, y):  # y = (g, r g')
        k, gl = coef(r)
        return np.vstack([y[1] / r, r * k * (y[0] - gl)])

    gw = coef(np.array([Rr, Ro]))[1]

    def bcs(ya, yb):
        if bc == "dirichlet":
            return np.array([ya[0] - gw[0], yb[0] - gw[1]])
        return np.array([ya[1], yb[1]])

    x = np.linspace(Rr, Ro, 2001)
    ref = solve_bvp(fun, bcs, x, np.vstack([coef(x)[1], np.zeros_like(x)]), tol=1e-8,
                    max_nodes=100000)
    assert ref.status == 0
    g_ref = ref.sol(s.r)[0]
    m = s.I > 1e-6
    assert m.sum() > 100
    rel = np.abs(s.g[m] - g_ref[m]) / g_ref[m]
    assert rel.max() < 1e-4, rel.max()


# ---------------------------------------------------------------- default grid
@pytest.mark.parametrize("row,Rr,dmu,Afac,bc", [
    (ROW_04, 25, 0.15, 1.0, "dirichlet"), (ROW_08, 100, 0.05, 1.0, "neumann"),
    (ROW_00, 50, 0.4, 0.3, "dirichlet"), (ROW_04, 25, 0.01, 2.0, "neumann"),
])
def test_default_grid_converged(row, Rr, dmu, Afac, bc):
    """Default grid vs the Richardson extrapolation of 2x and 4x refinements."""
    A, loc = row[0] * Afac, rheo(row)
    muw = loc.mu_s + dmu
    s = solve_annular(Rr, 3 * Rr, muw, loc, A, bc=bc)
    assert s.status == 0
    n = s.info["n"]
    f2 = solve_annular(Rr, 3 * Rr, muw, loc, A, bc=bc, n=2 * (n - 1) + 1)
    f4 = solve_annular(Rr, 3 * Rr, muw, loc, A, bc=bc, n=4 * (n - 1) + 1)
    ref = (4 * f4.g[::4] - f2.g[::2]) / 3
    m = s.I > 1e-6
    rel = np.abs(s.g[m] - ref[m]) / ref[m]
    assert rel.max() < 1e-4, rel.max()
    # and against the 4x refined solution alone (no extrapolation)
    assert np.max(np.abs(s.g[m] - f4.g[::4][m]) / f4.g[::4][m]) < 1e-4
    # the refinements converge: the 2x solution is closer than the default one
    assert np.max(np.abs(f2.g[::2][m] - ref[m]) / ref[m]) < rel.max() / 3


# ---------------------------------------------------------------- velocity and outputs
def test_velocity_profile_consistent():
    A, loc = ROW_04[0], rheo(ROW_04)
    s = solve_annular(25, 75, 0.45, loc, A, n=4001)
    assert s.v[-1] == 0.0 and s.V == s.v[0] > 0
    assert np.all(np.diff(s.v) <= 0)
    omega = s.v / s.r
    # gdot = -r d(omega)/dr, second-order centred differences
    dom = (omega[2:] - omega[:-2]) / (s.r[2:] - s.r[:-2])
    gd = -s.r[1:-1] * dom
    np.testing.assert_allclose(gd, s.gdot[1:-1], atol=2e-5 * s.gdot.max())
    np.testing.assert_allclose(s.I, s.g * s.mu, rtol=1e-15)  # P = m = 1
    np.testing.assert_allclose(s.mu, 0.45 * (25 / s.r) ** 2, rtol=1e-15)
    with pytest.raises(ValueError):
        s.g[0] = 1.0  # read-only results


def test_units_P_and_m():
    """I and mu are dimensionless; g scales as sqrt(P/m)."""
    A, loc = ROW_04[0], rheo(ROW_04)
    a = solve_annular(25, 75, 0.45, loc, A, n=1001)
    b = solve_annular(25, 75, 0.45, loc, A, n=1001, P=4.0, m=0.25)
    np.testing.assert_allclose(b.g, 4.0 * a.g, rtol=1e-12)
    np.testing.assert_allclose(b.I, a.I, rtol=1e-12)
    c = solve_annular(50, 150, 0.45, loc, A, n=1001, d=2.0)  # d = 2: the same cell in grain units
    np.testing.assert_allclose(c.g, a.g, rtol=1e-10)  # a rate: no length in it (2D)
    np.testing.assert_allclose(c.v, 2.0 * a.v, rtol=1e-10, atol=1e-300)


def test_general_profile_matches_torque_law():
    A, loc = ROW_04[0], rheo(ROW_04)
    s = solve_annular(25, 75, 0.4, loc, A, n=2001)
    same = solve_annular_profile(s.r, s.mu, loc, A, n=2001)
    np.testing.assert_array_equal(same.g, s.g)
    # a measured-like profile on a coarse grid, interpolated onto the solver grid
    r = np.linspace(25, 75, 1001)
    p = solve_annular_profile(r, 0.4 * (25 / r) ** 2, loc, A, n=2001)
    m = s.I > 1e-6
    assert np.max(np.abs(p.g[m] / s.g[m] - 1)) < 1e-3
    # pressure profile: uniform array equals scalar
    q = solve_annular_profile(r, 0.4 * (25 / r) ** 2, loc, A, P=np.ones_like(r), n=2001)
    np.testing.assert_allclose(q.g, p.g, rtol=1e-14)


# ---------------------------------------------------------------- root-find
@pytest.mark.parametrize("V,bc", [(2.5, "dirichlet"), (0.05, "dirichlet"), (2.5, "neumann")])
def test_velocity_root_find(V, bc):
    A, loc = ROW_04[0], rheo(ROW_04)
    s = solve_annular_velocity(50, 150, V, loc, A, bc=bc)
    assert s.status == 0 and s.success
    assert abs(s.V - V) <= 1e-6 * V
    muw = s.info["mu_wall"]
    assert muw > loc.mu_s
    # an independent solve at that mu_wall on the same grid gives the same wall speed
    again = solve_annular(50, 150, muw, loc, A, bc=bc, n=s.info["n"])
    assert abs(again.V - V) <= 1e-6 * V
    # and v(R) is increasing in mu_wall
    assert solve_annular(50, 150, muw * 1.01, loc, A, bc=bc, n=s.info["n"]).V > V


def test_velocity_root_find_unreachable():
    loc = rheo(ROW_04)
    s = solve_annular_velocity(25, 75, 1e6, loc, 0.8, mu_max=0.5)
    assert s.status == 2 and not s.success and "V" in s.message


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw,name", [
    (dict(A=0.0), "A"), (dict(A=-1.0), "A"), (dict(A=float("nan")), "A"),
    (dict(mu_wall=0.0), "mu_wall"), (dict(mu_wall=float("inf")), "mu_wall"),
    (dict(Ro=25.0), "Ro"), (dict(Ro=10.0), "Ro"), (dict(R=-1.0), "R"),
    (dict(bc="robin"), "bc"), (dict(n=2), "n"), (dict(n=10.5), "n"), (dict(P=0.0), "P"),
])
def test_bad_input(kw, name):
    args = dict(R=25.0, Ro=75.0, mu_wall=0.4, rheology=rheo(ROW_04), A=0.8)
    args.update(kw)
    with pytest.raises(ParameterError) as exc:
        solve_annular(**args)
    msg = str(exc.value)
    assert msg.startswith(name + " ") and "\n" not in msg


def test_bad_rheology_and_profiles():
    with pytest.raises(ParameterError, match="rheology"):
        solve_annular(25, 75, 0.4, object(), 0.8)
    loc = rheo(ROW_04)
    with pytest.raises(ParameterError, match="increasing"):
        solve_annular_profile([25, 24, 30], [0.4, 0.3, 0.2], loc, 0.8)
    with pytest.raises(ParameterError, match="non-finite"):
        solve_annular_profile([25, 26, 30], [0.4, np.nan, 0.2], loc, 0.8)
    with pytest.raises(ParameterError, match="V"):
        solve_annular_velocity(25, 75, -1.0, loc, 0.8)


def test_continuum_calibration_and_measurement_never_import_dem():
    import subprocess
    import sys

    code = ("import sys, ngf.continuum, ngf.calibrate, ngf.rheology, ngf.published, ngf.measure; "
            "print(any(m == 'ngf.dem' or m.startswith('ngf.dem.') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
