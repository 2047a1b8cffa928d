"""The `ngf dem planar` and `ngf bench` commands: output, metadata, bad input."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from ngf.cli import main

def cli(argv):
    """Exit status of `ngf ARGV` (argparse's own errors exit through SystemExit)."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


TINY = ["--V", "1.0", "--gap", "10", "--width", "10", "--travel-steady", "3", "--travel-average", "3",
        "--n-snapshots", "16", "--n-blocks", "4", "--exclude", "2", "--quiet"]


def test_planar_json_and_file(tmp_path, capsys):
    out = tmp_path / "run.nc"
    rc = main(["dem", "planar", *TINY, "--mu-surf", "0.2", "--seed", "3", "--out", str(out), "--json"])
    assert rc == 0
    rec = json.loads(capsys.readouterr().out)
    for k in ("mu", "mu_err", "I", "I_err", "P", "phi", "n_grains", "steps", "grain_steps_per_s", "out",
              "mu_total", "I_total", "P_total", "I_grains", "P_grains"):
        assert k in rec
    assert rec["out"] == str(out)
    ds = xr.open_dataset(out, engine="h5netcdf")
    a = ds.attrs
    assert a["material_mu_surf"] == 0.2 and a["seed"] == 3 and a["cell_V"] == 1.0
    assert a["ngf_version"] and a["integrator"] == "verlet" and a["dt_fraction"] == 0.01
    for k in ("material_e", "material_kn", "material_kt_kn", "material_polydispersity", "material_damping",
              "cell_gap", "cell_width", "cell_travel_steady", "cell_travel_average", "cell_n_snapshots",
              "cell_gp", "skin", "dt", "d", "m", "P_w"):
        assert k in a, k
    for v in ("wall_x", "wall_y", "wall_shear_force", "wall_normal_force", "v_x", "sigma_xy", "phi",
              "final_x", "final_radius", "bulk_mu", "bulk_I", "sigma_k_xx", "sigma_k_xy", "sigma_k_yy",
              "bulk_mu_total", "bulk_P_total"):
        assert v in ds, v
    assert ds["v_x"].dims == ("block", "y") and ds.sizes["block"] == 4
    assert int(ds["block_snapshots"].sum()) == 16
    assert float(ds["bulk_mu"]) == pytest.approx(rec["mu"])
    assert float(ds["bulk_mu_total"]) == pytest.approx(rec["mu_total"])
    # the wall friction is the ratio of the top-wall loads' time means over the window
    from conftest import window_mean

    dt = a["dt"]
    t_steady = round(a["cell_travel_steady"] / a["cell_V"] / dt) * dt
    fx, _ = window_mean(ds, "wall_shear_force", t_steady)
    fy, _ = window_mean(ds, "wall_normal_force", t_steady)
    assert float(ds["wall_mu"]) == pytest.approx(abs(fx) / fy, rel=1e-9)
    assert np.isfinite(float(ds["wall_mu_err"]))
    # the wall travel equals V t
    np.testing.assert_allclose(ds["wall_x"].values, 1.0 * ds["t"].values, rtol=1e-9)
    ds.close()
    assert [p.name for p in tmp_path.iterdir()] == ["run.nc"]   # no temp files left


@pytest.mark.parametrize("args,needle", [
    (["--V", "-1"], "V = -1.0"),
    (["--V", "nan"], "V = nan"),
    (["--mu-surf", "inf"], "mu_surf"),
    (["--gap", "2"], "gap = 2.0"),
    (["--integrator", "euler"], "integrator = 'euler'"),
    (["--damping", "viscous"], "damping = 'viscous'"),
    (["--dt-fraction", "0.5"], "dt_fraction = 0.5"),
    (["--n-blocks", "1"], "n_blocks = 1"),
    (["--seed", "-4"], "seed = -4"),
    (["--V", "fast"], "--V"),
])
def test_bad_input_exit_2_one_line_no_file(tmp_path, capsys, args, needle):
    out = tmp_path / "run.nc"
    base = ["dem", "planar", "--V", "1.0", "--gap", "10", "--width", "10", "--exclude", "2", "--quiet"]
    assert cli(base + args + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_unwritable_output_is_refused_before_running(tmp_path, capsys):
    rc = main(["dem", "planar", *TINY, "--out", str(tmp_path / "run.txt")])
    assert rc == 2 and "out =" in capsys.readouterr().err
    (tmp_path / "sub").mkdir()
    rc = main(["dem", "planar", *TINY, "--out", str(tmp_path / "sub")])
    assert rc == 2


def test_bench_json(capsys):
    rc = main(["bench", "--gap", "10", "--width", "10", "--steps", "200", "--repeats", "1",
               "--warmup", "0.5", "--json"])
    assert rc == 0
    rec = json.loads(capsys.readouterr().out)
    assert set(rec["grain_steps_per_s"]) == {"verlet", "gear3"}
    assert rec["threads"] == 1 and rec["steps"] == 200 and rec["n_grains"] > 50
    assert all(v > 0 for v in rec["grain_steps_per_s"].values())


def test_bench_cells_runs_the_study_cell_as_a_run_steps_it(capsys):
    """--cells: the study preset's own planar cell (its size, V and time step), stepped in its
    protocol's record intervals; the parts of the step add up to the time it took, and the
    figures are the ones printed."""
    from ngf.benchmark import PARTS
    from ngf.campaign import Campaign
    from ngf.campaign.execute import build
    from ngf.dem.run import schedule

    rc = main(["bench", "--cells", "planar", "--wall-speed", "5", "--records", "2", "--warmup", "0.2", "--json"])
    assert rc == 0
    (rec,) = json.loads(capsys.readouterr().out)
    spec = next(s for s in Campaign.preset("study").runs()
                if s["kind"] == "planar" and s["material"]["mu_surf"] == 0.4 and s["cell"]["V"] == 5.0)
    mat, cell = build(spec)
    dt = mat.time_step(spec["dt_fraction"])
    assert rec["cell"] == "planar" and rec["n_grains"] == cell.n_grains(mat) and rec["dt"] == dt
    assert rec["interval"] == schedule(cell, dt).interval and rec["steps"] == 2 * rec["interval"]
    assert list(rec["share"]) == list(PARTS) and sum(rec["share"].values()) == pytest.approx(1.0, rel=1e-9)
    assert rec["share"]["forces"] > 0 and all(v >= 0 for k, v in rec["share"].items() if k != "forces")
    assert rec["grain_steps_per_s"] > 0 and rec["engine_alone_grain_steps_per_s"] > 0


@pytest.mark.parametrize("args,needle", [
    (["--cells", "R30"], "cells = 'R30'"),
    (["--cells", "planar", "--wall-speed", "0.3"], "wall_speed = 0.3"),
    (["--cells", "--mu-surf", "0.3"], "mu_surf = 0.3"),
    (["--cells", "planar", "--records", "0"], "records = 0"),
    # options the study's cells do not use are refused, not ignored
    (["--cells", "planar", "--gap", "10"], "gap = 10.0: --gap is not used with --cells"),
    (["--cells", "R25", "--steps", "100"], "steps = 100: --steps is not used with --cells"),
    (["--cells", "--integrator", "gear3"], "--integrator is not used with --cells"),
    (["--records", "5"], "records = 5: --records is not used without --cells"),
])
def test_bench_cells_bad_input_one_line_exit_2(args, needle, capsys):
    assert cli(["bench", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_entry_point_runs():
    r = subprocess.run([sys.executable, "-m", "ngf.cli", "dem", "planar", "--V", "0", "--out", "x.nc"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "V = 0.0" in r.stderr and "Traceback" not in r.stderr


def test_annular_json_and_file(tmp_path, capsys):
    out = tmp_path / "ann.nc"
    rc = main(["dem", "annular", "--R", "10", "--sector", "0.25", "--V", "1", "--travel-steady", "8",
               "--travel-average", "4", "--n-snapshots", "8", "--n-blocks", "4", "--out", str(out),
               "--quiet", "--json"])
    assert rc == 0
    rec = json.loads(capsys.readouterr().out)
    for k in ("S_w", "mu_wall", "R", "Ro", "n_grains", "steps", "grain_steps_per_s", "out",
              "r", "v_theta", "mu", "I", "P", "phi"):
        assert k in rec, k
    assert rec["R"] == 10.0 and rec["mu_wall"] == rec["S_w"] and len(rec["r"]) == len(rec["v_theta"]) > 100
    ds = xr.open_dataset(out, engine="h5netcdf")
    for v in ("v_theta", "sigma_rr", "sigma_tt", "sigma_rt", "phi", "block_torque", "Ro", "inner_torque",
              "outer_pressure", "S_w", "sigma_k_rr", "sigma_k_tt", "sigma_k_rt"):
        assert v in ds, v
    assert ds.attrs["cell_kind"] == "annular" and ds.attrs["cell_R"] == 10.0
    ds.close()


@pytest.mark.parametrize("args,needle", [
    (["--R", "3"], "R = 3.0"),
    (["--R", "10"], "sector = None"),
    (["--R", "10", "--sector", "0.02"], "fewer than 2 wall grains"),
    (["--R", "25", "--sector", "0.03"], "sector = 0.03: the arc"),
    (["--R", "25", "--sector", "0.3"], "sector = 0.3"),
])
def test_annular_bad_geometry(tmp_path, capsys, args, needle):
    out = tmp_path / "a.nc"
    assert cli(["dem", "annular", *args, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists()
