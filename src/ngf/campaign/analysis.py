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

import math
import warnings

import numpy as np

from ngf.campaign.cache import load_verified, run_path


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


#: calibration.average -> (planar, annular) stress averages (see ngf.measure.bulk)
AVERAGES = {"area": ("area", "area"), "grains": ("grains", "grains"), "paper": ("grains", "area")}


def run_stationarity(ds):
    """The stationarity test of a run file's window, computed from its blocks (so every run
    is judged by the same, current test; the copy in the file's attributes is the one its
    run made)."""
    from ngf.measure.stationarity import stationarity

    return stationarity(ds)


def _steady_summary(ds):
    from ngf.measure.stationarity import wall_pressure

    t = run_stationarity(ds)
    w = wall_pressure(ds)
    return {"steady": bool(t["steady"]), "drifting": list(t["failed"]), "method": t["method"],
            "P_wall": w["P_wall"], "P_wall_err": w["P_wall_err"], "walls_settled": w["settled"],
            "window_start_travel": float(ds.attrs.get("window_start_travel", float("nan"))),
            "transient_extensions": int(ds.attrs.get("transient_extensions", 0))}


def planar_point(ds, stress="contact", average="area"):
    from ngf.measure import planar_bulk

    b = planar_bulk(ds, stress=stress, average=average)
    keys = ("I", "I_err", "mu", "mu_err", "P", "phi", "gamma_dot", "I_floor")
    return {"V": float(ds.attrs["cell_V"]), **{k: float(b[k]) for k in keys}, "n_grains": int(ds.attrs["n_grains"]),
            **_steady_summary(ds)}


def fit_local(points):
    """Eq. 5 (and the linear law) on planar points; never raises on a bad fit."""
    from ngf.rheology import LinearRheology, LocalRheology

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
    from ngf.errors import ParameterError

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


def annular_profile(ds, stress="contact", average="area", n_boot=0, seed=0, batches=0):
    """The calibration input of one annular run (a profile for :func:`ngf.calibrate.fit_A`),
    its summary numbers, and the full radial profiles.

    The profile holds the points 2 d or more from either wall: ``r, mu, I, I_err,
    I_floor`` (the noise floor: points at or below it are not fitted), the run's ``R``,
    mean ``Ro`` and ``mu_wall = S_w/P_w``, its ``n_blocks``, and with ``n_boot > 0`` the
    bootstrap replicates ``mu_boot, I_boot`` (blocks resampled with replacement, seeded).
    ``batches > 0``: the window's blocks are merged into that many batches of consecutive
    blocks first (:func:`ngf.measure.blocks.rebin`), so that the jackknife errors and the
    bootstrap resample stretches longer than the creep's correlation time; the stationarity
    test still sees every block.
    """
    from ngf.measure import radial_profiles
    from ngf.measure.blocks import rebin
    from ngf.measure.radial import shear_rate_signed

    nb = int(ds.sizes["block"])
    prof_ds = rebin(ds, batches) if 0 < batches < nb else ds
    pr = radial_profiles(prof_ds, stress=stress, average=average, n_boot=n_boot, seed=seed)
    R = float(ds.attrs["cell_R"])
    r = pr["r"]
    inner = (r > r[0] + 2.0) & (r < r[-1] - 2.0) & np.isfinite(pr["mu"])
    # Eq. 6 fit: μ(r) = K / r² by least squares over the gap (2 d from the walls)
    x = 1.0 / r[inner] ** 2
    K = float(np.sum(x * pr["mu"][inner]) / np.sum(x * x)) if inner.any() else float("nan")
    prof = {"R": R, "Ro": pr["Ro_mean"], "mu_wall": pr["mu_wall"], "r": r[inner], "mu": pr["mu"][inner],
            "I": pr["I"][inner], "I_err": pr["I_err"][inner], "I_floor": pr["I_floor"][inner],
            "n_blocks": pr["n_blocks"]}
    if n_boot > 0:
        prof.update(mu_boot=pr["mu_boot"][:, inner], I_boot=pr["I_boot"][:, inner])
    theta = float(ds.attrs["cell_theta"])
    prof["batches"] = {"s": shear_rate_signed(r, pr["v_theta_blocks"])[:, inner],
                       "sigma_rt": pr["sigma_rt_blocks"][:, inner], "P": pr["P_blocks"][:, inner],
                       "S_w": np.abs(prof_ds["block_torque"].values) / (R * R * theta),
                       "Ro": np.asarray(prof_ds["block_Ro"].values, float),
                       "P_w": float(ds.attrs.get("cell_P_w", 1.0))}
    summary = {"R": R, "sector": float(ds.attrs["cell_sector"]), "V": float(ds.attrs["cell_V"]),
               "Ro": pr["Ro_mean"], "S_w": pr["S_w"], "S_w_err": pr["S_w_err"], "mu_wall": pr["mu_wall"],
               "mu_wall_eq6_fit": K / R ** 2, "P_outer": pr["P_outer"], "P_outer_err": pr["P_outer_err"],
               "n_grains": int(ds.attrs["n_grains"]), **_steady_summary(ds)}
    return prof, summary, pr


