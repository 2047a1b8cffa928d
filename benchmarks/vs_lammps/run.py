"""ngf against LAMMPS on the same 2D sheared system, one core each.

    python benchmarks/vs_lammps/run.py [--repeats 5] [--steps 20000] [--json out.json]

LAMMPS (Debian's ``lammps`` package, installed with apt-get if ``lmp`` is missing) runs
``bench.in``: 2,500 disks (diameters uniform in [0.8, 1.2], m = d²), pair granular hooke
k_n = 1e4 with linear_history k_t = 0.5 k_n, μ = 0.4, damping velocity, limit_damping;
Δt = τ_c/100 = 2.7542e-4; Lees–Edwards simple shear at γ̇ = 0.03 from the sheared steady
state in ``end_cv_N2500_gd0.03.restart`` (packing fraction 0.804); skin 0.3, checked every
step; one MPI rank, one OpenMP thread.

ngf runs the planar shear cell of the same N and packing: gap 50 × width 50 (2,513
flowing grains, the same diameters and masses, the same contact law and Δt = τ_c/100),
walls sheared at V = 1.5 (mean shear rate V/gap = 0.03) under P_w = 1, where the bulk
packing fraction comes to 0.79–0.80 after the warm-up (0.804 in LAMMPS's pressure-controlled
runs at γ̇ = 0.03) and the half list holds 2.6 pairs per grain (LAMMPS: 2.67); skin 0.3;
one thread.  Only flowing grains are counted as grain-steps (the 50 + 50 wall grains cost
ngf work that is not counted); LAMMPS counts all its atoms.  Why a planar cell and not a
Lees–Edwards box: see docs/performance.md.

The two are run alternately (LAMMPS, ngf verlet, ngf gear3, LAMMPS, …), ``--repeats``
times each; the medians and the ratios of the medians are printed.  Not part of CI.
"""
from __future__ import annotations

import argparse
import copy
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
INPUTS = ("bench.in", "common.in", "end_cv_N2500_gd0.03.restart")


def ensure_lammps():
    lmp = shutil.which("lmp")
    if lmp:
        return lmp
    if os.geteuid() != 0:
        sys.exit("lmp not found: install Debian's lammps package (apt-get install -y lammps)")
    print("installing Debian's lammps package ...", file=sys.stderr)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(["apt-get", "update"], check=True, env=env, stdout=subprocess.DEVNULL)
    subprocess.run(["apt-get", "install", "-y", "lammps"], check=True, env=env,
                   stdout=subprocess.DEVNULL)
    lmp = shutil.which("lmp")
    if not lmp:
        sys.exit("apt-get installed lammps but lmp is still not on PATH")
    return lmp


def lammps_run(lmp, workdir, steps, skin=0.3, gd=0.03):
    """One LAMMPS run; returns (atom-steps/s, atoms, neighbour builds, pair share)."""
    log = Path(workdir) / "bench.log"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    subprocess.run([lmp, "-in", "bench.in", "-var", "rst", INPUTS[2], "-var", "gd", str(gd),
                    "-var", "nsteps", str(steps), "-var", "skin", str(skin), "-log", str(log),
                    "-screen", "none"], cwd=workdir, check=True, env=env)
    text = log.read_text()
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    loop, procs, nsteps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    assert procs == 1 and nsteps == steps
    builds = int(re.search(r"Neighbor list builds = (\d+)", text).group(1))
    pair = re.search(r"^Pair\s*\|.*\|\s*([0-9.]+)\s*$", text, re.M)
    return atoms * nsteps / loop, atoms, builds, float(pair.group(1)) if pair else float("nan")


def ngf_state(warmup):
    from ngf.benchmark import make_cell, prepare
    from ngf.material import Material

    cell = make_cell("planar", gap=50.0, width=50.0, V=1.5)
    sim = prepare(cell, Material(mu_surf=0.4), seed=0, warmup=warmup, threads=1, skin=0.3)
    return sim


