"""Write a campaign's outputs: table2.csv/.md, results.json, figures, report.html."""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from ngf import __version__
from ngf.io import write_text
from ngf.measure.stationarity import WALL_ERRORS, WALL_TOLERANCE
from ngf.report import figures
from ngf.report.tables import extra_tables, pm, table2_rows, to_csv, to_markdown


def _tag(mu_surf):
    return f"{mu_surf:g}".replace(".", "p")


def campaign_meta(campaign):
    """What a report says about the campaign it comes from (see :func:`write_report`)."""
    return {"name": campaign.campaign["name"], "calibration": campaign.calibration,
            "warnings": campaign.warnings(), "n_runs": len(campaign.runs()), "versions": [__version__],
            "campaigns": campaign.to_toml(), "campaign": campaign.to_dict()}


def write_report(meta, folder, results, data, snapshots=()):
    """Write every output file of a report into ``folder``; return their paths.

    ``meta``: :func:`campaign_meta` of a campaign, or what
    :func:`ngf.report.results.merged_report` gathers from result folders (with each
    material's own calibration window, ``I_ranges``: {mu_surf: I_range}); ``data``: each
    material's figure arrays (:func:`ngf.report.results.as_arrays`); ``snapshots``: (title,
    run Dataset) pairs whose final state is drawn (a campaign's report only: result folders
    keep no configuration)."""
    folder = Path(folder)
    figdir = folder / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    rows = table2_rows(results)
    tables = to_markdown(rows).rstrip("\n") + "\n\n" + extra_tables(results, rows)
    out = {"table2.csv": write_text(folder / "table2.csv", to_csv(rows)),
           "table2.md": write_text(folder / "table2.md", tables.rstrip("\n") + "\n\n"
                                   + stress_note(meta["calibration"]) + "\n\n"
                                   + verdict_lines(meta, results) + "\n"),
           "results.json": write_text(folder / "results.json", json.dumps(
               {"ngf_version": __version__, "made_with": meta["versions"],
                **({"campaign": meta["campaign"]} if "campaign" in meta else {}),
                "materials": results}, indent=2, allow_nan=False) + "\n")}
    figs = []
    p = figdir / "fig3_4_planar_mu_I.png"
    figures.planar_mu_I(results, p)
    figs.append(("Figs. 3–4: planar μ(I) with the Eq. 5 fit", p))
    for res, dat in zip(results, data):
        t = _tag(res["mu_surf"])
        p = figdir / f"fig5_mu_I_musurf{t}.png"
        I_range = meta.get("I_ranges", {}).get(res["mu_surf"], meta["calibration"]["I_range"])
        figures.ngf_vs_dem(res, dat, p, I_range=tuple(I_range))      # the window this material was fitted in
        figs.append((f"Fig. 5: NGF against DEM, μ_surf = {res['mu_surf']:g}", p))
        p = figdir / f"velocity_musurf{t}.png"
        figures.velocity_profiles(res, dat, p)
        figs.append((f"Velocity profiles, μ_surf = {res['mu_surf']:g}", p))
    p = figdir / "fig6_A_mu_s.png"
    figures.summary_vs_mu_surf(results, p)
    figs.append(("Fig. 6: A and μ_s against μ_surf", p))
    if len(results) > 1 and any(r.get("spread") for r in results):
        p = figdir / "spread_vs_mu_surf.png"
        figures.spread_vs_mu_surf(results, p)
        figs.append(("The annuli's spread about the local law against μ_surf", p))
    if any(r.get("A_vs_transient") for r in results):
        p = figdir / "A_vs_transient.png"
        figures.A_vs_transient(results, p)
        figs.append(("A against the transient (windows cut from the runs' records)", p))
    for title, ds in snapshots:
        p = figdir / ("snapshot_" + title.replace(" = ", "").replace(" ", "_").replace(".", "p") + ".png")
        figures.snapshot(ds, p, title=f"{title}, μ_surf = {results[0]['mu_surf']:g} (final state)")
        figs.append((f"Snapshot: {title}", p))
    for title, p in figs:
        out[str(p.relative_to(folder))] = p
    out["report.html"] = write_text(folder / "report.html", _html(meta, results, rows, figs))
    return out


