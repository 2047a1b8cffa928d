"""The figures of a campaign report (matplotlib, Agg): paper Figs. 3–6, profiles, snapshots.

Every figure is written as PNG (embedded in report.html) and in each further format of
:data:`FORMATS` (``pdf``, ``svg``) beside it, at :data:`DPI` (``ngf reproduce|report
--fig-format png,pdf --dpi 300``: :func:`configure`).  Axes carry the paper's notation in
math text and their units (d = m = P_w = 1: lengths in d, speeds in d sqrt(P_w/m)).
"""
from __future__ import annotations

import numpy as np

from ngf.campaign.analysis import local_law
from ngf.continuum import solve_annular
from ngf.errors import ParameterError, check_number
from ngf.io import atomic_path
from ngf.published import I_WINDOW, local_rheology, table2

#: formats every figure is written in (png always: the HTML report embeds it)
FORMATS = ("png",)
#: resolution of the raster formats
DPI = 150
ALLOWED_FORMATS = ("png", "pdf", "svg")
SPEED = r"[$d\sqrt{P_w/m}$]"


def configure(formats=None, dpi=None):
    """Set the figure formats (a comma-separated string or a sequence of png, pdf, svg) and
    the dpi; ParameterError naming the value otherwise."""
    global FORMATS, DPI
    if formats is not None:
        fs = [f.strip().lower() for f in (formats.split(",") if isinstance(formats, str) else formats) if f.strip()]
        bad = [f for f in fs if f not in ALLOWED_FORMATS]
        if bad or not fs:
            raise ParameterError(f"fig_format = {formats!r}: allowed formats are {', '.join(ALLOWED_FORMATS)} "
                                 "(comma-separated)")
        FORMATS = tuple(["png"] + [f for f in fs if f != "png"])
    if dpi is not None:
        DPI = int(check_number("dpi", dpi, 30, 2400, integer=True))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path, dpi=None):
    """``path`` (.png) and the same figure in every other format of FORMATS beside it (at ``dpi``,
    default DPI)."""
    from pathlib import Path

    path = Path(path)
    for fmt in FORMATS:
        target = path.with_suffix("." + fmt)
        with atomic_path(target, suffix="." + fmt) as tmp:
            fig.savefig(tmp, dpi=DPI if dpi is None else dpi, format=fmt)
    _plt().close(fig)


def _ngf(prof, loc, A):
    """The NGF solution of one annulus with the calibrated A, or None if it cannot be drawn."""
    if loc is None or not A or not (prof["mu_wall"] > 0) or not np.isfinite(prof["Ro"]):
        return None
    try:
        sol = solve_annular(R=prof["R"], Ro=prof["Ro"], mu_wall=prof["mu_wall"], rheology=loc, A=A)
    except ParameterError:
        return None
    return sol if sol.success else None


