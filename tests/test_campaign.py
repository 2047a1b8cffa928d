"""`ngf reproduce` on a tiny campaign: outputs, cache, resume, Dask, corruption, bad input."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ngf.campaign import Campaign, run_campaign
from ngf.campaign.cache import load_verified, run_path
from ngf.cli import main
from ngf.errors import ParameterError
from ngf.report.study import report, reproduce

TINY = Path(__file__).parent / "data" / "tiny_campaign.toml"
FIGS = {"fig3_4_planar_mu_I.png", "fig5_mu_I_musurf0p4.png", "fig6_A_mu_s.png", "velocity_musurf0p4.png",
        "snapshot_annular_R10.png", "snapshot_planar_V4.png"}


def cli(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def checksums(folder, camp):
    out = {}
    for s in camp.runs():
        ds = load_verified(run_path(folder, s), s)
        assert ds is not None
        out[run_path(folder, s).name] = ds.attrs["data_sha256"]
    return out


@pytest.fixture(scope="module")
def tiny():
    return Campaign.load(TINY)


@pytest.fixture(scope="module")
def done(tmp_path_factory, tiny):
    folder = tmp_path_factory.mktemp("tiny")
    reproduce(tiny, folder, workers=2, progress=False)
    return folder


def test_end_to_end_writes_every_output(done, tiny):
    for name in ("table2.csv", "table2.md", "results.json", "report.html", "campaign.log", "campaign.toml"):
        assert (done / name).is_file(), name
    assert {p.name for p in (done / "figures").iterdir()} == FIGS
    assert len(list((done / "runs").glob("*.nc"))) == len(tiny.runs()) == 5
    res = json.loads((done / "results.json").read_text())
    m = res["materials"][0]
    assert m["mu_surf"] == 0.4 and len(m["planar"]) == 4 and len(m["annular"]) == 1
    assert m["local"]["status"] in ("ok", "failed")
    assert "A" in m and m["paper"]["A"] == 0.8
    html = (done / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(FIGS)     # self-contained
    for text in (html, (done / "table2.md").read_text()):     # which stress the fits used
        assert "calibration.average = area" in text and "calibration.stress = contact" in text
    csv = (done / "table2.csv").read_text().splitlines()
    assert csv[0].startswith("mu_surf,A,A_low,A_high") and csv[1].startswith("0.4,")
    import csv as csvmod

    index = list(csvmod.DictReader((done / "runs" / "index.csv").open()))
    assert sorted(r["file"] for r in index) == sorted(run_path(done, s).name for s in tiny.runs())
    assert sorted(float(r["V"]) for r in index if r["kind"] == "planar") == [0.5, 1.0, 2.0, 4.0]
    assert all(r["done"] == "True" and r["mu_surf"] == "0.4" for r in index)


def test_second_invocation_runs_nothing(done, tiny, monkeypatch):
    import ngf.campaign.execute as ex

    def boom(*a):
        raise AssertionError("simulated although cached")
    monkeypatch.setattr(ex, "simulate", boom)
    results = run_campaign(tiny, done, workers=1, progress=False)
    assert all(r["cached"] for r in results)
    assert "5 found in the cache, 0 to run" in (done / "campaign.log").read_text()


def test_report_rebuilds_without_simulating(done, monkeypatch, capsys):
    import ngf.campaign.execute as ex

    monkeypatch.setattr(ex, "simulate", lambda *a: (_ for _ in ()).throw(AssertionError("simulated")))
    before = (done / "table2.csv").read_text()
    (done / "table2.csv").unlink()
    assert cli(["report", str(done)]) == 0
    assert (done / "table2.csv").read_text() == before
    assert "report:" in capsys.readouterr().out


def test_total_stress_analysis_uses_the_same_runs(done, tiny, monkeypatch):
    """calibration.stress is analysis only: the same cached runs, a larger P, and the paper's choice by default."""
    import ngf.campaign.execute as ex
    from ngf.campaign.analysis import analyse

    monkeypatch.setattr(ex, "simulate", lambda *a: (_ for _ in ()).throw(AssertionError("simulated")))
    d = tiny.to_dict()
    d["calibration"] = dict(d["calibration"], stress="total")
    total = Campaign.from_dict(d)
    assert [run_path(done, s) for s in total.runs()] == [run_path(done, s) for s in tiny.runs()]
    (con,), _ = analyse(tiny, done)
    (tot,), _ = analyse(total, done)
    for a, b in zip(con["planar"], tot["planar"]):
        assert b["P"] > a["P"] and b["I"] < a["I"]
        assert a["gamma_dot"] == b["gamma_dot"]
    # calibration.average = "paper": grain-area stress in the planar cell only
    d["calibration"] = dict(tiny.to_dict()["calibration"], average="paper")
    (pap,), _ = analyse(Campaign.from_dict(d), done)
    for a, b in zip(con["planar"], pap["planar"]):
        assert b["mu"] == pytest.approx(a["mu"]) and b["P"] == pytest.approx(a["P"] / a["phi"], rel=0.05)
    assert pap["annular"] == con["annular"]


