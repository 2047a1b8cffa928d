"""Annular cell R = 25 (Table 1) at μ_surf = 0.4 through the whole protocol.

Reports the velocity profile (a fast layer at the inner wall, creep far from
it), μ(r) against the torque-balance law S_w R²/(r² P_w), and the (μ, I)
points against the local rheology of Table 2.  Writes ``annular_R25.nc``,
``summary.json`` and ``annular_R25.png`` into the output folder.

    python validation/annular_R25.py --out validation/annular_R25 [--R 25] [--V 2.5]
"""
from __future__ import annotations

import argparse
import json
import math
import os

import numpy as np

MU_S, MU0, B, C = 0.265, 0.270, 1.45, 0.025


def mu_loc(I):
    return MU0 + B * I + (MU_S - MU0) * np.exp(-I / C)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="validation/annular_R25")
    ap.add_argument("--R", type=float, default=25.0)
    ap.add_argument("--V", type=float, default=2.5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--integrator", default="verlet")
    ap.add_argument("--from-file", help="analyse an existing run file instead of simulating")
    a = ap.parse_args()
    import ngf
    from ngf.dem import AnnularCell, run
    from ngf.io import write_dataset
    from ngf.measure import radial_profiles

    os.makedirs(a.out, exist_ok=True)
    cell = AnnularCell(R=a.R, V=a.V)
    if a.from_file:
        import xarray as xr

        ds = xr.open_dataset(a.from_file, engine="h5netcdf").load()
    else:
        ds = run(cell, ngf.Material(mu_surf=0.4), seed=a.seed, integrator=a.integrator, progress=True)
        write_dataset(ds, os.path.join(a.out, f"annular_R{a.R:g}.nc"))
    pr = radial_profiles(ds)
    r = pr["r"]
    law = pr["S_w"] * a.R ** 2 / r ** 2
    inner = (r > r[0] + 2) & (r < r[-1] - 2)
    dev = (pr["mu"] - law)[inner]
    ok = (pr["I"] > 5e-4) & (pr["I"] < 5e-2) & inner
    summary = {
        "R": a.R, "sector": cell.sector, "V": a.V, "n_grains": ds.attrs["n_grains"],
        "steps": ds.attrs["steps"], "wall_time_s": ds.attrs["wall_time_s"],
        "grain_steps_per_s": ds.attrs["grain_steps_per_s"], "S_w": pr["S_w"], "S_w_err": pr["S_w_err"],
        "Ro_mean": pr["Ro_mean"], "P_outer": pr["P_outer"],
        "v_theta_at": {f"{x:g}": float(np.interp(a.R + x, r, pr["v_theta"])) for x in (2, 5, 10, 20, 30, 40)},
        "mu_minus_torque_law_rms": float(np.sqrt(np.mean(dev ** 2))),
        "mu_minus_torque_law_mean": float(np.mean(dev)),
        "mu_minus_mu_loc_rms_in_I_window": float(np.sqrt(np.mean((pr["mu"][ok] - mu_loc(pr["I"][ok])) ** 2))),
        "mean_P_bulk": float(np.mean(pr["P"][inner])),
        "torque_ratio_r2tau_over_SwR2_at": {f"{x:g}": float(np.interp(a.R + x, r, r ** 2 * pr["tau"]) / (pr["S_w"] * a.R ** 2))
                                             for x in (2, 5, 10, 20, 30, 40)},
        "P_at": {f"{x:g}": float(np.interp(a.R + x, r, pr["P"])) for x in (2, 5, 10, 20, 30, 40)},
    }
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2, default=float)
    print(json.dumps(summary, indent=2, default=float))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 4, figsize=(17, 3.8))
    ax[0].errorbar(r - a.R, pr["v_theta"], yerr=pr["v_theta_err"], fmt="-", color="C0")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("r − R [d]")
    ax[0].set_ylabel("v_θ")
    ax[0].set_title(f"velocity, R = {a.R:g}, V = {a.V:g}")
    ax[1].errorbar(r, pr["mu"], yerr=pr["mu_err"], fmt=".", ms=2, color="C3", label="DEM μ(r)")
    ax[1].plot(r, law, "k-", label="S_w R²/(r² P_w)")
    ax[1].set_xlabel("r [d]")
    ax[1].set_ylabel("μ")
    ax[1].legend()
    ax[1].set_title("torque balance")
    Ig = np.logspace(-5, 0, 200)
    ax[2].plot(Ig, mu_loc(Ig), "k-", label="μ_loc (Table 2)")
    ax[2].plot(pr["I"][inner], pr["mu"][inner], ".", ms=3, color="C2", label=f"annulus R = {a.R:g}")
    ax[2].set_xscale("log")
    ax[2].set_xlim(1e-5, 1)
    ax[2].set_ylim(0.1, 0.6)
    ax[2].axvspan(5e-4, 5e-2, color="0.9", zorder=-1)
    ax[2].set_xlabel("I")
    ax[2].set_ylabel("μ")
    ax[2].legend()
    ax[3].plot(r, r ** 2 * pr["tau"] / (pr["S_w"] * a.R ** 2), "-", color="C4", label="r² τ(r) / (S_w R²)")
    ax[3].plot(r, pr["P"], "-", color="C1", label="P(r) / P_w")
    ax[3].axhline(1.0, color="k", lw=0.8)
    ax[3].set_ylim(0, 1.5)
    ax[3].set_xlabel("r [d]")
    ax[3].legend()
    ax[3].set_title("torque balance and pressure")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, f"annular_R{a.R:g}.png"), dpi=120)


if __name__ == "__main__":
    main()