def local_law(local):
    """The :class:`~ngf.rheology.LocalRheology` of a result's ``local`` dict (None if the
    fit failed): what the figures and a merged report use instead of the fitted object."""
    from ngf.rheology import LocalRheology

    if not local or local.get("mu_s") is None:
        return None
    return LocalRheology(local["mu_s"], local["mu0"], local["b"], local["C"], I_max=local.get("I_max"))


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
    from ngf.campaign.spec import INTERVALS

    return INTERVALS[cal.get("interval", "bootstrap")]


def local_rheology_of(mu_surf):
    """The paper's Table 2 fit of μ_loc for this μ_surf."""
    from ngf.published import local_rheology

    return local_rheology(mu_surf)


def A_with_law(loc, profiles, cal, seed):
    """A from the same annular profiles with another local law (the paper's Table 2 fit, to
    tell the planar side of a difference in A from the annular side): ``A``, ``interval``,
    ``rms_log_I``, or ``message`` if the fit fails."""
    from ngf.calibrate import fit_A
    from ngf.errors import ParameterError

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
    from ngf.calibrate import fit_A
    from ngf.errors import ParameterError
    from ngf.measure.blocks import all_blocks, block_start_travel, window_of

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
        profs = [annular_profile(w, cal["stress"], AVERAGES[cal["average"]][1], n_boot=cal["n_boot"], seed=sd)[0]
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
    from ngf.errors import ParameterError
    from ngf.published import record

    try:
        return record(mu_surf)
    except ParameterError:
        return None


def analyse(campaign, folder):
    """Analyse every material of a campaign from its cached runs.

    Returns (results, extras): ``results`` is JSON-ready (one dict per
    material); ``extras`` holds arrays and objects for the figures.
    """
    from ngf.calibrate import fit_A
    from ngf.errors import ParameterError
    from ngf.published import record

    specs = campaign.runs()
    results, extras = [], []
    cal = campaign.calibration
    avg_planar, avg_annular = AVERAGES[cal["average"]]
    from ngf.campaign.spec import is_calibration

    for mat in campaign.materials:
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
                prof, summ, pr = annular_profile(ds, cal["stress"], avg_annular, n_boot=cal["n_boot"],
                                                 seed=next(seeds), batches=cal["batches"])
                annular.append((summ, ds))
                profiles.append(prof)
                radial.append(pr)
        planar.sort(key=lambda t: t[0]["V"])
        loc, local = fit_local([p for p, _ in planar])
        res = {"material": dict(mat), "mu_surf": mat["mu_surf"], "planar": [p for p, _ in planar],
               "local": local, "annular": [a for a, _ in annular]}
        A = None
        usable = [p for p in profiles if np.isfinite(p["mu_wall"]) and p["mu_wall"] > 0
                  and np.isfinite(p["Ro"]) and np.sum(np.isfinite(p["I"]) & np.isfinite(p["mu"])) >= 3]
        if loc is None:
            res["A"] = {"status": "skipped", "message": "no local fit"}
        elif not usable:
            res["A"] = {"status": "skipped", "message": "no usable annular profile (S_w > 0 and 3 finite points)"}
        else:
            try:
                A = fit_A(loc, usable, I_range=tuple(cal["I_range"]), bc=cal["bc"],
                          A_bounds=tuple(cal["A_bounds"]), n_boot=cal["n_boot"], seed=campaign.campaign["seed"],
                          interval_method=interval_method(cal))
            except ParameterError as exc:
                res["A"] = {"status": "failed", "message": str(exc)}
            else:
                steady = [(f"the annulus R = {a['R']:g}", a["steady"]) for a in res["annular"]]
                steady += [(f"the planar run V = {p['V']:g}", p["steady"]) for p in res["planar"]]
                paper = _paper(mat["mu_surf"])
                verdict = A.assess(steady=steady, A_ref=paper["A"] if paper else None)
                res["A"] = {"A": A.A, "interval": list(A.interval), "objective": A.objective,
                            "rms_log_I": A.rms_log_I, "status": int(A.status), "message": A.message,
                            "n_points": int(A.n_points), "n_below_floor": list(A.n_below_floor),
                            "n_boot": int(A.n_boot), "n_boot_failed": int(A.n_boot_failed),
                            "per_geometry": [{k: p[k] for k in ("R", "n_points", "rms", "bias", "resolved")}
                                             for p in A.per_profile],
                            "verdict": verdict["verdict"], "reasons": verdict["reasons"],
                            "summary": verdict["summary"]}
                if not np.isfinite(A.A):
                    A = None
                if paper:
                    res["A_paper_law"] = A_with_law(local_rheology_of(mat["mu_surf"]), usable, cal,
                                                    campaign.campaign["seed"])
        if loc is not None and profiles:
            res["spread"] = spread_about_local(loc, profiles, tuple(cal["I_range"]))
            res["A_vs_transient"] = A_against_transient(loc, [ds for _, ds in annular], cal,
                                                        campaign.campaign["seed"])
        res["planar_steady"] = all(p["steady"] for p in res["planar"])
        res["paper"] = _paper(mat["mu_surf"])
        results.append(_clean(res))
        extras.append({"local": loc, "A": A, "planar": planar, "annular": annular, "profiles": profiles,
                       "radial": radial})
    return results, extras
