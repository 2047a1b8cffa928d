"""The prediction report: how the calibrated model does on flows it was not fitted on.

From the prediction documents of :mod:`ngf.campaign.predictions` (a campaign's analysis, or
the result folders' ``prediction.json``) :func:`write_prediction_report` writes

* ``prediction.csv`` — one row per run and prediction (the calibration, the paper's Table 2,
  the local law, the run's own best-fit A): μ_surf, geometry, run, constants, A, the rms and
  mean of ln I_DEM − ln I_NGF, the fraction within a factor 2, the points, the local law's
  dead zone, the rms of ln v, the run's stationarity;
* ``prediction.md`` — per material the runs' misfits side by side, the chutes' flow threshold
  (the DEM's answer beside the dynamic NGF's and the local law's, and the critical width), and
  each run's verdict in words;
* ``figures/prediction_<material>_<run>.png`` — each run's velocity (log scale, DEM with its
  errors) and I beside the predictions, and ``figures/prediction_rms.png``, every run's misfit
  by prediction.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ngf.campaign.predictions import load
from ngf.io import write_text
from ngf.prediction import chute_threshold
from ngf.report import figures

COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
#: the resolution of the per-run figures (at most; there are many of them, and they are committed)
FIG_DPI = 80
COLUMNS = ("mu_surf", "geometry", "run", "constants", "A", "rms_lnI", "bias_lnI", "within_2", "n_scored",
           "n_points", "n_no_flow", "no_flow_shear_share", "n_dead", "rms_lnI_dead", "rms_lnI_flowing",
           "rms_lnv", "n_v", "steady", "dem_flows")


def _f(v, fmt):
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def rows(docs):
    """The rows of ``prediction.csv``: one per run and prediction."""
    out = []
    for d in docs:
        for r in d["runs"]:
            th = r["comparison"].get("threshold")
            flows = None if th is None else th["dem_flows"]
            for p in r["comparison"]["predictions"]:
                scores = {k: (None if flows is False else p.get(k)) for k in COLUMNS[5:-2]}  # a chute at rest: none
                out.append({"mu_surf": d["mu_surf"], "geometry": r["kind"], "run": r["label"],
                            "constants": p["label"], "A": p.get("A"), **scores, "steady": r["steady"],
                            "dem_flows": flows})
    return out


def to_csv(rs):
    lines = [",".join(COLUMNS)]
    for r in rs:
        cells = []
        for k in COLUMNS:
            v = r.get(k)
            if v is None:
                cells.append("")
            elif isinstance(v, float):
                cells.append(f"{v:.6g}")
            else:
                s = str(v)
                cells.append(f'"{s}"' if "," in s else s)
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def _short(label):
    """A prediction's column name: ours, paper, local, best A (and "ours (neumann walls)": the
    first calibration with the other wall condition)."""
    for suffix in (", neumann walls", ", dirichlet walls"):
        if label.endswith(suffix):
            return f"{_short(label[:-len(suffix)])} ({suffix[2:]})"
    if label.startswith("ours"):
        return "ours"
    if label.startswith("paper"):
        return "paper"
    if label == "local law":
        return "local"
    if label.startswith("best A"):
        return "best A"
    return label


def _misfit_cell(p):
    if not p or p.get("n_scored", 0) == 0:
        return "no flow"
    s = f"{_f(p['rms_lnI'], '.2f')} ({_f(p['bias_lnI'], '+.2f')})"
    if p.get("A") is not None and _short(p["label"]) == "best A":
        s = f"{s}, A = {p['A']:.2f}"
    return s


def misfit_table(d):
    """One material's runs, the misfit of each prediction: rms ln I (mean)."""
    head = ("| run | steady | points | ours | paper | local law (no-flow points, share of shear) | "
            "best A for the run | ours where the local law has no flow / elsewhere | ours, the other walls |")
    lines = [head, "|" + "---|" * 9]
    for r in d["runs"]:
        c = r["comparison"]
        stopped = c.get("threshold") is not None and not c["threshold"]["dem_flows"]
        by = {_short(p["label"]): p for p in c["predictions"]}
        loc = by.get("local")
        if stopped:
            lines.append(f"| {r['label']} | {'yes' if r['steady'] else '**no**'} | – | stopped: see the threshold "
                         "| | | | | |")
            continue
        lc = _misfit_cell(loc) + (f" ({loc['n_no_flow']}, {_f(loc['no_flow_shear_share'], '.0%')})"
                                  if loc and loc.get("n_no_flow") else "")
        ours = by.get("ours") or c["predictions"][0]
        split = (f"{_f(ours.get('rms_lnI_dead'), '.2f')} / {_f(ours.get('rms_lnI_flowing'), '.2f')}"
                 if ours.get("n_dead") else "–")
        other = next((p for k, p in by.items() if k.startswith("ours (")), None)
        lines.append(f"| {r['label']} | {'yes' if r['steady'] else '**no**'} | {c['n_points']} | "
                     f"{_misfit_cell(ours)} | {_misfit_cell(by.get('paper'))} | {lc} | "
                     f"{_misfit_cell(by.get('best A'))} | {split} | "
                     f"{_misfit_cell(other) if other else '–'} |")
    return "\n".join(lines) + "\n"


