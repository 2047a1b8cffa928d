"""The engine of two versions of the code, alternated in one command: is a change free?

    python benchmarks/engine_ab.py --base REV [--cells planar,annular50] [--threads 1,2] [--reps 3]

Exports the tree at git revision ``REV`` (the base) into a temporary folder, then, per cell and
thread count, runs ``--reps`` pairs of fresh processes, one on the base's ``src/`` and one on
this tree's, alternately (ABAB…, each side with its own numba cache folder, compiled before the
first timing).  Each process prepares the same dense sheared state (``ngf.benchmark.prepare``,
same seed), settles it for ``--steps`` steps, times five stretches of ``--steps`` steps and
reports the second best.  Prints each side's median grain-steps/s and the ratio of medians
(this tree / base) with the range of the per-pair ratios.

(A first version kept both processes alive and asked them in turn; with the same code on both
sides it measured a ratio of 1.28, so a difference between the two processes, not the code,
was being timed.  Fresh processes in turn measure 1.00 on the same code: ``--base HEAD``.)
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
import sys, time
from ngf.benchmark import make_cell, prepare
from ngf.material import Material
name, threads, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
cell = make_cell("planar", gap=30.0, width=20.0, V=0.5) if name == "planar" else \
    make_cell("planar", V=0.5) if name == "planar50" else make_cell("annular", R=float(name[7:]))
sim = prepare(cell, Material(mu_surf=0.4), seed=0, warmup=1.0, threads=threads)
sim.advance(steps)
t = []
for _ in range(5):
    t0 = time.perf_counter()
    sim.advance(steps)
    t.append(time.perf_counter() - t0)
print(steps * sim.st.n_flow / sorted(t)[1], sim.st.n_flow)
"""


def export(rev, dest):
    """The tree at ``rev`` in ``dest`` (git archive: no work tree of this checkout is touched)."""
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "src"], check=True,
                          capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)
    return Path(dest) / "src"


def timed(src, cache, name, threads, steps):
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache),
               NUMBA_NUM_THREADS=str(max(threads, 2)))
    out = subprocess.run([sys.executable, "-c", WORKER, name, str(threads), str(steps)], env=env,
                         check=True, capture_output=True, text=True).stdout.split()
    return float(out[0]), int(out[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="git revision of the base")
    ap.add_argument("--cells", default="planar,annular50")
    ap.add_argument("--threads", default="1")
    ap.add_argument("--steps", type=int, default=3000, help="steps per timed stretch (planar: x6)")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--json", help="also write the results to this file")
    a = ap.parse_args()
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        base = export(a.base, tmp)
        # numba caches of each side (kept under NUMBA_CACHE_DIR when set, so reruns skip compiling)
        keep = Path(os.environ.get("NUMBA_CACHE_DIR") or tmp)
        sides = ((base, keep / "ab-base"), (ROOT / "src", keep / "ab-this"))
        print(f"{'cell':10s} {'thr':>3s} {'grains':>7s} {'base Mgs/s':>10s} {'this Mgs/s':>10s} "
              f"{'ratio':>6s} {'per-pair range':>15s}", flush=True)
        for name in a.cells.split(","):
            steps = a.steps * (6 if name == "planar" else 1)
            for threads in (int(t) for t in a.threads.split(",")):
                for src, cache in sides:          # compile each side once, untimed
                    timed(src, cache, name, threads, 10)
                ga, gb = [], []
                for _ in range(a.reps):
                    g, n = timed(*sides[0], name, threads, steps)
                    ga.append(g)
                    gb.append(timed(*sides[1], name, threads, steps)[0])
                ratios = [b / x for x, b in zip(ga, gb)]
                ma, mb = statistics.median(ga), statistics.median(gb)
                results.append({"cell": name, "threads": threads, "grains": n, "base": ma, "this": mb,
                                "ratio": mb / ma, "ratio_min": min(ratios), "ratio_max": max(ratios),
                                "reps": a.reps, "steps": steps, "base_rev": a.base})
                print(f"{name:10s} {threads:3d} {n:7d} {ma / 1e6:10.2f} {mb / 1e6:10.2f} "
                      f"{mb / ma:6.3f} {min(ratios):7.3f}–{max(ratios):.3f}", flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
