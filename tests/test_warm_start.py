"""Warm starts: a cell that begins from the final configuration of a run or state file."""
import numpy as np
import pytest

from ngf.dem import AnnularCell, PlanarCell, Simulation, run, state_file
from ngf.errors import ParameterError
from ngf.io import write_dataset
from ngf.material import Material

MAT = Material(mu_surf=0.4)
ANN = dict(R=10.0, sector=0.25, V=2.5, travel_steady=5.0, travel_average=5.0, n_snapshots=20, n_blocks=4)
PLA = dict(V=1.0, gap=10, width=10, exclude=2, travel_steady=3.0, travel_average=3.0, n_snapshots=12,
           n_blocks=4)


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    d = tmp_path_factory.mktemp("states")
    out = {}
    for kind, cls, kw in (("annular", AnnularCell, ANN), ("planar", PlanarCell, PLA)):
        ds = run(cls(**kw), MAT, seed=2)
        write_dataset(state_file(ds), d / f"{kind}.nc")
        write_dataset(ds, d / f"{kind}_run.nc")
        out[kind] = (ds, d / f"{kind}.nc", d / f"{kind}_run.nc")
    return out


@pytest.mark.parametrize("kind,cls,kw", [("annular", AnnularCell, ANN), ("planar", PlanarCell, PLA)])
def test_the_warm_start_is_the_final_configuration(sources, kind, cls, kw):
    ds, state, runfile = sources[kind]
    for path in (state, runfile):                   # a state file or a whole run file
        sim = Simulation(cls(**dict(kw, start=str(path))), MAT, seed=9)
        st = sim.st
        body = ds["final_body"].values
        for b in (0, 1, 2):
            src = np.c_[ds["final_x"].values[body == b], ds["final_y"].values[body == b]]
            got = np.c_[st.x[st.body == b], st.y[st.body == b]]
            key = lambda a: a[np.lexsort((a[:, 1], a[:, 0]))]  # noqa: E731
            np.testing.assert_allclose(key(got), key(src), atol=1e-9, err_msg=f"body {b}")
        flow = st.body == 0
        assert np.allclose(np.sort(st.rad[flow]), np.sort(ds["final_radius"].values[body == 0]))
        assert np.allclose(st.rad, st.rad_final)                      # no growth
        np.testing.assert_allclose(st.mass[flow], (2 * st.rad[flow]) ** 2)
        assert np.isclose(np.sum(st.vx[flow]), np.sum(ds["final_vx"].values[body == 0]), atol=1e-4)


def test_a_warm_run_runs_without_growth(sources):
    _, state, _ = sources["annular"]
    ds = run(AnnularCell(**dict(ANN, start=str(state), travel_steady=2.0)), MAT, seed=0)
    assert ds.attrs["growth_end_step"] == 0 and ds.attrs["cell_start"] == str(state)
    assert np.isfinite(ds["S_w"].values)


def test_a_start_of_another_cell_is_refused_in_one_line(sources, tmp_path):
    _, ann, _ = sources["annular"]
    _, pla, _ = sources["planar"]
    with pytest.raises(ParameterError, match="a planar state, not annular"):
        AnnularCell(**dict(ANN, start=str(pla)))
    with pytest.raises(ParameterError, match="R = "):
        AnnularCell(**dict(ANN, R=12.0, start=str(ann)))
    with pytest.raises(ParameterError, match="no such file"):
        PlanarCell(**dict(PLA, start=str(tmp_path / "none.nc")))
    with pytest.raises(ParameterError, match="material_mu_surf"):
        Simulation(AnnularCell(**dict(ANN, start=str(ann))), Material(mu_surf=0.1))
    (tmp_path / "junk.nc").write_bytes(b"not a netcdf file")
    with pytest.raises(ParameterError, match="not an ngf run or state file"):
        PlanarCell(**dict(PLA, start=str(tmp_path / "junk.nc")))


def test_the_run_hash_follows_the_start_file(sources, tmp_path):
    import shutil

    from ngf.campaign import Campaign
    from ngf.campaign.cache import run_hash

    _, ann, _ = sources["annular"]
    copy = tmp_path / "s.nc"
    shutil.copy(ann, copy)
    text = ("[[material]]\nmu_surf = 0.4\n[planar]\nV = [1.0, 2.0, 3.0, 4.0]\ngap = 10.0\nwidth = 10.0\n"
            "exclude = 2.0\n[[annular]]\nR = 10.0\nsector = 0.25\ntravel_steady = 5.0\n"
            f"travel_average = 5.0\nn_snapshots = 20\nn_blocks = 4\nstart = \"{copy}\"\n")
    h1 = run_hash(Campaign.from_toml(text).runs()[-1])
    shutil.copy(sources["annular"][2], copy)           # another file of the same cell under the same name
    h2 = run_hash(Campaign.from_toml(text).runs()[-1])
    assert h1 != h2


def test_a_shipped_state_is_named_with_or_without_its_suffix():
    from ngf.campaign.spec import _with_start
    from ngf.dem.cells.protocol import start_path

    assert start_path("ngf:annular_R25_musurf0.4") == start_path("ngf:annular_R25_musurf0.4.nc")
    cell = AnnularCell(R=25.0, start="ngf:annular_R25_musurf0.4")
    assert cell.start == "ngf:annular_R25_musurf0.4"
    a, b = ({"cell": {"start": f"ngf:annular_R25_musurf0.4{s}"}} for s in ("", ".nc"))
    assert _with_start(a)["start_sha256"] == _with_start(b)["start_sha256"]    # a campaign's too


def test_an_unknown_shipped_state_lists_those_there_are(tmp_path, capsys):
    from ngf.campaign.spec import _with_start
    from ngf.cli import main

    with pytest.raises(ParameterError, match="start = 'ngf:annular_R30'"):
        AnnularCell(R=25.0, start="ngf:annular_R30")
    with pytest.raises(ParameterError, match="start = 'ngf:annular_R30'"):       # in a campaign
        _with_start({"cell": {"start": "ngf:annular_R30"}})
    missing = str(tmp_path / "nope.nc")             # a path that is not there: named, not a traceback
    with pytest.raises(ParameterError, match=f"start = '{missing}': cannot read it"):
        _with_start({"cell": {"start": missing}})
    assert main(["dem", "annular", "--start", "ngf:annular_R30", "--quiet", "--out", str(tmp_path / "r.nc")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("ngf: error: start = 'ngf:annular_R30': "), err
    for name in ("annular_R25_musurf0.4", "annular_R50_musurf0.4", "annular_R100_musurf0.4"):
        assert f"'ngf:{name}'" in err, err
    assert list(tmp_path.iterdir()) == []
