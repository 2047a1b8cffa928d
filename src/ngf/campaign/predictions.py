"""The prediction side of a campaign: its prediction cells, predicted with nothing refitted.

A campaign's prediction cells (``[[gravity_shear]]``, ``[[chute]]``, ``[[annular]]`` with
``predict = true``) run like its other cells; here each run is predicted by the material's
calibration (``[prediction].constants``: this campaign's own, the paper's Table 2, or one read
from a result folder, :func:`ngf.prediction.load_constants`), by the paper's Table 2 row of the
material (beside a calibration of one's own) and by the local law alone, and scored against
its DEM profile with the run's own best-fit A beside (:func:`ngf.prediction.compare`).

:func:`analyse` returns, per material, a JSON-ready document: the constants, and for every run
its cell, stationarity, comparison and the arrays of its figure.  :func:`export` writes it as
``DIR/musurf0p4/prediction.json`` (with the material's ``campaign.toml``), the small result
folder that ``ngf report DIR`` turns into the prediction tables and figures without a run file
(:mod:`ngf.report.predictions`).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ngf import __version__
from ngf.campaign.cache import load_verified, run_path
from ngf.campaign.spec import is_calibration, material_tag
from ngf.errors import ParameterError
from ngf.io import jsonable, write_text
from ngf.measure.blocks import all_blocks, block_start_travel, growth_end_time, window_of
from ngf.measure.gap import gap_summary
from ngf.measure.stationarity import steady_summary
from ngf.prediction import as_json, compare, constants_of_result, load_constants, paper_constants, verdict

FILE = "prediction.json"
#: significant digits of the arrays kept for the figures (their errors are at the 1 % level)
DIGITS = 4
#: every THIN-th point of the DEM profiles is kept for the figures (0.2 d: they are smoothed over d)
THIN = 2
#: at most this many points of each prediction curve are kept for the figures
CURVE_POINTS = 250


def _arr(a, every=1):
    return [float(f"{v:.{DIGITS}g}") if math.isfinite(v) else None for v in np.asarray(a, float).ravel()[::every]]


def constants_of(campaign, material, result=None):
    """The calibrations a material's prediction runs are predicted with: the campaign's
    ``[prediction].constants`` first (``result``: this campaign's analysis of the material, for
    "campaign"), then the paper's Table 2 row where the first is not it and Table 2 has one."""
    src = campaign.prediction_settings()["constants"]
    mu = material["mu_surf"]
    if src == "campaign":
        if result is None:
            raise ParameterError("prediction.constants = 'campaign': the material has no calibration in this campaign")
        first = constants_of_result(result, "this campaign", "ours (this campaign)")
    elif src == "paper":
        first = paper_constants(mu)
    else:
        first = load_constants(src, mu_surf=mu, label=f"ours ({src})")
    out = [first]
    if first.source != "paper":
        try:
            out.append(paper_constants(mu))
        except ParameterError:
            pass
    return out


def label_of(spec):
    """A run's name in tables and figures: ``gravity shear V = 1``, ``chute W = 40``,
    ``annulus R = 25, R_o = 2R``."""
    c = spec["cell"]
    if spec["kind"] == "gravity-shear":
        return f"gravity shear V = {c['V']:g}, weight {c.get('weight', 1.0):g}"
    if spec["kind"] == "chute":
        return f"chute W = {c['W']:g}, mu_w = {c['mu_w']:g}"
    return f"annulus R = {c['R']:g}, R_o = {c.get('Ro_factor', 3.0):g}R, V = {c.get('V', 2.5):g}"


def figure_data(cmp):
    """The arrays of a comparison's figure (JSON-ready lists, the curves thinned)."""
    p, sel = cmp["profile"], cmp["selected"]
    curves = {}
    for label, s in cmp["curves"].items():
        every = max(1, int(np.ceil(s.r.size / CURVE_POINTS)))
        curves[label] = {"x": _arr(s.r, every), "I": _arr(s.I, every), "v": _arr(s.v, every)}
    return {**{k: _arr(p[k], THIN) for k in ("x", "I", "I_floor", "v", "v_err")},
            "scored": [bool(b) for b in sel[::THIN]], "curves": curves}


