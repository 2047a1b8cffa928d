"""Prediction: a calibrated NGF model against flows it was not fitted on (SPEC §11).

A calibration gives the local law μ_loc(I) and the nonlocal amplitude A.  Their worth is in
what they predict elsewhere, with nothing refitted.  This module has three parts.

**Constants** (:class:`Constants`, :func:`load_constants`, :func:`paper_constants`): a
calibration read from a committed result folder (``validation/table2/musurf0p4``), a
campaign's ``results.json``, the JSON of ``ngf fit A``, or the paper's Table 2.

**Flows** (:class:`Flow`): the stress field a steady flow's statics fixes, as NGF needs it, for
the three geometries: the annulus (μ = μ_wall (R/r)², P uniform: paper Eq. 6), planar shear
under gravity (τ uniform, P growing with depth) and the vertical chute (P uniform, τ linear and
zero at the centre, the walls' load at their surfaces).  Made from a cell's parameters, or from
a DEM run's *measured* wall loads and packing fraction (:func:`flow_of_run`) — never from a
fitted parameter.  The solver's domain runs from wall centre line to wall centre line, as the
calibration's annuli do (R to R_o), with the same wall condition on g.

**Comparison** (:func:`compare`): the DEM run's profile beside the predictions of several
calibrations and of the local law alone, scored on the creeping points: the points 2 d or more
from the walls' surfaces whose measured I is above its noise floor and at most ``I_max``
(default the top of the calibration window, 5·10⁻²; below the window's bottom too — the creep
the local law does not predict is where the prediction is tested).  For each prediction: the
rms and the mean of ln I_DEM − ln I_NGF at equal position, the same of ln v where both
velocities are positive and the DEM's is above twice its error, and the fraction of points
within a factor 2 in I; a predicted I below a point's noise floor counts as the floor (the DEM
cannot tell them apart).  The local law gives I = 0 where μ ≤ μ_s: those points are counted,
with the share of the DEM's shear (∫ γ̇ dy over the gap) they carry, and the rest are scored;
so that the models compare on the same points, every prediction's rms is also given over the
local law's dead zone and over the rest.
Beside them, the run's own best-fit A with the same μ_loc (a scalar minimisation of the rms of
ln I over the same points): the loss from predicting instead of fitting.

The chute's flow threshold comes from the dynamic form of NGF (the steady equation the
calibration uses always has a flowing solution where μ > μ_s somewhere): see
:func:`ngf.continuum.chute_threshold` and :func:`chute_verdict`.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ngf import published
from ngf.errors import ParameterError, check_choice, check_number
from ngf.io import jsonable  # noqa: F401  (public here too: ngf.prediction.jsonable)
from ngf.measure import radial_profiles
from ngf.measure.gap import gap_profiles
from ngf.rheology import LocalRheology

# ngf.continuum is imported inside the functions that solve: it loads scipy.linalg, and
# `ngf predict`'s parser imports this module for GEOMETRIES and I_MAX (docs/architecture.md)

#: the geometries NGF predicts here
GEOMETRIES = ("annular", "gravity-shear", "chute")
#: the default top of the scored I (the top of the calibration window, SPEC §8)
I_MAX = published.I_WINDOW[1]
#: the points scored lie at least this far [d] from the walls' surfaces (as the calibration's)
WALL_MARGIN = 2.0
#: a chute flows when its largest resolved I is at least this (the calibration window's bottom)
FLOW_I = published.I_WINDOW[0]


# -- constants ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Constants:
    """A calibration: the local law, A with its interval, and where they come from."""

    rheology: object
    A: float
    interval: tuple = (math.nan, math.nan)
    label: str = ""
    source: str = ""
    mu_surf: float = math.nan
    verdict: str = ""

    def describe(self):
        r = self.rheology
        iv = "" if not all(map(math.isfinite, self.interval)) else f" [{self.interval[0]:.2f}, {self.interval[1]:.2f}]"
        return (f"{self.label}: A = {self.A:.3g}{iv}, mu_s = {r.mu_s:.4g}, mu0 = {r.mu0:.4g}, b = {r.b:.3g}, "
                f"C = {r.C:.3g}")

    def with_A(self, A, label):
        return Constants(self.rheology, float(A), (math.nan, math.nan), label, self.source, self.mu_surf, "")

    def as_dict(self):
        r = self.rheology
        return {"label": self.label, "source": self.source, "mu_surf": self.mu_surf, "A": self.A,
                "A_interval": list(self.interval), "verdict": self.verdict,
                "mu_s": r.mu_s, "mu0": r.mu0, "b": r.b, "C": r.C}


def paper_constants(mu_surf):
    """The paper's Table 2 row of ``mu_surf`` (ParameterError if it has none)."""
    rec = published.record(mu_surf)
    return Constants(published.local_rheology(mu_surf), float(rec["A"]), label="paper Table 2",
                     source="paper", mu_surf=float(rec["mu_surf"]))


