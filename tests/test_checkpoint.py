"""Checkpoints: a run killed with SIGKILL at a random moment and resumed ends bitwise
identical to an uninterrupted run, for both integrators and both cells."""
import os
import random
import signal
import subprocess
import sys
import time

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ngf.cli import main

CELLS = {
    "planar": ["planar", "--V", "1", "--gap", "10", "--width", "10", "--exclude", "2",
               "--travel-steady", "8", "--travel-average", "8", "--n-snapshots", "16", "--n-blocks", "4"],
    "annular": ["annular", "--R", "10", "--sector", "0.25", "--V", "1", "--travel-steady", "8",
                "--travel-average", "8", "--n-snapshots", "16", "--n-blocks", "4"],
}


def dem_args(cell, integrator, out):
    return ["dem", *CELLS[cell], "--integrator", integrator, "--seed", "2", "--out", str(out), "--quiet"]


def same_data(a, b):
    A = xr.open_dataset(a, engine="h5netcdf").load()
    B = xr.open_dataset(b, engine="h5netcdf").load()
    assert set(A.data_vars) == set(B.data_vars)
    for k in A.data_vars:
        np.testing.assert_array_equal(A[k].values, B[k].values, err_msg=k)
    for k in A.coords:
        np.testing.assert_array_equal(A[k].values, B[k].values, err_msg=k)
    for k, v in A.attrs.items():
        if k not in ("wall_time_s", "grain_steps_per_s"):
            assert B.attrs[k] == v or (isinstance(v, float) and np.isnan(v)), k


@pytest.mark.parametrize("cell", ["planar", "annular"])
@pytest.mark.parametrize("integrator", ["verlet", "gear3"])
def test_sigkill_and_resume_is_bitwise_identical(tmp_path, cell, integrator):
    ref = tmp_path / "ref.nc"
    assert main(dem_args(cell, integrator, ref)) == 0
    out = tmp_path / "run.nc"
    ckpt = tmp_path / "run.nc.ckpt"
    rng = random.Random(f"{cell}-{integrator}")
    for attempt in range(6):
        cmd = [sys.executable, "-m", "ngf.cli", *dem_args(cell, integrator, out), "--checkpoint-every", "0"]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.time()
        while not ckpt.exists() and proc.poll() is None and time.time() - t0 < 120:
            time.sleep(0.005)
        time.sleep(rng.uniform(0.0, 0.4))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if not out.exists():
            break
        out.unlink()                     # it finished before the kill: try again
    assert not out.exists(), "the run always finished before it could be killed"
    assert ckpt.exists() or os.path.exists(str(ckpt) + ".prev")
    # resume (possibly after a second kill) and finish
    assert main(dem_args(cell, integrator, out) + ["--resume"]) == 0
    same_data(ref, out)
    assert not ckpt.exists() and not os.path.exists(str(ckpt) + ".prev")   # removed at the end


