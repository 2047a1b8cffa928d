"""Campaigns stop cleanly: SIGTERM or SIGHUP to `ngf reproduce` stops every worker with a
checkpoint, a worker whose campaign process died exits by itself, a failed start leaves no
trace; and the cores a finished run frees go to the runs still going."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ngf.campaign import Campaign, run_campaign
from ngf.campaign.cache import load_verified, run_path

TINY = Path(__file__).parent / "data" / "tiny_campaign.toml"


def slow_campaign(tmp_path):
    """Two annuli that run for tens of seconds each (so that a stop finds them running)."""
    text = TINY.read_text().replace("travel_steady = 20.0\ntravel_average = 10.0",
                                    "travel_steady = 400.0\ntravel_average = 20.0")
    text = text.replace("[[annular]]\nR = 10.0", "[[annular]]\nR = 12.0\nsector = 0.25\nV = 1.0\n"
                        "travel_steady = 400.0\ntravel_average = 20.0\nn_snapshots = 16\nn_blocks = 4\n\n"
                        "[[annular]]\nR = 10.0")
    path = tmp_path / "slow.toml"
    path.write_text(text)
    return path


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:      # a zombie is gone for our purpose
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def start_and_wait_for_workers(toml, out, n=2):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "ngf.cli", "reproduce", "--campaign", str(toml), "--out",
                             str(out), "--workers", "2", "--quiet"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, text=True)
    t0 = time.time()
    pids = []
    while time.time() - t0 < 120:
        try:
            st = json.loads((out / "status.json").read_text())
            pids = [r["pid"] for r in st["running"].values()]
            # both workers past their start-up (they have reported progress)
            if len(pids) >= n and all(r["grain_steps"] > 0 for r in st["running"].values()):
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.3)
    assert len(pids) >= n, "the workers never reported"
    return proc, pids


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_to_the_campaign_stops_every_worker_with_a_checkpoint(tmp_path, sig):
    toml = slow_campaign(tmp_path)
    out = tmp_path / "out"
    proc, pids = start_and_wait_for_workers(toml, out)
    t0 = time.time()
    proc.send_signal(sig)
    proc.wait(timeout=60)
    took = time.time() - t0
    assert proc.returncode == 130, proc.stderr.read()
    assert "interrupted" in proc.stderr.read()
    assert took < 15, took
    t1 = time.time()
    while any(alive(p) for p in pids) and time.time() - t1 < 5:
        time.sleep(0.1)
    assert not any(alive(p) for p in pids), "a worker outlived its campaign"
    assert len(list((out / "runs").glob("*.ckpt"))) >= 2          # each stopped run kept its place
    status = subprocess.run([sys.executable, "-m", "ngf.cli", "campaign", "status", str(out)],
                            capture_output=True, text=True)
    assert "interrupted" in status.stdout and "no campaign process is running" in status.stdout


def test_a_worker_whose_campaign_died_exits_by_itself(tmp_path):
    toml = slow_campaign(tmp_path)
    out = tmp_path / "out"
    proc, pids = start_and_wait_for_workers(toml, out)
    proc.kill()                                   # SIGKILL: the campaign process cannot react
    proc.wait(timeout=10)
    t0 = time.time()
    while any(alive(p) for p in pids) and time.time() - t0 < 20:
        time.sleep(0.2)
    assert not any(alive(p) for p in pids), "orphaned workers"


def test_a_failed_start_leaves_the_folder_as_it_found_it(tmp_path, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_dask(name, *a, **k):
        if name.startswith("dask"):
            raise ImportError(name)
        return real(name, *a, **k)
    monkeypatch.setattr(builtins, "__import__", no_dask)
    camp = Campaign.load(TINY)
    from ngf.errors import ParameterError

    new = tmp_path / "new"
    with pytest.raises(ParameterError, match="dask"):
        run_campaign(camp, new, scheduler="local:2", progress=False)
    assert not new.exists()
    old = tmp_path / "old"
    old.mkdir()
    (old / "notes.txt").write_text("mine")
    with pytest.raises(ParameterError, match="dask"):
        run_campaign(camp, old, scheduler="tcp://nowhere:1", progress=False)
    assert sorted(p.name for p in old.iterdir()) == ["notes.txt"]


def _contents(folder):
    """Every file under ``folder``, with its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_scheduler_that_does_not_answer_leaves_the_folder_as_it_found_it(tmp_path, monkeypatch, capsys):
    """`ngf reproduce --scheduler ADDR` where no scheduler answers: one line naming the
    scheduler, exit 2, and the output folder as it was: gone if it was not there, its files
    (an earlier campaign's log and runs) unchanged and nothing added if it was.  Dask is
    replaced by a connection that fails as ``execute.connect`` fails where no scheduler
    answers, so that the test needs no Dask (the next test has the real one)."""
    import ngf.campaign.execute as ex
    from ngf.cli import main
    from ngf.errors import ParameterError

    def no_scheduler(sched):
        raise ParameterError(f"scheduler = {sched[1]!r}: no Dask scheduler answers there (timed out)")
    monkeypatch.setattr(ex, "check_scheduler", ex.parse_scheduler)        # as if Dask were installed
    monkeypatch.setattr(ex, "connect", no_scheduler)
    addr = "tcp://127.0.0.1:9"

    def reproduce(out):
        rc = main(["reproduce", "--campaign", str(TINY), "--scheduler", addr, "--out", str(out), "--quiet"])
        err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("ngf: warning:")]
        assert rc == 2 and len(err) == 1, err          # (the tiny campaign's narrow sector: a warning)
        assert err[0].startswith(f"ngf: error: scheduler = '{addr}': "), err

    new = tmp_path / "new"
    reproduce(new)
    assert not new.exists()
    old = tmp_path / "old"
    (old / "runs").mkdir(parents=True)
    (old / "notes.txt").write_text("mine")
    (old / "campaign.log").write_text("an earlier campaign's log\n")
    (old / "campaign.toml").write_text("# an earlier campaign\n")
    run_path(old, Campaign.load(TINY).runs()[0]).write_bytes(b"an earlier, damaged run")
    before = _contents(old)
    reproduce(old)
    assert _contents(old) == before
    assert sorted(str(p.relative_to(old)) for p in old.rglob("*")) == sorted([*before, "runs"])