def constants_of_result(res, source, label):
    """Constants of one material's result dict (``local`` and ``A`` as the campaign writes)."""
    loc, A = res.get("local") or {}, res.get("A") or {}
    if loc.get("mu_s") is None or not isinstance(A, dict) or A.get("A") is None:
        raise ParameterError(f"constants = {source!r}: holds no calibrated local law and A "
                             f"(mu_surf = {res.get('mu_surf')!r})")
    iv = tuple(float(x) if x is not None else math.nan for x in (A.get("interval") or [None, None]))
    mu_surf = res.get("mu_surf", (res.get("material") or {}).get("mu_surf", math.nan))
    return Constants(LocalRheology.from_dict(loc), float(A["A"]), iv,
                     label, source, float(mu_surf) if mu_surf is not None else math.nan, str(A.get("verdict", "")))


def load_constants(path, mu_surf=None, label=None):
    """A calibration from a file or folder.

    ``path``: a result folder of ``ngf reproduce --results`` (its ``result.json``), a campaign
    folder or its ``results.json`` (several materials: ``mu_surf`` picks one), or the JSON of
    ``ngf fit A``.  ``label`` (default: "ours (PATH)") names it in tables and figures.
    Raises ParameterError naming ``constants`` when the file holds no calibration, or
    ``mu_surf`` when it does not pick exactly one.
    """
    p = Path(path)
    if p.is_dir():
        for name in ("result.json", "results.json"):
            if (p / name).is_file():
                p = p / name
                break
        else:
            raise ParameterError(f"constants = {str(path)!r}: a folder without result.json or results.json")
    if not p.is_file():
        raise ParameterError(f"constants = {str(path)!r}: no such file or folder (expected a result folder, "
                             "a campaign's results.json or the JSON of `ngf fit A`)")
    try:
        d = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ParameterError(f"constants = {str(path)!r}: not JSON ({type(exc).__name__})") from None
    label = label or f"ours ({path})"
    if not isinstance(d, dict):
        raise ParameterError(f"constants = {str(path)!r}: expected a JSON object")
    if "result" in d:                                  # a result folder's result.json
        return _check_mu(constants_of_result(d["result"], str(path), label), mu_surf)
    if "materials" in d:                               # a campaign's (or merged) results.json
        mats = d["materials"]
        if mu_surf is not None:
            mats = [m for m in mats if m.get("mu_surf") is not None and math.isclose(m["mu_surf"], mu_surf)]
        if len(mats) != 1:
            have = ", ".join(f"{m.get('mu_surf'):g}" for m in d["materials"] if m.get("mu_surf") is not None)
            raise ParameterError(f"mu_surf = {mu_surf!r}: the constants {str(path)!r} hold the materials "
                                 f"{have or 'none'}; pick one of them")
        return constants_of_result(mats[0], str(path), label)
    if "local" in d and "A" in d and not isinstance(d["A"], dict):   # ngf fit A
        res = {"local": d["local"], "A": {"A": d["A"], "interval": d.get("interval"), "verdict": d.get("verdict")},
               "mu_surf": d.get("mu_surf")}
        return _check_mu(constants_of_result(res, str(path), label), mu_surf)
    raise ParameterError(f"constants = {str(path)!r}: not a result folder, a campaign's results.json or "
                         "the JSON of `ngf fit A`")


def _check_mu(c, mu_surf):
    if mu_surf is not None and math.isfinite(c.mu_surf) and not math.isclose(c.mu_surf, mu_surf):
        raise ParameterError(f"mu_surf = {mu_surf!r}: the constants {c.source!r} are those of mu_surf = {c.mu_surf:g}")
    return c


