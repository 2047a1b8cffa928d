"""Result folders: one material's outcome of a campaign, small, self-contained, mergeable.

A campaign's DEM runs are large (trajectory blocks, MB each) and live in its cache; what a
table and its figures need is small.  :func:`export` writes, for one material::

    DIR/musurf0p4/result.json     every number of the material's table row and report
                                  section, the arrays its figures draw (the calibration
                                  profiles and their residuals at every point, the
                                  velocity profiles at every THIN-th), each run's name,
                                  checksum, cost and transient, ngf's version
    DIR/musurf0p4/campaign.toml   the campaign of this material alone (`ngf reproduce
                                  --campaign` it to recompute its runs)

and :func:`merged_report` (``ngf report DIR``) rebuilds the table, the figures and the HTML
report of every result folder under ``DIR`` without a run file.  ``ngf reproduce --results
DIR`` runs a campaign material by material, writes each material's folder as soon as its
runs are done, and skips materials whose folder is current (the same run specifications and
calibration), so a study survives the loss of its run cache between materials.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ngf import __version__
from ngf.calibrate import fit_A
from ngf.campaign import Campaign
from ngf.campaign.cache import load_verified, run_path
from ngf.campaign.spec import is_calibration
from ngf.campaign.spec import material_tag as tag  # noqa: F401  (the folder name of a material)
from ngf.errors import ParameterError
from ngf.io import write_text
from ngf.report.build import write_report

FILE = "result.json"
#: significant digits of the arrays kept in a result file (their errors are at the 1 % level)
DIGITS = 6
#: every THIN-th point of the velocity profiles is kept for the figures (0.5 d: the profiles
#: are smoothed over 1 d); the calibration profiles and their residuals keep every point,
#: so that A can be fitted again from a result folder (refit_A)
THIN = 5




def _arr(a, every=1):
    """An array as a JSON list of ``DIGITS`` significant digits (NaN as null), every
    ``every``-th element."""
    return [float(f"{v:.{DIGITS}g}") if math.isfinite(v) else None for v in np.asarray(a, float).ravel()[::every]]


def _np(a):
    return np.array([np.nan if v is None else v for v in a], float)


def figure_data(res, ex):
    """The arrays a material's figures draw, from the extras of
    :func:`ngf.campaign.analysis.analyse`, as JSON-ready lists."""
    cal = ex.get("A")
    planar = []
    for pt, ds in ex["planar"]:
        with np.errstate(invalid="ignore"):
            vb = ds["v_x"].values
            cnt = np.isfinite(vb).sum(axis=0)
            v = np.where(cnt > 0, np.nansum(vb, axis=0) / np.maximum(cnt, 1), np.nan)
        planar.append({"V": pt["V"], "y": _arr(ds["y"].values, THIN), "v_x": _arr(v, THIN)})
    profiles = [{"R": float(p["R"]), "Ro": float(p["Ro"]), "mu_wall": float(p["mu_wall"]),
                 "n_blocks": int(p["n_blocks"]),
                 **{k: _arr(p[k]) for k in ("r", "I", "mu", "I_err", "I_floor")}} for p in ex["profiles"]]
    radial = [{"R": float(p["R"]), "r": _arr(pr["r"], THIN), "v_theta": _arr(pr["v_theta"], THIN),
               "v_theta_err": _arr(pr["v_theta_err"], THIN)} for p, pr in zip(ex["profiles"], ex["radial"])]
    residuals = [] if cal is None else [
        {"R": float(p["R"]), "rms": p["rms"], "bias": p["bias"], "mu": _arr(p["mu"]), "residual": _arr(p["residual"])}
        for p in cal.per_profile]
    return {"planar": planar, "profiles": profiles, "radial": radial, "residuals": residuals}


def refit_A(doc, local, I_range=None, bc=None):
    """A fitted again from a result folder's calibration profiles with another local law
    (:class:`~ngf.rheology.LocalRheology`): the point estimate and the fit's misfit (the
    folder keeps no bootstrap replicates, so no interval: use the folder's own interval as
    the error).  Returns a :class:`ngf.calibrate.CalibrationResult`."""
    cal = doc["campaign"]["calibration"]
    profs = as_arrays({"p": doc["figure_data"]["profiles"]})["p"]
    return fit_A(local, profs, I_range=tuple(I_range or cal["I_range"]), bc=bc or cal["bc"],
                 A_bounds=tuple(cal["A_bounds"]), n_boot=0)


def as_arrays(data):
    """:func:`figure_data` with its lists as NumPy arrays (what the figures take)."""
    def conv(d):
        return {k: (_np(v) if isinstance(v, list) else v) for k, v in d.items()}
    return {k: [conv(d) for d in v] for k, v in data.items()}


def run_records(campaign, folder):
    """Each run of the (one-material) campaign: file, kind, cell, grains, cost, transient."""
    out = []
    for s in (s for s in campaign.runs() if is_calibration(s)):
        ds = load_verified(run_path(folder, s), s)
        if ds is None:
            raise ParameterError(f"run {run_path(folder, s).name} is missing in {folder}")
        a = ds.attrs
        out.append({"file": run_path(folder, s).name, "kind": s["kind"],
                    "cell": {k: v for k, v in s["cell"].items()},
                    "n_grains": int(a["n_grains"]), "steps": int(a["steps"]),
                    "grain_steps": float(a["n_grains"]) * float(a["steps"]),
                    "wall_time_s": float(a.get("wall_time_s", float("nan"))),
                    "window_start_travel": float(a.get("window_start_travel", float("nan"))),
                    "transient_extensions": int(a.get("transient_extensions", 0)),
                    "data_sha256": str(a.get("data_sha256", ""))})
    return out


def _spec_key(campaign):
    """What makes a result folder current: its runs' names (their hashes cover every input and
    the engine revision) and the calibration settings."""
    return {"runs": sorted(run_path(Path("."), s).name for s in campaign.runs() if is_calibration(s)),
            "calibration": campaign.calibration}


def export(campaign, res, ex, folder, dest):
    """Write the result folder of the single material of ``campaign`` (see the module
    docstring) under ``dest``; return its path.  ``folder`` holds the campaign's runs."""
    if len(campaign.materials) != 1:
        raise ParameterError("export: give the campaign of one material (Campaign.only)")
    sub = Path(dest) / tag(res["mu_surf"])
    doc = {"ngf_version": __version__, "campaign": campaign.to_dict(), "key": _spec_key(campaign),
           "result": res, "runs": run_records(campaign, folder), "figure_data": figure_data(res, ex)}
    write_text(sub / "campaign.toml", campaign.to_toml())
    write_text(sub / FILE, json.dumps(doc, separators=(",", ":"), allow_nan=False) + "\n")
    return sub