def test_corrupted_cache_file_is_rerun(done, tiny, tmp_path):
    folder = tmp_path / "c"
    shutil.copytree(done, folder)
    ref = checksums(done, tiny)
    spec = [s for s in tiny.runs() if s["kind"] == "planar"][0]
    path = run_path(folder, spec)
    import h5py

    with h5py.File(path, "r+") as f:                                 # a changed number in the data
        f["final_x"][3] = f["final_x"][3] + 1e-9
    other = run_path(folder, [s for s in tiny.runs() if s["kind"] == "planar"][1])
    other.write_bytes(other.read_bytes()[:1000])                    # truncated
    assert load_verified(path, spec) is None
    results = run_campaign(tiny, folder, workers=1, progress=False)
    assert sum(not r["cached"] for r in results) == 2
    assert checksums(folder, tiny) == ref
    assert "corrupted: rerunning" in (folder / "campaign.log").read_text()


def test_killed_campaign_resumes_to_the_same_results(done, tiny, tmp_path):
    folder = tmp_path / "k"
    cmd = [sys.executable, "-m", "ngf.cli", "reproduce", "--campaign", str(TINY), "--out", str(folder),
           "--workers", "1", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while time.time() - t0 < 120:
        if list((folder / "runs").glob("*.nc")) or proc.poll() is not None:
            break
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    n_before = len(list((folder / "runs").glob("*.nc")))
    assert n_before < len(tiny.runs()), "the campaign finished before it could be killed"
    assert not (folder / "table2.csv").exists()
    assert cli(["reproduce", "--campaign", str(TINY), "--out", str(folder), "--workers", "2", "--quiet"]) == 0
    assert checksums(folder, tiny) == checksums(done, tiny)
    assert (folder / "table2.csv").read_text() == (done / "table2.csv").read_text()
    log = (folder / "campaign.log").read_text()
    assert f"{n_before} found in the cache, {len(tiny.runs()) - n_before} to run" in log
    assert not list((folder / "runs").glob(".*.part"))   # no half-written file is left to be taken


def test_dask_local_cluster_gives_identical_results(done, tiny, tmp_path):
    pytest.importorskip("dask.distributed", reason="dask is a test extra: pip install -e '.[test]'")
    folder = tmp_path / "d"
    run_campaign(tiny, folder, scheduler="local:2", progress=False)
    assert checksums(folder, tiny) == checksums(done, tiny)
    report(tiny, folder)
    assert (folder / "table2.csv").read_text() == (done / "table2.csv").read_text()


def test_fit_commands_on_run_files(done, tiny, tmp_path, capsys):
    planar = [str(run_path(done, s)) for s in tiny.runs() if s["kind"] == "planar"]
    annular = [str(run_path(done, s)) for s in tiny.runs() if s["kind"] == "annular"]
    local = tmp_path / "local.json"
    cli(["fit", "local", *planar, "--out", str(local)])
    d = json.loads(local.read_text())
    assert {"mu_s", "mu0", "b", "C", "stderr", "points"} <= set(d) and len(d["points"]) == 4
    capsys.readouterr()
    cli(["fit", "A", "--local", str(local), *annular, "--n-boot", "5", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert {"A", "interval", "objective", "status", "n_points", "verdict", "per_geometry"} <= set(out)
    # the tiny annulus' blocks (a travel of 10 in 4) are far shorter than an interval needs
    short = "the interval is made from batches shorter than a wall travel of 50"
    assert any(short in r and "R = 10 (2.5)" in r for r in out["reasons"]), out["reasons"]
    jack = tmp_path / "jack.json"
    assert cli(["fit", "A", "--local", str(local), *annular, "--interval", "jackknife",
                "--out", str(jack), "--quiet"]) == 0
    j = json.loads(jack.read_text())
    assert j["A"] == pytest.approx(out["A"], rel=1e-6) and j["interval_method"] == "jackknife"
    assert j["interval"][0] < j["A"] < j["interval"][1] and j["interval"] != out["interval"]
    assert cli(["fit", "A", "--local", str(local), *annular, "--interval", "seeds"]) == 2
    assert "interval = 'seeds'" in capsys.readouterr().err
    cli(["fit", "A", "--local", str(local), *annular, "--n-boot", "5"])     # a human summary
    text = capsys.readouterr().out
    assert text.startswith("A = ") and "R = 10: " in text and len(text.splitlines()) <= 3
    cli(["fit", "local", *planar])
    text = capsys.readouterr().out
    assert text.startswith("local law") and text.count("V = ") == 4
    # wrong kinds and non-NetCDF files: one line, exit 2
    assert cli(["fit", "local", *annular]) == 2
    bad = tmp_path / "bad.nc"
    bad.write_text("not netcdf")
    assert cli(["fit", "local", str(bad)]) == 2
    assert "not a readable NetCDF file" in capsys.readouterr().err


def test_calibration_interval_jackknife(done, tiny):
    """calibration.interval = "jackknife": the same A from the same runs, its interval from the
    refits without each block of each annulus; the default stays out of the settings (and so
    out of earlier results' keys); an unknown way is refused in one line."""
    from ngf.campaign.analysis import analyse

    assert "interval" not in tiny.calibration and "interval" not in tiny.to_dict()["calibration"]
    d = tiny.to_dict()
    d["calibration"]["interval"] = "jackknife"
    jk = Campaign.from_dict(d)
    assert jk.to_dict()["calibration"]["interval"] == "jackknife"
    (boot,), _ = analyse(tiny, done)
    (jack,), ex = analyse(jk, done)
    assert jack["A"]["A"] == pytest.approx(boot["A"]["A"], rel=1e-12)
    assert jack["A"]["interval"] != boot["A"]["interval"]
    n_blocks = [p["n_blocks"] for p in ex[0]["profiles"]]
    assert [j.size for j in ex[0]["A"].jackknife] == n_blocks
    assert any("batches shorter than a wall travel of 50" in r and "R = 10 (2.5)" in r for r in boot["A"]["reasons"])
    d["calibration"]["interval"] = "seeds"
    with pytest.raises(ParameterError, match="calibration.interval = 'seeds'"):
        Campaign.from_dict(d)


def test_a_material_without_a_fit_of_A_records_an_int_status(done, tiny, monkeypatch):
    """Where no fit of A is made, the material's A.status is still a FitStatus number
    (SKIPPED without a usable profile, FAILED where fit_A refuses its input), as every fit's
    is, and a result file keeps it as that int."""
    from ngf.calibrate import FitStatus
    from ngf.campaign import analysis

    monkeypatch.setattr(analysis, "_usable", lambda profiles: [])
    (res,), _ = analysis.analyse(tiny, done)
    assert res["A"]["status"] == FitStatus.SKIPPED and type(res["A"]["status"]) is int
    assert json.loads(json.dumps(res["A"]))["status"] == 5
    monkeypatch.undo()

    def refuse(*args, **kwargs):
        raise ParameterError("I_range: refused for the test")
    monkeypatch.setattr(analysis, "fit_A", refuse)
    (res,), _ = analysis.analyse(tiny, done)
    assert res["A"] == {"status": FitStatus.FAILED, "message": "I_range: refused for the test"}
    assert type(res["A"]["status"]) is int


def test_preset_show_round_trips(capsys):
    for name in ("quick", "study", "paper"):
        assert cli(["campaign", "show", name]) == 0
        text = capsys.readouterr().out
        c = Campaign.from_toml(text)
        assert c.to_dict() == Campaign.preset(name).to_dict()
    paper = Campaign.preset("paper")
    assert len(paper.materials) == 7 and len(paper.planar["V"]) == 8 and len(paper.annular) == 3
    assert len(paper.runs()) == 7 * 11


@pytest.mark.parametrize("edit,needle", [
    (("mu_surf = 0.4", "mu_surf = 0.4\nfriction = 3"), "material[0].friction: unknown key"),
    (("gap = 10.0", "gap = \"wide\""), "planar.gap = 'wide': expected a number"),
    (("mu_surf = 0.4", "mu_surf = -1.0"), "mu_surf = -1.0"),
    (("[calibration]", "[calibrate]"), "calibrate: unknown section"),
    (("V = [0.5, 1.0, 2.0, 4.0]", "V = [0.5, 1.0]"), "planar.V"),
    (("n_boot = 20", "n_boot = 2.5"), "calibration.n_boot = 2.5: expected an integer"),
    (("sector = 0.25", "sector = 0.5"), "sector = 0.5"),
    (("[[material]]", "[[material"), "not valid TOML"),
    (("n_boot = 20", "n_boot = 20\nstress = \"kinetic\""), "calibration.stress = 'kinetic'"),
    (("n_boot = 20", "n_boot = 20\naverage = \"volume\""), "calibration.average = 'volume'"),
])
def test_bad_campaign_file_exit_2_nothing_run(tmp_path, capsys, edit, needle):
    refused_in_one_line(tmp_path, capsys, TINY.read_text().replace(*edit, 1), needle)


def refused_in_one_line(tmp_path, capsys, text, needle):
    """``ngf reproduce`` on campaign ``text``: exit 2, one line holding ``needle``, nothing made."""
    f = tmp_path / "c.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert cli(["reproduce", "--campaign", str(f), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists()


#: TINY for two materials, with overrides for one run of each kind of the second
OVERRIDDEN = TINY.read_text().replace("[[material]]\nmu_surf = 0.4",
                                      "[[material]]\nmu_surf = 0.4\n\n[[material]]\nmu_surf = 0.2") + """
[[override]]
mu_surf = 0.2
cell = "annular"
R = 10.0
travel_steady = 30.0

[[override]]
mu_surf = 0.2
cell = "planar"
V = 2.0
travel_average = 6.0
"""


def test_override_changes_only_the_runs_it_names():
    from ngf.report import results as rf

    c = Campaign.from_toml(OVERRIDDEN)
    plain = Campaign.from_toml(OVERRIDDEN.split("[[override]]")[0])
    changed = [(a, b) for a, b in zip(plain.runs(), c.runs()) if a != b]
    assert [(b["material"]["mu_surf"], b["kind"]) for _, b in changed] == [(0.2, "planar"), (0.2, "annular")]
    (p0, p1), (a0, a1) = changed
    assert p1["cell"]["V"] == 2.0 and p1["cell"]["travel_average"] == 6.0
    assert {k: v for k, v in p1["cell"].items() if k != "travel_average"} == \
        {k: v for k, v in p0["cell"].items() if k != "travel_average"}
    assert a1["cell"] == {**a0["cell"], "travel_steady": 30.0}
    assert run_path(Path("."), a1) != run_path(Path("."), a0)       # its own cache file
    # one material's campaign keeps its overrides, and the file round-trips
    hi, lo = c.only(c.materials[0]), c.only(c.materials[1])
    assert hi.overrides == [] and len(lo.overrides) == 2 and lo.runs() == c.runs()[len(hi.runs()):]
    assert hi.runs() == plain.only(plain.materials[0]).runs()
    assert rf._spec_key(hi) == rf._spec_key(plain.only(plain.materials[0]))
    assert rf._spec_key(lo) != rf._spec_key(plain.only(plain.materials[1]))
    assert Campaign.from_toml(c.to_toml()).to_dict() == c.to_dict()
    assert "override" not in plain.to_dict()


@pytest.mark.parametrize("edit,needle", [
    (("mu_surf = 0.2\ncell = \"annular\"", "mu_surf = 0.3\ncell = \"annular\""),
     "override[0].mu_surf = 0.3: not one of the campaign's materials (0.4, 0.2)"),
    (("R = 10.0\ntravel_steady", "R = 11.0\ntravel_steady"), "override[0].R = 11.0: not the R of an [[annular]] table (10)"),
    (("V = 2.0\ntravel_average", "V = 3.0\ntravel_average"), "override[1].V = 3.0: not one of planar.V"),
    (("V = 2.0\ntravel_average", "R = 10.0\ntravel_average"), "override[1]: a planar override picks its run by V"),
    (("cell = \"annular\"", "cell = \"hopper\""), "override[0].cell = 'hopper': allowed values"),
    (("travel_steady = 30.0", "sector = 0.5"), "override[0].sector: unknown key"),
    (("travel_average = 6.0", ""), "override[1]: changes nothing"),
    (("travel_steady = 30.0", "travel_steady = -1.0"), "travel_steady = -1.0"),
])
def test_bad_override_one_line_exit_2(tmp_path, capsys, edit, needle):
    assert edit[0] in OVERRIDDEN
    refused_in_one_line(tmp_path, capsys, OVERRIDDEN.replace(*edit, 1), needle)


#: OVERRIDDEN with a fifth planar velocity for its second material, run at its own time step
EXTRA = OVERRIDDEN + """
[[override]]
mu_surf = 0.2
cell = "planar"
extra_V = [0.25]

[[override]]
mu_surf = 0.2
cell = "planar"
V = 0.25
dt_fraction = 0.02
"""


def test_extra_V_adds_one_materials_run_as_a_campaign_with_that_V_has_it():
    c, base = Campaign.from_toml(EXTRA), Campaign.from_toml(OVERRIDDEN)
    hi, lo = c.only(c.materials[0]), c.only(c.materials[1])
    assert hi.runs() == base.only(base.materials[0]).runs()          # the other material unchanged
    assert c.planar_V(c.materials[1]) == [0.5, 1.0, 2.0, 4.0, 0.25]
    new = [s for s in lo.runs() if s not in base.runs()]
    assert len(new) == 1 and new[0]["cell"]["V"] == 0.25 and new[0]["dt_fraction"] == 0.02
    # the same specification (and cache file) as a campaign whose planar.V has 0.25 at that step
    d = base.only(base.materials[1]).to_dict()
    d["planar"]["V"] = [0.25] + d["planar"]["V"]
    d["planar"]["dt_fraction"] = 0.02
    assert new[0] == Campaign.from_dict(d).runs()[0]
    assert run_path(Path("."), new[0]) == run_path(Path("."), Campaign.from_dict(d).runs()[0])
    assert [s for s in lo.runs() if s != new[0]] == base.only(base.materials[1]).runs()
    assert Campaign.from_toml(c.to_toml()).to_dict() == c.to_dict()


@pytest.mark.parametrize("edit,needle", [
    (("extra_V = [0.25]", "extra_V = [0.5]"), "override[2].extra_V[0] = 0.5: already one of this material's"),
    (("extra_V = [0.25]", "extra_V = [0.25, 0.25]"), "override[2].extra_V[1] = 0.25: already one"),
    (("extra_V = [0.25]", "extra_V = [0.25]\n\n[[override]]\nmu_surf = 0.2\ncell = \"planar\"\nextra_V = [0.25]"),
     "override[3].extra_V[0] = 0.25: already one"),
    (("extra_V = [0.25]", "extra_V = [-0.25]"), "override[2].extra_V[0] = -0.25"),
    (("extra_V = [0.25]", "extra_V = [0.25]\ntravel_max = 9.0"), "override[2].extra_V: adds planar velocities"),
    (("cell = \"planar\"\nextra_V", "cell = \"annular\"\nextra_V"), "override[2].extra_V: adds planar"),
    (("V = 0.25\ndt_fraction = 0.02", "V = 0.3\ndt_fraction = 0.02"), "override[3].V = 0.3: not one of planar.V or"),
    (("dt_fraction = 0.02", "dt_fraction = 0.5"), "override[3].dt_fraction = 0.5"),
])
def test_bad_extra_V_one_line_exit_2(tmp_path, capsys, edit, needle):
    assert edit[0] in EXTRA
    refused_in_one_line(tmp_path, capsys, EXTRA.replace(*edit, 1), needle)


def test_a_cell_with_its_own_time_step_is_the_run_of_a_campaign_with_that_step():
    base = Campaign.from_toml(TINY.read_text())
    d = base.to_dict()
    d["annular"][0]["dt_fraction"] = 0.02
    mixed = Campaign.from_dict(d)
    d = base.to_dict()
    d["campaign"]["dt_fraction"] = 0.02
    coarse = Campaign.from_dict(d)
    kinds = [s["kind"] for s in base.runs()]
    for kind, b, m, c in zip(kinds, base.runs(), mixed.runs(), coarse.runs()):
        assert m == (c if kind == "annular" else b)         # the same specifications, hashes, files
    assert {s["dt_fraction"] for s in mixed.runs()} == {0.01, 0.02}
    assert Campaign.from_dict(mixed.to_dict()).runs() == mixed.runs()
    assert Campaign.from_toml(mixed.to_toml()).to_dict() == mixed.to_dict()
    d["annular"][0]["dt_fraction"] = 0.5
    with pytest.raises(ParameterError, match=r"annular\[0\]\.dt_fraction = 0\.5"):
        Campaign.from_dict(d)


def test_planar_runs_with_a_longer_transient_keep_their_room_to_be_extended():
    d = Campaign.from_toml(TINY.read_text()).to_dict()
    d["planar"].update(steady="test", travel_max=20.0, t_min=3.0)      # V t_min > 4 from V = 2
    runs = [s["cell"] for s in Campaign.from_dict(d).runs() if s["kind"] == "planar"]
    room = [c["travel_max"] - c["travel_steady"] - c["travel_average"] for c in runs]
    assert [c["travel_steady"] for c in runs] == [4.0, 4.0, 6.0, 12.0]
    assert room == [12.0] * 4                                  # 20 - 4 - 4 at every V
    d["planar"]["steady"] = "fixed"                            # no extensions: the cap as before
    runs = [s["cell"] for s in Campaign.from_dict(d).runs() if s["kind"] == "planar"]
    assert [c["travel_max"] for c in runs] == [20.0, 20.0, 20.0, 20.0]


def test_unknown_preset_and_bad_workers(tmp_path, capsys):
    out = tmp_path / "o"
    assert cli(["reproduce", "--preset", "huge", "--out", str(out)]) == 2
    assert "preset = 'huge': allowed values are 'quick', 'study', 'paper'" in capsys.readouterr().err
    assert cli(["reproduce", "--campaign", str(TINY), "--workers", "0", "--out", str(out)]) == 2
    assert cli(["reproduce", "--campaign", str(TINY), "--scheduler", "local:0", "--out", str(out)]) == 2
    assert not out.exists()


def test_threads_go_only_to_cores_no_run_would_use():
    import numba

    from ngf.campaign.execute import threads_per_run
    from ngf.dem.run import AUTO_THREADS_MIN_GRAINS

    big = AUTO_THREADS_MIN_GRAINS
    top = numba.config.NUMBA_NUM_THREADS
    assert threads_per_run(big - 1, 1, 8) == 1          # small cells: threads do not pay
    assert threads_per_run(big, 2, 2) == 1              # a run per core: processes only
    assert threads_per_run(big, 4, 2) == 1
    assert threads_per_run(big, 1, 2) == min(2, top)    # one run at a time: its cores
    assert threads_per_run(big, 3, 8) == min(2, top)
    assert threads_per_run(big, 1, 10 ** 6) == top      # never more than numba has
