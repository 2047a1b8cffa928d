"""From the runs of a campaign to the continuum constants (paper §3).

For each material: the planar bulk points (μ, I) give the local law (Eq. 5)
with parameter errors (and the linear law for comparison); each annular run
gives smoothed radial profiles, S_w and a fit of Eq. 6, μ(r) = K/r²; the
annular profiles together calibrate A (:func:`ngf.calibrate.fit_A`) with a
bootstrap interval over the blocks (each replicate recomputes the profiles from the
resampled blocks), and the fit's assessment (:meth:`ngf.calibrate.CalibrationResult.assess`,
with the stationarity test of every annular run) gives the verdict on A in words.  Everything is computed from the cached
run files, so ``ngf report`` can redo it without simulating.
"""
from __future__ import annotations

import warnings

import numpy as np

from ngf.calibrate import FitStatus, annular_profile, annulus_name, batch_travel, fit_A, planar_point  # noqa: F401  (public here too)
from ngf.campaign.cache import load_verified, run_path
from ngf.campaign.spec import AVERAGES, INTERVALS, is_calibration  # noqa: F401  (AVERAGES: public here too)
from ngf.errors import ParameterError
from ngf.io import jsonable
from ngf.measure import stationarity as measure_stationarity   # called through the module: a patch of it reaches here
from ngf.measure.blocks import all_blocks, block_start_travel, window_of
from ngf.published import local_rheology, record
from ngf.rheology import LinearRheology, LocalRheology


def run_stationarity(ds):
    """The stationarity test of a run file's window, computed from its blocks (so every run
    is judged by the same, current test; the copy in the file's attributes is the one its
    run made)."""
    return measure_stationarity.stationarity(ds)


def fit_local(points):
    """Eq. 5 (and the linear law) on planar points; never raises on a bad fit."""
    I = np.array([p["I"] for p in points])
    mu = np.array([p["mu"] for p in points])
    err = np.array([p["mu_err"] for p in points])
    ok = np.isfinite(I) & np.isfinite(mu) & (I > 0)
    sigma = np.where(np.isfinite(err) & (err > 0), err, np.nan)
    if np.all(np.isfinite(sigma[ok])):
        sig = sigma[ok]
    else:
        sig = None
    out = {"n_points": int(ok.sum())}
    if ok.sum() < 4:
        out.update(status="failed", message=f"{int(ok.sum())} usable planar points; Eq. 5 needs 4")
        return None, out
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            loc = LocalRheology.fit(I[ok], mu[ok], sigma=sig)
        except ParameterError as exc:
            out.update(status="failed", message=f"Eq. 5 fit: {exc}")
            return None, out
        try:
            lin = LinearRheology.fit(I[ok], mu[ok], sigma=sig)
        except ParameterError as exc:
            lin = None
            out["linear_message"] = str(exc)
    out.update({k: float(getattr(loc, k)) for k in ("mu_s", "mu0", "b", "C")})
    out["I_max"] = loc.I_max
    out["stderr"] = dict(loc.stderr or {})
    info = getattr(loc, "fit_info", {}) or {}
    out["status"] = "ok" if info.get("success", True) else "failed"
    out["message"] = str(info.get("message", ""))
    out["warnings"] = [str(w.message) for w in caught]
    out["linear"] = None if lin is None else {"mu_s": float(lin.mu_s), "b": float(lin.b),
                                              "stderr": dict(lin.stderr or {})}
    return loc, out


def local_law(local):
    """The :class:`~ngf.rheology.LocalRheology` of a result's ``local`` dict (None if the
    fit failed): what the figures and a merged report use instead of the fitted object."""
    if not local or local.get("mu_s") is None:
        return None
    return LocalRheology.from_dict(local, I_max=local.get("I_max"))


def spread_about_local(loc, profiles, I_range):
    """How far the annuli's μ–I points lie from the local law: Δμ = μ_DEM − μ_loc(I_DEM)
    over the points with I inside ``I_range`` and above their noise floor (the points the
    calibration of A uses), per geometry (``rms``, ``mean``, ``n_points``) and pooled
    (``rms``, and ``rms_over_mu_s``, the spread in units of the yield value).

    This is the measure of nonlocality behind the paper's third finding: a local material
    has all its geometries on one μ(I) curve (spread 0); creep below μ_s (Δμ < 0 far from
    the wall) and the strengthening of the fast layer (Δμ > 0) make it grow.
    """
    lo, hi = I_range
    rows, pooled = [], []
    for p in profiles:
        I, mu = np.asarray(p["I"], float), np.asarray(p["mu"], float)
        ok = np.isfinite(I) & np.isfinite(mu) & (I >= lo) & (I <= hi)
        if p.get("I_floor") is not None:
            ok &= I > np.asarray(p["I_floor"], float)
        d = mu[ok] - loc.mu(I[ok]) if ok.any() else np.array([])
        pooled.append(d)
        rows.append({"R": float(p["R"]), "n_points": int(ok.sum()),
                     "rms": float(np.sqrt(np.mean(d ** 2))) if d.size else None,
                     "mean": float(np.mean(d)) if d.size else None})
    d = np.concatenate(pooled) if pooled else np.array([])
    rms = float(np.sqrt(np.mean(d ** 2))) if d.size else None
    return {"rms": rms, "rms_over_mu_s": None if rms is None or not loc.mu_s > 0 else rms / loc.mu_s,
            "mu_s": float(loc.mu_s), "n_points": int(d.size), "per_geometry": rows}