# -- flows -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Flow:
    """The statics of one steady flow, as NGF needs it (lengths [d], stresses [P_w]).

    ``geometry``: one of :data:`GEOMETRIES`; ``span``: the solver's domain (R to R_o; 0 to the
    top wall's centre line); ``params``: the annulus's ``R, Ro, mu_wall, P``; planar shear under
    gravity's ``H, tau, P`` (P a pair of arrays (y, P) or a number); the chute's ``Y`` (the
    walls' centre lines 0 and Y), ``half`` (the distance from the centre to a wall's surface,
    where the wall's load acts), ``mu_w`` and ``P``.
    """

    geometry: str
    params: dict = field(default_factory=dict)

    @classmethod
    def annulus(cls, R, Ro, mu_wall, P=1.0):
        R = check_number("R", R, 0.0, None, lo_open=True)
        Ro = check_number("Ro", Ro, R, None, lo_open=True)
        return cls("annular", {"R": R, "Ro": Ro, "mu_wall": check_number("mu_wall", mu_wall, 0.0, None, lo_open=True),
                               "P": check_number("P", P, 0.0, None, lo_open=True)})

    @classmethod
    def gravity_shear(cls, gap, tau, weight, P_top=1.0, wall_radius=1.0, profile=None):
        """``gap`` between the walls' surfaces, ``tau`` the uniform shear stress, ``weight``
        the layer's weight per unit length (uniform density) or ``profile`` = (y, P) the pressure
        measured or from statics, on y from the bottom wall's centre line."""
        gap = check_number("gap", gap, 0.0, None, lo_open=True)
        H = gap + 2 * wall_radius
        P_top = check_number("P_top", P_top, 0.0, None, lo_open=True)
        if profile is None:
            weight = check_number("weight", weight, 0.0, None)
            y = np.linspace(0.0, H, 201)
            P = P_top + weight * np.clip((H - wall_radius - y) / gap, 0.0, 1.0)
            profile = (y, P)
        return cls("gravity-shear", {"H": H, "tau": check_number("tau", tau, 0.0, None, lo_open=True),
                                     "P": profile, "P_top": P_top, "wall_radius": wall_radius})

    @classmethod
    def chute(cls, W, mu_w, P=1.0, wall_radius=1.0):
        """``W`` between the walls' surfaces, ``mu_w`` the walls' stress ratio, ``P`` uniform."""
        W = check_number("W", W, 0.0, None, lo_open=True)
        return cls("chute", {"Y": W + 2 * wall_radius, "half": 0.5 * W,
                             "mu_w": check_number("mu_w", mu_w, 0.0, None, lo_open=True),
                             "P": check_number("P", P, 0.0, None, lo_open=True), "wall_radius": wall_radius})

    def span(self):
        p = self.params
        if self.geometry == "annular":
            return p["R"], p["Ro"]
        return 0.0, p["H"] if self.geometry == "gravity-shear" else p["Y"]

    def mu_P(self, x):
        """(μ, P) of the statics at positions ``x``."""
        p = self.params
        x = np.asarray(x, float)
        if self.geometry == "annular":
            return p["mu_wall"] * (p["R"] / x) ** 2, np.full(x.shape, p["P"])
        if self.geometry == "gravity-shear":
            P = np.interp(x, *p["P"])
            return p["tau"] / P, P
        # τ grows linearly from the centre to the walls' surfaces, where the walls take the load,
        # and no further (the wall grains' rows carry no weight of flowing grains)
        return p["mu_w"] * np.minimum(np.abs(x - 0.5 * p["Y"]) / p["half"], 1.0), np.full(x.shape, p["P"])

    def describe(self):
        p = self.params
        if self.geometry == "annular":
            return f"annulus R = {p['R']:g}, R_o = {p['Ro']:.4g}, mu_wall = {p['mu_wall']:.4g}"
        if self.geometry == "gravity-shear":
            P = np.asarray(p["P"][1])
            return (f"planar shear under gravity, gap {p['H'] - 2 * p['wall_radius']:.4g}, tau = {p['tau']:.4g}, "
                    f"P from {P.min():.3g} to {P.max():.3g}")
        return f"chute W = {2 * p['half']:.4g}, mu_w = {p['mu_w']:.4g}, P = {p['P']:.4g}"


def _grid_n(flow, rheology, A, n):
    from ngf.continuum.annular import default_points, source_width

    if n is not None:
        return int(n)
    a, b = flow.span()
    x = np.linspace(a, b, 401)
    mu, _ = flow.mu_P(x)
    return default_points(b - a, A, 1.0, float(np.max(np.abs(mu - rheology.mu_s))),
                          source_width(x, mu, rheology.mu_s))[0]


