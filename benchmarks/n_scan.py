"""Grain-steps/s against the number of grains: planar cells of growing width, annular cells.

    python benchmarks/n_scan.py [--integrator verlet] [--threads 1] [--rounds 3] [--sort auto|on|off]

Planar cells of gap 50 and widths 10 … 1000 (500 … 50,000 grains) and the annular cells of
Table 1 (R = 25, 50, 100), each grown and sheared to a dense state first; then every cell is
timed once per round, cells interleaved, ``--rounds`` rounds; the median of each is printed
with its fraction of the best, and the mean numbers of touching and listed pairs per grain in
the timed steps (the work of a grain-step grows with the touching pairs, which differ from
cell to cell), and worst/best among the planar and among the annular cells alone.  Each timing is about ``--seconds`` long.  Not part of CI.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

PLANAR_WIDTHS = (10, 20, 50, 100, 200, 500, 1000)
ANNULAR_R = (25.0, 50.0, 100.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--integrator", default="verlet")
    ap.add_argument("--threads", default="1")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=0.6)
    ap.add_argument("--warmup", type=float, default=1.0, help="shear after growth [time units]")
    ap.add_argument("--sort", default="auto", help="auto | on | off")
    ap.add_argument("--json")
    a = ap.parse_args()

    from ngf.benchmark import make_cell, prepare, set_integrator
    from ngf.commands.common import threads_from
    from ngf.dem.integrators import ACC_NC
    from ngf.material import Material

    sort = {"auto": None, "on": True, "off": False}[a.sort]
    threads = threads_from(a.threads)
    cells = [("planar", f"planar 50x{w}", make_cell("planar", gap=50.0, width=float(w)))
             for w in PLANAR_WIDTHS]
    cells += [("annular", f"annular R={R:g}", make_cell("annular", R=R)) for R in ANNULAR_R]
    sims = []
    for kind, name, cell in cells:
        t0 = time.perf_counter()
        sim = prepare(cell, Material(), warmup=a.warmup, threads=threads, sort=sort)
        set_integrator(sim, a.integrator)
        sim.advance(50)
        sims.append((name, sim))
        print(f"prepared {name}: {sim.st.n_flow} grains in {time.perf_counter() - t0:.1f} s",
              file=sys.stderr)
    figs = {name: [] for name, _ in sims}
    for _, sim in sims:
        sim.acc[:] = 0.0            # from here on: the touching pairs of the timed steps
    for r in range(a.rounds):
        for name, sim in sims:
            steps = max(20, int(a.seconds * 3e7 / sim.st.n_flow))
            t0 = time.perf_counter()
            sim.advance(steps)
            figs[name].append(sim.st.n_flow * steps / (time.perf_counter() - t0))
    med = {name: statistics.median(v) for name, v in figs.items()}
    best = max(med.values())
    rows = []
    print(f"{'cell':18s} {'grains':>7s} {'grain-steps/s':>14s} {'of best':>8s} "
          f"{'touching/grain':>14s} {'list/grain':>10s}")
    for name, sim in sims:
        touching = sim.acc[ACC_NC] / max(sim.acc[0], 1.0) / sim.st.n_flow
        listed = sim.nl.npairs / sim.st.n_flow
        rows.append({"cell": name, "n_grains": sim.st.n_flow, "grain_steps_per_s": med[name],
                     "fraction_of_best": med[name] / best, "all": figs[name],
                     "sorted": sim.sort, "threads": sim.threads,
                     "touching_pairs_per_grain": touching, "list_pairs_per_grain": listed})
        print(f"{name:18s} {sim.st.n_flow:7d} {med[name]:14.3g} {med[name] / best:8.2f} "
              f"{touching:14.2f} {listed:10.2f}")
    lo = min(r["fraction_of_best"] for r in rows)
    print(f"worst/best = {lo:.2f} ({a.integrator}, threads {a.threads}, sort {a.sort})")
    for kind in ("planar", "annular"):
        sub = [r["fraction_of_best"] for r in rows if r["cell"].startswith(kind)]
        print(f"  among the {kind} cells alone: worst/best = {min(sub) / max(sub):.2f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
