"""Table 2 and the ``ngf predict`` command."""
import csv

import numpy as np
import pytest

from ngf import published
from ngf.cli import main
from ngf.continuum import solve_annular
from ngf.errors import ParameterError
from ngf.rheology import LocalRheology


def read_profile(path):
    lines = path.read_text().splitlines()
    meta = dict(l[2:].split(" = ", 1) for l in lines if l.startswith("# ") and " = " in l and
                not l.startswith("# units"))
    body = [l for l in lines if not l.startswith("#")]
    header = body[0].split(",")
    data = np.array([[float(x) for x in l.split(",")] for l in body[1:]])
    return meta, header, data


# ---------------------------------------------------------------- Table 2
def test_table2_records():
    rows = published.table2()
    assert len(rows) == 7
    assert all(set(r) == {"mu_surf", "A", "mu_s", "mu0", "b", "C"} for r in rows)
    assert [r["mu_surf"] for r in rows] == [0.8, 0.4, 0.2, 0.1, 0.05, 0.025, 0.0]
    rows[0]["A"] = -1  # a copy: the table itself is not modified
    assert published.table2()[0]["A"] > 0


def test_table2_qualitative_findings():
    """SPEC section 9: mu_s falls with mu_surf; A is order one and varies < 10x."""
    rows = sorted(published.table2(), key=lambda r: r["mu_surf"])
    mu_s = [r["mu_s"] for r in rows]
    assert np.all(np.diff(mu_s) > 0)
    A = np.array([r["A"] for r in rows])
    assert 0.3 < A.min() and A.max() < 3 and A.max() / A.min() < 10
    assert A[0] > A[-1]  # rises at small mu_surf
    # every published law is a valid, monotonic LocalRheology
    for r in rows:
        loc = published.local_rheology(r["mu_surf"])
        assert isinstance(loc, LocalRheology) and loc.is_monotonic
        assert loc.mu(0.0) == pytest.approx(r["mu_s"])


def test_record_lookup():
    assert published.record(0.4)["A"] == published.nonlocal_amplitude(0.4)
    assert published.record("0.025")["mu_s"] == published.local_rheology(0.025).mu_s
    with pytest.raises(ParameterError, match="mu_surf = 0.3"):
        published.record(0.3)


# ---------------------------------------------------------------- predict
def test_predict_V(tmp_path, capsys):
    out = tmp_path / "pred"
    rc = main(["predict", "--mu-surf", "0.4", "--R", "25", "50", "--V", "1.5", "--out", str(out)])
    assert rc == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["mu_I.png", "profile_R25.csv", "profile_R50.csv", "summary.csv", "velocity.png"]
    for png in ("mu_I.png", "velocity.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    loc, A = published.local_rheology(0.4), published.nonlocal_amplitude(0.4)
    with open(out / "summary.csv") as fh:
        summary = list(csv.DictReader(fh))
    assert [float(r["R"]) for r in summary] == [25.0, 50.0]
    for R in (25, 50):
        meta, header, data = read_profile(out / f"profile_R{R}.csv")
        assert header == ["r", "mu", "g", "g_loc", "I", "v"]
        assert float(meta["A"]) == A and float(meta["R"]) == R and float(meta["Ro"]) == 3 * R
        r, mu, g, gl, I, v = data.T
        assert r[0] == R and r[-1] == 3 * R
        assert v[0] == pytest.approx(1.5, rel=1e-6) and v[-1] == 0
        muw = float(meta["mu_wall"])
        assert mu[0] == pytest.approx(muw, rel=1e-9)
        # the file holds the solver's answer at that mu_wall (10 significant digits)
        s = solve_annular(R, 3 * R, muw, loc, A, n=int(meta["n"]))
        np.testing.assert_allclose(r, s.r, rtol=1e-9)
        np.testing.assert_allclose(mu, s.mu, rtol=1e-9)
        np.testing.assert_allclose(s.mu, muw * (R / s.r) ** 2, rtol=1e-14)
        np.testing.assert_allclose(g, s.g, rtol=1e-9, atol=1e-300)
        np.testing.assert_allclose(I, s.I, rtol=1e-9, atol=1e-300)
        row = [x for x in summary if float(x["R"]) == R][0]
        assert float(row["mu_wall"]) == pytest.approx(muw, rel=1e-9)
    assert "mu_wall" in capsys.readouterr().out


def test_predict_mu_wall_per_R_and_neumann(tmp_path):
    out = tmp_path / "p2"
    rc = main(["predict", "--mu-surf", "0", "--R", "25", "100", "--mu-wall", "0.3", "0.25",
               "--bc", "neumann", "--Ro-factor", "2.5", "--quiet", "--out", str(out)])
    assert rc == 0
    meta, _, data = read_profile(out / "profile_R100.csv")
    assert meta["bc"] == "neumann" and float(meta["Ro"]) == 250.0
    assert data[0, 1] == pytest.approx(0.25)
    meta25, _, d25 = read_profile(out / "profile_R25.csv")
    assert d25[0, 1] == pytest.approx(0.3)
    # neumann: zero slope of g at the walls (one-sided, to grid accuracy)
    g = d25[:, 2]
    h = d25[1, 0] - d25[0, 0]
    assert abs((g[1] - g[0]) / h) < 0.05 * abs((g[40] - g[0]) / (40 * h))


@pytest.mark.parametrize("argv,name", [
    (["--mu-surf", "0.3"], "mu_surf"),
    (["--mu-surf", "0.4", "--R", "-25"], "R"),
    (["--mu-surf", "0.4", "--R", "25", "25"], "R"),
    (["--mu-surf", "0.4", "--Ro-factor", "1"], "Ro_factor"),
    (["--mu-surf", "0.4", "--V", "0"], "V"),
    (["--mu-surf", "0.4", "--V", "nan"], "V"),
    (["--mu-surf", "0.4", "--mu-wall", "-0.5"], "mu_wall"),
    (["--mu-surf", "0.4", "--R", "25", "50", "--mu-wall", "0.5", "0.6", "0.7"], "mu_wall"),
    (["--mu-surf", "0.4", "--A", "0"], "A"),
    (["--mu-surf", "0.4", "--A", "inf"], "A"),
    (["--mu-surf", "0.4", "--bc", "robin"], "bc"),
])
def test_predict_bad_input(tmp_path, capsys, argv, name):
    out = tmp_path / "nothing" / "here"
    rc = main(["predict", *argv, "--out", str(out)])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"ngf: error: {name} = ") and "\n" not in err
    assert not (tmp_path / "nothing").exists()


def test_predict_exclusive_drive_and_out_is_file(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["predict", "--mu-surf", "0.4", "--V", "1", "--mu-wall", "0.5", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    f = tmp_path / "file"
    f.write_text("keep")
    assert main(["predict", "--mu-surf", "0.4", "--out", str(f)]) == 2
    assert f.read_text() == "keep"
    assert "out = " in capsys.readouterr().err