def solve(flow, rheology, A, bc="dirichlet", n=None):
    """The NGF solution of ``flow`` with the local law ``rheology`` and amplitude ``A``
    (:class:`ngf.continuum.NGFSolution` on the flow's domain; ``bc`` at the walls, and the
    chute's centre by symmetry: :func:`ngf.continuum.solve_chute_profile`, whose velocity is 0
    at both walls)."""
    from ngf.continuum import solve_annular, solve_chute_profile, solve_gravity_shear_profile

    bc = check_choice("bc", bc, ("dirichlet", "neumann"))
    p = flow.params
    if flow.geometry == "annular":
        return solve_annular(p["R"], p["Ro"], p["mu_wall"], rheology, A, bc=bc, P=p["P"], n=n)
    a, b = flow.span()
    x = np.linspace(a, b, 2001)
    mu, P = flow.mu_P(x)
    if flow.geometry == "gravity-shear":
        return solve_gravity_shear_profile(x, mu, rheology, A, P=P, bc=bc, n=n)
    return solve_chute_profile(x, mu, rheology, A, P=P, bc=bc, n=n)


class _Profile:
    """The local law's arrays on a grid: x (alias ``r``), mu, I, v."""

    def __init__(self, x, mu, I, v):
        self.r, self.mu, self.I, self.v = x, mu, I, v
        self.status, self.message, self.success = 0, "local law", True


def local_prediction(flow, rheology, n=2001):
    """The local law alone on ``flow``: I = I_loc(μ) point by point (0 where μ ≤ μ_s) and the
    velocity from γ̇ = I sqrt(P/m) (0 at the fixed wall; the chute's at both)."""
    a, b = flow.span()
    x = np.linspace(a, b, n)
    mu, P = flow.mu_P(x)
    I = rheology.I(mu)
    gd = I * np.sqrt(P)
    seg = 0.5 * (gd[1:] + gd[:-1]) * np.diff(x)
    if flow.geometry == "annular":
        f = gd / x
        omega = np.concatenate((np.cumsum((0.5 * (f[1:] + f[:-1]) * np.diff(x))[::-1])[::-1], [0.0]))
        v = x * omega
    elif flow.geometry == "gravity-shear":
        v = np.concatenate(([0.0], np.cumsum(seg)))
    else:
        m = x.size // 2
        left = np.concatenate(([0.0], np.cumsum(seg)))
        right = np.concatenate(([0.0], np.cumsum(seg[::-1])))[::-1]
        v = np.where(np.arange(x.size) <= m, left, right)
    return _Profile(x, mu, I, v)


# -- a DEM run ---------------------------------------------------------------------------------
def flow_of_run(ds, pressure="statics"):
    """The statics of a DEM run from its measured wall loads (and packing fraction), and its
    profile.  Returns (Flow, profile dict: ``x, I, I_floor, resolved, v, v_err, gamma_dot,
    wall_lo, wall_hi`` — the positions of the walls' surfaces).

    ``pressure``: ``"statics"`` (default): planar shear under gravity takes P(y) = P_top +
    ρ_s g ∫_y φ dy' from the measured top-wall pressure and packing fraction, the chute the
    measured wall pressure; ``"measured"``: the run's own profile P(y) = (σ_xx + σ_yy)/2
    (smoothed; the annulus always takes P_w, as the calibration does).
    """
    check_choice("pressure", pressure, ("statics", "measured"))
    kind = ds.attrs.get("cell_kind")
    if kind == "annular":
        pr = radial_profiles(ds)
        Pw = float(ds.attrs.get("cell_P_w", 1.0))
        rw = float(ds.attrs.get("cell_wall_radius", 1.0))
        flow = Flow.annulus(float(ds.attrs["cell_R"]), pr["Ro_mean"], pr["mu_wall"], Pw)
        x, v, verr = pr["r"], pr["v_theta"], pr["v_theta_err"]
        lo, hi = float(ds.attrs["cell_R"]) + rw, pr["Ro_mean"] - rw
    elif kind in ("gravity-shear", "chute"):
        pr = gap_profiles(ds)
        rw = float(ds.attrs.get("cell_wall_radius", 1.0))
        Y = pr["top_wall_y"]
        gap = Y - 2 * rw
        x, v, verr = pr["y"], pr["v_x"], pr["v_x_err"]
        lo, hi = rw, Y - rw
        if kind == "gravity-shear":
            if pressure == "measured":
                prof = (x, pr["P"])
            else:
                # statics: σ_yy(y) = P_top + ρ_s g ∫_y^top φ dy', ρ_s = 4/π (m_i = d_i²)
                rho_g = 4.0 / math.pi * pr["gravity"]
                phi = np.where(np.isfinite(pr["phi"]), pr["phi"], 0.0)
                above = np.concatenate(([0.0], np.cumsum(0.5 * (phi[1:] + phi[:-1]) * np.diff(x))))
                above = above[-1] - above
                yy = np.concatenate(([0.0], x, [Y]))
                P = pr["P_top"] + rho_g * np.concatenate(([above[0]], above, [0.0]))
                prof = (yy, P)
            flow = Flow.gravity_shear(gap, pr["S_top"], None, pr["P_top"], rw, profile=prof)
        else:
            P = float(np.nanmean(pr["P"])) if pressure == "measured" else pr["P_top"]
            flow = Flow.chute(gap, pr["mu_wall"], P, rw)
    else:
        raise ParameterError(f"cell_kind = {kind!r}: NGF predicts runs of the cells {', '.join(GEOMETRIES)}")
    prof = {"x": x, "I": pr["I"], "I_floor": pr["I_floor"], "resolved": pr["creep_resolved"],
            "v": v, "v_err": verr, "gamma_dot": pr["gamma_dot"], "wall_lo": lo, "wall_hi": hi,
            "mu": pr["mu"], "P": pr["P"]}
    return flow, prof