def test_a_dask_scheduler_that_does_not_answer_is_one_line_and_no_folder(tmp_path, capsys):
    """The same with Dask's own client (the connection timeout shortened), and an address
    Dask cannot parse."""
    pytest.importorskip("dask.distributed")
    import dask

    from ngf.cli import main

    for addr in ("tcp://127.0.0.1:9", "nonsense://x"):
        out = tmp_path / "out"
        with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
            rc = main(["reproduce", "--campaign", str(TINY), "--scheduler", addr, "--out", str(out), "--quiet"])
        err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("ngf: warning:")]
        assert rc == 2 and len(err) == 1, err
        assert err[0].startswith(f"ngf: error: scheduler = '{addr}': "), err
        assert not out.exists()


def test_cores_freed_by_finished_runs_go_to_the_runs_still_going(tmp_path, monkeypatch):
    """With two workers on two cores, the last run takes the second core when the other
    ends (logged), and the results are those of a campaign run one run at a time."""
    import importlib

    dr = importlib.import_module("ngf.dem.run")          # (ngf.dem.run is also the function)
    monkeypatch.setattr(dr, "AUTO_THREADS_MIN_GRAINS", 0)          # tiny cells count as large
    monkeypatch.setattr(dr, "idle_cores", lambda: 2)
    camp = Campaign.load(TINY)
    a = tmp_path / "a"
    run_campaign(camp, a, workers=2, progress=False)
    log = (a / "campaign.log").read_text()
    assert "now has 2 threads" in log
    b = tmp_path / "b"
    run_campaign(camp, b, workers=1, progress=False, rebalance=False)
    for s in camp.runs():
        assert (load_verified(run_path(a, s), s).attrs["data_sha256"]
                == load_verified(run_path(b, s), s).attrs["data_sha256"])


def test_allocation_of_spare_cores():
    from ngf.campaign.execute import allocate

    assert allocate({"a": (10, True), "b": (5, True)}, 2, 8) == {"a": 1, "b": 1}
    assert allocate({"a": (10, True)}, 2, 8) == {"a": 2}
    assert allocate({"a": (10, True), "b": (50, False)}, 4, 8) == {"a": 3, "b": 1}
    assert allocate({"a": (10, True), "b": (50, True)}, 5, 8) == {"a": 2, "b": 3}
    assert allocate({"a": (10, True)}, 16, 4) == {"a": 4}                 # numba's cap
    assert allocate({}, 4, 8) == {}


def test_dask_workers_report_progress_while_they_run(tmp_path, monkeypatch):
    """The campaign bar moves inside runs on Dask too (each task reports through a Variable)."""
    pytest.importorskip("dask.distributed")
    import ngf.campaign.execute as ex

    seen = []
    real = ex._Bar.update

    def spy(self, running):
        seen.extend(d for d, _, _ in running.values())
        return real(self, running)
    monkeypatch.setattr(ex._Bar, "update", spy)
    monkeypatch.setattr(ex, "STATUS_EVERY", 0.2)
    text = TINY.read_text().replace("travel_steady = 20.0\ntravel_average = 10.0",
                                    "travel_steady = 120.0\ntravel_average = 10.0")
    run_campaign(Campaign.from_toml(text), tmp_path, scheduler="local:1", progress=False)
    assert any(d > 0 for d in seen), "no progress reported from inside a run"


def test_a_worker_that_crashes_stops_the_campaign_and_says_what_to_do(tmp_path):
    """A worker killed by a segmentation fault (as by a corrupt numba cache) ends the campaign
    with a line naming the run and the cache folder to remove; the other worker stops too."""
    from ngf._kernel_cache import cache_dir

    toml = slow_campaign(tmp_path)
    out = tmp_path / "out"
    proc, pids = start_and_wait_for_workers(toml, out)
    os.kill(pids[0], signal.SIGSEGV)
    proc.wait(timeout=60)
    err = proc.stderr.read()
    assert proc.returncode != 0
    assert "died (exit code -11): a segmentation fault" in err and cache_dir() in err, err[-2000:]
    t1 = time.time()
    while any(alive(p) for p in pids) and time.time() - t1 < 10:
        time.sleep(0.1)
    assert not any(alive(p) for p in pids), "a worker outlived its campaign"
