"""Every variable of a run file and a state file carries units and a long name; the file
says its conventions and unit system; a sweep of run files concatenates with xarray."""
import numpy as np
import pytest
import xarray as xr

from ngf.dem import AnnularCell, PlanarCell, run, state_file
from ngf.io import write_dataset
from ngf.material import Material
from ngf.metadata import CONVENTIONS, missing

TINY = {"travel_steady": 2.0, "travel_average": 2.0, "n_snapshots": 8, "n_blocks": 4}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("meta")
    out = {}
    for V in (0.5, 1.0):
        ds = run(PlanarCell(V=V, gap=10.0, width=10.0, exclude=2.0, **TINY), Material(), seed=1)
        out[f"planar{V:g}"] = write_dataset(ds, d / f"p{V:g}.nc")
    ds = run(AnnularCell(R=10.0, sector=0.25, V=1.0, **TINY), Material(), seed=1)
    out["annular"] = write_dataset(ds, d / "a.nc")
    out["state"] = write_dataset(state_file(ds), d / "s.nc")
    return out


@pytest.mark.parametrize("which", ["planar0.5", "annular", "state"])
def test_every_variable_has_units_and_a_long_name(runs, which):
    with xr.open_dataset(runs[which], engine="h5netcdf") as ds:
        assert missing(ds) == []
        assert ds.attrs["Conventions"] == CONVENTIONS and "P_w = 1" in ds.attrs["units_system"]
        assert ds["final_x"].attrs["units"] == "d" and ds["final_body"].attrs["units"] == "1"
        if which == "planar0.5":
            assert ds["bulk_mu"].attrs["units"] == "1" and ds["bulk_P_err"].attrs["units"] == "P_w"
            assert ds["transient_phi"].attrs["units"] == "1"
            assert ds["transient_block_snapshots"].attrs["long_name"] == "snapshots in the block (a block of the transient)"
        if which == "annular":
            assert ds["S_w"].attrs["units"] == "P_w" and ds["Ro_err"].attrs["long_name"].startswith("standard error")


def test_a_sweep_concatenates_with_its_inputs_as_coordinates(runs):
    from ngf.io import sweep_coords

    files = [runs["planar0.5"], runs["planar1"]]
    both = xr.concat([sweep_coords(xr.open_dataset(f, engine="h5netcdf")) for f in files], dim="run", join="outer")
    assert both.sizes["run"] == 2
    np.testing.assert_array_equal(both["V"].values, [0.5, 1.0])
    assert float(both["mu_surf"]) == 0.4 and both["V"].attrs["units"] == "d sqrt(P_w/m)"   # equal: stays scalar
    assert "t" in both.coords and "block" in both.coords and "grain" in both.coords
    one = sweep_coords(xr.open_dataset(runs["planar0.5"], engine="h5netcdf"))
    assert float(both["bulk_mu"].sel(run=0)) == float(one["bulk_mu"])
    pytest.importorskip("dask")
    with xr.open_mfdataset(files, engine="h5netcdf", preprocess=sweep_coords, combine="nested",
                           concat_dim="run", join="outer") as mf:
        np.testing.assert_array_equal(mf["V"].values, [0.5, 1.0])
        np.testing.assert_allclose(mf["bulk_mu"].values, both["bulk_mu"].values)


def test_measurements_and_solutions_as_datasets_with_units(runs):
    from ngf.continuum import solve_annular
    from ngf.measure import planar_bulk, radial_profiles
    from ngf.published import local_rheology

    with xr.open_dataset(runs["planar0.5"], engine="h5netcdf") as ds:
        d, b = planar_bulk(ds, as_dataset=True), planar_bulk(ds)
    assert float(d["mu"]) == b["mu"] and float(d["I_err"]) == b["I_err"]
    assert d["P"].attrs["units"] == "P_w" and d["gamma_dot"].attrs["units"] == "sqrt(P_w/m)"
    assert d.sizes["block"] == 4 and missing(d) == []
    with xr.open_dataset(runs["annular"], engine="h5netcdf") as ds:
        pr, prd = radial_profiles(ds, n_boot=3), radial_profiles(ds, n_boot=3, as_dataset=True)
    np.testing.assert_array_equal(prd["mu"].values, pr["mu"])
    np.testing.assert_array_equal(prd["r"].values, pr["r"])
    assert prd["v_theta"].attrs["units"] == "d sqrt(P_w/m)" and prd["mu_boot"].dims == ("boot", "r")
    assert float(prd["S_w"]) == pr["S_w"] and missing(prd) == []
    sol = solve_annular(R=25.0, Ro=75.0, mu_wall=0.4, rheology=local_rheology(0.4), A=0.8)
    x = sol.to_xarray()
    np.testing.assert_array_equal(x["v"].values, sol.v)
    assert x["r"].attrs["units"] == "d" and x.attrs["R"] == 25.0 and missing(x) == []