def is_current(campaign, dest):
    """Whether ``dest`` holds a result folder of the (one-material) ``campaign`` made from the
    same runs and calibration."""
    path = Path(dest) / tag(campaign.materials[0]["mu_surf"]) / FILE
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return doc.get("key") == json.loads(json.dumps(_spec_key(campaign)))


def load(folder):
    """Every result folder under ``folder`` (``*/result.json``, or ``folder`` itself), in the
    order of Table 2 (μ_surf from high to low).  Raises ParameterError if there is none or
    two hold the same material."""
    folder = Path(folder)
    paths = [folder / FILE] if (folder / FILE).is_file() else sorted(folder.glob(f"*/{FILE}"))
    if not paths:
        raise ParameterError(f"folder = {str(folder)!r}: holds no campaign.toml and no result folders "
                             f"(*/{FILE}); expected an `ngf reproduce` output folder or a folder of results")
    docs, seen = [], {}
    for p in paths:
        try:
            doc = json.loads(p.read_text())
            mu = doc["result"]["mu_surf"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError(f"{p}: not an ngf result file ({type(exc).__name__})") from None
        if mu in seen:
            raise ParameterError(f"{p}: μ_surf = {mu:g} is also in {seen[mu]}; keep one result per material")
        seen[mu] = p
        doc["path"] = str(p.parent)
        docs.append(doc)
    docs.sort(key=lambda d: -d["result"]["mu_surf"])
    return docs


def merged_report(folder, out=None):
    """Rebuild table2.csv/.md, results.json, the figures and report.html of every result
    folder under ``folder`` (into ``out``, default ``folder``) without a run file; returns the
    written paths."""
    docs = load(folder)
    results = [d["result"] for d in docs]
    data = [as_arrays(d["figure_data"]) for d in docs]
    cals = {json.dumps(d["campaign"]["calibration"], sort_keys=True) for d in docs}
    cal = docs[0]["campaign"]["calibration"]
    warnings = []
    for d in docs:
        warnings += Campaign.from_dict(d["campaign"]).warnings()
    if len(cals) > 1:
        warnings.append("the result folders were calibrated with different [calibration] settings")
    versions = sorted({d["ngf_version"] for d in docs})
    meta = {"name": Path(folder).resolve().name, "calibration": cal, "warnings": sorted(set(warnings)),
            "n_runs": sum(len(d["runs"]) for d in docs), "versions": versions,
            "campaigns": "\n".join(f"# {Path(d['path']).name}/campaign.toml\n"
                                   + Campaign.from_dict(d["campaign"]).to_toml() for d in docs),
            "runs": {d["result"]["mu_surf"]: d["runs"] for d in docs},
            "I_ranges": {d["result"]["mu_surf"]: d["campaign"]["calibration"]["I_range"] for d in docs}}
    return write_report(meta, Path(out or folder), results, data)