def planar_mu_I(results, path):
    """Figs. 3/4: planar μ–I points with the Eq. 5 fit, linear and semilog axes."""
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for k, res in enumerate(results):
        loc = local_law(res.get("local"))
        c = f"C{k % 10}"
        pts = res["planar"]
        I = np.array([p["I"] for p in pts], float)
        mu = np.array([p["mu"] for p in pts], float)
        Ie = np.array([p["I_err"] or 0 for p in pts], float)
        me = np.array([p["mu_err"] or 0 for p in pts], float)
        Ig = np.logspace(-4, 0, 300)
        for ax in axs:
            ax.errorbar(I, mu, xerr=Ie, yerr=me, fmt="o", ms=4, color=c, label=f"$\\mu_{{surf}}$ = {res['mu_surf']:g}")
            if loc is not None:
                ax.plot(Ig, loc.mu(Ig), "-", color=c, lw=1)
            if res.get("paper"):
                ax.plot(Ig, local_rheology(res["mu_surf"]).mu(Ig), ":", color=c, lw=1)
    top = max([0.6] + [p["mu"] + 0.05 for r in results for p in r["planar"] if p["mu"] is not None])
    axs[0].set_xlim(0, 0.25)
    axs[1].set_xscale("log")
    axs[1].set_xlim(1e-4, 1)
    for ax in axs:
        ax.set_ylim(0.0, top)
    for ax in axs:
        ax.set_xlabel("inertial number $I$")
        ax.set_ylabel(r"stress ratio $\mu = \tau / P$")
    axs[0].set_title(r"planar shear: DEM, fit of $\mu_{loc}(I)$ (—), paper (···)", fontsize=10)
    axs[1].set_title("semilog", fontsize=10)
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def ngf_vs_dem(res, data, path, I_range=I_WINDOW):
    """Fig. 5: NGF μ–I curves of the annuli with the calibrated A against the DEM points,
    and below it the residuals ln I_DEM − ln I_NGF of the fitted points against μ.

    DEM points the fit used are filled; points below their noise floor (not fitted: the
    creep there is not resolved) are open; the calibration window of I is shaded.  ``data``:
    :func:`ngf.report.results.as_arrays` of the material's figure data.
    """
    plt = _plt()
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(6.4, 7.0), gridspec_kw={"height_ratios": [3, 1.4]})
    Ig = np.logspace(-6, 0, 300)
    loc = local_law(res.get("local"))
    pts = res["planar"]
    ax.plot([p["I"] for p in pts], [p["mu"] for p in pts], "ks", ms=5, label="planar DEM")
    if loc is not None:
        ax.plot(Ig, loc.mu(Ig), "k-", lw=1, label="local fit (Eq. 5)")
    A = res["A"].get("A")
    per = {p["R"]: p for p in data["residuals"]}
    for k, (prof, summ) in enumerate(zip(data["profiles"], res["annular"])):
        c = f"C{k + 1}"
        ok = ~(prof["I"] <= prof["I_floor"])
        ax.plot(prof["I"][ok], prof["mu"][ok], ".", ms=3, color=c, label=f"annulus $R$ = {summ['R']:g}")
        ax.plot(prof["I"][~ok], prof["mu"][~ok], "o", ms=2.5, mfc="none", mew=0.5, color=c)
        sol = _ngf(prof, loc, A)
        if sol is not None:
            good = sol.I > 1e-7
            ax.plot(sol.I[good], sol.mu[good], "-", color=c, lw=1.2)
        pp = per.get(summ["R"])
        if pp is not None and len(pp["residual"]):
            axr.plot(pp["mu"], pp["residual"], ".", ms=3, color=c,
                     label=f"R = {summ['R']:g}: rms {pp['rms']:.2f}, mean {pp['bias']:+.2f}")
    lo, hi = I_range
    ax.axvspan(lo, hi, color="0.93", zorder=-5)
    ax.plot([], [], "o", ms=2.5, mfc="none", mew=0.5, color="0.4", label="below the noise floor (not fitted)")
    ax.set_xscale("log")
    ax.set_xlim(1e-5, 1)
    ax.set_ylim(0.0, 0.7)
    ax.set_xlabel("inertial number $I$")
    ax.set_ylabel(r"stress ratio $\mu$")
    title = f"$\\mu_{{surf}}$ = {res['mu_surf']:g}"
    if A:
        lo_, hi_ = res["A"]["interval"]
        title += f": A = {A:.2f}" + (f" [{lo_:.2f}, {hi_:.2f}]" if lo_ is not None else "")
        if res["A"].get("verdict"):
            title += f", {res['A']['verdict']}"
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left")
    axr.axhline(0.0, color="k", lw=0.8)
    for y in (np.log(2), -np.log(2)):
        axr.axhline(y, color="0.6", lw=0.6, ls=":")
    axr.set_xlabel(r"$\mu$ (fitted points, $I$ in the calibration window)")
    axr.set_ylabel(r"$\ln I_{DEM} - \ln I_{NGF}$")
    if per:
        axr.legend(fontsize=7, loc="best")
    fig.tight_layout()
    _save(fig, path)