def snapshots_of(extras):
    """The final states a campaign's report draws: the fastest planar run and every annulus
    of its first material."""
    if not extras:
        return []
    ex = extras[0]
    snaps = [(f"planar V = {pt['V']:g}", ds) for pt, ds in ex["planar"][-1:]]
    return snaps + [(f"annular R = {s['R']:g}", ds) for s, ds in ex["annular"]]


def verdict_lines(meta, results):
    """The verdict on each material's A in words, the runs that are not steady, and the
    campaign's warnings (Markdown list)."""
    lines = []
    for res in results:
        A = res.get("A", {})
        head = f"- μ_surf = {res['mu_surf']:g}: "
        lines.append(head + (A.get("summary") or f"A not computed ({A.get('message', '')})"))
        for a in res.get("annular", []):
            if not a.get("steady", True):
                lines.append(f"  - annulus R = {a['R']:g} not steady after a wall travel of "
                             f"{a['window_start_travel']:.0f}: drifting {', '.join(a['drifting'])}")
        for p in res.get("planar", []):
            if not p.get("steady", True):
                lines.append(f"  - planar V = {p['V']:g} not steady after a wall travel of "
                             f"{p['window_start_travel']:.0f}: drifting {', '.join(p['drifting'])}")
        for what, r in ([(f"annulus R = {a['R']:g}", a) for a in res.get("annular", [])]
                        + [(f"planar V = {p['V']:g}", p) for p in res.get("planar", [])]):
            if r.get("walls_settled") is False:
                lines.append(f"  - {what}: {wall_words(r['P_wall'], r['P_wall_err'])}")
    for w in meta["warnings"]:
        lines.append(f"- warning: {w}")
    return "\n".join(lines)


def wall_words(P, err, Pw=1.0):
    """The warning for a wall that has not settled (ngf.measure.stationarity.wall_pressure)."""
    return (f"the walls have not settled: the pressure on the pressure-controlled wall over the window is "
            f"{P:.3g} ± {err:.2g} against the imposed {Pw:g} (settled: within {100 * WALL_TOLERANCE:.0f} % of it "
            f"or {WALL_ERRORS:g} standard errors); the window's stresses are not those of the imposed pressure")


def stress_note(cal):
    """One sentence on the stress the fits used (it moves b, C and A: docs/dem.md)."""
    what = {"area": "per unit area of the cell (the continuum stress) in both cells",
            "grains": "per unit area of the grains (σ/φ) in both cells",
            "paper": "per unit area of the grains (σ/φ) in the planar cell and of the cell in the annulus"}
    kind = "contact + kinetic" if cal.get("stress") == "total" else "contact"
    return (f"Stresses: the {kind} stress {what[cal.get('average', 'area')]} "
            f"(calibration.stress = {cal.get('stress', 'contact')}, calibration.average = "
            f"{cal.get('average', 'area')}). The paper's Table 2 fit of the planar runs matches ngf's "
            "with average = grains or paper (validation/README.md).")


def _num(v, nd=4):
    """A number for a table: NaN/None as a dash, else ``nd`` significant digits."""
    if v is None or (isinstance(v, float) and v != v):
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return f"{v:.{nd}g}"
    return str(v)


