"""A campaign of prediction cells: [[gravity_shear]], [[chute]], a predicted [[annular]], the
[prediction] constants; result folders written once and rebuilt by `ngf report` without a run;
[[override]]s of the new cells; bad input."""
import json
import re
from pathlib import Path

import pytest

from ngf.campaign import Campaign
from ngf.campaign.predictions import constants_of
from ngf.campaign.spec import is_calibration
from ngf.cli import main
from ngf.errors import ParameterError
from ngf.report.study import reproduce

ROOT = Path(__file__).resolve().parents[1]
TABLE2 = ROOT / "validation" / "table2"

TOML = """
[campaign]
name = "tinypred"
seed = 1

[[material]]
mu_surf = 0.4

[[gravity_shear]]
V = 0.5
gap = 12.0
width = 10.0
weight = 1.0
travel_steady = 10.0
travel_average = 10.0
n_snapshots = 16
n_blocks = 4
steady = "fixed"

[[chute]]
W = 8.0
length = 10.0
mu_w = 0.2
travel_steady = 20.0
travel_average = 20.0
n_snapshots = 16
n_blocks = 4
steady = "fixed"

[[annular]]
R = 10.0
sector = 0.25
V = 1.0
Ro_factor = 2.0
travel_steady = 20.0
travel_average = 10.0
n_snapshots = 16
n_blocks = 4
predict = true

[prediction]
constants = "CONSTANTS"
"""


def campaign(text=TOML, constants=TABLE2):
    return Campaign.from_toml(text.replace("CONSTANTS", str(constants)))


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    d = tmp_path_factory.mktemp("pred")
    out, files = reproduce(campaign(), d / "cache", workers=2, progress=False, results=d / "results")
    return d, files


def test_a_campaign_of_prediction_cells_has_no_planar_runs_and_calibrates_nothing():
    c = campaign()
    assert not c.calibrates and c.predicts and c.planar["V"] == []
    kinds = [s["kind"] for s in c.runs()]
    assert kinds == ["annular", "gravity-shear", "chute"]
    assert not any(is_calibration(s) for s in c.runs())
    assert "predict" not in c.runs()[0]["cell"] and c.runs()[0]["role"] == "predict"
    # the TOML round-trips, and a campaign without prediction cells writes none of their sections
    assert Campaign.from_toml(c.to_toml()).to_dict() == c.to_dict()
    assert "gravity_shear" not in Campaign.preset("quick").to_toml()
    assert "predict" not in Campaign.preset("study").to_toml()


def test_reproduce_writes_a_prediction_folder_and_report_rebuilds_it_without_runs(results, tmp_path, capsys):
    d, files = results
    folder = d / "results" / "musurf0p4"
    assert sorted(p.name for p in folder.iterdir()) == ["campaign.toml", "prediction.json"]
    doc = json.loads((folder / "prediction.json").read_text())["prediction"]
    assert [r["kind"] for r in doc["runs"]] == ["annular", "gravity-shear", "chute"]
    assert doc["constants"][0]["label"].startswith("ours (") and doc["constants"][1]["label"] == "paper Table 2"
    for r in doc["runs"]:
        labels = [p["label"] for p in r["comparison"]["predictions"]]
        assert labels[1:4] == ["paper Table 2", f"{labels[0]}, neumann walls", "local law"]
    md = (d / "results" / "prediction.md").read_text()
    assert "## μ_surf = 0.4" in md and "chute W = 8" in md
    assert {"prediction.csv", "prediction.md", "prediction_rms.png"} <= set(files)
    # the report again, elsewhere, from the result folders alone: the same tables
    assert main(["report", str(d / "results"), "--out", str(tmp_path / "again"), "--quiet"]) == 0
    assert (tmp_path / "again" / "prediction.md").read_text() == md
    assert (tmp_path / "again" / "prediction.csv").read_text() == (d / "results" / "prediction.csv").read_text()


def test_a_current_prediction_folder_is_skipped(results, monkeypatch):
    d, _ = results
    import ngf.report.study as study

    def boom(*a, **k):
        raise AssertionError("ran a campaign whose result folder is current")

    monkeypatch.setattr(study, "run_campaign", boom)
    reproduce(campaign(), d / "cache", workers=2, progress=False, results=d / "results")