def threshold_table(docs):
    """The chutes: does each flow, by the DEM and by each prediction; the critical widths."""
    lines = ["| μ_surf | W | μ_w | DEM (largest resolved I) | ours: μ_w,c → | paper: μ_w,c → | local law |",
             "|---|---|---|---|---|---|---|"]
    summary = []
    for d in docs:
        chutes = [r for r in d["runs"] if r["comparison"].get("threshold")]
        if not chutes:
            continue
        for r in chutes:
            t = r["comparison"]["threshold"]
            by = {_short(p["label"]): p for p in t["predictions"]}

            def cell(k):
                p = by.get(k)
                if p is None:
                    return "–"
                mark = "" if p["agrees"] else " **(wrong)**"
                return f"{p['mu_w_crit']:.3f} → {'flows' if p['flows'] else 'stops'}{mark}"

            loc = by["local"]
            lines.append(f"| {d['mu_surf']:g} | {t['W']:.3g} | {t['mu_w']:.4f} | "
                         f"{'flows' if t['dem_flows'] else 'stops'} ({t['dem_I_max']:.2g}) | {cell('ours')} | "
                         f"{cell('paper')} | {'flows' if loc['flows'] else 'stops'}"
                         f"{'' if loc['agrees'] else ' **(wrong)**'} |")
        groups = {}
        for r in chutes:                        # the chutes of one stress ratio (the cell's, as asked)
            groups.setdefault(r["cell"]["mu_w"], []).append(r["comparison"]["threshold"])
        summary += [_critical_width_line(d["mu_surf"], mu_w, ths) for mu_w, ths in groups.items()]
    if len(lines) == 2:
        return ""
    return "\n".join(lines) + "\n\n" + "\n".join(summary) + "\n"