def against_window(ds, constants, settings):
    """The first calibration's misfit in windows cut from the run's records
    (:func:`ngf.measure.blocks.window_of`): each half as long as the run's window, one after
    the other from the first block after the grains reached full size to the end — so that the
    data show whether the prediction's misfit has stopped moving with the transient (steady
    state shown from the run, not assumed).  One dict per window: ``start`` (wall travel, or
    time in the chute), ``rms_lnI``, ``bias_lnI``, ``rms_lnI_dead``, ``n_points``, ``flow_rate``
    (∫ v dy of a planar-geometry cell; None in the annulus)."""
    allb = all_blocks(ds)
    n = max(2, int(ds.attrs["cell_n_blocks"]) // 2)
    t0 = allb["block_time_end"].values - allb["block_duration"].values
    first = int(np.argmax(t0 >= growth_end_time(ds) - 1e-9))
    nb = allb.sizes["block"]
    out = []
    for k in range(nb - n, first - 1, -n)[::-1]:
        w = window_of(ds, k, n)
        try:
            c = compare(w, constants[:1], bc=settings["bc"], I_max=settings["i_max"],
                        pressure=settings["pressure"], fit=False, I_min=settings["i_min"], other_bc=False)
        except (ParameterError, ValueError) as exc:
            out.append({"start": float(block_start_travel(w)[0]), "message": str(exc)})
            continue
        p = c["predictions"][0]
        flow = None
        if ds.attrs["cell_kind"] != "annular":
            flow = gap_summary(w)["flow_rate"]
        out.append({"start": float(block_start_travel(w)[0]), "length": n, "rms_lnI": p["rms_lnI"],
                    "bias_lnI": p["bias_lnI"], "rms_lnI_dead": p.get("rms_lnI_dead"), "n_points": p["n_points"],
                    "flow_rate": flow,
                    "flows": c["threshold"]["dem_flows"] if "threshold" in c else None})
    return out


def analyse(campaign, folder, results=None):
    """Predict every prediction run of ``campaign`` from its cached runs in ``folder``.
    ``results``: the campaign's calibration results (:func:`ngf.campaign.analysis.analyse`), one
    per material, when it calibrates.  Returns one document per material (module notes)."""
    settings = campaign.prediction_settings()
    specs = [s for s in campaign.runs() if not is_calibration(s)]
    by_mu = {r["mu_surf"]: r for r in results or []}
    docs = []
    for mat in campaign.materials:
        consts = constants_of(campaign, mat, by_mu.get(mat["mu_surf"]))
        runs = []
        for s in (s for s in specs if s["material"] == mat):
            ds = load_verified(run_path(folder, s), s)
            if ds is None:
                raise ParameterError(f"run {run_path(folder, s).name} is missing or corrupted in "
                                     f"{folder}: run `ngf reproduce` to (re)compute it")
            cmp = compare(ds, consts, bc=settings["bc"], I_max=settings["i_max"], pressure=settings["pressure"],
                          I_min=settings["i_min"])
            a = ds.attrs
            runs.append({"kind": s["kind"], "label": label_of(s), "cell": dict(s["cell"]),
                         "file": run_path(folder, s).name, "n_grains": int(a["n_grains"]),
                         "grain_steps": float(a["n_grains"]) * float(a["steps"]),
                         "wall_time_s": float(a.get("wall_time_s", math.nan)),
                         **steady_summary(ds), "comparison": as_json(cmp), "verdict": verdict(cmp),
                         "against_window": against_window(ds, consts, settings), "figure": figure_data(cmp)})
        docs.append({"mu_surf": mat["mu_surf"], "material": dict(mat), "settings": settings,
                     "constants": [c.as_dict() for c in consts], "runs": runs})
    return docs


def _key(campaign, constants):
    """What makes a prediction folder current: its runs' names, the prediction settings and the
    constants themselves (a calibration recomputed, or a result folder rewritten, makes it stale)."""
    return jsonable({"runs": sorted(run_path(Path("."), s).name for s in campaign.runs() if not is_calibration(s)),
                     "prediction": campaign.prediction_settings(), "constants": [c.as_dict() for c in constants]})


def export(campaign, doc, dest, result=None):
    """Write the prediction result folder of the single material of ``campaign`` (``result``: its
    calibration in this campaign, for constants = "campaign"); return it."""
    if len(campaign.materials) != 1:
        raise ParameterError("export: give the campaign of one material (Campaign.only)")
    sub = Path(dest) / material_tag(doc["mu_surf"])
    out = {"ngf_version": __version__, "campaign": campaign.to_dict(),
           "key": _key(campaign, constants_of(campaign, campaign.materials[0], result)),
           "prediction": jsonable(doc)}
    write_text(sub / "campaign.toml", campaign.to_toml())
    write_text(sub / FILE, json.dumps(out, separators=(",", ":"), allow_nan=False) + "\n")
    return sub


def is_current(campaign, dest, result=None):
    """Whether ``dest`` holds a prediction folder of the (one-material) ``campaign`` made from
    the same runs, settings and constants (``result``: its calibration in this campaign, for
    constants = "campaign"; without it such a folder is never current)."""
    path = Path(dest) / material_tag(campaign.materials[0]["mu_surf"]) / FILE
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    if campaign.prediction_settings()["constants"] == "campaign" and result is None:
        return False
    return doc.get("key") == json.loads(json.dumps(_key(campaign, constants_of(campaign, campaign.materials[0],
                                                                               result))))


def load(folder):
    """Every prediction folder under ``folder`` (``*/prediction.json``), μ_surf from high to low;
    [] if there is none."""
    docs = []
    for p in sorted(Path(folder).glob(f"*/{FILE}")):
        try:
            d = json.loads(p.read_text())
            d["prediction"]["mu_surf"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError(f"{p}: not an ngf prediction file ({type(exc).__name__})") from None
        docs.append(d)
    docs.sort(key=lambda d: -d["prediction"]["mu_surf"])
    return docs
