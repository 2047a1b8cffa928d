"""Table 2 under the three stress conventions, from the study's runs (analysis only).

    python validation/table2_stress.py --runs DIR        # DIR: the --out folder of the study
    python validation/table2_stress.py --runs DIR --redo # also recompute the rows already written

A row already written is kept only while its runs are the study's (their names, which hash
every input): a material whose runs changed is recomputed.

The paper does not say whether its planar stresses are per unit area of the cell (the
continuum stress, ngf's default) or of the grains (σ/φ); its Table 2 fit of μ_loc matches
ngf's planar runs only with the latter (validation/README.md).  For every material whose
runs are all in DIR, this fits the local law and A with calibration.average = "area",
"grains" and "paper" (grains in the planar cell, area in the annulus) from the same runs, and
writes validation/table2/stress_conventions.md and .json: how far the convention moves
μ_s, μ_0, b, C and A, row by row.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent / "table2"


def main():
    from ngf.campaign import Campaign
    from ngf.campaign.analysis import analyse
    from ngf.campaign.cache import load_verified, run_path
    from ngf.published import record

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", required=True)
    ap.add_argument("--redo", action="store_true", help="recompute the materials already in the .json too")
    a = ap.parse_args()
    study = Campaign.preset("study")
    old = HERE / "stress_conventions.json"
    kept = [] if a.redo or not old.is_file() else json.loads(old.read_text())
    names = {m["mu_surf"]: sorted(run_path(Path("."), s).name for s in study.only(m).runs())
             for m in study.materials}
    done = {r["mu_surf"] for r in kept if r.get("runs") == names.get(r["mu_surf"])}
    rows = []
    for m in study.materials:
        if m["mu_surf"] in done:
            rows += [r for r in kept if r["mu_surf"] == m["mu_surf"]]
            continue
        one = study.only(m)
        if not all(load_verified(run_path(a.runs, s), s) is not None for s in one.runs()):
            continue
        for avg in ("area", "grains", "paper"):
            d = one.to_dict()
            d["calibration"] = dict(d["calibration"], average=avg)
            (res,), _ = analyse(Campaign.from_dict(d), a.runs)
            loc, A = res["local"], res["A"]
            rows.append({"mu_surf": m["mu_surf"], "average": avg, "runs": names[m["mu_surf"]],
                         **{k: loc.get(k) for k in ("mu_s", "mu0", "b", "C")},
                         "stderr": loc.get("stderr"), "A": A.get("A"), "interval": A.get("interval"),
                         "rms_log_I": A.get("rms_log_I"), "verdict": A.get("verdict")})
            print(rows[-1], flush=True)
    (HERE / "stress_conventions.json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = ["# Table 2 under the three stress conventions (`validation/table2_stress.py`)", "",
             "The same runs, analysed with `calibration.average` = area (ngf's default: the continuum stress), "
             "grains (σ/φ in both cells) and paper (σ/φ in the planar cell, the continuum stress in the annulus).", "",
             "| μ_surf | average | μ_s | μ_0 | b | C | A | interval | rms ln I | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        se = r["stderr"] or {}
        f = lambda k, nd=3: f"{r[k]:.{nd}f} ± {se.get(k, float('nan')):.{nd}f}"  # noqa: E731
        lo, hi = r["interval"] or (None, None)
        lines.append(f"| {r['mu_surf']:g} | {r['average']} | {f('mu_s')} | {f('mu0')} | {f('b', 2)} | {f('C', 4)} | "
                     f"{r['A']:.2f} | [{lo:.2f}, {hi:.2f}] | {r['rms_log_I']:.2f} | {r['verdict']} |")
    for mu in sorted({r["mu_surf"] for r in rows}, reverse=True):
        p = record(mu)
        lines.append(f"| {mu:g} | **paper** | {p['mu_s']:.3f} | {p['mu0']:.3f} | {p['b']:.2f} | {p['C']:.4f} | "
                     f"{p['A']:.2f} | | | |")
    (HERE / "stress_conventions.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
