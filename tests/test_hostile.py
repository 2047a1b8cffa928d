"""Hostile input (property-based): every bad input ends with one clear line, exit 2,
no traceback, and no file left behind.  Counts are printed in the test summary."""
import math
import os
import string

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import HOSTILE_COUNTS
from ngf.campaign.spec import dump_toml
from ngf.cli import main

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck),
                    derandomize=True)   # the same cases on every run: CI cannot be flaky


def run_cli(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    cap = capsys.readouterr()
    return rc, cap.err


def count(key):
    HOSTILE_COUNTS[key] = HOSTILE_COUNTS.get(key, 0) + 1


def assert_clean_failure(rc, err, folder):
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("ngf: error:"), err
    assert "Traceback" not in err
    assert list(folder.iterdir()) == [], list(folder.iterdir())


# one invalid value per example, the others valid or not
BAD_NUMBERS = st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e400", "-0.5", "1e12", "abc", "", "1,5",
                               "0x10", "--", "None", "[]"])
# flag -> (low, high, low included); None: integer flags
PLANAR_FLAGS = {"--V": (0.0, 100.0, False), "--gap": (4.0, 1e4, True), "--width": (8.0, 1e5, True),
                "--mu-surf": (0.0, 10.0, True), "--e": (0.0, 1.0, False), "--dt-fraction": (0.0, 0.2, False),
                "--travel-steady": (0.0, 1e7, True), "--travel-average": (0.0, 1e7, False),
                "--skin": (0.0, 2.0, False), "--polydispersity": (0.0, 0.9, True),
                "--n-snapshots": None, "--n-blocks": None, "--seed": None, "--exclude": (0.0, 1e4, True)}


def _is_valid(flag, text):
    """Whether ``text`` is an allowed value of ``flag`` (then the example is skipped)."""
    try:
        x = float(text)
    except ValueError:
        return False
    if not math.isfinite(x):
        return False
    rng = PLANAR_FLAGS[flag]
    if rng is None:
        return flag == "--seed" and x >= 0 and x == int(x) or (flag != "--seed" and x == int(x) and x >= 2)
    lo, hi, incl = rng
    return (lo <= x if incl else lo < x) and x <= hi


@SETTINGS
@given(flag=st.sampled_from(sorted(PLANAR_FLAGS)), bad=BAD_NUMBERS,
       cell=st.sampled_from(["planar", "annular"]), json=st.booleans())
def test_dem_command_rejects_bad_numbers(tmp_path_factory, capsys, flag, bad, cell, json):
    if _is_valid(flag, bad):
        return
    if cell == "annular" and flag in ("--gap", "--width", "--exclude"):
        flag = "--R"
        bad = "3" if bad in ("1e12",) else bad
    folder = tmp_path_factory.mktemp("h")
    argv = ["dem", cell, flag, bad, "--out", str(folder / "run.nc"), "--quiet"] + (["--json"] if json else [])
    if cell == "annular" and flag != "--R":
        argv += ["--R", "25"]
    rc, err = run_cli(argv, capsys)
    count(f"ngf dem {cell} bad numbers")
    assert_clean_failure(rc, err, folder)


@SETTINGS
@given(word=st.text(alphabet=string.ascii_letters + string.digits + "-_ ", min_size=0, max_size=12))
def test_choice_flags_reject_unknown_words(tmp_path_factory, capsys, word):
    if word in ("verlet", "gear3", "restitution", "paper", "rebound"):
        return
    folder = tmp_path_factory.mktemp("h")
    for flag in ("--integrator", "--damping"):
        rc, err = run_cli(["dem", "planar", flag, word, "--out", str(folder / "r.nc"), "--quiet"], capsys)
        count("ngf dem choice flags")
        assert_clean_failure(rc, err, folder)


@SETTINGS
@given(flag=st.sampled_from(["--mu-surf", "--A", "--Ro-factor", "--R", "--V", "--n"]), bad=BAD_NUMBERS)
def test_predict_rejects_bad_numbers(tmp_path_factory, capsys, flag, bad):
    if bad == "1e12" or (bad == "0" and flag == "--mu-surf"):
        return        # valid values (a huge A is allowed; μ_surf = 0 is in Table 2)
    folder = tmp_path_factory.mktemp("h")
    out = folder / "pred"
    argv = ["predict", "--mu-surf", "0.4", flag, bad, "--out", str(out)]
    if flag == "--mu-surf":
        argv = ["predict", "--mu-surf", bad, "--out", str(out)]
    rc, err = run_cli(argv, capsys)
    count("ngf predict bad numbers")
    if rc == 0:
        pytest.fail(f"accepted {flag} {bad}")
    assert_clean_failure(rc, err, folder)


TINY = {"campaign": {"name": "h", "seed": 0}, "material": [{"mu_surf": 0.4}],
        "planar": {"V": [0.5, 1.0, 2.0, 4.0], "gap": 10.0, "width": 10.0, "travel_steady": 2.0,
                   "travel_average": 2.0, "n_snapshots": 8, "n_blocks": 4, "exclude": 2.0},
        "annular": [{"R": 10.0, "sector": 0.25}], "calibration": {"n_boot": 5}}

PATHS = [("campaign", "seed"), ("campaign", "integrator"), ("campaign", "dt_fraction"), ("material", "mu_surf"),
         ("material", "e"), ("material", "damping"), ("planar", "V"), ("planar", "gap"), ("planar", "n_blocks"),
         ("planar", "travel_average"), ("annular", "R"), ("annular", "sector"), ("calibration", "I_range"),
         ("calibration", "bc"), ("calibration", "n_boot")]
WRONG = st.one_of(st.just("text"), st.just(True), st.just(float("nan")), st.just(float("inf")),
                  st.just(-1.0), st.just(-7), st.just([]), st.just(["a"]), st.just(1e300), st.just(0))


