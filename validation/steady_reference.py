"""The steady reference at μ_surf = 0.4: A after a transient long enough, and A against the transient.

The three annuli of Table 1 (in Table 1's sectors) are sheared for a wall travel of 3000 with every
block of 25 recorded (``steady_reference/campaign.toml``), so that one run per annulus gives
A for a window starting at any transient: the runs are deterministic, so the blocks of the
window [T, T + 200] are what a run with a transient T would have averaged (to the single
precision in which a run file keeps its transient's blocks).

    python validation/steady_reference.py run --out DIR        # the DEM runs (ngf reproduce), ~1 h on 2 cores
    python validation/steady_reference.py analyse --runs DIR   # A(T), the reference A, figure, summary
    python validation/steady_reference.py plot                 # redraw from summary.json
    python validation/steady_reference.py states --runs DIR    # the final states shipped with ngf

``analyse`` writes ``summary.json``, ``summary.md`` and ``A_vs_transient.png`` into
``validation/steady_reference``.  A is fitted with two local laws: ours (the campaign's
planar runs, Eq. 5) and the paper's Table 2 fit, which isolates the annular side.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent / "steady_reference"
CAMPAIGN = HERE / "campaign.toml"
#: the window of the paper's protocol (a travel of 200 in 8 blocks of 25)
PAPER_WINDOW = 8
#: window starts (wall travel) of the study of A against the transient
STARTS = (100, 150, 200, 300, 400, 500, 700, 1000, 1300, 1600, 2000, 2400, 2800)
#: the steady window: from a travel of 1000 to the end (3000), in 8 batches of 250
STEADY_FROM = 1000.0
BATCHES = 8
N_BOOT = 200


def cmd_run(args):
    out = Path(args.out)
    return subprocess.call(["ngf", "reproduce", "--campaign", str(CAMPAIGN), "--out", str(out),
                            "--workers", str(args.workers)])


def _load(folder):
    from ngf.campaign import Campaign
    from ngf.campaign.analysis import fit_local, planar_point
    from ngf.campaign.cache import load_verified, run_path

    camp = Campaign.load(CAMPAIGN)
    planar, annular = [], []
    for s in camp.runs():
        ds = load_verified(run_path(folder, s), s)
        if ds is None:
            sys.exit(f"run {run_path(folder, s).name} is missing in {folder}: run `steady_reference.py run` first")
        if s["kind"] == "planar":
            planar.append((planar_point(ds), ds))
        else:
            annular.append(ds)
    planar.sort(key=lambda t: t[0]["V"])
    loc, local = fit_local([p for p, _ in planar])
    return camp, planar, annular, loc, local


def _first_block(ds, travel):
    from ngf.measure.blocks import all_blocks, block_start_travel

    start = block_start_travel(all_blocks(ds))
    k = int(np.argmin(np.abs(start - travel)))
    return k, float(start[k])


def _window(ds, travel, n, batches=None):
    from ngf.measure.blocks import rebin, window_of

    k, t0 = _first_block(ds, travel)
    w = window_of(ds, k, n)
    return (rebin(w, batches) if batches else w), t0


def _fit(loc, wins, seed=0):
    from ngf.calibrate import fit_A
    from ngf.campaign.analysis import annular_profile

    seeds = np.random.SeedSequence(seed).spawn(len(wins))       # one bootstrap stream per annulus
    profs = [annular_profile(w, n_boot=N_BOOT, seed=sd)[0] for w, sd in zip(wins, seeds)]
    res = fit_A(loc, profs, n_boot=N_BOOT, seed=seed)
    return res


def _row(res, steady):
    v = res.assess(steady=steady, A_ref=0.80)
    lo, hi = res.interval
    return {"A": res.A, "low": lo, "high": hi, "rms_log_I": res.rms_log_I, "verdict": v["verdict"],
            "per_geometry": [{k: p[k] for k in ("R", "n_points", "rms", "bias", "resolved")} for p in res.per_profile],
            "n_boot_failed": res.n_boot_failed}


def cmd_analyse(args):
    from ngf.measure.stationarity import stationarity
    from ngf.published import local_rheology

    camp, planar, annular, loc_ours, local = _load(Path(args.runs))
    laws = {"ours": loc_ours, "paper": local_rheology(0.4)}
    annular.sort(key=lambda d: d.attrs["cell_R"])
    Rs = [float(d.attrs["cell_R"]) for d in annular]
    out = {"campaign": str(CAMPAIGN.relative_to(HERE.parent.parent)), "local_fit": local,
           "planar": [p for p, _ in planar], "annuli": [], "A_vs_transient": {}, "steady": {}}
    for ds in annular:
        out["annuli"].append({"R": float(ds.attrs["cell_R"]), "sector": float(ds.attrs["cell_sector"]),
                              "n_grains": int(ds.attrs["n_grains"]), "steps": int(ds.attrs["steps"]),
                              "wall_time_s": float(ds.attrs["wall_time_s"]),
                              "grain_steps_per_s": float(ds.attrs["grain_steps_per_s"])})
    # A against the transient: the paper's window of 200 (8 blocks of 25) starting at T
    for law, loc in laws.items():
        rows = []
        for T in STARTS:
            wins, steady = [], []
            for ds in annular:
                w, t0 = _window(ds, T, PAPER_WINDOW)
                wins.append(w)
                steady.append((f"R = {w.attrs['cell_R']:g}", bool(stationarity(w)["steady"])))
            res = _fit(loc, wins)
            row = {"T": t0, **_row(res, steady), "steady": dict(steady)}
            row["per_annulus"] = {}
            for R, w in zip(Rs, wins):
                one = _fit(loc, [w])
                row["per_annulus"][f"{R:g}"] = {"A": one.A, "low": one.interval[0], "high": one.interval[1],
                                                "rms_log_I": one.rms_log_I}
            rows.append(row)
            print(f"[{law}] T = {t0:6.0f}: A = {res.A:.3f} [{res.interval[0]:.3f}, {res.interval[1]:.3f}] "
                  f"rms {res.rms_log_I:.2f}; per annulus " +
                  ", ".join(f"{k}: {v['A']:.2f}" for k, v in row["per_annulus"].items()), flush=True)
        out["A_vs_transient"][law] = rows
        # the steady window: from STEADY_FROM to the end, in batches long enough to be independent
        wins = []
        for ds in annular:
            k, t0 = _first_block(ds, STEADY_FROM)
            nb = int(ds.sizes["block"] + ds.sizes.get("transient_block", 0))
            w, _ = _window(ds, STEADY_FROM, nb - k, BATCHES)
            wins.append(w)
        res = _fit(loc, wins)
        st = {"from": STEADY_FROM, "to": float(wins[0]["block_travel_end"].values[-1]), **_row(res, None)}
        st["per_annulus"] = {f"{R:g}": dict(zip(("A", "low", "high"), (o.A, *o.interval)))
                             for R, o in zip(Rs, (_fit(loc, [w]) for w in wins))}
        pair = _fit(loc, wins[:2])
        st["R25_R50"] = {"A": pair.A, "low": pair.interval[0], "high": pair.interval[1], "rms_log_I": pair.rms_log_I}
        out["steady"][law] = st
        print(f"[{law}] steady window {STEADY_FROM:.0f}-{st['to']:.0f}: A = {res.A:.3f} "
              f"[{res.interval[0]:.3f}, {res.interval[1]:.3f}], rms {res.rms_log_I:.2f}; R25+R50: {pair.A:.3f}", flush=True)
    # how honest is the interval of one paper-length window? its spread over later windows
    for law in laws:
        late = [r for r in out["A_vs_transient"][law] if r["T"] >= STEADY_FROM]
        lnA = np.log([r["A"] for r in late])
        half = np.mean([0.5 * (math.log(r["high"]) - math.log(r["low"])) for r in late])
        out["steady"][law]["paper_window_scatter"] = {
            "windows": len(late), "sd_lnA": float(np.std(lnA, ddof=1)),
            "mean_interval_half_width_lnA": float(half)}
    HERE.mkdir(exist_ok=True)
    (HERE / "summary.json").write_text(json.dumps(out, indent=2, default=float) + "\n")
    _plot(out, HERE / "A_vs_transient.png")
    (HERE / "summary.md").write_text(_markdown(out))
    print((HERE / "summary.md").read_text())


def _plot(out, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, law in zip(axs, ("ours", "paper")):
        rows = out["A_vs_transient"][law]
        T = np.array([r["T"] for r in rows])
        A = np.array([r["A"] for r in rows])
        lo = np.array([r["low"] for r in rows])
        hi = np.array([r["high"] for r in rows])
        ax.errorbar(T, A, yerr=[np.clip(A - lo, 0, None), np.clip(hi - A, 0, None)], fmt="o", color="C3",
                    capsize=3, label="all three annuli, window 200")
        for k, (R, c) in enumerate((("25", "C0"), ("50", "C1"), ("100", "C2"))):
            ax.plot(T * (1 + 0.02 * (k - 1)), [r["per_annulus"][R]["A"] for r in rows], ".", color=c, ms=5,
                    label=f"R = {R} alone")
        st = out["steady"][law]
        ax.axhspan(st["low"], st["high"], color="C3", alpha=0.15,
                   label=f"steady: travel {st['from']:.0f}–{st['to']:.0f}, A = {st['A']:.2f}")
        ax.axhline(0.80, color="k", ls="--", lw=1, label="paper, 0.80")
        ax.axvline(100, color="0.6", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_xlabel("transient: wall travel before the window [d]")
        ax.set_title({"ours": "local law: our planar fit", "paper": "local law: the paper's Table 2 fit"}[law])
        ax.set_ylim(0.3, 2.0)
    axs[0].set_ylabel("A")
    axs[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=150)


def _markdown(out):
    lines = ["# Steady reference at μ_surf = 0.4 (generated by `validation/steady_reference.py analyse`)", ""]
    for law in ("ours", "paper"):
        st = out["steady"][law]
        lines.append(f"- **{law} local law**: steady window {st['from']:.0f}–{st['to']:.0f}: "
                     f"A = {st['A']:.3f} [{st['low']:.3f}, {st['high']:.3f}], rms ln I {st['rms_log_I']:.2f}, "
                     f"{st['verdict']}; R = 25 and 50 alone: {st['R25_R50']['A']:.3f} "
                     f"[{st['R25_R50']['low']:.3f}, {st['R25_R50']['high']:.3f}]; per annulus "
                     + ", ".join(f"R = {k}: {v['A']:.2f}" for k, v in st["per_annulus"].items()))
        sc = st["paper_window_scatter"]
        lines.append(f"  - one window of 200 after a travel of {STEADY_FROM:.0f}: sd of ln A over "
                     f"{sc['windows']} windows {sc['sd_lnA']:.3f}, mean half-width of its interval "
                     f"{sc['mean_interval_half_width_lnA']:.3f} (in ln A)")
    lines += ["", "| T | A (ours) | interval | rms | A (paper's μ_loc) | interval | rms | steady (R = 25, 50, 100) |",
              "|---|---|---|---|---|---|---|---|"]
    for a, b in zip(out["A_vs_transient"]["ours"], out["A_vs_transient"]["paper"]):
        st = ", ".join("yes" if v else "no" for v in a["steady"].values())
        lines.append(f"| {a['T']:.0f} | {a['A']:.3f} | [{a['low']:.3f}, {a['high']:.3f}] | {a['rms_log_I']:.2f} | "
                     f"{b['A']:.3f} | [{b['low']:.3f}, {b['high']:.3f}] | {b['rms_log_I']:.2f} | {st} |")
    return "\n".join(lines) + "\n"


def cmd_plot(args):
    out = json.loads((HERE / "summary.json").read_text())
    _plot(out, HERE / "A_vs_transient.png")
    (HERE / "summary.md").write_text(_markdown(out))


def cmd_states(args):
    from ngf.campaign import Campaign
    from ngf.campaign.cache import load_verified, run_path
    from ngf.dem import state_file
    from ngf.io import write_dataset

    camp = Campaign.load(CAMPAIGN)
    dest = Path(__file__).resolve().parent.parent / "src" / "ngf" / "data" / "states"
    for s in camp.runs():
        if s["kind"] != "annular":
            continue
        ds = load_verified(run_path(args.runs, s), s)
        name = f"annular_R{s['cell']['R']:g}_musurf{s['material']['mu_surf']:g}.nc"
        write_dataset(state_file(ds), dest / name)
        print(dest / name, os.path.getsize(dest / name))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--out", required=True)
    r.add_argument("--workers", type=int, default=2)
    r.set_defaults(func=cmd_run)
    a = sub.add_parser("analyse")
    a.add_argument("--runs", required=True)
    a.set_defaults(func=cmd_analyse)
    p = sub.add_parser("plot", help="redraw the figure and summary.md from summary.json")
    p.set_defaults(func=cmd_plot)
    s = sub.add_parser("states")
    s.add_argument("--runs", required=True)
    s.set_defaults(func=cmd_states)
    args = ap.parse_args()
    sys.exit(args.func(args) or 0)


if __name__ == "__main__":
    main()
