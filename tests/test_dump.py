"""Trajectories: the frames read back are the state; a resumed run continues its dump with no
frame missing or repeated; `ngf export` writes the frame of a run file."""
import numpy as np
import pytest

from ngf.dem import AnnularCell, PlanarCell, Simulation, run
from ngf.dem.dump import Dump, read_frames
from ngf.material import Material

SHORT = {"travel_steady": 2.0, "travel_average": 2.0, "n_snapshots": 8, "n_blocks": 4}
CELLS = {"planar": lambda: PlanarCell(V=1.0, gap=10.0, width=10.0, exclude=2.0, **SHORT),
         "annular": lambda: AnnularCell(R=10.0, sector=0.25, V=1.0, **SHORT)}


@pytest.mark.parametrize("fmt", ["xyz", "lammps"])
@pytest.mark.parametrize("kind", ["planar", "annular"])
def test_frames_read_back_equal_the_state(tmp_path, kind, fmt):
    cell, mat = CELLS[kind](), Material()
    sim = Simulation(cell, mat, seed=1)
    path = tmp_path / f"t.{fmt}"
    ds = run(cell, mat, sim=sim, dump=Dump(path, fmt, every="1steps"))       # a frame at every record
    frames = read_frames(path, fmt)
    assert len(frames) >= 10 and all(b["step"] > a["step"] for a, b in zip(frames, frames[1:]))
    last = frames[-1]
    assert last["step"] == ds.attrs["steps"]
    assert last["time"] == pytest.approx(ds.attrs["steps"] * ds.attrs["dt"], rel=1e-12)
    o = np.argsort(sim.st.gid, kind="stable")
    np.testing.assert_array_equal(last["id"], sim.st.gid[o] + 1)
    np.testing.assert_array_equal(last["type"], ds["final_body"].values[o] + 1)
    for col, var in (("x", "final_x"), ("y", "final_y"), ("vx", "final_vx"), ("vy", "final_vy"),
                     ("omega", "final_omega"), ("radius", "final_radius")):
        np.testing.assert_allclose(last[col], ds[var].values[o], rtol=1e-9, atol=1e-12, err_msg=col)
    assert np.all(last["z"] == 0) and np.all(last["vz"] == 0)
    for fr in frames:                      # every frame holds every grain, in the box
        assert fr["id"].size == ds.sizes["grain"]
    if fmt == "lammps":
        (xlo, xhi), (ylo, yhi), _ = last["box"]
        assert xlo <= last["x"].min() and last["y"].max() <= yhi
        if kind == "planar":
            assert (xlo, xhi) == (0.0, 10.0)


@pytest.mark.parametrize("fmt", ["xyz", "lammps"])
def test_a_resumed_run_continues_its_dump(tmp_path, fmt):
    """Interrupted after a checkpoint (with frames written after it, simulated by extra
    bytes), then resumed: the same dump as an uninterrupted run, byte for byte."""
    cell, mat = CELLS["planar"](), Material()
    ref = tmp_path / f"ref.{fmt}"
    whole = run(cell, mat, seed=2, dump=Dump(ref, fmt, every="2steps"))

    class Stop:
        n = 0

        def threads(self):
            return 1

        def report(self, steps, total, n_flow):
            Stop.n += 1
            if Stop.n == 9:
                raise KeyboardInterrupt

    path, ck = tmp_path / f"run.{fmt}", tmp_path / "run.ckpt"
    with pytest.raises(KeyboardInterrupt):
        run(cell, mat, seed=2, dump=Dump(path, fmt, every="2steps"), checkpoint=ck, checkpoint_every=0.0,
            control=Stop())
    with open(path, "a") as f:
        f.write("a frame the checkpoint does not know of\n")
    again = run(cell, mat, seed=2, dump=Dump(path, fmt, every="2steps"), checkpoint=ck, resume=True)
    assert path.read_bytes() == ref.read_bytes()
    np.testing.assert_array_equal(again["final_x"].values, whole["final_x"].values)


def test_export_writes_the_frame_of_a_run_file(tmp_path, capsys):
    from ngf.cli import main
    from ngf.io import write_dataset

    ds = run(CELLS["annular"](), Material(), seed=1)
    src = write_dataset(ds, tmp_path / "a.nc")
    assert main(["export", str(src), "--format", "lammps"]) == 0
    (fr,) = read_frames(tmp_path / "a.lammpstrj", "lammps")
    np.testing.assert_allclose(fr["x"], ds["final_x"].values, rtol=1e-9)
    assert fr["step"] == ds.attrs["steps"] and "1 frame of" in capsys.readouterr().out
    assert main(["export", str(src), "--format", "pdb"]) == 2
    assert main(["export", str(tmp_path / "missing.nc")]) == 2
