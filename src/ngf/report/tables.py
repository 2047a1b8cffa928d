"""Table 2 of a campaign, beside the paper's: CSV and Markdown."""
from __future__ import annotations

import csv
import io
import math

import numpy as np

from ngf.published import I_WINDOW
from ngf.rheology import LocalRheology

PARAMS = ("A", "mu_s", "mu0", "b", "C")
#: agreement with the paper's Table 2: |ours − paper| at most this (A also agrees when the
#: paper's value lies inside our interval)
AGREE = {"mu_s": 0.01, "mu0": 0.01, "b": 0.15, "A": 0.15}
#: the calibration window of I (SPEC §7), over which the local laws are compared as curves
WINDOW = I_WINDOW


def law_gap(local, paper, window=WINDOW, n=200):
    """max |μ_loc,ours(I) − μ_loc,paper(I)| over ``window`` (log-spaced), or None: the laws
    compared as curves, which stays meaningful where the fit's parameters are not determined."""
    try:
        ours, theirs = LocalRheology.from_dict(local), LocalRheology.from_dict(paper)
    except (TypeError, ValueError):        # (ParameterError is a ValueError)
        return None
    I = np.geomspace(*window, n)
    return float(np.max(np.abs(ours.mu(I) - theirs.mu(I))))


def table2_rows(results):
    rows = []
    for res in results:
        loc = res.get("local", {})
        A = res.get("A", {})
        paper = res.get("paper") or {}
        se = loc.get("stderr", {}) or {}
        interval = A.get("interval") or [None, None]
        row = {"mu_surf": res["mu_surf"], "A": A.get("A"), "A_low": interval[0], "A_high": interval[1],
               "A_status": A.get("status"), "A_rms_log_I": A.get("rms_log_I"), "A_verdict": A.get("verdict"),
               "annuli_steady": all(a.get("steady", False) for a in res.get("annular", [])),
               "planar_steady": res.get("planar_steady")}
        for k in PARAMS[1:]:
            row[k] = loc.get(k)
            row[k + "_err"] = se.get(k)
        for k in PARAMS:
            row["paper_" + k] = paper.get(k)
            ours = row[k]
            row["diff_" + k] = (ours - paper[k]) if (ours is not None and k in paper) else None
        for k, tol in AGREE.items():
            d = row["diff_" + k]
            ok = None if d is None else abs(d) <= tol
            if k == "A" and ok is False and interval[0] is not None:
                ok = interval[0] <= paper["A"] <= interval[1]
            row["agree_" + k] = ok
        row["law_gap"] = law_gap(loc, paper) if loc and paper else None
        pl = res.get("A_paper_law") or {}
        row["A_paper_law"] = pl.get("A")
        row["A_paper_law_low"], row["A_paper_law_high"] = (pl.get("interval") or [None, None])[:2]
        sp = res.get("spread") or {}
        row["spread_rms"] = sp.get("rms")
        row["spread_over_mu_s"] = sp.get("rms_over_mu_s")
        first = (res.get("A_vs_transient") or [{}])[0]
        row["A_first_window_T"] = first.get("T")
        row["A_first_window"] = first.get("A")
        runs = res.get("planar", []) + res.get("annular", [])
        row["longest_transient"] = max((r.get("window_start_travel") or 0.0 for r in runs), default=None)
        errs = sorted(q["mu_err"] for q in res.get("planar", []) if q.get("mu_err") is not None)
        row["planar_mu_err"] = errs[len(errs) // 2] if errs else None     # the scale of law_gap
        row["fit_warnings"] = list(loc.get("warnings") or [])
        rows.append(row)
    return rows


def to_csv(rows):
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else "; ".join(v) if isinstance(v, list) else v)
                        for k, v in r.items()})
    return buf.getvalue()


def pm(v, e):
    """``v ± e`` rounded to the error: e to two significant digits when its first is 1 or 2,
    else one, and v to the same decimal place (``0.2514, 0.0069`` → ``0.251 ± 0.007``); a
    value without a usable error keeps 4 significant digits; a missing value is a dash."""
    if v is None or not math.isfinite(v):
        return "–"
    if e is None or not math.isfinite(e) or e <= 0:
        return f"{v:.4g}"
    k = math.floor(math.log10(e))
    dec = (2 if e / 10 ** k < 3 else 1) - 1 - k
    if dec >= 0:
        return f"{v:.{dec}f} ± {e:.{dec}f}"
    q = 10 ** (-dec)
    return f"{round(v / q) * q:.0f} ± {round(e / q) * q:.0f}"


def _f(x, nd=3):
    return "–" if x is None else f"{x:.{nd}f}"