def inside_walls(prof, margin=WALL_MARGIN):
    """The profile's points ``margin`` or more from the walls' surfaces."""
    x = prof["x"]
    return (x >= prof["wall_lo"] + margin) & (x <= prof["wall_hi"] - margin)


def scored_points(prof, I_max=I_MAX, margin=WALL_MARGIN, I_min=0.0):
    """The points a prediction is scored on (module notes): a boolean mask on ``prof["x"]``;
    ``I_min`` > 0 adds a lower bound to the noise floor (SPEC §11's reading: the calibration
    window, ``I_min`` = 5·10⁻⁴)."""
    I = prof["I"]
    return inside_walls(prof, margin) & prof["resolved"] & np.isfinite(I) & (I > I_min) & (I <= I_max)


def _rms(r):
    return float(np.sqrt(np.mean(r * r))) if r.size else math.nan


def score(pred, prof, sel, dead=None, local=False):
    """The misfits of one prediction (arrays on its grid) at the DEM points ``sel``; ``dead``
    (a mask on the profile) the points where the local law predicts no flow (μ ≤ μ_s), over
    which, and over the rest, the rms is also given (``rms_lnI_dead``, ``rms_lnI_flowing``).

    A predicted I below a point's noise floor counts as the floor — zero included for NGF, whose
    I vanishes only on a node (a Dirichlet wall at rest, a chute's centre).  The local law
    (``local``) predicts I = 0 over its whole dead zone: those points are counted
    (``n_no_flow``) and left out of its rms, as the module notes say."""
    x = prof["x"][sel]
    I_dem = prof["I"][sel]
    I_pred = np.interp(x, pred.r, pred.I)
    flows = I_pred > 0 if local else np.ones(I_pred.shape, bool)
    out = {"n_points": int(sel.sum()), "n_no_flow": int(np.sum(I_pred <= 0))}
    # a prediction below the point's noise floor is as good as the floor: the DEM cannot tell
    # them apart (without it a few noise points barely above the floor where the model's I
    # vanishes, the centre of a chute, would rule the rms)
    floor = np.where(np.isfinite(prof["I_floor"][sel]), prof["I_floor"][sel], 0.0)[flows]
    with np.errstate(divide="ignore"):
        r = np.log(I_dem[flows]) - np.log(np.maximum(I_pred[flows], floor))
    r = r[np.isfinite(r)]
    out["n_scored"] = int(r.size)
    out["rms_lnI"] = _rms(r)
    out["bias_lnI"] = float(np.mean(r)) if r.size else math.nan
    out["within_2"] = float(np.mean(np.abs(r) <= math.log(2.0))) if r.size else math.nan
    if dead is not None and r.size == int(flows.sum()):
        d = dead[sel][flows]
        out["n_dead"], out["rms_lnI_dead"], out["rms_lnI_flowing"] = int(d.sum()), _rms(r[d]), _rms(r[~d])
    v_dem, v_err = prof["v"][sel], prof["v_err"][sel]
    v_pred = np.interp(x, pred.r, pred.v)
    okv = (v_dem > 2 * np.where(np.isfinite(v_err), v_err, np.inf)) & (v_pred > 0)
    rv = np.log(v_dem[okv]) - np.log(v_pred[okv])
    out["n_v"] = int(rv.size)
    out["rms_lnv"] = float(np.sqrt(np.mean(rv * rv))) if rv.size else math.nan
    out["bias_lnv"] = float(np.mean(rv)) if rv.size else math.nan
    # the share of the DEM's resolved shear (∫ γ̇ dx over the resolved points inside the walls'
    # margins: unresolved γ̇ = |dv/dx| of noise is biased up) where this prediction has no flow
    res = inside_walls(prof) & prof["resolved"]
    gd = np.where(np.isfinite(prof["gamma_dot"]) & res, prof["gamma_dot"], 0.0)
    no_flow = np.interp(prof["x"], pred.r, pred.I) <= 0
    tot = float(np.sum(gd))
    out["no_flow_shear_share"] = float(np.sum(gd[no_flow]) / tot) if tot > 0 else math.nan
    return out


