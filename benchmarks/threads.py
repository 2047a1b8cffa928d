"""Threads against the serial step, in one process: whole runs and the steps alone.

    python benchmarks/threads.py [--R 100] [--threads 2] [--rounds 9] [--steps 800]

Prepares the dense sheared annulus of radius R (or, with ``--planar W``, the planar cell of
gap 50 and width W), then times the serial step and the threaded step alternately,
``--rounds`` times each: ``--steps`` steps through ``Simulation.advance`` (list rebuilds
included, as in a run), and 40-step calls in which no rebuild happened (the threaded step
alone).  Prints the medians in grain-steps/s, their ratio, and each round's ratio (whose
spread shows how much the other work on the machine moved the figures).  Both runs start
from copies of one state and go through the same steps, so they also end in the same
state, to the last bit; the script checks that.  Not part of CI.
"""
from __future__ import annotations

import argparse
import copy
import statistics
import time

import numpy as np


def calls_without_rebuild(sim, k, steps=40):
    out = []
    for _ in range(k):
        b = sim.nl.builds
        t0 = time.perf_counter()
        sim.advance(steps)
        dt = time.perf_counter() - t0
        if sim.nl.builds == b:
            out.append(sim.st.n_flow * steps / dt)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--R", type=float, default=100.0)
    ap.add_argument("--planar", type=float, default=None, help="width of a planar cell instead")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--steps", type=int, default=800)
    a = ap.parse_args()
    from ngf.benchmark import make_cell, prepare, time_steps
    from ngf.material import Material

    cell = (make_cell("planar", width=a.planar) if a.planar else make_cell("annular", R=a.R))
    sim = prepare(cell, Material(), warmup=0.5, threads=a.threads)
    one = copy.deepcopy(sim)
    one.threads = 1
    time_steps(sim, 100, 1, settle=10)      # compile the threaded kernels outside the timing
    time_steps(one, 100, 1, settle=10)
    whole = {1: [], a.threads: []}
    steps = {1: [], a.threads: []}
    for _ in range(a.rounds):
        for s, k in ((one, 1), (sim, a.threads)):
            whole[k] += time_steps(s, a.steps, 1, settle=20)
            steps[k] += calls_without_rebuild(s, 10)
    same = all(np.array_equal(getattr(one.st, v), getattr(sim.st, v)) for v in ("x", "vx", "w", "fx"))
    n = sim.st.n_flow
    print(f"{cell.kind} cell, {n} grains, {sim.nl.builds} list builds; {a.threads} threads "
          f"against the serial step, {a.rounds} alternated rounds; same final state: {same}")
    for label, r in (("whole steps incl. rebuilds", whole), ("steps alone (no rebuild)", steps)):
        m1, mt = statistics.median(r[1]), statistics.median(r[a.threads])
        print(f"  {label:27s} serial {m1:.3g}  threads {mt:.3g} grain-steps/s  ratio {mt / m1:.3f}")
    rounds = [round(b / c, 2) for c, b in zip(whole[1], whole[a.threads])]
    print(f"  whole-step ratio of each round: {rounds}")


if __name__ == "__main__":
    main()