def _critical_width_line(mu_surf, mu_w, ths):
    """The critical width at the stress ratio ``mu_w`` by the DEM (bracketed by the widths that
    stop and flow) and by NGF (at the chutes' measured μ_w, their mean)."""
    stop = [t["W"] for t in ths if not t["dem_flows"]]
    flow = [t["W"] for t in ths if t["dem_flows"]]
    if stop and flow:
        dem = (f"between {max(stop):.3g} and {min(flow):.3g} d" if max(stop) < min(flow)
               else "not bracketed (the flowing and stopped widths interleave)")
    elif flow:
        dem = f"below {min(flow):.3g} d (every width flows)"
    else:
        dem = f"above {max(stop):.3g} d (every width stops)"
    labels = [p["label"] for p in ths[0]["predictions"] if _short(p["label"]) != "local"]
    def width(k):
        ws = [p["W_crit"] for t in ths for p in t["predictions"] if p["label"] == k]
        ws = np.array([math.inf if w is None else w for w in ws], float)    # (None: inf or NaN in the file)
        if np.all(np.isinf(ws)):
            return "none: every width stays at rest"
        if np.all(ws == 0):
            return "none: every width flows"
        return _f(float(np.nanmean(ws)), ".3g") + " d"

    ngf = "; ".join(f"{_short(k)} {width(k)}" for k in labels)
    loc = next(p for p in ths[0]["predictions"] if p["label"] == "local law")
    local = "none (every width flows: μ_w > μ_s)" if loc["flows"] else "every width stops (μ_w ≤ μ_s)"
    return (f"* μ_surf = {mu_surf:g}, μ_w = {mu_w:.4g}: the DEM's critical width lies {dem}; the dynamic "
            f"NGF's (g' = 0 at the walls): {ngf}; the local law's: {local}.")


def markdown(docs):
    out = ["# Prediction: the calibrated model against DEM flows it was not fitted on", "",
           "Each run is predicted from its own measured wall loads and pressure, with nothing refitted "
           "(`ngf.prediction`); the misfit is the rms of ln I_DEM − ln I_NGF (its mean in brackets) over the "
           "creeping points above the noise floor, 2 d or more from the walls; a predicted I below a point's "
           "floor counts as the floor. `best A for the run` is the least misfit NGF can reach there with "
           "the same μ_loc: the loss from predicting instead of fitting.", ""]
    for d in docs:
        consts = "; ".join(f"{c['label']}: A = {c['A']:.3g}, μ_s = {c['mu_s']:.4g}" for c in d["constants"])
        out += [f"## μ_surf = {d['mu_surf']:g}", "", f"Constants: {consts}.", "", misfit_table(d)]
    th = threshold_table(docs)
    if th:
        out += ["## The chutes' flow threshold", "",
                "The DEM chute flows when its largest resolved I is at least 5·10⁻⁴. NGF's threshold comes from "
                "its dynamic form (the arrested state loses stability: `ngf.continuum.chute_threshold`, g' = 0 at "
                "the walls); the steady equation the calibration uses flows for any μ_w > μ_s.", "", th]
    out += ["## Steady state, from the runs' records", "",
            "The first calibration's misfit in consecutive windows cut from each run's records, each half as long "
            "as the run's window, from the first block after the grains reached full size (their start: wall "
            "travel, time in the chute): rms ln I (mean). A run whose last windows still move shows a prediction "
            "scored on a transient.", "",
            "| μ_surf | run | windows: start: rms (mean) |", "|---|---|---|"]
    for d in docs:
        for r in d["runs"]:
            ws = r.get("against_window") or []
            cells = "; ".join(f"{w['start']:.0f}: " + ("stopped" if w.get("flows") is False else
                                                         f"{_f(w.get('rms_lnI'), '.2f')} ({_f(w.get('bias_lnI'), '+.2f')})")
                              for w in ws)
            out.append(f"| {d['mu_surf']:g} | {r['label']} | {cells or '–'} |")
    out += ["", "## Each run in words", ""]
    for d in docs:
        for r in d["runs"]:
            steady = "steady" if r["steady"] else f"NOT steady (drifting: {', '.join(r['drifting'])})"
            out += [f"### μ_surf = {d['mu_surf']:g}, {r['label']} ({steady}, window from "
                    f"{r['window_start_travel']:.0f})", "", "```", r["verdict"], "```", ""]
    return "\n".join(out).rstrip("\n") + "\n"


def _slug(s):
    return re.sub(r"[^A-Za-z0-9]+", "_", s).strip("_")


