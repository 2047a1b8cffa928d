"""Is the window of a run steady?  A test on the run's own blocks (SPEC §5).

The paper takes the flow as steady after a wall travel of 100; in the annulus's creeping
zone that is not so (docs/calibration.md).  This module decides it from the data.

Each monitored quantity ``q`` has one value per block of snapshots.  The window's ``n``
blocks are compared with the ``n`` blocks before it — the *previous stretch*, the record
of the transient that every run keeps (``transient_*`` variables), as many of them as were
recorded after the grains reached full size, up to ``n``.  Where fewer than ``max(2, n/4)``
are, the window's first half is compared with its second half instead.  For the two parts ``a`` (earlier) and
``b`` (later)::

    Δ = (mean(q_b) − mean(q_a)) / |mean(q_window)|
    se(Δ) = sqrt(τ s_a²/n_a + τ s_b²/n_b) / |mean(q_window)|

with ``s²`` the block variance of each part and ``τ`` the correlation time of the blocks
(in blocks, ≥ 1; :func:`block_correlation_time`), estimated from both parts together after
a straight line through them is removed (so that a steady drift does not pass for slow
noise).  The creep
far from the driving wall comes in bursts that last several blocks; without ``τ`` the test
would call every burst a drift.

A quantity *drifts* when ``|Δ| > t se(Δ)`` and ``|Δ|`` exceeds the quantity's tolerance
(``TOLERANCE``: the smallest change that matters), with ``t`` the two-sided Student
quantile at level ``alpha / m`` for ``m`` monitored quantities (Bonferroni) and ``n/τ − 2``
degrees of freedom.  The run is *steady* when no quantity drifts.  Measured on synthetic
steady series of 8 + 8 blocks with AR(1) noise, four quantities, ``alpha`` = 0.05: the test
calls 2 % of them drifting for uncorrelated blocks, 8 % at a lag-1 correlation of 0.3, 10 %
at 0.5 and 14 % at 0.7 (``tests/test_stationarity.py`` checks the 0.3 case).  Sixteen blocks cannot tell a slow drift from slow
noise much better than that: the test catches drifts that are large against the block
scatter (the loose start's compaction and creep decay), and the study of A against the
transient (``validation/steady_reference``) is the evidence that A has stopped moving.
The quantities:

* annulus: the inner-wall stress ``S_w``, the packing of the cell (``phi_cell``, which goes
  as ``1/(R_o² − R²)``: a change of the outer radius at constant grains), and the creep flux —
  the mean of ``v_θ`` over the radii where the window's ``I`` lies in each decade of the
  calibration range (5·10⁻⁴ … 5·10⁻³ and 5·10⁻³ … 5·10⁻², above the noise floor);
* planar: the top-wall stress ratio, the top-wall height, the bulk shear rate and the bulk
  pressure;
* planar shear under gravity and the chute (:mod:`ngf.dem.cells.gravity`): the top-wall stress
  ratio and height, the creep flux as in the annulus (on the gap profiles); under gravity, the
  bottom wall's shear over the top wall's (``shear_balance``, 1 once the layer carries a uniform
  shear stress); in the chute, the walls' load along gravity over the weight (``wall_load``, 1
  once the flow has stopped accelerating) and the flow rate ∫ v_x dy.

:func:`wall_pressure` checks the other thing a short transient leaves unsettled: whether the
pressure-controlled wall carries the imposed P_w.

The result is a dict (JSON-ready): ``steady`` (bool), ``failed`` (names of drifting
quantities), ``method`` ("previous stretch" or "window halves"), ``alpha`` and, per quantity,
``delta``, ``se``, ``tau``, ``t_crit``, ``tolerance``, ``drift``, ``n_before``, ``n_window``.
"""
from __future__ import annotations

import math

import numpy as np

from ngf.measure.blocks import all_blocks, growth_end_time
from ngf.measure.bulk import planar_bulk
from ngf.measure.gap import gap_profiles
from ngf.measure.profiles import moving_average
from ngf.measure.radial import radial_profiles, velocity_name
from ngf.periodic import PLANAR_KINDS

ALPHA = 0.05
#: the decades of I whose creep flux is monitored (the calibration range, SPEC §8)
CREEP_BANDS = ((5e-4, 5e-3), (5e-3, 5e-2))
#: ... and in the gravity cells, whose prediction is scored on every resolved point below the
#: calibration range's top (ngf.prediction), the decade below it too
GAP_CREEP_BANDS = ((5e-5, 5e-4),) + CREEP_BANDS


