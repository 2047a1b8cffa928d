"""Table 2 of a campaign, beside the paper's: CSV and Markdown."""
from __future__ import annotations

import csv
import io

PARAMS = ("A", "mu_s", "mu0", "b", "C")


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
        rows.append(row)
    return rows


def to_csv(rows):
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    return buf.getvalue()


def _f(x, nd=3):
    return "–" if x is None else f"{x:.{nd}f}"


def to_markdown(rows):
    head = ("| μ_surf | A (ours) | A interval | A (paper) | ΔA | rms ln I | verdict on A | μ_s (ours) | μ_s (paper) | Δμ_s | "
            "μ_0 (ours) | μ_0 (paper) | b (ours) | b (paper) | C (ours) | C (paper) |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        iv = "–" if r["A_low"] is None else f"[{r['A_low']:.2f}, {r['A_high']:.2f}]"
        def pm(k, nd=3):
            v, e = r[k], r.get(k + "_err")
            return _f(v, nd) if e is None else f"{_f(v, nd)} ± {_f(e, nd)}"
        lines.append(f"| {r['mu_surf']:g} | {_f(r['A'], 2)} | {iv} | {_f(r['paper_A'], 2)} | {_f(r['diff_A'], 2)} | "
                     f"{_f(r.get('A_rms_log_I'), 2)} | {r.get('A_verdict') or '–'} | "
                     f"{pm('mu_s')} | {_f(r['paper_mu_s'])} | {_f(r['diff_mu_s'])} | {pm('mu0')} | {_f(r['paper_mu0'])} | "
                     f"{pm('b', 2)} | {_f(r['paper_b'], 2)} | {pm('C')} | {_f(r['paper_C'])} |")
    return "\n".join(lines) + "\n"