def interval_method(cal):
    """fit_A's ``interval_method`` for a campaign's calibration settings (``interval``)."""
    return INTERVALS[cal.get("interval", "bootstrap")]


def boot_replicates(cal):
    """The bootstrap replicates a run's profile needs: the calibration's n_boot, none where the
    interval is the jackknife (which refits the batches instead)."""
    return cal["n_boot"] if interval_method(cal) != "jackknife" else 0


def local_rheology_of(mu_surf):
    """The paper's Table 2 fit of μ_loc for this μ_surf."""
    return local_rheology(mu_surf)


def A_with_law(loc, profiles, cal, seed):
    """A from the same annular profiles with another local law (the paper's Table 2 fit, to
    tell the planar side of a difference in A from the annular side): ``A``, ``interval``,
    ``rms_log_I``, or ``message`` if the fit fails."""
    try:
        r = fit_A(loc, profiles, I_range=tuple(cal["I_range"]), bc=cal["bc"], A_bounds=tuple(cal["A_bounds"]),
                  n_boot=cal["n_boot"], seed=seed, interval_method=interval_method(cal))
    except ParameterError as exc:
        return {"A": None, "message": str(exc)}
    return {"A": r.A, "interval": list(r.interval), "rms_log_I": r.rms_log_I}


def A_against_transient(loc, runs, cal, seed):
    """A from windows of ``cal["transient_window"]`` wall travel starting at each travel of
    ``cal["transients"]``, cut from the blocks every annular run recorded
    (:func:`ngf.measure.blocks.window_of`): the runs are deterministic, so such a window is
    what a run with that transient would have averaged.  With loose starts the window at
    T = 100 of length 200 is the paper's protocol.  A window the records of all runs do not
    cover is left out.  Each window is fitted with its own blocks (``batches`` is not applied:
    a short window has few).  Returns one dict per window: ``T`` (its start), ``A``,
    ``interval``, ``rms_log_I``, ``steady`` (each run's stationarity test of that window)."""
    out = []
    starts_of = [block_start_travel(all_blocks(ds)) for ds in runs] if cal.get("transients") else []
    for T in cal.get("transients", []):
        wins = []
        for ds, starts in zip(runs, starts_of):
            length = float(ds.attrs["cell_travel_average"]) / int(ds.attrs["cell_n_blocks"])
            k = int(np.argmin(np.abs(starts - T)))
            n = max(1, int(round(cal["transient_window"] / length)))
            if abs(starts[k] - T) > 0.5 * length or k + n > starts.size:
                wins = None
                break
            wins.append(window_of(ds, k, n))
        if not wins:
            continue
        seeds = np.random.SeedSequence(seed).spawn(len(wins))
        profs = [annular_profile(w, cal["stress"], AVERAGES[cal["average"]][1], n_boot=boot_replicates(cal), seed=sd)[0]
                 for w, sd in zip(wins, seeds)]
        try:
            res = fit_A(loc, profs, I_range=tuple(cal["I_range"]), bc=cal["bc"], A_bounds=tuple(cal["A_bounds"]),
                        n_boot=cal["n_boot"], seed=seed, interval_method=interval_method(cal))
        except ParameterError as exc:
            out.append({"T": float(T), "A": None, "message": str(exc)})
            continue
        out.append({"T": float(block_start_travel(wins[0])[0]), "window": float(cal["transient_window"]),
                    "A": res.A, "interval": list(res.interval), "rms_log_I": res.rms_log_I,
                    "steady": [bool(run_stationarity(w)["steady"]) for w in wins]})
    return out


def _paper(mu_surf):
    """The paper's Table 2 row for this μ_surf (None for frictions outside Table 2)."""
    try:
        return record(mu_surf)
    except ParameterError:
        return None


def analyse(campaign, folder):
    """Analyse every material of a campaign from its cached runs.

    Returns (results, extras): ``results`` is JSON-ready (one dict per
    material); ``extras`` holds arrays and objects for the figures.
    """
    specs = campaign.runs()
    results, extras = [], []
    for mat in campaign.materials:
        res, extra = _analyse_material(campaign, folder, mat, specs)
        results.append(res)
        extras.append(extra)
    return results, extras