def _table(head, rows):
    esc = html.escape
    out = ["<table><tr>" + "".join(f"<th>{esc(h)}</th>" for h in head) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{esc(_num(v))}</td>" for v in r) + "</tr>")
    out.append("</table>")
    return "".join(out)


def _pm(v, e, nd=4):
    return _num(v, nd) if e is None else pm(v, e)


def _material_html(res):
    """One material's section: verdict, local fit, annuli, A per geometry, planar points."""
    esc = html.escape
    A = res.get("A", {})
    loc = res.get("local", {})
    se = loc.get("stderr") or {}
    out = [f"<h3>μ_surf = {res['mu_surf']:g}</h3>",
           f"<p><b>A:</b> {esc(A.get('summary') or A.get('message', 'not computed'))}</p>"]
    out.append("<p>Local fit (Eq. 5), status " + esc(str(loc.get("status"))) + ":</p>")
    out.append(_table(["μ_s", "μ_0", "b", "C"], [[_pm(loc.get(k), se.get(k)) for k in ("mu_s", "mu0", "b", "C")]]))
    out.append("<p>Annular runs (steady: the stationarity test of the window, ngf.measure.stationarity):</p>")
    out.append(_table(["R", "sector", "S_w", "μ_wall (Eq. 6 fit)", "R_o", "window from travel", "steady", "drifting"],
                      [[a["R"], a["sector"], _pm(a["S_w"], a.get("S_w_err")), a["mu_wall_eq6_fit"], a["Ro"],
                        a.get("window_start_travel"), a.get("steady"), ", ".join(a.get("drifting", [])) or "–"]
                       for a in res.get("annular", [])]))
    if A.get("per_geometry"):
        out.append("<p>Fit of A per geometry (residual = ln I_DEM − ln I_NGF):</p>")
        out.append(_table(["R", "points", "rms residual", "mean residual", "above the noise floor"],
                          [[g["R"], g["n_points"], g["rms"], g["bias"],
                            None if g["resolved"] is None else f"{100 * g['resolved']:.0f} %"]
                           for g in A["per_geometry"]]))
        out.append(f"<p>Bootstrap: {A.get('n_boot_failed', 0)} of {A.get('n_boot', 0)} replicates failed.</p>")
    out.append("<p>Planar runs:</p>")
    out.append(_table(["V", "I", "μ", "P", "φ", "window from travel", "steady", "drifting"],
                      [[p["V"], _pm(p["I"], p["I_err"]), _pm(p["mu"], p["mu_err"]), p["P"], p["phi"],
                        p.get("window_start_travel"), p.get("steady"), ", ".join(p.get("drifting", [])) or "–"]
                       for p in res.get("planar", [])]))
    return out


def _html(meta, results, rows, figs):
    esc = html.escape
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>ngf report: {esc(meta['name'])}</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
             "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}"
             "img{max-width:100%;border:1px solid #ddd;margin:6px 0}</style></head><body>",
             f"<h1>ngf campaign “{esc(meta['name'])}”</h1>",
             f"<p>ngf {esc(__version__)} (runs made with {esc(', '.join(meta['versions']))}) · units d = m = P_w = 1 · "
             f"{meta['n_runs']} DEM runs.</p>",
             f"<p>{esc(stress_note(meta['calibration']))}</p>",
             "<h2>Table 2: ours beside the paper's</h2><table><tr>"]
    head = ["μ_surf", "A", "A interval", "A (paper)", "rms ln I", "verdict on A", "μ_s", "μ_s (paper)",
            "μ_0", "μ_0 (paper)", "b", "b (paper)", "C", "C (paper)", "spread Δμ/μ_s"]
    parts.append("".join(f"<th>{esc(c)}</th>" for c in head) + "</tr>")
    for r in rows:
        iv = "–" if r["A_low"] is None else f"[{r['A_low']:.2f}, {r['A_high']:.2f}]"
        cells = [f"{r['mu_surf']:g}", _num(r["A"], 3), iv, _num(r["paper_A"], 3), _num(r["A_rms_log_I"], 2),
                 r["A_verdict"] or "–"]
        for k in ("mu_s", "mu0", "b", "C"):
            cells += [_pm(r[k], r[k + "_err"]), _num(r["paper_" + k], 4)]
        cells.append(_num(r.get("spread_over_mu_s"), 2))
        parts.append("<tr>" + "".join(f"<td>{esc(str(c))}</td>" for c in cells) + "</tr>")
    parts.append("</table>")
    for w in meta["warnings"]:
        parts.append(f"<p><b>Warning:</b> {esc(w)}</p>")
    for res in results:
        parts.extend(_material_html(res))
    parts.append("<h2>Figures</h2>")
    for title, p in figs:
        b64 = base64.b64encode(Path(p).read_bytes()).decode()
        parts.append(f"<h3>{esc(title)}</h3><img alt='{esc(title)}' src='data:image/png;base64,{b64}'>")
    parts.append("<h2>Campaign</h2><pre>" + esc(meta["campaigns"]) + "</pre></body></html>")
    return "\n".join(parts)
