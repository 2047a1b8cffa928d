"""Every core busy to the end? A campaign with threads fixed at each run's start against the
same campaign whose finished runs hand their cores to the runs still going.

    python benchmarks/campaign_cores.py [--campaign full-annuli|quick|FILE] [--workers 2]

Runs the campaign twice from empty folders in one command — ``rebalance=False`` (the
executor of ngf 0.1: a run's threads are chosen when it starts) then ``rebalance=True`` —
and prints each one's wall time, the CPU time of its workers, the idle-core fraction
``1 − CPU / (wall × cores)`` and the ratio of the wall times; the two must give the same
run files to the last bit (checked).  ``full-annuli`` is the three annuli of Table 1 in
Table 1's sectors with the paper's window (transients 100, 150, 300) at μ_surf = 0.4.
"""
from __future__ import annotations

import argparse
import resource
import shutil
import tempfile
import time
from pathlib import Path

FULL_ANNULI = """
[campaign]
name = "full-annuli"
seed = 0
[[material]]
mu_surf = 0.4
[planar]
V = [0.5, 1.0, 2.5, 5.0]
gap = 10.0
width = 10.0
travel_steady = 4.0
travel_average = 4.0
n_snapshots = 16
n_blocks = 4
exclude = 2.0
[[annular]]
R = 25.0
travel_steady = 100.0
[[annular]]
R = 50.0
travel_steady = 150.0
[[annular]]
R = 100.0
travel_steady = 300.0
"""


def campaign(name):
    from ngf.campaign import Campaign

    if name == "full-annuli":
        return Campaign.from_toml(FULL_ANNULI)
    if name in ("quick", "paper"):
        return Campaign.preset(name)
    return Campaign.load(name)


def one(camp, workers, rebalance):
    from ngf.campaign import run_campaign
    from ngf.campaign.cache import load_verified, run_path
    from ngf.dem.run import idle_cores

    folder = Path(tempfile.mkdtemp(prefix="ngf-cores-"))
    cores = idle_cores()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    run_campaign(camp, folder, workers=workers, progress=False, rebalance=rebalance)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    sums = {s["kind"] + str(s["cell"].get("R", s["cell"].get("V"))):
            load_verified(run_path(folder, s), s).attrs["data_sha256"] for s in camp.runs()}
    log = (folder / "campaign.log").read_text()
    shutil.rmtree(folder, ignore_errors=True)
    return {"wall": wall, "cpu": cpu, "cores": cores, "idle": 1 - cpu / (wall * cores), "sums": sums,
            "thread_changes": log.count(" now has ")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--campaign", default="full-annuli")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    camp = campaign(a.campaign)
    out = {}
    for rebalance in (False, True):
        out[rebalance] = one(camp, a.workers, rebalance)
        r = out[rebalance]
        print(f"rebalance={rebalance!s:5s} wall {r['wall']:7.1f} s  worker CPU {r['cpu']:7.1f} s  cores {r['cores']}  "
              f"idle {100 * r['idle']:5.1f} %  thread changes {r['thread_changes']}", flush=True)
    assert out[False]["sums"] == out[True]["sums"], "the two executors gave different run files"
    print(f"same run files bit for bit; wall time rebalanced / fixed = {out[True]['wall'] / out[False]['wall']:.3f}")


if __name__ == "__main__":
    main()