def block_correlation_time(series):
    """τ of a short block series from the lag-1 autocorrelation of its residuals about a
    straight line, as for AR(1) noise: ``τ = (1 + ρ)/(1 − ρ)`` with ρ the lag-1 estimate
    corrected for its small-sample bias (``ρ + 2 (1 + 4ρ)/n``: twice the usual correction, for
    the line removed; conservative, τ = 1.29 for 16 uncorrelated blocks), clipped to
    [0, 0.9].  The line is removed so that a steady drift does not pass for correlated noise.
    The two parts are compared as if they were independent of each other; their positive
    covariance across the boundary makes the test more conservative still."""
    x = np.asarray(series, float)
    n = x.size
    if n >= 3:
        t = np.arange(n) - (n - 1) / 2.0
        x = x - x.mean() - t * (np.dot(t, x - x.mean()) / np.dot(t, t))
    c0 = float(np.dot(x, x))
    if n < 4 or c0 <= 0:
        return 1.0
    r1 = float(np.dot(x[:-1], x[1:])) / c0
    rho = min(0.9, max(0.0, r1 + 2.0 * (1.0 + 4.0 * max(r1, 0.0)) / n))
    return (1.0 + rho) / (1.0 - rho)


def compare(before, window, scale=None):
    """The change of a block series between ``before`` and ``window`` (see the module notes).

    Returns ``(delta, se, tau, dof)``; ``scale`` (default the window's mean) sets the unit
    of Δ; ``dof`` = n/τ − 2, the degrees of freedom of the t quantile the test uses.
    """
    a = np.asarray(before, float)
    b = np.asarray(window, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 2 or b.size < 2:
        return math.nan, math.nan, math.nan, math.nan
    sc = abs(float(np.mean(b))) if scale is None else abs(float(scale))
    if not sc > 0:
        return math.nan, math.nan, math.nan, math.nan
    tau = block_correlation_time(np.concatenate([a, b]))
    se = math.sqrt(tau * (a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)) / sc
    dof = max(2.0, (a.size + b.size) / tau - 2.0)
    return (float(b.mean() - a.mean()) / sc, se, tau, dof)


def steadiness(series, n_window, n_before, tolerance=None, alpha=ALPHA):
    """Steadiness of block series ``{name: values}`` (time order, the window last).

    ``n_before``: how many blocks before the window to compare with (0: the window's halves);
    ``tolerance``: ``{name: smallest relative change that counts}`` (default 0).
    """
    tolerance = tolerance or {}
    m = len(series)
    method = "previous stretch" if n_before > 0 else "window halves"
    out = {"steady": True, "failed": [], "method": method, "alpha": alpha, "quantities": {}}
    for name, q in series.items():
        q = np.asarray(q, float)
        win = q[-n_window:]
        if n_before > 0:
            before = q[-n_window - n_before:-n_window]
            scale = np.mean(win)
        else:
            half = n_window // 2
            before, win, scale = win[:half], win[half:], np.mean(win)
        d, se, tau, dof = compare(before, win, scale)
        z = _t(alpha, m, dof)
        tol = float(tolerance.get(name, 0.0))
        drift = bool(np.isfinite(d) and np.isfinite(se) and abs(d) > z * se and abs(d) > tol)
        out["quantities"][name] = {"delta": d, "se": se, "tau": tau, "t_crit": z, "tolerance": tol, "drift": drift,
                                   "n_before": int(len(before)), "n_window": int(len(win))}
        if drift:
            out["steady"] = False
            out["failed"].append(name)
    return out


def _t(alpha, m, dof):
    """Two-sided t quantile at level alpha/m (Bonferroni over m quantities)."""
    from scipy.stats import t as student_t

    if not np.isfinite(dof):
        return math.nan
    return float(student_t.ppf(1.0 - alpha / (2.0 * max(1, m)), dof))


#: the smallest relative change of each monitored quantity that counts as a drift: S_w by
#: 2 % (below the error of S_w over a window of the paper's length, 3–4 %), the cell's
#: packing fraction by 0.2 % (0.0016 in φ: a tenth of its fall across the calibration range
#: of I), the creep flux by 25 % (ln I by 0.22, well inside the scatter of A's fit)
TOLERANCE = {"S_w": 0.02, "phi_cell": 0.002, "creep": 0.25,
             "wall_mu": 0.02, "wall_y": 0.002, "gamma_dot": 0.05, "P": 0.02,
             # the chute: its walls' load along gravity over the weight (1 in steady flow), its flow
             # rate (∫ v dy, per unit length: the chute's own measure of flow)
             "wall_load": 0.02, "flow_rate": 0.05,
             # planar shear under gravity: the bottom wall's shear over the top wall's (1 in steady flow)
             "shear_balance": 0.02}


def stationarity(ds, alpha=ALPHA, tolerance=None):
    """The stationarity test of a run's window (see the module notes); a JSON-ready dict."""
    tol = dict(TOLERANCE)
    tol.update(tolerance or {})
    n = int(ds.attrs["cell_n_blocks"])
    allb = all_blocks(ds)
    nb = allb.sizes["block"]
    t_start = allb["block_time_end"].values - allb["block_duration"].values
    full = t_start >= growth_end_time(ds) - 1e-9
    before = int(min(n, np.sum(full[:nb - n]))) if nb > n else 0
    if before < max(2, n // 4):
        before = 0
    if ds.attrs["cell_kind"] == "annular":
        series, tols = _annular_series(ds, allb, tol)
    elif ds.attrs["cell_kind"] in ("gravity-shear", "chute"):
        series, tols = _gap_series(ds, allb, tol)
    else:
        series, tols = _planar_series(allb, tol)
    out = steadiness(series, n, before, tols, alpha)
    out["window_start_travel"] = float(ds.attrs.get("window_start_travel", float("nan")))
    return out


def _annular_series(ds, allb, tol):
    R = float(ds.attrs["cell_R"])
    theta = float(ds.attrs["cell_theta"])
    ro = allb["block_Ro"].values
    series = {"S_w": np.abs(allb["block_torque"].values) / (R * R * theta),
              # the packing fraction of the cell goes as 1/(R_o² − R²): compaction
              "phi_cell": 1.0 / (ro * ro - R * R)}
    tols = {"S_w": tol["S_w"], "phi_cell": tol["phi_cell"]}
    _creep_series(series, tols, tol, radial_profiles(ds), ds["r"].values, "r",
                  np.asarray(allb[velocity_name(allb)].values, float), float(ds.attrs.get("cell_smooth", 1.0)))
    return series, tols


def _creep_series(series, tols, tol, win, grid, coord, v, width, *, bands=CREEP_BANDS):
    """Add to ``series`` the creep flux of each band of ``bands``: the mean velocity per
    block over the points where the window's profile ``win`` (on ``win[coord]``) has its I in
    the band, above the noise floor; ``v`` the per-block velocity on the run's ``grid``,
    smoothed over ``width`` as the profiles are."""
    first = int(np.searchsorted(grid, win[coord][0] - 1e-9))     # the window's points on the grid
    if width > 0:
        v = moving_average(v, grid[1] - grid[0], width, axis=-1)
    v = v[:, first:first + win[coord].size]
    for lo, hi in bands:
        sel = win["creep_resolved"] & (win["I"] >= lo) & (win["I"] < hi)
        name = f"creep I {lo:.0e}-{hi:.0e}"
        if sel.sum() >= 3:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                series[name] = np.nanmean(v[:, sel], axis=1)
            tols[name] = tol["creep"]


def _gap_series(ds, allb, tol):
    """The gravity cells: the top wall's stress ratio and height, the chute's walls' load along
    the body force over the weight and its flow rate, and the creep flux (as the annulus's)."""
    fx, fy = allb["block_wall_shear_force"].values, allb["block_wall_normal_force"].values
    with np.errstate(invalid="ignore", divide="ignore"):
        series = {"wall_mu": np.abs(fx) / fy}
    series["wall_y"] = allb["block_wall_y"].values
    tols = {"wall_mu": tol["wall_mu"], "wall_y": tol["wall_y"]}
    vname = "v_x_disp" if "v_x_disp" in allb else "v_x"
    v = np.asarray(allb[vname].values, float)
    if ds.attrs["cell_kind"] == "gravity-shear":     # steady: the two walls carry the same shear
        with np.errstate(invalid="ignore", divide="ignore"):
            series["shear_balance"] = np.abs(allb["block_bottom_shear_force"].values) / np.abs(fx)
        tols["shear_balance"] = tol["shear_balance"]
    if ds.attrs["cell_kind"] == "chute":
        weight = float(ds.attrs["flowing_mass"]) * float(ds.attrs["gravity_x"])
        if weight > 0:
            series["wall_load"] = (fx + allb["block_bottom_shear_force"].values) / weight
            tols["wall_load"] = tol["wall_load"]
        y = ds["y"].values
        rw = float(ds.attrs.get("cell_wall_radius", 1.0))
        inside = (y >= rw) & (y <= float(np.min(allb["block_wall_y"].values)) - rw)
        with np.errstate(invalid="ignore"):
            series["flow_rate"] = np.nansum(np.where(np.isfinite(v[:, inside]), v[:, inside], 0.0), axis=1) * (y[1] - y[0])
        tols["flow_rate"] = tol["flow_rate"]
    _creep_series(series, tols, tol, gap_profiles(ds), ds["y"].values, "y", v, 1.0, bands=GAP_CREEP_BANDS)
    return series, tols


def _planar_series(allb, tol):
    fx, fy = allb["block_wall_shear_force"].values, allb["block_wall_normal_force"].values
    blocks = planar_bulk(allb)["blocks"]
    with np.errstate(invalid="ignore", divide="ignore"):
        wall_mu = np.abs(fx) / fy
    series = {"wall_mu": wall_mu, "wall_y": allb["block_wall_y"].values,
              "gamma_dot": np.array([b["slope"] for b in blocks]),
              "P": np.array([b["P"] for b in blocks])}
    return series, {k: tol[k] for k in series}


#: a wall's measured pressure counts as settled within this fraction of the imposed P_w ...
WALL_TOLERANCE = 0.05
#: ... or within this many standard errors of its block mean
WALL_ERRORS = 3.0


def wall_pressure(ds):
    """The pressure the grains put on the pressure-controlled wall over the window, against
    the imposed P_w: the top wall's normal load per unit width (planar) or the outer wall's
    radial load per unit arc (annular), block means with their standard error.

    ``settled`` is False when the mean is further from P_w than both ``WALL_TOLERANCE``·P_w
    and ``WALL_ERRORS`` standard errors: the wall has not come to balance with the grains
    (a transient too short for the loose start to compact, say), and the stresses of the
    window are not those of the imposed pressure.  Settled runs of the steady reference lie
    within 0.1-3.2 % of P_w (planar and annular).  Returns ``P_wall, P_wall_err, P_w,
    settled``.
    """
    Pw = float(ds.attrs.get("cell_P_w", 1.0))
    if ds.attrs["cell_kind"] in PLANAR_KINDS:
        blocks = np.abs(ds["block_wall_normal_force"].values) / float(ds.attrs["cell_width"])
    else:
        blocks = ds["block_radial_load"].values / (ds["block_Ro"].values * float(ds.attrs["cell_theta"]))
    blocks = blocks[np.isfinite(blocks)]
    n = blocks.size
    P = float(np.mean(blocks)) if n else float("nan")
    err = float(np.std(blocks, ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    off = abs(P - Pw)
    settled = bool(math.isfinite(P) and (off <= WALL_TOLERANCE * Pw or (math.isfinite(err) and off <= WALL_ERRORS * err)))
    return {"P_wall": P, "P_wall_err": err, "P_w": Pw, "settled": settled}


def steady_summary(ds):
    """What a run's calibration point or profile says of its window: the stationarity test
    computed from the run's blocks (:func:`stationarity`: ``steady``, the ``drifting``
    quantities, the ``method``; so every run is judged by the same, current test, not the copy
    in the file's attributes), the pressure on its wall (:func:`wall_pressure`: ``P_wall``,
    ``P_wall_err``, ``walls_settled``), and the window's start and the transient's extensions
    (attributes ``window_start_travel``, ``transient_extensions``)."""
    t = stationarity(ds)
    w = wall_pressure(ds)
    return {"steady": bool(t["steady"]), "drifting": list(t["failed"]), "method": t["method"],
            "P_wall": w["P_wall"], "P_wall_err": w["P_wall_err"], "walls_settled": w["settled"],
            "window_start_travel": float(ds.attrs.get("window_start_travel", float("nan"))),
            "transient_extensions": int(ds.attrs.get("transient_extensions", 0))}