def summary_vs_mu_surf(results, path):
    """Fig. 6: A and μ_s against μ_surf with error bars, beside the paper's."""
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    paper = table2()
    ms = [r["mu_surf"] for r in paper]
    axs[0].plot(ms, [r["A"] for r in paper], "k^--", mfc="none", label="paper")
    axs[1].plot(ms, [r["mu_s"] for r in paper], "k^--", mfc="none", label="paper")
    for res in results:
        A = res["A"].get("A")
        if A:
            lo, hi = res["A"]["interval"]
            yerr = None if lo is None else [[A - lo], [hi - A]]
            axs[0].errorbar([res["mu_surf"]], [A], yerr=yerr, fmt="o", color="C3", capsize=3)
        loc = res["local"]
        if loc.get("mu_s") is not None:
            axs[1].errorbar([res["mu_surf"]], [loc["mu_s"]], yerr=[(loc.get("stderr") or {}).get("mu_s") or 0],
                            fmt="o", color="C3", capsize=3)
    axs[0].plot([], [], "o", color="C3", label="ngf")
    axs[1].plot([], [], "o", color="C3", label="ngf")
    axs[0].set_ylabel("nonlocal amplitude $A$")
    axs[1].set_ylabel(r"yield stress ratio $\mu_s$")
    for ax in axs:
        ax.set_xlabel(r"surface friction $\mu_{surf}$")
        ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def velocity_profiles(res, data, path):
    """Velocity profiles: planar v_x(y)/V and annular v_θ(r) (DEM and NGF); ``data`` as
    for :func:`ngf_vs_dem`."""
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for k, pt in enumerate(data["planar"]):
        y, v = pt["y"], pt["v_x"]
        ok = np.isfinite(v)
        axs[0].plot(y[ok], v[ok] / pt["V"], "-", lw=1, color=f"C{k % 10}", label=f"$V$ = {pt['V']:g}")
    axs[0].set_xlabel("height $y$ [$d$]")
    axs[0].set_ylabel("$v_x / V$")
    axs[0].set_title("planar")
    axs[0].legend(fontsize=7)
    loc, A = local_law(res.get("local")), res["A"].get("A")
    for k, (prof, pr) in enumerate(zip(data["profiles"], data["radial"])):
        c = f"C{k + 1}"
        axs[1].plot(pr["r"] - prof["R"], pr["v_theta"], "-", color=c, lw=1, label=f"DEM $R$ = {prof['R']:g}")
        sol = _ngf(prof, loc, A)
        if sol is not None:
            axs[1].plot(sol.r - prof["R"], sol.v, "--", color=c, lw=1)
    axs[1].set_yscale("log")
    axs[1].set_ylim(1e-5, 10)
    axs[1].set_xlabel("distance from the inner wall $r - R$ [$d$]")
    axs[1].set_ylabel(r"$v_\theta$ " + SPEED)
    axs[1].set_title("annular: DEM (—), NGF with the calibrated A (- -)")
    axs[1].legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)