def test_sigterm_writes_a_checkpoint_and_resume_finishes(tmp_path):
    longer = ["dem", *CELLS["annular"], "--seed", "2", "--quiet"]
    longer[longer.index("--travel-steady") + 1] = "40"
    ref = tmp_path / "ref.nc"
    assert main(longer + ["--out", str(ref)]) == 0
    out = tmp_path / "run.nc"
    ckpt = tmp_path / "run.nc.ckpt"
    cmd = [sys.executable, "-m", "ngf.cli", *[a for a in longer if a != "--quiet"], "--out", str(out),
           "--checkpoint-every", "1000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seen = b""
    while b"grain-step/s]" not in seen and proc.poll() is None:   # the progress bar: the run loop is on
        seen += proc.stderr.read1(256)
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    _, rest = proc.communicate(timeout=120)
    err = (seen + rest).decode(errors="replace")
    assert proc.returncode == 130 and "interrupted" in err and "--resume" in err, (proc.returncode, err)
    assert ckpt.exists() and not out.exists()
    assert main(longer + ["--out", str(out), "--resume"]) == 0
    same_data(ref, out)


def _stopped_run(cell, mat, path, n, write=True):
    """The states a run (seed 1) checkpoints at each event until it stops itself at the n-th;
    each written to ``path`` when ``write``."""
    from ngf.dem import checkpoint as ck
    from ngf.dem import run

    class Stop(Exception):
        pass
    got = []
    orig = ck.save

    def save_then_maybe_stop(p, k, state):
        if write:
            orig(p, k, state)
        got.append(state)
        if len(got) == n:
            raise Stop
    ck.save = save_then_maybe_stop
    try:
        with pytest.raises(Stop):
            run(cell, mat, seed=1, checkpoint=path, checkpoint_every=0.0)
    finally:
        ck.save = orig
    return got


def test_corrupt_newest_checkpoint_falls_back_to_the_previous(tmp_path):
    from ngf.dem import PlanarCell, run
    from ngf.dem import checkpoint as ck
    from ngf.material import Material

    cell = PlanarCell(V=1.0, gap=10, width=10, exclude=2, travel_steady=4, travel_average=4,
                      n_snapshots=8, n_blocks=4)
    mat = Material()
    ref = run(cell, mat, seed=1)
    path = tmp_path / "x.ckpt"
    key = ck.inputs_key(cell, mat, 1, "verlet", 0.01, 0.3)

    # a run that stops itself after a few events, leaving two checkpoints
    saved = [st["sim"]["step"] for st in _stopped_run(cell, mat, path, 3)]
    orig = ck.save
    assert path.exists() and os.path.exists(str(path) + ".prev")
    raw = bytearray(path.read_bytes())
    raw[100] ^= 0xFF                                   # damage the newest
    path.write_bytes(bytes(raw))
    state = ck.load(path, key)
    assert state["sim"]["step"] == saved[1]           # the previous one
    res = run(cell, mat, seed=1, checkpoint=path, resume=True)
    for k in ref.data_vars:
        np.testing.assert_array_equal(ref[k].values, res[k].values, err_msg=k)
    # a checkpoint of other inputs is refused with one clear error
    orig(path, "other-key", {"event": 0})
    from ngf.errors import ParameterError
    with pytest.raises(ParameterError, match="made with other inputs"):
        ck.load(path, key)


def _old_layout(sim):
    """The attributes of ``sim`` as the code before ngf.dem.blocks.BlockPlan pickled them."""
    import copy

    old = copy.deepcopy(sim.__dict__)
    plan = old.pop("plan")
    old.update(blocks=plan.bs, _col=plan.col, compact=plan.compact)
    for name in ("cstart", "colpos", "nslots", "tl", "racc", "bs"):
        setattr(old["nl"], name, getattr(plan, name))
    return old


class _Pickled:
    """Pickles as a Simulation whose attributes are ``attrs`` (a format-1 checkpoint's)."""

    def __init__(self, attrs):
        self.attrs = attrs

    def __reduce__(self):
        from ngf.dem.run import Simulation

        return (Simulation.__new__, (Simulation,), self.attrs)


def test_a_format_1_checkpoint_is_converted_and_the_run_resumes_bitwise(tmp_path):
    """A checkpoint of the code before named fields (the pickled Simulation, of the layout
    before the block plan, and RunRecorder) is read, converted and resumed: the run ends as
    the uninterrupted one, and its next checkpoint is format 2."""
    import hashlib
    import pickle

    from ngf.dem import PlanarCell, run
    from ngf.dem import checkpoint as ck
    from ngf.dem.output import RunRecorder
    from ngf.dem.run import Simulation
    from ngf.errors import ParameterError
    from ngf.material import Material

    cell = PlanarCell(V=1.0, gap=10, width=10, exclude=2, travel_steady=4, travel_average=4,
                      n_snapshots=8, n_blocks=4)
    mat = Material()
    ref = run(cell, mat, seed=1)
    path = tmp_path / "x.ckpt"

    got = _stopped_run(cell, mat, path, 4, write=False)
    orig = ck.save
    state = dict(got[-1])
    sim = Simulation.from_fields(cell, mat, state["sim"])
    rec = RunRecorder.from_fields(sim, state["rec"])
    state.update(sim=_Pickled(_old_layout(sim)), rec=rec,
                 key=ck.inputs_key_v1(cell, mat, 1, "verlet", 0.01, 0.3))
    payload = pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)
    path.write_bytes(ck.MAGIC_V1 + hashlib.sha256(payload).digest() + payload)
    key = ck.inputs_key(cell, mat, 1, "verlet", 0.01, 0.3)
    loaded = ck.load(path, key, ck.inputs_key_v1(cell, mat, 1, "verlet", 0.01, 0.3))
    assert loaded["format"] == 2 and loaded["sim"]["step"] == sim.step > 0
    with pytest.raises(ParameterError, match="other inputs"):
        ck.load(path, key, "another run's key")
    fmt, steps = [], []

    def save_and_note(p, k, st):
        orig(p, k, st)
        fmt.append(Path(p).read_bytes()[:8])
        steps.append(st["sim"]["step"])
    ck.save = save_and_note
    try:
        res = run(cell, mat, seed=1, checkpoint=path, resume=True, checkpoint_every=0.0)
    finally:
        ck.save = orig
    assert steps[0] > sim.step and set(fmt) == {ck.MAGIC}     # resumed, then format 2
    for k in ref.data_vars:
        np.testing.assert_array_equal(ref[k].values, res[k].values, err_msg=k)


def test_a_simulation_pickled_before_the_block_plan_resumes_bitwise():
    """A checkpoint of the code before ngf.dem.blocks.BlockPlan (the blocks, the slots and the
    kernel choice kept on the Simulation and its NeighborList) resumes as the run goes on."""
    import pickle

    from ngf.dem import PlanarCell
    from ngf.dem.run import Simulation
    from ngf.material import Material

    sim = Simulation(PlanarCell(V=1.0, gap=10, width=10, exclude=2), Material(), seed=2,
                     block_grains=32)
    sim.advance(400)
    assert sim.plan.n_blocks > 1 and sim.plan.nslots > 0
    old = _old_layout(sim)
    plan = sim.plan
    back = Simulation.__new__(Simulation)
    back.__setstate__(pickle.loads(pickle.dumps(old)))
    assert not hasattr(back.nl, "cstart") and back.plan.nslots == plan.nslots
    sim.advance(600)
    back.advance(600)
    for name in ("x", "y", "vx", "vy", "w", "fx", "fy", "tq"):
        np.testing.assert_array_equal(getattr(back.st, name), getattr(sim.st, name), err_msg=name)
    np.testing.assert_array_equal(back.nl.hist, sim.nl.hist)