def comparison_figure(fig_data, geometry, title, path=None):
    """The velocity (log scale, DEM with its errors) and I of one run beside its predictions.
    ``fig_data``: arrays (x, I, I_floor, v, v_err, scored, curves: {label: {x, I, v}}) as lists or
    arrays.  Written to ``path`` (png and the report's other formats), or returned as PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    a = lambda v: np.array([np.nan if x is None else x for x in v], float)  # noqa: E731
    x, I, fl, v, ve = (a(fig_data[k]) for k in ("x", "I", "I_floor", "v", "v_err"))
    sel = np.array(fig_data["scored"], bool)
    fig = Figure(figsize=(9, 3.6), dpi=100)
    FigureCanvasAgg(fig)
    a1, a2 = fig.subplots(1, 2)
    ok = np.isfinite(v) & (v > 0)
    a1.errorbar(x[ok], v[ok], yerr=np.where(np.isfinite(ve[ok]), ve[ok], 0), fmt=".", ms=2, color="k",
                ecolor="0.6", elinewidth=0.5, label="DEM")
    a2.plot(x, I, ".", ms=2, color="0.6", label="DEM")
    a2.plot(x[sel], I[sel], ".", ms=2.5, color="k", label="DEM, scored")
    a2.plot(x, fl, ":", color="0.4", lw=0.8, label="noise floor")
    for i, (label, c) in enumerate(fig_data["curves"].items()):
        col = COLORS[i % len(COLORS)]
        ls = "--" if label == "local law" else (":" if label.startswith("best A") else "-")
        cx, cI, cv = a(c["x"]), a(c["I"]), a(c["v"])
        # zero as a gap, not a line across it (the local law's dead zone)
        a1.plot(cx, np.where(cv > 0, cv, np.nan), ls, color=col, lw=1.4, label=label)
        a2.plot(cx, np.where(cI > 0, cI, np.nan), ls, color=col, lw=1.4, label=label)
    vmax = float(np.nanmax(v[ok])) if ok.any() else 1.0
    a1.set_yscale("log")
    a1.set_ylim(1e-6 * vmax, 3 * vmax)
    a1.set_ylabel("velocity along the flow [$d\\sqrt{P_w/m}$]")
    a2.set_yscale("log")
    a2.set_ylim(1e-6, 1.0)
    a2.set_ylabel("inertial number $I$")
    for ax in (a1, a2):
        ax.set_xlabel("radius $r/d$" if geometry == "annular" else "$y/d$ (from the fixed wall's centres)")
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    if path is None:
        import io

        b = io.BytesIO()
        fig.savefig(b, format="png")
        return b.getvalue()
    figures._save(fig, path, dpi=min(figures.DPI, FIG_DPI))
    return path


def rms_figure(docs, path):
    """Every flowing run's misfit (rms ln I) by prediction, a panel per geometry, the materials
    along x, with the factor-2 line."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    kinds = [k for k in ("annular", "gravity-shear", "chute") if any(r["kind"] == k for d in docs for r in d["runs"])]
    keys = ("ours", "paper", "local", "best A")
    fig = Figure(figsize=(4.2 * max(1, len(kinds)), 3.8), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, max(1, len(kinds)), squeeze=False)[0]
    mus = [d["mu_surf"] for d in docs]
    for ax, kind in zip(axes, kinds):
        for j, k in enumerate(keys):
            xs, ys = [], []
            for i, d in enumerate(docs):
                for r in d["runs"]:
                    c = r["comparison"]
                    if r["kind"] != kind or (c.get("threshold") is not None and not c["threshold"]["dem_flows"]):
                        continue
                    p = next((p for p in c["predictions"] if _short(p["label"]) == k), None)
                    if p is not None and p.get("rms_lnI") is not None:
                        xs.append(i + (j - 1.5) * 0.15)
                        ys.append(p["rms_lnI"])
            ax.plot(xs, ys, "o", ms=4, color=COLORS[j], label=k, alpha=0.8)
        ax.axhline(math.log(2.0), color="k", ls="--", lw=0.8, label="a factor 2")
        ax.set_xticks(range(len(mus)))
        ax.set_xticklabels([f"{m:g}" for m in mus])
        ax.set_xlabel("$\\mu_{surf}$")
        ax.set_title({"annular": "annulus R_o = 2R", "gravity-shear": "shear under gravity",
                      "chute": "flowing chutes"}[kind], fontsize=9)
        ax.set_ylim(0, None)
    axes[0].set_ylabel("rms of ln I_DEM − ln I_NGF")
    axes[-1].legend(fontsize=7)
    fig.tight_layout()
    figures._save(fig, path)
    return path