def best_A(flow, prof, sel, rheology, bc="dirichlet", bounds=(0.05, 5.0), n_scan=25):
    """The A that makes this run's prediction best (the rms of ln I over ``sel``), with the
    same μ_loc: a log scan then a bounded Brent minimisation in ln A.  Returns (A, rms, status)
    with status 0, or 2 at the edge of ``bounds``."""
    from scipy.optimize import minimize_scalar

    def J(lnA):
        s = score(solve(flow, rheology, math.exp(lnA), bc), prof, sel)
        return s["rms_lnI"] if math.isfinite(s["rms_lnI"]) else 1e3

    t = np.linspace(math.log(bounds[0]), math.log(bounds[1]), n_scan)
    v = np.array([J(a) for a in t])
    j = int(np.argmin(v))
    if j in (0, n_scan - 1):
        return float(math.exp(t[j])), float(v[j]), 2
    res = minimize_scalar(J, bounds=(t[j - 1], t[j + 1]), method="bounded", options={"xatol": 1e-4})
    return float(math.exp(res.x)), float(res.fun), 0


def compare(ds, constants, bc="dirichlet", I_max=I_MAX, pressure="statics", fit=True, I_min=0.0, other_bc=True):
    """Predict the DEM run ``ds`` with each calibration of ``constants`` (a list of
    :class:`Constants`; the first one's μ_loc also gives the local law's prediction and the
    run's best-fit A) and score them (module notes).  Returns a JSON-ready dict: ``geometry``,
    ``flow`` (what statics made of the run), ``n_points``, ``predictions`` (one dict per
    calibration, then ``local``, then ``best A``: ``label, A, rms_lnI, bias_lnI, within_2,
    rms_lnv, bias_lnv, n_scored, n_no_flow, no_flow_shear_share``), and the arrays for a figure
    under ``curves`` (not JSON: dropped by :func:`as_json`)."""
    if not constants:
        raise ParameterError("constants: at least one calibration is needed")
    flow, prof = flow_of_run(ds, pressure)
    sel = scored_points(prof, I_max, I_min=I_min)
    ours = constants[0]
    dead = flow.mu_P(prof["x"])[0] <= ours.rheology.mu_s       # the local law's dead zone
    preds, curves = [], {}
    for c in constants:
        sol = solve(flow, c.rheology, c.A, bc)
        d = {"label": c.label, "A": c.A, "status": sol.status, **score(sol, prof, sel, dead)}
        preds.append(d)
        curves[c.label] = sol
    if other_bc:         # the first calibration with the other wall condition (SPEC §11: both)
        other = "neumann" if bc == "dirichlet" else "dirichlet"
        sol = solve(flow, ours.rheology, ours.A, other)
        preds.append({"label": f"{ours.label}, {other} walls", "A": ours.A, "status": sol.status,
                      **score(sol, prof, sel, dead)})
    loc = local_prediction(flow, ours.rheology)
    preds.append({"label": "local law", "A": None, "status": 0, **score(loc, prof, sel, dead, local=True)})
    curves["local law"] = loc
    if fit and sel.sum() >= 3:
        A, _, st = best_A(flow, prof, sel, ours.rheology, bc)
        sol = solve(flow, ours.rheology, A, bc)
        preds.append({"label": "best A for this run", "A": A, "status": st, **score(sol, prof, sel, dead)})
        curves["best A for this run"] = sol
    out = {"geometry": flow.geometry, "flow": flow.describe(), "bc": bc, "pressure": pressure, "I_max": I_max,
           "I_min": I_min,
           "n_points": int(sel.sum()), "predictions": preds, "curves": curves, "profile": prof, "selected": sel,
           "flow_object": flow}
    if flow.geometry == "chute":
        out["threshold"] = chute_verdict(flow, prof, constants)
    return out