def test_an_override_of_a_chute_changes_its_runs_only():
    base = campaign()
    over = campaign(TOML + '\n[[override]]\nmu_surf = 0.4\ncell = "chute"\nW = 8.0\nmu_w = 0.35\n')
    a, b = base.runs(), over.runs()
    assert [s for s in a if s["kind"] != "chute"] == [s for s in b if s["kind"] != "chute"]
    assert [s["cell"]["mu_w"] for s in b if s["kind"] == "chute"] == [0.35]
    g = campaign(TOML + '\n[[override]]\nmu_surf = 0.4\ncell = "gravity-shear"\ntravel_max = 900.0\nweight = 2.5\n')
    assert [(s["cell"]["travel_max"], s["cell"]["weight"]) for s in g.runs() if s["kind"] == "gravity-shear"] == [
        (900.0, 2.5)]


def test_a_cell_of_one_material_runs_for_that_material_alone():
    two = TOML.replace("[[material]]\nmu_surf = 0.4", "[[material]]\nmu_surf = 0.4\n\n[[material]]\nmu_surf = 0.0")
    two = two.replace("[[chute]]\nW = 8.0", "[[chute]]\nmu_surf = 0.0\nW = 8.0")
    c = campaign(two)
    chutes = [s["material"]["mu_surf"] for s in c.runs() if s["kind"] == "chute"]
    assert chutes == [0.0] and all("mu_surf" not in s["cell"] for s in c.runs())
    assert [s["kind"] for s in c.only(c.materials[0]).runs()] == ["annular", "gravity-shear"]
    with pytest.raises(ParameterError, match=re.escape("chute[0].mu_surf = 0.1: not one of the campaign's materials")):
        campaign(two.replace("[[chute]]\nmu_surf = 0.0", "[[chute]]\nmu_surf = 0.1"))


@pytest.mark.parametrize("extra, needle", [
    ('\n[[override]]\nmu_surf = 0.4\ncell = "chute"\nW = 9.0\nmu_w = 0.3\n', "override[0].W = 9.0: not the W"),
    ('\n[[override]]\nmu_surf = 0.4\ncell = "annular"\nmu_w = 0.3\n', "only a chute override sets mu_w"),
    ('\n[[override]]\nmu_surf = 0.4\ncell = "chute"\nweight = 2.0\n', "only a gravity-shear override sets weight"),
    ('\n[[override]]\nmu_surf = 0.4\ncell = "chute"\nR = 8.0\nmu_w = 0.3\n', "picks its run by W, not by R"),
    ('\n[[override]]\nmu_surf = 0.4\ncell = "spiral"\nmu_w = 0.3\n', "override[0].cell = 'spiral'"),
])
def test_bad_overrides_of_the_new_cells(extra, needle):
    with pytest.raises(ParameterError, match=re.escape(needle)):
        campaign(TOML + extra)


@pytest.mark.parametrize("edit, needle", [
    (('constants = "CONSTANTS"', 'constants = "campaign"'), "prediction.constants = 'campaign'"),
    (('constants = "CONSTANTS"', 'constants = "/nowhere/at/all"'), "prediction.constants = '/nowhere/at/all'"),
    (('constants = "CONSTANTS"', 'constants = "paper"\nbc = "robin"'), "prediction.bc"),
    (("mu_w = 0.2", "mu_w = -0.2"), "mu_w = -0.2"),
    (("W = 8.0", "W = 1.0"), "W = 1.0"),
    (("weight = 1.0", "weight = -1.0"), "weight = -1.0"),
    (("predict = true", "predict = 1"), "annular[0].predict = 1: expected true or false"),
    (("[[chute]]\nW = 8.0", "[[chute]]\nwidth = 3.0\nW = 8.0"), "chute[0].width: unknown key"),
])
def test_bad_prediction_campaigns_name_the_key(edit, needle):
    with pytest.raises(ParameterError, match=re.escape(needle)):
        campaign(TOML.replace(*edit))


def test_bad_prediction_campaign_file_exits_2_and_runs_nothing(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(TOML.replace("CONSTANTS", "campaign"))
    assert main(["reproduce", "--campaign", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "prediction.constants = 'campaign'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_campaigns_own_calibration_and_the_paper_s_row_are_the_constants():
    c = campaign(TOML.replace('constants = "CONSTANTS"', 'constants = "paper"'))
    (p,) = constants_of(c, c.materials[0])
    assert p.label == "paper Table 2"
    res = json.loads((TABLE2 / "musurf0p4" / "result.json").read_text())["result"]
    own = Campaign.from_dict({**c.to_dict(), "prediction": {"constants": "campaign"},
                              "planar": {"V": [0.5, 1.0, 2.0, 4.0]}})
    ours, paper = constants_of(own, own.materials[0], res)
    assert ours.label == "ours (this campaign)" and ours.A == res["A"]["A"] and paper.label == "paper Table 2"