def threshold_figure(docs, path):
    """The chutes in the plane of width and wall stress ratio, a panel per material: each DEM
    chute as it ended (flowing: a filled circle; at rest: a cross) beside the dynamic NGF's
    critical μ_w(W) of each calibration (:func:`ngf.prediction.chute_threshold`) and μ_s."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    with_chutes = [d for d in docs if any(r["comparison"].get("threshold") for r in d["runs"])]
    if not with_chutes:
        return None
    n = len(with_chutes)
    cols = min(4, n)
    rows_ = int(math.ceil(n / cols))
    fig = Figure(figsize=(3.2 * cols, 2.9 * rows_), dpi=100)
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(rows_, cols, squeeze=False)).ravel()
    Ws = np.geomspace(8.0, 120.0, 13)
    for ax, d in zip(axes, with_chutes):
        ths = [r["comparison"]["threshold"] for r in d["runs"] if r["comparison"].get("threshold")]
        for t in ths:
            ax.plot(t["W"], t["mu_w"], "o" if t["dem_flows"] else "x", ms=6, color="k" if t["dem_flows"] else "tab:red",
                    mfc="k" if t["dem_flows"] else "none")
        for j, c in enumerate(d["constants"]):
            crit = [chute_threshold(W, c["mu_s"], c["A"]) for W in Ws]
            ax.plot(Ws, crit, "-" if j == 0 else "--", color=COLORS[j], lw=1.3, label=f"NGF, {_short(c['label'])}")
        ax.axhline(d["constants"][0]["mu_s"], color="tab:green", ls=":", lw=1.0, label="local: μ_s")
        ax.set_xscale("log")
        ax.set_title(f"μ_surf = {d['mu_surf']:g}", fontsize=9)
        ax.set_xlabel("W / d", fontsize=8)
        ax.set_ylabel("μ_w", fontsize=8)
    for ax in axes[n:]:
        ax.axis("off")
    axes[0].plot([], [], "o", color="k", label="DEM flows")
    axes[0].plot([], [], "x", color="tab:red", label="DEM at rest")
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    figures._save(fig, path)
    return path


def write_prediction_report(docs, folder):
    """Write prediction.csv, prediction.md and the figures into ``folder``; return the paths."""
    folder = Path(folder)
    figdir = folder / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    out = {"prediction.csv": write_text(folder / "prediction.csv", to_csv(rows(docs))),
           "prediction.md": write_text(folder / "prediction.md", markdown(docs))}
    for d in docs:
        for r in d["runs"]:
            mat = _slug("musurf" + format(d["mu_surf"], "g"))
            p = figdir / f"prediction_{mat}_{_slug(r['label'])}.png"
            out[p.name] = comparison_figure(r["figure"], r["kind"], f"μ_surf = {d['mu_surf']:g}: {r['label']}", p)
    out["prediction_rms.png"] = rms_figure(docs, figdir / "prediction_rms.png")
    p = threshold_figure(docs, figdir / "prediction_threshold.png")
    if p is not None:
        out["prediction_threshold.png"] = p
    return out


def merged_prediction_report(folder, out=None):
    """The prediction report of every prediction folder under ``folder`` (``*/prediction.json``),
    written into ``out`` (default ``folder``) without a run file; {} if there is none."""
    docs = [d["prediction"] for d in load(folder)]
    return write_prediction_report(docs, Path(out or folder)) if docs else {}