def chute_flows(prof, margin=WALL_MARGIN):
    """Whether a DEM chute flows: its largest resolved I, 2 d or more from the walls, is at
    least :data:`FLOW_I` (the calibration window's bottom; a chute at rest creeps at I ~ 10⁻⁷,
    its grains' elastic relaxation).  Returns (flows, that largest I)."""
    x = prof["x"]
    inside = (x >= prof["wall_lo"] + margin) & (x <= prof["wall_hi"] - margin) & prof["resolved"]
    top = float(np.nanmax(prof["I"][inside])) if inside.any() else 0.0
    return bool(top >= FLOW_I), top


def chute_eigenvalue(W, mu_w, mu_s, A, bc="neumann", wall_radius=1.0):
    """The largest eigenvalue of the dynamic NGF linearised about rest in the chute of
    :meth:`Flow.chute` (the steady solve's own domain and stress profile: the half from the wall's
    centre line to the centre, ``bc`` at the wall, φ' = 0 at the centre by symmetry;
    :func:`ngf.continuum.stability_eigenvalue`).  > 0: the arrested chute is unstable, it flows."""
    from ngf.continuum import stability_eigenvalue
    from ngf.continuum.stability import threshold_points

    f = Flow.chute(W, mu_w, wall_radius=wall_radius)
    half = 0.5 * f.params["Y"]
    x = np.linspace(0.0, half, threshold_points(half, A, 1.0, max(mu_w - mu_s, mu_s, 1e-3)))
    return stability_eigenvalue(x, f.mu_P(x)[0], mu_s, A, bc=(bc, "neumann"))


def chute_threshold(W, mu_s, A, bc="neumann", wall_radius=1.0):
    """The critical μ_w of the chute of width ``W`` (between the walls' surfaces) on the steady
    solve's own domain and profile (:func:`chute_eigenvalue`; λ grows with μ_w).  The dynamic
    form's threshold: below it the chute at rest stays at rest."""
    from scipy.optimize import brentq

    lam = lambda m: chute_eigenvalue(W, m, mu_s, A, bc, wall_radius)  # noqa: E731
    lo = max(mu_s, 1e-6)
    if lam(lo) >= 0:
        return lo
    hi = max(2 * lo, lo + 0.05)
    while lam(hi) <= 0:
        lo, hi = hi, 2 * hi
        if hi > 1e3:
            return math.inf
    return float(brentq(lam, lo, hi, xtol=1e-10, rtol=1e-10))


def critical_width(mu_w, mu_s, A, bc="neumann", wall_radius=1.0, rtol=1e-6):
    """The width below which a chute at the walls' stress ratio ``mu_w`` stays at rest
    (:func:`chute_eigenvalue` falls as W does), bracketed around the large-W asymptote
    μ_w − μ_s ≈ 1.0188 (2 μ_w A d / W)^(2/3); inf for μ_w ≤ μ_s, NaN when no bracket is found
    below 10⁴ d."""
    from scipy.optimize import brentq

    if not mu_w > mu_s:
        return math.inf
    f = lambda w: chute_eigenvalue(w, mu_w, mu_s, A, bc, wall_radius)  # noqa: E731
    est = 2 * mu_w * A * (1.0188 / (mu_w - mu_s)) ** 1.5
    lo, hi = max(est / 2, 0.5), min(est * 2, 1e4)
    while f(lo) > 0 and lo > 0.5:
        lo /= 2
    while f(hi) < 0 and hi < 1e4:
        hi = min(2 * hi, 1e4)
    if not f(lo) < 0 < f(hi):
        return 0.0 if f(lo) >= 0 else math.nan
    return float(brentq(f, lo, hi, rtol=rtol))


