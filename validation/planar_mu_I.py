"""Planar shear at μ_surf = 0.4 against the paper's fitted μ_loc(I) (Table 2).

Runs the planar cell through the full protocol (SPEC §5) at wall velocities
chosen to give I ≈ 0.005, 0.05 and 0.15, in parallel processes, and compares
the bulk μ with μ_loc(I) = μ0 + b I + (μ_s − μ0) exp(−I/C) of Table 2 at the
measured I.  Writes one NetCDF file per run, ``summary.json``, ``summary.md``
and ``mu_I.png`` into the output folder.

    python validation/planar_mu_I.py --out validation/planar_mu_I [--width 25] [--workers 2]
"""
from __future__ import annotations

import argparse
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor

# Table 2 of the paper, μ_surf = 0.4
MU_S, MU0, B, C = 0.265, 0.270, 1.45, 0.025


def mu_loc(I):
    return MU0 + B * I + (MU_S - MU0) * math.exp(-I / C)


def one(args):
    V, gap, width, seed, out, t_min = args
    import ngf
    from ngf.dem import PlanarCell, run
    from ngf.io import write_dataset

    # the paper's transient is a wall travel of 100; at high V that is a short time, in which
    # the pressure-controlled wall (speed (P - P_w) d/g_p) cannot relax: give it t_min at least
    cell = PlanarCell(V=V, gap=gap, width=width, travel_steady=max(100.0, V * t_min))
    ds = run(cell, ngf.Material(mu_surf=0.4), seed=seed)
    path = os.path.join(out, f"planar_V{V:g}.nc")
    write_dataset(ds, path)
    v = lambda k: float(ds[k].values)  # noqa: E731
    return {"V": V, "travel_steady": cell.travel_steady, "mu": v("bulk_mu"), "mu_err": v("bulk_mu_err"), "I": v("bulk_I"),
            "I_err": v("bulk_I_err"), "P": v("bulk_P"), "phi": v("bulk_phi"),
            "n_grains": ds.attrs["n_grains"], "steps": ds.attrs["steps"],
            "wall_time_s": ds.attrs["wall_time_s"], "grain_steps_per_s": ds.attrs["grain_steps_per_s"],
            "file": os.path.basename(path)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="validation/planar_mu_I")
    ap.add_argument("--V", type=float, nargs="+", default=[0.25, 2.5, 5.0, 7.5])
    ap.add_argument("--t-min", type=float, default=80.0,
                    help="shortest transient in time units (default 80; 0 = the paper's travel 100)")
    ap.add_argument("--gap", type=float, default=50.0)
    ap.add_argument("--width", type=float, default=25.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    jobs = [(V, a.gap, a.width, a.seed, a.out, a.t_min) for V in sorted(a.V, reverse=True)]
    with ProcessPoolExecutor(a.workers) as ex:
        rows = sorted(ex.map(one, jobs), key=lambda r: r["V"])
    for r in rows:
        r["mu_loc_paper"] = mu_loc(r["I"])
        r["difference"] = r["mu"] - r["mu_loc_paper"]
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump({"gap": a.gap, "width": a.width, "seed": a.seed, "mu_surf": 0.4, "t_min": a.t_min,
                   "runs": rows}, f, indent=2)
    lines = ["| V | transient travel | I | μ (DEM) | μ_loc (paper) | difference | grains | steps | wall time [s] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['V']:g} | {r['travel_steady']:g} | {r['I']:.4f} ± {r['I_err']:.4f} | {r['mu']:.4f} ± {r['mu_err']:.4f} | "
                     f"{r['mu_loc_paper']:.4f} | {r['difference']:+.4f} | {r['n_grains']} | {r['steps']} | "
                     f"{r['wall_time_s']:.0f} |")
    with open(os.path.join(a.out, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(5, 3.6))
    Ig = np.logspace(-4, 0, 200)
    ax.plot(Ig, [mu_loc(i) for i in Ig], "k-", label="paper fit (Table 2)")
    ax.errorbar([r["I"] for r in rows], [r["mu"] for r in rows], xerr=[r["I_err"] for r in rows],
                yerr=[r["mu_err"] for r in rows], fmt="o", color="C3", label="ngf DEM")
    ax.set_xscale("log")
    ax.set_xlabel("I")
    ax.set_ylabel("μ")
    ax.set_title("planar shear, μ_surf = 0.4")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "mu_I.png"), dpi=120)


if __name__ == "__main__":
    main()
