"""Worker faults: a Dask worker killed mid-run, and results that must not read as complete."""
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from ngf.campaign import Campaign, run_campaign
from ngf.campaign.cache import load_verified, run_path

TINY = Path(__file__).parent / "data" / "tiny_campaign.toml"


def slow_tiny():
    # the annular run lasts a few seconds, so that a worker can be killed while it runs
    text = TINY.read_text().replace("travel_steady = 20.0\ntravel_average = 10.0",
                                    "travel_steady = 60.0\ntravel_average = 20.0")
    return Campaign.from_toml(text)


def test_killed_dask_worker_campaign_completes_identically(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    camp = slow_tiny()
    clean = tmp_path / "clean"
    run_campaign(camp, clean, workers=1, progress=False)
    ref = {run_path(clean, s).name: load_verified(run_path(clean, s), s).attrs["data_sha256"] for s in camp.runs()}

    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = distributed.Client(cluster)
    killed = []

    def killer():
        # wait until some task is executing, then SIGKILL the worker process running it
        t0 = time.time()
        while time.time() - t0 < 60 and not killed:
            busy = {w: ts for w, ts in client.processing().items() if ts}
            if busy:
                pids = client.run(os.getpid)
                w = next(iter(busy))
                time.sleep(0.5)
                os.kill(pids[w], signal.SIGKILL)
                killed.append(w)
                return
            time.sleep(0.05)

    th = threading.Thread(target=killer, daemon=True)
    th.start()
    try:
        folder = tmp_path / "faulty"
        run_campaign(camp, folder, scheduler=cluster.scheduler_address, progress=False)
    finally:
        th.join(timeout=5)
        client.close()
        cluster.close()
    assert killed, "no worker was killed"
    got = {run_path(folder, s).name: load_verified(run_path(folder, s), s).attrs["data_sha256"] for s in camp.runs()}
    assert got == ref


def test_interrupted_write_never_reads_as_complete(tmp_path):
    """A result cut at any length is refused by the cache (checksum and structure),
    so an interrupted write can only cost a rerun."""
    camp = Campaign.load(TINY)
    folder = tmp_path / "w"
    run_campaign(camp, folder, workers=1, progress=False)
    spec = [s for s in camp.runs() if s["kind"] == "planar"][0]
    path = run_path(folder, spec)
    raw = path.read_bytes()
    assert load_verified(path, spec) is not None
    for k in range(1, 40):
        path.write_bytes(raw[: len(raw) * k // 40])
        assert load_verified(path, spec) is None
    path.write_bytes(raw)
    assert load_verified(path, spec) is not None
