"""Why small cells step faster: the branch predictor learns a small list's contact pattern.

    python benchmarks/predictor.py [--width 20] [--repeats 300]

Takes a dense sheared planar cell (gap 50, default width 20: about 1,000 grains, 2,600 list
pairs), keeps four snapshots of it a few thousand steps apart (four different patterns of
touching pairs) and times one force evaluation (``blocks.block_forces``, both kernels) on the
same frozen arrays (the row kernel, the compact kernel, and the row loop of
``pairs.list_forces`` without its per-pair force stores):

* one snapshot, over and over;
* four copies of one snapshot in turn (four times the memory, the same branch pattern);
* the four different snapshots in turn (four times the memory, four patterns).

The row kernel (``block_rows``) branches on the end of every short row and on every touching
test; when the same few thousand outcomes come back call after call, the predictor learns
them.  If the second and third figures differ, the difference is the predictor, not the
caches (both use the same memory).  The compact kernel (``block_pairs``) has no such
branches.  The state is frozen (the tangential history still grows), so the figures are for
comparison with each other only.  Not part of CI.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numba as nb
import numpy as np

from ngf.dem.pairs import list_rows


@nb.njit(cache=True)
def rows_without_stores(g, pr, p):
    """pairs.list_forces without the per-pair F_n, F_t stores (timing only)."""
    return list_rows(g, pr, p, False)


def frozen(part):
    """A copy of a named part of the state (ngf.dem.parts), every array copied."""
    return type(part)(*(np.array(v, copy=True) if isinstance(v, np.ndarray) else v
                        for v in part))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--width", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=300)
    a = ap.parse_args()

    from ngf.benchmark import make_cell, prepare
    from ngf.dem.blocks import block_forces
    from ngf.material import Material

    sim = prepare(make_cell("planar", gap=50.0, width=a.width), Material(), warmup=1.0,
                  sort=False)
    snaps = []
    for _ in range(4):
        sim.advance(3000)
        snaps.append([frozen(v) for v in (sim.st.grains(), sim.nl.pairs(), sim.plan.parts())])
    same = [[frozen(v) for v in snaps[0]] for _ in range(4)]
    nf = sim.st.n_flow

    def call(s, kernel):
        g, pr, bk = s
        if kernel == "bare":
            return rows_without_stores(g, pr, sim.p)
        return block_forces(g, pr, bk._replace(compact=kernel == "compact"), sim.p, True)

    def per_grain(states, kernel):
        for s in states:
            call(s, kernel)
        t0 = time.perf_counter()
        for _ in range(a.repeats):
            for s in states:
                call(s, kernel)
        return (time.perf_counter() - t0) / (a.repeats * len(states)) / nf * 1e9

    print(f"{nf} grains, {int(sim.nl.npairs)} pairs; ns per grain and force evaluation "
          f"(median of 5)")
    for kernel, name in (("bare", "rows, no stores"), ("rows", "row kernel"),
                         ("compact", "compact kernel")):
        figs = {"one snapshot": [], "4 copies of one": [], "4 different": []}
        for _ in range(5):
            figs["one snapshot"].append(per_grain(snaps[:1], kernel))
            figs["4 copies of one"].append(per_grain(same, kernel))
            figs["4 different"].append(per_grain(snaps, kernel))
        print(f"{name:15s} " + "   ".join(f"{k} {statistics.median(v):5.1f}"
                                         for k, v in figs.items()))


if __name__ == "__main__":
    main()
