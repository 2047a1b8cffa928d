"""What the snapshots cost: every snapshot of a run (from the transient's first block on)
against the whole run, per cell.

    python benchmarks/sampling_cost.py [--cells annular25,annular50,annular100,planar]

For each cell: prepares a dense sheared state, times the steps (``Simulation.advance``) and
one snapshot of the run's sampler (per-grain stress + the radial ψ-weighted sums of Eq. 7
and 9 in the annulus, the chord-weighted strips in the planar cell, and the displacement
flow), and prints the cost of the protocol's snapshots — one every record interval from the
transient's first whole block to the end — as a fraction of the protocol's steps (SPEC §5:
travel 100 + 200 at the cell's V).  Also times a short stretch of steps with snapshots
taken at the protocol's interval against the same stretch without, alternately.
"""
from __future__ import annotations

import argparse
import copy
import statistics
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", default="planar,annular25,annular50,annular100")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    from ngf.benchmark import make_cell, prepare
    from ngf.dem.output import RunRecorder
    from ngf.dem.run import schedule
    from ngf.material import Material

    print(f"{'cell':12s} {'grains':>7s} {'step [ms]':>9s} {'snapshot [ms]':>13s} {'interval':>8s} "
          f"{'snaps / run':>15s} {'direct':>7s}")
    for name in a.cells.split(","):
        if name == "planar":
            cell = make_cell("planar", V=0.5)
        else:
            cell = make_cell("annular", R=float(name[len("annular"):]))
        sim = prepare(cell, Material(), warmup=1.0)
        sch = schedule(cell, sim.dt)
        iv = sch.interval
        rec = RunRecorder(sim, sch)
        rec.start()
        rec.record()
        rec.snapshot()                      # compile
        t_snap, t_step, with_s, without_s = [], [], [], []
        for _ in range(a.rounds):
            s1 = copy.deepcopy(sim)
            r1 = RunRecorder(s1, sch)
            r1.start()
            t0 = time.perf_counter()
            for _ in range(3):
                s1.advance(iv)
                r1.record()
                r1.snapshot()
            with_s.append(time.perf_counter() - t0)
            s2 = copy.deepcopy(sim)
            r2 = RunRecorder(s2, sch)
            r2.start()
            t0 = time.perf_counter()
            for _ in range(3):
                s2.advance(iv)
                r2.record()
            without_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            for _ in range(5):
                r2.snapshot()
            t_snap.append((time.perf_counter() - t0) / 5)
            t_step.append(without_s[-1] / (3 * iv))
        ts, tp = statistics.median(t_snap), statistics.median(t_step)
        n_snaps = (sch.n_total - sch.sample_start) // iv
        frac = n_snaps * ts / (sch.n_total * tp)
        direct = statistics.median(w / o for w, o in zip(with_s, without_s)) - 1
        print(f"{name:12s} {sim.st.n_flow:7d} {tp * 1e3:9.3f} {ts * 1e3:13.2f} {iv:8d} "
              f"{100 * frac:14.2f}% {100 * direct:6.2f}%")


if __name__ == "__main__":
    main()
