"""The engine of two versions of the code, alternated in one command: is a change free?

    python benchmarks/engine_ab.py --base REV [--cells planar,annular50,annular100] [--threads 1,2]

Exports the tree at git revision ``REV`` (the base) into a temporary folder and starts, per
cell and thread count, one worker process on the base's ``src/`` and one on this tree's.  Each
worker prepares the same dense sheared state (``ngf.benchmark.prepare``, same seed, compiled
and settled before timing), then times ``--steps`` steps of ``Simulation.advance`` whenever
the parent asks.  The parent asks them in turn, ABBA, ``--rounds`` times, so that the load of
a shared machine falls on both alike, and prints each side's median grain-steps/s and the
ratio of medians (this tree / base) with the spread of the per-round ratios.  Both sides run
the same number of steps from the same state, so they do the same work.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

WORKER = r"""
import json, sys, time
from ngf.benchmark import make_cell, prepare
from ngf.material import Material
name, threads, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
cell = make_cell("planar", gap=30.0, width=20.0, V=0.5) if name == "planar" else \
    make_cell("planar", V=0.5) if name == "planar50" else make_cell("annular", R=float(name[7:]))
sim = prepare(cell, Material(mu_surf=0.4), seed=0, warmup=2.0, threads=threads)
sim.advance(steps)
print(json.dumps({"n": int(sim.st.n_flow)}), flush=True)
for line in sys.stdin:
    t0 = time.perf_counter()
    sim.advance(steps)
    dt = time.perf_counter() - t0
    print(json.dumps({"gs": steps * sim.st.n_flow / dt}), flush=True)
"""


def export(rev, dest):
    """The tree at ``rev`` in ``dest`` (git archive: no work tree of this checkout is touched)."""
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "src"], check=True,
                          capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)
    return Path(dest) / "src"


def start(src, name, threads, steps):
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_NUM_THREADS=str(max(threads, 1)))
    p = subprocess.Popen([sys.executable, "-c", WORKER, name, str(threads), str(steps)], env=env,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    info = json.loads(p.stdout.readline())
    return p, info


def ask(p):
    p.stdin.write("go\n")
    p.stdin.flush()
    return json.loads(p.stdout.readline())["gs"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="git revision of the base")
    ap.add_argument("--cells", default="planar,annular50,annular100")
    ap.add_argument("--threads", default="1")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--json", help="also write the results to this file")
    a = ap.parse_args()
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        base = export(a.base, tmp)
        head = ROOT / "src"
        print(f"{'cell':10s} {'thr':>3s} {'grains':>7s} {'base Mgs/s':>10s} {'this Mgs/s':>10s} "
              f"{'ratio':>6s} {'per-round range':>16s}", flush=True)
        for name in a.cells.split(","):
            for threads in (int(t) for t in a.threads.split(",")):
                pa, info = start(base, name, threads, a.steps)
                pb, _ = start(head, name, threads, a.steps)
                ga, gb = [], []
                for r in range(a.rounds):
                    order = ((pa, ga), (pb, gb)) if r % 2 == 0 else ((pb, gb), (pa, ga))
                    for p, g in order:
                        g.append(ask(p))
                for p in (pa, pb):
                    p.stdin.close()
                    p.wait()
                ratios = [b / x for x, b in zip(ga, gb)]
                ma, mb = statistics.median(ga), statistics.median(gb)
                row = {"cell": name, "threads": threads, "grains": info["n"], "base": ma, "this": mb,
                       "ratio": mb / ma, "ratio_min": min(ratios), "ratio_max": max(ratios),
                       "rounds": a.rounds, "steps": a.steps, "base_rev": a.base}
                results.append(row)
                print(f"{name:10s} {threads:3d} {info['n']:7d} {ma / 1e6:10.2f} {mb / 1e6:10.2f} "
                      f"{mb / ma:6.3f} {min(ratios):7.3f}–{max(ratios):.3f}", flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