def ngf_run(base, integrator, steps):
    from ngf.benchmark import set_integrator

    sim = copy.deepcopy(base)
    set_integrator(sim, integrator)
    sim.advance(200)
    b0 = sim.nl.builds
    t0 = time.perf_counter()
    sim.advance(steps)
    dt = time.perf_counter() - t0
    return sim.st.n_flow * steps / dt, sim.nl.builds - b0


def packing_fraction(sim, exclude=5.0):
    """Bulk packing fraction of the planar cell (area of grains with centres in the bulk)."""
    import numpy as np

    st = sim.st
    nf = st.n_flow
    y = st.y[:nf]
    top = sim.W[1] - 1.0
    lo, hi = 1.0 + exclude, top - exclude
    sel = (y > lo) & (y < hi)
    return float(np.sum(np.pi * st.rad_final[:nf][sel] ** 2) / ((hi - lo) * sim.cell.width))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs of each (default 5)")
    ap.add_argument("--steps", type=int, default=20000, help="steps per run (default 20000)")
    ap.add_argument("--warmup", type=float, default=40.0,
                    help="ngf: shear before timing, in time units (default 40: the bulk "
                         "packing fraction has then come up to about 0.80)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    a = ap.parse_args()

    lmp = ensure_lammps()
    work = tempfile.mkdtemp(prefix="ngf-vs-lammps-")
    for f in INPUTS:
        shutil.copy(HERE / f, work)
    print(f"preparing the ngf cell (growth + {a.warmup:g} time units of shear) ...", file=sys.stderr)
    base = ngf_state(a.warmup)
    phi = packing_fraction(base)
    figs = {"lammps": [], "verlet": [], "gear3": []}
    builds = {"lammps": [], "verlet": [], "gear3": []}
    ngf_run(base, "verlet", 1000)           # compile
    ngf_run(base, "gear3", 1000)
    for r in range(a.repeats):
        f, atoms, nb, pair = lammps_run(lmp, work, a.steps)
        figs["lammps"].append(f)
        builds["lammps"].append(a.steps / max(nb, 1))
        for name in ("verlet", "gear3"):
            g, nbl = ngf_run(base, name, a.steps)
            figs[name].append(g)
            builds[name].append(a.steps / max(nbl, 1))
        print(f"repeat {r + 1}: LAMMPS {f:.3g}  ngf verlet {figs['verlet'][-1]:.3g}  "
              f"gear3 {figs['gear3'][-1]:.3g} grain-steps/s", file=sys.stderr)
    med = {k: statistics.median(v) for k, v in figs.items()}
    pairwise = {k: statistics.median(g / l for g, l in zip(figs[k], figs["lammps"]))
                for k in ("verlet", "gear3")}
    out = {"lammps_atoms": atoms, "ngf_grains": base.st.n_flow, "ngf_bulk_packing": phi,
           "steps": a.steps, "repeats": a.repeats, "median_grain_steps_per_s": med,
           "ratio_of_medians": {k: med[k] / med["lammps"] for k in ("verlet", "gear3")},
           "median_pairwise_ratio": pairwise,
           "steps_per_rebuild": {k: statistics.median(v) for k, v in builds.items()},
           "lammps_pair_share_percent": pair, "all": figs}
    print(f"LAMMPS  ({atoms} atoms, 1 core): {med['lammps']:.3g} grain-steps/s (median of {a.repeats})")
    for k in ("verlet", "gear3"):
        print(f"ngf {k:6s} ({base.st.n_flow} grains, 1 thread): {med[k]:.3g} grain-steps/s  "
              f"ratio {med[k] / med['lammps']:.2f} (pairwise median {pairwise[k]:.2f})")
    print(f"bulk packing fraction of the ngf cell {phi:.3f}; steps per list rebuild: "
          + ", ".join(f"{k} {v:.0f}" for k, v in out["steps_per_rebuild"].items()))
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