def chute_verdict(flow, prof, constants):
    """Does the chute flow?  The DEM's answer (:func:`chute_flows`) beside each calibration's
    from the dynamic form of NGF (flows when μ_w exceeds the threshold of its width,
    :func:`chute_threshold`, on the steady solve's own domain and profile, with g' = 0 at the
    walls, and with g = 0) and the local law's (flows when μ_w > μ_s)."""
    W, mu_w, rw = 2 * flow.params["half"], flow.params["mu_w"], flow.params["wall_radius"]
    flows, top = chute_flows(prof)
    rows = []
    for c in constants:
        crit = chute_threshold(W, c.rheology.mu_s, c.A, "neumann", rw)
        crit_d = chute_threshold(W, c.rheology.mu_s, c.A, "dirichlet", rw)
        Wc = critical_width(mu_w, c.rheology.mu_s, c.A, "neumann", rw)
        rows.append({"label": c.label, "mu_w_crit": crit, "mu_w_crit_dirichlet": crit_d, "W_crit": Wc,
                     "flows": bool(mu_w > crit), "agrees": bool(mu_w > crit) == flows})
    mu_s = constants[0].rheology.mu_s
    rows.append({"label": "local law", "mu_w_crit": mu_s, "mu_w_crit_dirichlet": mu_s,
                 "W_crit": 0.0 if mu_w > mu_s else math.inf, "flows": bool(mu_w > mu_s),
                 "agrees": bool(mu_w > mu_s) == flows})
    return {"W": W, "mu_w": mu_w, "dem_flows": flows, "dem_I_max": top, "predictions": rows}


def as_json(cmp):
    """``compare``'s dict without its arrays and objects."""
    return jsonable({k: v for k, v in cmp.items() if k not in ("curves", "profile", "selected", "flow_object")})


def verdict(cmp):
    """The comparison in words: one line per prediction, factor-2 language (module notes)."""
    lo = f"{cmp['I_min']:g} < " if cmp.get("I_min") else ""
    lines = [f"{cmp['flow']}: {cmp['n_points']} creeping points above the noise floor ({lo}I ≤ {cmp['I_max']:g}, "
             f"{WALL_MARGIN:g} d or more from the walls), {cmp['bc']} walls"]
    th = cmp.get("threshold")
    if th is not None:
        lines.append(f"  the DEM chute {'flows' if th['dem_flows'] else 'has stopped'} (largest resolved I "
                     f"{th['dem_I_max']:.2g}; flowing means at least {FLOW_I:g})")
        for t in th["predictions"]:
            crit = (f"mu_w,c = {t['mu_w_crit']:.4g} (g' = 0 at the walls; {t['mu_w_crit_dirichlet']:.4g} with g = 0)"
                    if t["label"] != "local law" else f"mu_s = {t['mu_w_crit']:.4g}")
            lines.append(f"  {t['label']}: {crit} against mu_w = {th['mu_w']:.4g}: "
                         f"{'flows' if t['flows'] else 'stops'} — {'agrees' if t['agrees'] else 'disagrees'}")
        if not th["dem_flows"]:
            lines.append("  a chute at rest is predicted by the threshold alone: the steady profile (which always "
                         "flows above mu_s) is not scored")
            return "\n".join(lines)
    best = next((p for p in cmp["predictions"] if p["label"] == "best A for this run"), None)
    for p in cmp["predictions"]:
        if p["label"] == "best A for this run":
            continue
        lines.append("  " + _words(p, best))
    if best is not None:
        lines.append(f"  the best A for this run alone would be {best['A']:.3g}"
                     + (" (at the edge of its bounds)" if best["status"] == 2 else "")
                     + f": rms ln I {best['rms_lnI']:.2f} — the least misfit NGF with this μ_loc can reach here")
    return "\n".join(lines)


def _words(p, best):
    name = p["label"] + (f" (A = {p['A']:.3g})" if p["A"] is not None else "")
    if p["n_scored"] == 0:
        return f"{name}: predicts no flow at any of the {p['n_points']} points"
    f = math.exp(p["rms_lnI"])
    q = "within a factor 2" if p["rms_lnI"] <= math.log(2.0) else f"off by a factor {f:.2g} (rms)"
    s = (f"{name}: I {q}: rms ln I {p['rms_lnI']:.2f}, mean {p['bias_lnI']:+.2f}, "
         f"{p['within_2']:.0%} of points within a factor 2")
    if math.isfinite(p["rms_lnv"]):
        s += f"; rms ln v {p['rms_lnv']:.2f} over {p['n_v']} points"
    if p["n_no_flow"]:
        s += (f"; no flow predicted at {p['n_no_flow']} of {p['n_points']} points, which carry "
              f"{p['no_flow_shear_share']:.0%} of the DEM's shear (the rest scored)")
    elif p.get("n_dead"):
        s += (f"; where the local law has no flow ({p['n_dead']} points) rms {p['rms_lnI_dead']:.2f}, "
              f"elsewhere {p['rms_lnI_flowing']:.2f}")
    if best is not None and p["A"] is not None and math.isfinite(best["rms_lnI"]):
        s += f" [best possible {best['rms_lnI']:.2f}]"
    return s