def _set(d, path, value):
    sec, key = path
    t = d[sec][0] if isinstance(d[sec], list) else d[sec]
    t[key] = value


@SETTINGS
@given(kind=st.sampled_from(["unknown_key", "unknown_section", "wrong_value", "missing", "garbage"]),
       path=st.sampled_from(PATHS), value=WRONG,
       junk=st.text(alphabet=string.printable, min_size=1, max_size=40))
def test_hostile_campaign_files(tmp_path_factory, capsys, kind, path, value, junk):
    import copy

    d = copy.deepcopy(TINY)
    if kind == "unknown_key":
        _set(d, path, 1.0)
        (d[path[0]][0] if isinstance(d[path[0]], list) else d[path[0]])["x_" + path[1]] = 1
        text = dump_toml(d)
    elif kind == "unknown_section":
        text = dump_toml(d) + "\n[extra]\na = 1\n"
    elif kind == "wrong_value":
        valid_alternatives = {("campaign", "seed"): (0,), ("annular", "sector"): (), ("calibration", "n_boot"): (0,),
                              ("planar", "travel_average"): (1e300,), ("planar", "gap"): (1e300,),
                              ("annular", "R"): (1e300,)}
        if value in valid_alternatives.get(path, ()) or (path == ("campaign", "seed") and value == 0):
            return
        if isinstance(value, list) and path in (("planar", "V"), ("calibration", "I_range")) and value == []:
            pass
        _set(d, path, value)
        text = dump_toml(d)
    elif kind == "missing":
        del d["material"][0]["mu_surf"]
        text = dump_toml(d)
    else:
        text = junk + "\n" + dump_toml(d)[: len(junk) * 3]
    folder = tmp_path_factory.mktemp("h")
    f = folder / "c.toml"
    f.write_text(text)
    out = folder / "out"
    rc, err = run_cli(["reproduce", "--campaign", str(f), "--out", str(out), "--quiet"], capsys)
    count("campaign files")
    if rc == 0:
        pytest.fail(f"accepted a hostile campaign ({kind} {path} {value!r})")
    f.unlink()
    assert_clean_failure(rc, err, folder)


@SETTINGS
@given(data=st.binary(min_size=0, max_size=2000), cut=st.floats(0.0, 0.99))
def test_fit_and_report_reject_broken_files(tmp_path_factory, capsys, data, cut):
    folder = tmp_path_factory.mktemp("h")
    bad = folder / "run.nc"
    bad.write_bytes(data)
    for argv in (["fit", "local", str(bad)], ["fit", "A", "--local", str(bad), str(bad)],
                 ["report", str(folder)]):
        rc, err = run_cli(argv, capsys)
        count("broken files for fit/report")
        assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert sorted(p.name for p in folder.iterdir()) == ["run.nc"]


def test_truncated_run_files(tmp_path, capsys):
    """Real run files cut at many lengths are refused by `ngf fit` with one line."""
    from ngf.dem import PlanarCell, run
    from ngf.io import write_dataset
    from ngf.material import Material

    ds = run(PlanarCell(V=1.0, gap=10, width=10, travel_steady=2, travel_average=2, n_snapshots=8,
                        n_blocks=4, exclude=2), Material())
    good = tmp_path / "good.nc"
    write_dataset(ds, good)
    raw = good.read_bytes()
    for frac in np.linspace(0.0, 0.98, 25):
        p = tmp_path / "cut.nc"
        p.write_bytes(raw[: int(len(raw) * frac)])
        rc, err = run_cli(["fit", "local", str(p)], capsys)
        count("truncated run files")
        assert rc == 2 and len(err.strip().splitlines()) == 1, err


def test_write_failures_are_one_line(tmp_path, capsys, monkeypatch):
    """A full disk (ENOSPC) while writing: one line, exit 2, no partial file."""
    import errno

    import ngf.io as io

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "run.nc"))
    monkeypatch.setattr("xarray.Dataset.to_netcdf", full)
    rc, err = run_cli(["dem", "planar", "--V", "1", "--gap", "10", "--width", "10", "--exclude", "2",
                       "--travel-steady", "1", "--travel-average", "1", "--n-snapshots", "8", "--n-blocks", "4",
                       "--out", str(tmp_path / "run.nc"), "--quiet"], capsys)
    count("write failures")
    assert rc == 2 and "No space left on device" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
    del io


def test_output_parent_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    for argv in (["dem", "planar", "--out", str(f / "run.nc")], ["reproduce", "--out", str(f / "o")],
                 ["predict", "--mu-surf", "0.4", "--out", str(f / "p")]):
        rc, err = run_cli(argv, capsys)
        count("output below a file")
        assert rc == 2 and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("err", ["EACCES", "EROFS"])
def test_read_only_output_folder(tmp_path, capsys, monkeypatch, err):
    """A read-only folder or file system (simulated: the tests may run as root, for whom
    permission bits do not apply): one line, exit 2, nothing left behind."""
    import errno
    import tempfile

    code = getattr(errno, err)

    def refuse(*a, **k):
        raise OSError(code, os.strerror(code), str(tmp_path))
    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    rc, msg = run_cli(["dem", "planar", "--V", "1", "--gap", "10", "--width", "10", "--exclude", "2",
                       "--travel-steady", "1", "--travel-average", "1", "--n-snapshots", "8", "--n-blocks", "4",
                       "--out", str(tmp_path / "run.nc"), "--quiet"], capsys)
    count("read-only output folders")
    assert rc == 2 and os.strerror(code) in msg and len(msg.strip().splitlines()) == 1, msg
    assert list(tmp_path.iterdir()) == []
