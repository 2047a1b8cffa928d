"""What a trajectory costs: the same run with and without a dump, alternated, in one process.

    python benchmarks/dump_cost.py [--R 25] [--every 1 0.1] [--rounds 3]

Runs the annulus of radius R (Table 1's sector) for a short protocol without a dump and with
a dump every T (time units, both formats), alternately, and prints the median wall times,
their ratio, the frames written and the file size per frame.  Not part of CI.
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path


def main():
    from ngf.dem import AnnularCell, run
    from ngf.dem.dump import Dump, read_frames
    from ngf.material import Material

    ap = argparse.ArgumentParser()
    ap.add_argument("--R", type=float, default=25.0)
    ap.add_argument("--every", type=float, nargs="+", default=[1.0, 0.1])
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    cell = AnnularCell(R=a.R, V=2.5, travel_steady=10.0, travel_average=10.0, n_snapshots=20, n_blocks=4)
    mat = Material()
    run(cell, mat, seed=0)                                   # compile
    times = {None: []}
    info = {}
    with tempfile.TemporaryDirectory() as d:
        for _ in range(a.rounds):
            t0 = time.perf_counter()
            ds = run(cell, mat, seed=0)
            times[None].append(time.perf_counter() - t0)
            for every in a.every:
                for fmt in ("xyz", "lammps"):
                    p = Path(d) / f"t.{fmt}"
                    t0 = time.perf_counter()
                    run(cell, mat, seed=0, dump=Dump(p, fmt, every=str(every)))
                    times.setdefault((every, fmt), []).append(time.perf_counter() - t0)
                    n = len(read_frames(p, fmt))
                    info[(every, fmt)] = (n, p.stat().st_size / max(n, 1))
    base = statistics.median(times[None])
    print(f"annulus R = {a.R:g}, {ds.attrs['n_grains']} grains, {ds.attrs['steps']} steps: no dump {base:.2f} s")
    for k, v in times.items():
        if k is None:
            continue
        n, per = info[k]
        print(f"dump every {k[0]:g} ({k[1]}): {statistics.median(v):.2f} s, ratio {statistics.median(v) / base:.3f}, "
              f"{n} frames, {per / 1e6:.2f} MB per frame")


if __name__ == "__main__":
    main()
