"""Kinetic (streaming) stress and the grain-area stress average in runs (the identities of the sums: test_cg)."""
import math

import numpy as np
import pytest

from ngf.dem import AnnularCell, PlanarCell, run
from ngf.errors import ParameterError
from ngf.material import Material
from ngf.measure import planar_bulk, radial_profiles

def tiny_run(**kw):
    cell = PlanarCell(V=2.0, gap=12, width=10, exclude=2, travel_steady=10, travel_average=10,
                      n_snapshots=20, n_blocks=4, **kw)
    return run(cell, Material(mu_surf=0.4), seed=1)


def test_run_records_kinetic_stress_and_total_bulk():
    ds = tiny_run()
    for c in ("xx", "xy", "yy"):
        assert f"sigma_k_{c}" in ds
        assert np.all(np.isfinite(ds[f"sigma_k_{c}"].values))
    # the kinetic normal stresses are positive where grains are, and the total pressure exceeds the contact one
    assert float(ds["bulk_P_total"]) > float(ds["bulk_P"])
    tot = planar_bulk(ds, stress="total")
    con = planar_bulk(ds)
    assert tot["P"] == pytest.approx(float(ds["bulk_P_total"]))
    assert con["mu"] == pytest.approx(float(ds["bulk_mu"]))
    # the kinetic shear stress has the sign of the contact one (momentum flows down the velocity gradient)
    assert np.sign(np.nanmean(ds["sigma_k_xy"].values)) == np.sign(np.nanmean(ds["sigma_xy"].values))
    with pytest.raises(ParameterError, match="stress"):
        planar_bulk(ds, stress="kinetic")
    old = ds.drop_vars(["sigma_k_xx", "sigma_k_xy", "sigma_k_yy"])
    with pytest.raises(ParameterError, match="sigma_k_xx"):
        planar_bulk(old, stress="total")
    assert planar_bulk(old)["mu"] == pytest.approx(con["mu"])


def test_annular_run_total_stress_profiles():
    cell = AnnularCell(R=10.0, sector=0.25, V=1.0, travel_steady=5, travel_average=5, n_snapshots=10, n_blocks=2)
    ds = run(cell, Material(mu_surf=0.4), seed=0)
    con = radial_profiles(ds)
    tot = radial_profiles(ds, stress="total")
    ok = np.isfinite(con["P"]) & np.isfinite(tot["P"])
    assert ok.sum() > 10
    assert np.all(tot["P"][ok] >= con["P"][ok] - 1e-12)
    assert math.isfinite(float(np.nanmax(ds["sigma_k_tt"].values)))


def test_grain_average_divides_the_stress_by_the_packing_fraction():
    """average="grains": per block P and τ are the area values over the bulk φ, μ is unchanged
    and I is smaller by sqrt(φ)."""
    ds = tiny_run()
    a = planar_bulk(ds)
    g = planar_bulk(ds, average="grains")
    for ba, bg in zip(a["blocks"], g["blocks"]):
        assert 0.5 < ba["phi"] < 0.95
        assert bg["P"] == pytest.approx(ba["P"] / ba["phi"], rel=1e-12)
        assert bg["mu"] == pytest.approx(ba["mu"], rel=1e-12)
        assert bg["I"] == pytest.approx(ba["I"] * math.sqrt(ba["phi"]), rel=1e-12)
    assert float(ds["bulk_I_grains"]) == pytest.approx(g["I"])
    with pytest.raises(ParameterError, match="average"):
        planar_bulk(ds, average="volume")


def test_annular_grain_average_profiles():
    cell = AnnularCell(R=10.0, sector=0.25, V=1.0, travel_steady=5, travel_average=5, n_snapshots=10, n_blocks=2)
    ds = run(cell, Material(mu_surf=0.4), seed=0)
    a = radial_profiles(ds)
    g = radial_profiles(ds, average="grains")
    ok = np.isfinite(a["P"]) & np.isfinite(g["P"]) & (a["phi"] > 0.3)
    assert ok.sum() > 10
    # the mean over blocks of P/φ is not P/φ of the means: compare per block through μ, which is unchanged
    np.testing.assert_allclose(g["mu"][ok], a["mu"][ok], rtol=1e-12)
    assert np.all(g["P"][ok] > a["P"][ok])