def _analyse_material(campaign, folder, mat, specs):
    """One material of :func:`analyse`: its runs measured, the local law, A and the checks of
    both.  Returns (the JSON-ready result, the extras for the figures)."""
    cal, seed = campaign.calibration, campaign.campaign["seed"]
    planar, annular, profiles, radial = _measure_runs(campaign, folder, mat, specs)
    loc, local = fit_local([p for p, _ in planar])
    res = {"material": dict(mat), "mu_surf": mat["mu_surf"], "planar": [p for p, _ in planar],
           "local": local, "annular": [a for a, _ in annular]}
    batches = [(annulus_name(s["R"]), batch_travel(ds, cal["batches"])) for s, ds in annular]
    A = _calibrate_A(res, loc, _usable(profiles), cal, seed, batches=batches)
    if loc is not None and profiles:
        res["spread"] = spread_about_local(loc, profiles, tuple(cal["I_range"]))
        res["A_vs_transient"] = A_against_transient(loc, [ds for _, ds in annular], cal, seed)
    res["planar_steady"] = all(p["steady"] for p in res["planar"])
    res["paper"] = _paper(mat["mu_surf"])
    return jsonable(res), {"local": loc, "A": A, "planar": planar, "annular": annular, "profiles": profiles,
                           "radial": radial}


def _measure_runs(campaign, folder, mat, specs):
    """The calibration runs of material ``mat`` measured from their cached files: the planar
    points (by V) and the annular summaries, each as (measure, run file), and the annuli's
    profiles for A and radial profiles.  ParameterError if a run file is missing or corrupted."""
    cal = campaign.calibration
    avg_planar, avg_annular = AVERAGES[cal["average"]]
    mine = [s for s in specs if s["material"] == mat and is_calibration(s)]
    planar, annular, profiles, radial = [], [], [], []
    # each annulus its own bootstrap stream (the same indices for all would correlate them)
    seeds = iter(np.random.SeedSequence(campaign.campaign["seed"]).spawn(len(mine)))
    for s in mine:
        ds = load_verified(run_path(folder, s), s)
        if ds is None:
            raise ParameterError(f"run {run_path(folder, s).name} is missing or corrupted in "
                                 f"{folder}: run `ngf reproduce` to (re)compute it")
        if s["kind"] == "planar":
            planar.append((planar_point(ds, cal["stress"], avg_planar), ds))
        else:
            prof, summ, pr = annular_profile(ds, cal["stress"], avg_annular, n_boot=boot_replicates(cal),
                                             seed=next(seeds), batches=cal["batches"])
            annular.append((summ, ds))
            profiles.append(prof)
            radial.append(pr)
    planar.sort(key=lambda t: t[0]["V"])
    return planar, annular, profiles, radial


def _usable(profiles):
    """The annular profiles A is fitted to: S_w > 0, a finite outer radius, and at least 3
    points with finite I and μ."""
    return [p for p in profiles if np.isfinite(p["mu_wall"]) and p["mu_wall"] > 0
            and np.isfinite(p["Ro"]) and np.sum(np.isfinite(p["I"]) & np.isfinite(p["mu"])) >= 3]


def _calibrate_A(res, loc, usable, cal, seed, *, batches=None):
    """A of a material (:func:`ngf.calibrate.fit_A` on its usable profiles), into ``res``:
    ``res["A"]`` (the fit and its verdict, or why there is none) and, for a friction of
    Table 2, ``res["A_paper_law"]`` (:func:`A_with_law`).  ``res`` has the material's planar
    points and annular summaries, whose stationarity the verdict weighs, as it weighs the
    length of the annuli's ``batches`` ((name, wall travel) pairs).  Returns the fit, or
    None where there is none or its A is not finite."""
    if loc is None:
        res["A"] = {"status": int(FitStatus.SKIPPED), "message": "no local fit"}
        return None
    if not usable:
        res["A"] = {"status": int(FitStatus.SKIPPED),
                    "message": "no usable annular profile (S_w > 0 and 3 finite points)"}
        return None
    try:
        A = fit_A(loc, usable, I_range=tuple(cal["I_range"]), bc=cal["bc"], A_bounds=tuple(cal["A_bounds"]),
                  n_boot=cal["n_boot"], seed=seed, interval_method=interval_method(cal))
    except ParameterError as exc:
        res["A"] = {"status": int(FitStatus.FAILED), "message": str(exc)}
        return None
    paper = _paper(res["mu_surf"])
    res["A"] = _A_entry(A, A.assess(steady=_steadiness(res), A_ref=paper["A"] if paper else None,
                                    batch_travel=batches))
    if paper:
        res["A_paper_law"] = A_with_law(local_rheology_of(res["mu_surf"]), usable, cal, seed)
    return A if np.isfinite(A.A) else None


def _steadiness(res):
    """(which run, whether it passed its stationarity test) for every calibration run of a
    material's result, the annuli first: what :meth:`~ngf.calibrate.CalibrationResult.assess`
    weighs."""
    steady = [(annulus_name(a["R"]), a["steady"]) for a in res["annular"]]
    return steady + [(f"the planar run V = {p['V']:g}", p["steady"]) for p in res["planar"]]


def _A_entry(A, verdict):
    """The result's ``A`` of a fit of A (a :class:`~ngf.calibrate.CalibrationResult`) and its
    assessment ``verdict``: the value, interval and quality of the fit, per geometry, and the
    verdict in words."""
    return {**A.to_dict(), "verdict": verdict["verdict"], "reasons": verdict["reasons"],
            "summary": verdict["summary"]}