def to_markdown(rows):
    head = ("| μ_surf | A (ours) | A interval | A (paper) | ΔA | rms ln I | verdict on A | μ_s (ours) | μ_s (paper) | Δμ_s | "
            "μ_0 (ours) | μ_0 (paper) | b (ours) | b (paper) | C (ours) | C (paper) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        iv = "–" if r["A_low"] is None else f"[{r['A_low']:.2f}, {r['A_high']:.2f}]"
        def err(k):
            return pm(r[k], r.get(k + "_err"))
        lines.append(f"| {r['mu_surf']:g} | {_f(r['A'], 2)} | {iv} | {_f(r['paper_A'], 2)} | {_f(r['diff_A'], 2)} | "
                     f"{_f(r.get('A_rms_log_I'), 2)} | {r.get('A_verdict') or '–'} | "
                     f"{err('mu_s')} | {_f(r['paper_mu_s'])} | {_f(r['diff_mu_s'])} | {err('mu0')} | {_f(r['paper_mu0'])} | "
                     f"{err('b')} | {_f(r['paper_b'], 2)} | {err('C')} | {_f(r['paper_C'])} |")
    notes = [(r["mu_surf"], w) for r in rows for w in r.get("fit_warnings") or []]
    if notes:
        lines += ["", "Warnings of the local fits (Eq. 5):", ""]
        lines += [f"* μ_surf = {mu:g}: {w}" for mu, w in notes]
    return "\n".join(lines) + "\n"


def _yes(v):
    return "–" if v is None else ("yes" if v else "**no**")


def extra_tables(results, rows=None):
    """Markdown: agreement with the paper row by row, the transient each run needed, A against
    the transient, and the spread of the annuli about the local law (``rows``: the
    :func:`table2_rows` of ``results`` when the caller has them)."""
    rows = table2_rows(results) if rows is None else rows
    out = ["Agreement with the paper's Table 2 (|Δμ_s| ≤ 0.01, |Δμ_0| ≤ 0.01, |Δb| ≤ 0.15, "
           "|ΔA| ≤ 0.15 or the paper's A inside our interval):", "",
           "| μ_surf | μ_s | μ_0 | b | A | max \\|Δμ_loc\\| over I = 5·10⁻⁴ … 5·10⁻² (the planar points' median σ_μ) | A with the paper's μ_loc (same annuli) | the paper's A inside it |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        pl = "–" if r["A_paper_law"] is None else (
            f"{r['A_paper_law']:.2f} [{r['A_paper_law_low']:.2f}, {r['A_paper_law_high']:.2f}]"
            if r["A_paper_law_low"] is not None else f"{r['A_paper_law']:.2f}")
        inside = None if r["A_paper_law_low"] is None or r["paper_A"] is None else (
            r["A_paper_law_low"] <= r["paper_A"] <= r["A_paper_law_high"])
        out.append(f"| {r['mu_surf']:g} | {_yes(r['agree_mu_s'])} | {_yes(r['agree_mu0'])} | {_yes(r['agree_b'])} | "
                   f"{_yes(r['agree_A'])} | {_f(r.get('law_gap'))} ({_f(r.get('planar_mu_err'))}) | {pl} | {_yes(inside)} |")
    out += ["", "Transients: the wall travel at which each run's window began (extended while its "
            "stationarity test failed), and whether the window passed the test:", "",
            "| μ_surf | run | window from travel | extensions | steady |", "|---|---|---|---|---|"]
    for res in results:
        for p in res.get("planar", []):
            out.append(f"| {res['mu_surf']:g} | planar V = {p['V']:g} | {p.get('window_start_travel', float('nan')):.0f} | "
                       f"{p.get('transient_extensions', 0)} | {_yes(p.get('steady'))} |")
        for a in res.get("annular", []):
            out.append(f"| {res['mu_surf']:g} | annulus R = {a['R']:g} | {a.get('window_start_travel', float('nan')):.0f} | "
                       f"{a.get('transient_extensions', 0)} | {_yes(a.get('steady'))} |")
    if any(res.get("A_vs_transient") for res in results):
        out += ["", "A against the transient (windows cut from the annuli's records; with loose starts "
                "the first, from a travel of 100 for 200, is the paper's protocol):", "",
                "| μ_surf | window from travel | length | A | interval | rms ln I | steady (each annulus) |",
                "|---|---|---|---|---|---|---|"]
        for res in results:
            for w in res.get("A_vs_transient") or []:
                if w.get("A") is None:
                    out.append(f"| {res['mu_surf']:g} | {w['T']:.0f} | – | – | {w.get('message', '')} | – | – |")
                    continue
                lo, hi = w["interval"]
                iv = "–" if lo is None else f"[{lo:.2f}, {hi:.2f}]"
                out.append(f"| {res['mu_surf']:g} | {w['T']:.0f} | {w['window']:.0f} | {w['A']:.2f} | {iv} | "
                           f"{_f(w['rms_log_I'], 2)} | {', '.join(_yes(v) for v in w['steady'])} |")
    if any(res.get("spread") for res in results):
        out += ["", "Spread of the annuli about the local law: rms of μ_DEM − μ_loc(I_DEM) over the points "
                "the calibration uses (I in its window, above the noise floor), pooled and per annulus:", "",
                "| μ_surf | rms Δμ | rms Δμ / μ_s | points | per annulus: R (rms, mean) |", "|---|---|---|---|---|"]
        for res in results:
            sp = res.get("spread")
            if not sp:
                continue
            per = "; ".join(f"{g['R']:g} ({_f(g['rms'])}, {_f(g['mean'])})" for g in sp["per_geometry"])
            out.append(f"| {res['mu_surf']:g} | {_f(sp['rms'])} | {_f(sp['rms_over_mu_s'], 2)} | {sp['n_points']} | {per} |")
    return "\n".join(out) + "\n"
