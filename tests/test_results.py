"""Result folders: a study that outlives its run cache, merged into one report; the presets."""
import json
import shutil
from pathlib import Path

import pytest

from ngf.campaign import Campaign
from ngf.cli import main
from ngf.errors import ParameterError
from ngf.report import results as rf
from ngf.report.study import report, reproduce

TINY = Path(__file__).parent / "data" / "tiny_campaign.toml"
#: the tiny campaign for two materials, with A also fitted in a window cut from the records
TWO = TINY.read_text().replace("[[material]]\nmu_surf = 0.4",
                               "[[material]]\nmu_surf = 0.4\n\n[[material]]\nmu_surf = 0.2").replace(
    "n_boot = 20", "n_boot = 20\ntransients = [10.0]\ntransient_window = 5.0\nbatches = 2")


def cli(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.fixture(scope="module")
def two():
    return Campaign.from_toml(TWO)


@pytest.fixture(scope="module")
def study(tmp_path_factory, two):
    base = tmp_path_factory.mktemp("study")
    reproduce(two, base / "runs", workers=2, progress=False, results=base / "results")
    return base


def test_each_material_gets_a_small_self_contained_folder(study, two):
    res = study / "results"
    assert sorted(p.name for p in res.iterdir() if p.is_dir()) == ["figures", "musurf0p2", "musurf0p4"]
    for m in two.materials:
        sub = res / rf.tag(m["mu_surf"])
        doc = json.loads((sub / rf.FILE).read_text())
        assert doc["result"]["mu_surf"] == m["mu_surf"]
        assert Campaign.load(sub / "campaign.toml").to_dict() == two.only(m).to_dict()
        assert len(doc["runs"]) == 5 and all(r["grain_steps"] > 0 for r in doc["runs"])
        assert {"planar", "profiles", "radial", "residuals"} <= set(doc["figure_data"])
        assert doc["result"]["A_vs_transient"][0]["T"] == pytest.approx(10.0, abs=1.3)
        assert doc["result"]["spread"]["n_points"] >= 0
        assert sum(p.stat().st_size for p in sub.iterdir()) < 200_000
    rows = (res / "table2.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[1].startswith("0.4,") and rows[2].startswith("0.2,")


def test_merged_report_equals_the_campaign_report(study, two, tmp_path):
    """The route through result folders gives the campaign's own table, number for number."""
    folder = tmp_path / "c"
    shutil.copytree(study / "runs", folder)
    report(two, folder)
    assert (folder / "table2.csv").read_text() == (study / "results" / "table2.csv").read_text()
    a = json.loads((folder / "results.json").read_text())["materials"]
    b = json.loads((study / "results" / "results.json").read_text())["materials"]
    assert a == b


def test_fig5_shades_the_window_each_material_was_fitted_in(study, two, tmp_path, monkeypatch):
    """Fig. 5 shades the campaign's calibration window (calibration.I_range), from a campaign
    and from result folders alike, not the default one."""
    from ngf.report import figures

    seen = []
    draw = figures.ngf_vs_dem
    monkeypatch.setattr(figures, "ngf_vs_dem", lambda res, dat, path, I_range=None: (
        seen.append(I_range), draw(res, dat, path, I_range=I_range))[1])
    d = two.to_dict()
    d["calibration"]["I_range"] = [1e-3, 3e-2]
    other = Campaign.from_dict(d)
    folder = tmp_path / "c"
    shutil.copytree(study / "runs", folder)
    report(other, folder)
    assert seen and all(r == (1e-3, 3e-2) for r in seen)
    res = tmp_path / "r"
    shutil.copytree(study / "results", res)
    doc = json.loads((res / "musurf0p4" / "result.json").read_text())
    doc["campaign"]["calibration"]["I_range"] = [2e-3, 2e-2]
    (res / "musurf0p4" / "result.json").write_text(json.dumps(doc))
    seen.clear()
    assert cli(["report", str(res), "--quiet"]) == 0
    assert (2e-3, 2e-2) in seen and (5e-4, 5e-2) in seen


def test_report_rebuilds_from_result_folders_alone(study, tmp_path, monkeypatch):
    import ngf.campaign.execute as ex

    monkeypatch.setattr(ex, "simulate", lambda *a: (_ for _ in ()).throw(AssertionError("simulated")))
    res = tmp_path / "r"
    shutil.copytree(study / "results", res)
    before = (res / "table2.csv").read_text()
    figs = {p.name for p in (res / "figures").iterdir()}
    shutil.rmtree(res / "figures")
    for name in ("table2.csv", "table2.md", "report.html", "results.json"):
        (res / name).unlink()
    assert cli(["report", str(res)]) == 0
    assert (res / "table2.csv").read_text() == before
    assert {p.name for p in (res / "figures").iterdir()} == figs
    assert {"fig5_mu_I_musurf0p2.png", "spread_vs_mu_surf.png", "A_vs_transient.png"} <= figs
    assert cli(["report", str(res / "musurf0p2")]) == 0          # one result folder alone
    assert len((res / "musurf0p2" / "table2.csv").read_text().splitlines()) == 2


def test_current_folders_are_skipped_without_their_runs(study, two, tmp_path, monkeypatch):
    import ngf.campaign.execute as ex

    res = tmp_path / "r"
    shutil.copytree(study / "results", res)
    monkeypatch.setattr(ex, "simulate", lambda *a: (_ for _ in ()).throw(AssertionError("simulated")))
    results, _ = reproduce(two, tmp_path / "empty", workers=1, progress=False, results=res)   # no run cache
    assert [r["mu_surf"] for r in results] == [0.4, 0.2]
    d = two.to_dict()
    d["calibration"]["n_boot"] = 21
    changed = Campaign.from_dict(d)
    assert not rf.is_current(changed.only(changed.materials[0]), res)
    d = two.to_dict()
    d["planar"]["V"] = [0.5, 1.0, 2.0, 3.0]
    changed = Campaign.from_dict(d)
    assert not rf.is_current(changed.only(changed.materials[0]), res)


def test_merging_refuses_nothing_and_duplicates(study, tmp_path, capsys):
    empty = tmp_path / "e"
    empty.mkdir()
    assert cli(["report", str(empty)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no result folders" in err
    dup = tmp_path / "d"
    shutil.copytree(study / "results" / "musurf0p4", dup / "a")
    shutil.copytree(study / "results" / "musurf0p4", dup / "b")
    with pytest.raises(ParameterError, match="also in"):
        rf.load(dup)


def test_study_preset_is_table2_at_table1_sizes():
    from ngf.dem.cells.annular import TABLE1
    from ngf.published import table2

    st = Campaign.preset("study")
    assert sorted(m["mu_surf"] for m in st.materials) == sorted(r["mu_surf"] for r in table2())
    assert {a["R"]: a["sector"] for a in st.annular} == pytest.approx(TABLE1)
    assert all(a["steady"] == "test" and a.get("start", "loose") == "loose" for a in st.annular)
    assert st.planar["steady"] == "test" and min(st.planar["V"]) <= 0.025
    assert 100.0 in st.calibration["transients"] and st.calibration["transient_window"] == 200.0
    assert not st.warnings()
    # the paper's lowest V only where leaving it out moves the fit (mu_surf = 0), at tau_c/50
    low = [(s["material"]["mu_surf"], s["dt_fraction"]) for s in st.runs()
           if s["kind"] == "planar" and s["cell"]["V"] < min(st.planar["V"])]
    assert low == [(0.0, 0.02)]
    assert all(s["dt_fraction"] == st.campaign["dt_fraction"] for s in st.runs()
               if s["kind"] == "planar" and s["cell"]["V"] >= min(st.planar["V"]))


def test_paper_preset_validates_and_starts_on_a_scheduler(tmp_path, monkeypatch, capsys):
    """`ngf reproduce --preset paper --scheduler ...`: the full study validates (77 runs) and,
    with its cells made tiny, runs to its report on a local Dask cluster."""
    pytest.importorskip("dask.distributed", reason="dask is a test extra: pip install -e '.[test]'")
    paper = Campaign.preset("paper")
    assert len(paper.runs()) == 77
    d = paper.to_dict()
    tiny = Campaign.load(TINY).to_dict()
    d["material"], d["planar"], d["annular"] = d["material"][1:2], tiny["planar"], tiny["annular"]
    d["calibration"]["n_boot"] = 10
    small = Campaign.from_dict(d)
    monkeypatch.setattr(Campaign, "preset", classmethod(lambda cls, name: small if name == "paper" else None))
    out = tmp_path / "p"
    assert cli(["reproduce", "--preset", "paper", "--scheduler", "local:1", "--out", str(out), "--quiet"]) == 0
    assert (out / "table2.csv").read_text().splitlines()[1].startswith("0.4,")
    assert "report:" in capsys.readouterr().out


def test_batches_merge_the_window_blocks_for_the_errors(study, two):
    """calibration.batches: the profiles and their bootstrap from batches of consecutive
    blocks (the means unchanged: equal blocks), the stationarity test from every block."""
    import numpy as np

    from ngf.campaign.analysis import annular_profile
    from ngf.campaign.cache import load_verified, run_path

    spec = [s for s in two.runs() if s["kind"] == "annular"][0]
    ds = load_verified(run_path(study / "runs", spec), spec)
    p4, s4, _ = annular_profile(ds, n_boot=5)
    p2, s2, _ = annular_profile(ds, n_boot=5, batches=2)
    assert (p4["n_blocks"], p2["n_blocks"]) == (4, 2) and p2["mu_boot"].shape[0] == 5
    # the same window means where both have points (a batch's mean R_o is the mean of its
    # blocks', so the gap of the batches may reach a grid point further out)
    r, i4, i2 = np.intersect1d(np.round(p4["r"], 6), np.round(p2["r"], 6), return_indices=True)
    assert r.size >= p4["r"].size - 1
    np.testing.assert_allclose(p2["mu"][i2], p4["mu"][i4], rtol=1e-6)
    np.testing.assert_allclose(p2["I"][i2], p4["I"][i4], rtol=1e-6)
    assert not np.allclose(p2["I_err"][i2], p4["I_err"][i4])        # the errors do change
    assert s2["steady"] == s4["steady"] and s2["drifting"] == s4["drifting"]


def test_a_profile_remade_from_its_batches_is_the_profile(study, two):
    """What the jackknife refits (ngf.calibrate.profile_of_batches) is, with every batch, the
    profile the measurement makes: the same mu, I, noise floor, wall stress ratio and R_o."""
    import numpy as np

    from ngf.calibrate import profile_of_batches
    from ngf.campaign.analysis import annular_profile
    from ngf.campaign.cache import load_verified, run_path

    spec = [s for s in two.runs() if s["kind"] == "annular"][0]
    ds = load_verified(run_path(study / "runs", spec), spec)
    for k in (0, 2):
        p, _, _ = annular_profile(ds, batches=k)
        q = profile_of_batches(p)
        assert q["n_blocks"] == p["n_blocks"] == (k or 4)
        for key in ("mu", "I", "I_floor"):
            np.testing.assert_allclose(q[key], p[key], rtol=1e-9, atol=1e-15)
        assert q["mu_wall"] == pytest.approx(p["mu_wall"], rel=1e-12) and q["Ro"] == pytest.approx(p["Ro"], rel=1e-12)
        drop = profile_of_batches(p, [1, 2, 3] if k == 0 else [1])
        assert drop["n_blocks"] == (3 if k == 0 else 1) and not np.allclose(drop["I"], p["I"])


def test_figures_for_print_and_numbers_rounded_to_their_errors(study, tmp_path, capsys):
    from ngf.report import figures
    from ngf.report.tables import pm

    out = tmp_path / "print"
    try:
        assert cli(["report", str(study / "results"), "--out", str(out), "--fig-format", "png,pdf,svg",
                    "--dpi", "200", "--quiet"]) == 0
    finally:
        figures.configure("png", 150)
    assert capsys.readouterr().out == ""
    names = {p.name for p in (out / "figures").iterdir()}
    for stem in ("fig3_4_planar_mu_I", "fig6_A_mu_s", "fig5_mu_I_musurf0p4"):
        assert {stem + ".png", stem + ".pdf", stem + ".svg"} <= names
    assert (out / "figures" / "fig6_A_mu_s.pdf").read_bytes()[:4] == b"%PDF"
    assert cli(["report", str(study / "results"), "--fig-format", "png,tiff"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "fig_format = 'png,tiff'" in err
    assert (pm(0.2514, 0.0069), pm(1.0539, 0.0773), pm(0.5, 0.15), pm(123.4, 27)) == (
        "0.251 ± 0.007", "1.05 ± 0.08", "0.50 ± 0.15", "123 ± 27")
    html = (out / "report.html").read_text()
    assert "± 0.0" in html and "0.25142399" not in html


def test_A_fitted_again_from_a_result_folder(study, two):
    """The folder keeps the calibration profiles whole: A refitted from them with the
    material's own local law is the A of the report (without the bootstrap)."""
    from ngf.calibrate import fit_A
    from ngf.campaign.analysis import analyse, local_law

    doc = rf.load(study / "results")[0]
    (res,), (ex,) = analyse(two.only(two.materials[0]), study / "runs")
    again = rf.refit_A(doc, local_law(doc["result"]["local"]))
    direct = fit_A(ex["local"], ex["profiles"], I_range=tuple(two.calibration["I_range"]), n_boot=0)
    assert again.A == pytest.approx(direct.A, rel=1e-4)
    assert doc["result"]["A"]["A"] == pytest.approx(direct.A, rel=1e-4)
    assert "A_paper_law" in doc["result"]


def test_law_gap_compares_the_local_laws_as_curves():
    from ngf.report.tables import law_gap

    paper = {"mu_s": 0.17, "mu0": 0.2, "b": 1.2, "C": 0.025}
    assert law_gap(paper, paper) == 0.0
    shifted = dict(paper, mu_s=0.18, mu0=0.21)          # the whole curve up by 0.01
    assert abs(law_gap(shifted, paper) - 0.01) < 1e-12
    # parameters far apart, curves close over the window (a degenerate fit): a small gap
    degenerate = {"mu_s": 0.1703, "mu0": 0.4525, "b": 5.9e-24, "C": 0.1315}
    assert law_gap(degenerate, paper) < 0.005
    assert law_gap({"mu_s": 0.17}, paper) is None