def snapshot(ds, path, title=""):
    """The final configuration, grains coloured by speed (as the paper's Fig. 1)."""
    from matplotlib.collections import EllipseCollection

    plt = _plt()
    x, y = ds["final_x"].values, ds["final_y"].values
    d = 2 * ds["final_radius"].values
    body = ds["final_body"].values
    speed = np.hypot(ds["final_vx"].values, ds["final_vy"].values)
    flow = body == 0
    span = max(np.ptp(x), np.ptp(y))
    fig, ax = plt.subplots(figsize=(6, 6 * max(0.3, min(1.5, np.ptp(y) / max(np.ptp(x), 1e-9)))))
    vmax = np.percentile(speed[flow], 99) if flow.any() else 1
    col = EllipseCollection(d[flow], d[flow], 0, units="xy", offsets=np.c_[x[flow], y[flow]],
                            offset_transform=ax.transData, cmap="viridis", linewidths=0)
    col.set_array(speed[flow])
    col.set_clim(0, vmax)
    ax.add_collection(col)
    walls = EllipseCollection(d[~flow], d[~flow], 0, units="xy", offsets=np.c_[x[~flow], y[~flow]],
                              offset_transform=ax.transData, facecolors="0.4", linewidths=0)
    ax.add_collection(walls)
    ax.set_xlim(x.min() - 1, x.max() + 1)
    ax.set_ylim(y.min() - 1, y.max() + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("$x$ [$d$]")
    ax.set_ylabel("$y$ [$d$]")
    ax.set_title(title, fontsize=9)
    fig.colorbar(col, ax=ax, label="grain speed $|v|$ " + SPEED, shrink=0.7)
    del span
    fig.tight_layout()
    _save(fig, path)


def spread_vs_mu_surf(results, path):
    """The paper's third finding: the spread of the annuli's μ–I points about the local law
    (rms of μ_DEM − μ_loc(I_DEM) over the calibration points), absolute and over μ_s."""
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    rows = [(r["mu_surf"], r["spread"]) for r in results if r.get("spread") and r["spread"].get("rms") is not None]
    ms = np.array([m for m, _ in rows])
    for ax, key, label in ((axs[0], "rms", r"rms $\Delta\mu$"), (axs[1], "rms_over_mu_s", r"rms $\Delta\mu / \mu_s$")):
        ax.plot(ms, [sp[key] if sp[key] is not None else np.nan for _, sp in rows], "o-", color="C3", label="all annuli")
        for k, R in enumerate(sorted({g["R"] for _, sp in rows for g in sp["per_geometry"]})):
            y = []
            for _, sp in rows:
                g = next((g for g in sp["per_geometry"] if g["R"] == R), None)
                v = None if g is None or g["rms"] is None else g["rms"] / (1.0 if key == "rms" else sp["mu_s"])
                y.append(np.nan if v is None else v)
            ax.plot(ms, y, ".:", color=f"C{k}", label=f"$R$ = {R:g}")
        ax.set_xlabel(r"surface friction $\mu_{surf}$")
        ax.set_ylabel(label)
        ax.set_ylim(bottom=0)
    axs[0].legend(fontsize=8)
    axs[0].set_title("spread of the annuli about the local law", fontsize=9)
    fig.tight_layout()
    _save(fig, path)


def A_vs_transient(results, path):
    """A from windows cut from the annuli's records against the travel at which the window
    starts, one line per μ_surf, with the window of the run itself (the calibrated A)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for k, res in enumerate(results):
        rows = [w for w in res.get("A_vs_transient") or [] if w.get("A") is not None]
        if not rows:
            continue
        c = f"C{k % 10}"
        T = np.array([w["T"] for w in rows])
        A = np.array([w["A"] for w in rows])
        lo = np.array([np.nan if w["interval"][0] is None else w["interval"][0] for w in rows])
        hi = np.array([np.nan if w["interval"][1] is None else w["interval"][1] for w in rows])
        ax.errorbar(T, A, yerr=[np.clip(A - lo, 0, None), np.clip(hi - A, 0, None)], fmt="o-", ms=4, capsize=2,
                    color=c, lw=0.8, label=f"$\\mu_{{surf}}$ = {res['mu_surf']:g}")
        a = res.get("A") or {}
        if a.get("A"):
            start = max((r.get("window_start_travel") or 0.0) for r in res.get("annular", []))
            ax.plot([start], [a["A"]], "s", color=c, ms=7, mfc="none")
    ax.plot([], [], "s", color="0.4", mfc="none", label="the run's window (calibrated A)")
    ax.axvline(100, color="0.6", ls=":", lw=1)
    ax.set_xlabel("wall travel at the start of the window [$d$]")
    ax.set_ylabel("nonlocal amplitude $A$")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path)
