"""Profiles across the gap of the cells between two parallel walls, and their walls' loads.

The planar geometry's cells (:data:`ngf.periodic.PLANAR_KINDS`: planar shear, planar shear
under gravity, the vertical chute) record per-block chord-weighted profiles on the height
``y`` above the bottom wall's centres (``v_x_disp`` or ``v_x``, ``sigma_xx``, ``sigma_xy``,
``sigma_yy``, ``phi``).  :func:`gap_profiles` turns them into profiles with jackknife errors
as :func:`ngf.measure.radial_profiles` does for the annulus (the same rules: each block
smoothed over a width d, the window means of the linear fields, only from them the derived
ones; :mod:`ngf.measure.windows`)::

    P = (σ_xx + σ_yy)/2,   τ = |σ_xy|,   μ = τ/P,
    s = dv_x/dy (signed),   γ̇ = |s|,   I = γ̇ d sqrt(m/P),

on the points between the walls' surfaces, with the noise floor of I (``I_floor``) and
``creep_resolved``.  :func:`gap_summary` gives the walls' loads per unit length and what
statics makes of them: the stress ratio on the walls, the body force, the flow rate.
"""
from __future__ import annotations

import numpy as np

from ngf.errors import ParameterError, check_choice
from ngf.measure.bulk import AVERAGE, FLOWS, mean_err, stress_fields
from ngf.measure.profiles import moving_average
from ngf.measure.windows import window_profiles
from ngf.metadata import to_dataset
from ngf.periodic import PLANAR_KINDS


def _check_kind(ds):
    kind = ds.attrs.get("cell_kind")
    if kind not in PLANAR_KINDS:
        raise ParameterError(f"cell_kind = {kind!r}: gap profiles need a run of the planar geometry "
                             f"({', '.join(PLANAR_KINDS)})")
    return kind


def derived(y, v, sxy, P):
    """(μ, I, s) from window means of v_x, σ_xy and P on the uniform grid y (any leading axes)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.gradient(v, y[1] - y[0], axis=-1)
        return np.abs(sxy) / P, np.abs(s) / np.sqrt(P), s


def gap_profiles(ds, smooth=1.0, stress="contact", average="area", flow="disp", n_boot=0, seed=0,
                 as_dataset=False):
    """Smoothed profiles across the gap with jackknife errors, from a run of the planar geometry.

    Returns a dict of 1-D arrays on ``y`` [d] (between the walls' surfaces, ``r_wall ≤ y ≤
    min(top wall) − r_wall``): ``v_x, sigma_xx, sigma_xy, sigma_yy, P, phi, tau, mu, I,
    gamma_dot, shear_rate`` and ``<name>_err``; ``I_floor``, ``creep_resolved``; per-block
    ``v_x_blocks, sigma_xy_blocks, P_blocks, mu_blocks, I_blocks``; with ``n_boot > 0``
    bootstrap replicates ``mu_boot, I_boot``; ``n_blocks``, ``flow`` and the scalars of
    :func:`gap_summary`.  ``smooth``: the width [d] of the moving average (0: none);
    ``stress``, ``average``, ``flow`` as in :func:`ngf.measure.radial_profiles`.
    ``as_dataset=True``: the same as an ``xarray.Dataset`` on ``y`` with units.
    """
    if as_dataset:
        return to_dataset(gap_profiles(ds, smooth, stress, average, flow, n_boot, seed), "y")
    _check_kind(ds)
    check_choice("average", average, AVERAGE)
    check_choice("flow", flow, FLOWS)
    vname = "v_x_disp" if flow == "disp" and "v_x_disp" in ds else "v_x"
    y = ds["y"].values
    h = y[1] - y[0]
    width = float(smooth)
    sm = (lambda f: moving_average(f, h, width, axis=-1)) if width > 0 else (lambda f: f)
    rw = float(ds.attrs.get("cell_wall_radius", 1.0))
    top = float(np.min(ds["block_wall_y"].values))
    keep = (y >= rw) & (y <= top - rw)
    vx = sm(np.asarray(ds[vname].values, float))
    sxx, sxy, syy = (sm(f) for f in stress_fields(ds, ("xx", "xy", "yy"), stress))
    phi = sm(np.asarray(ds["phi"].values, float))
    linear = {"v_x": vx, "sigma_xx": sxx, "sigma_xy": sxy, "sigma_yy": syy, "P": 0.5 * (sxx + syy), "phi": phi}

    def derive(m):
        mu, I, s = derived(y, m["v_x"], m["sigma_xy"], m["P"])
        return {"tau": np.abs(m["sigma_xy"]), "mu": mu, "I": I, "gamma_dot": np.abs(s), "shear_rate": s}

    out = {"y": y[keep]}
    out.update(window_profiles(linear, derive, keep, ("sigma_xx", "sigma_xy", "sigma_yy", "P"),
                               average == "grains", ("v_x", "sigma_xy", "P"), n_boot=n_boot, seed=seed))
    out["flow"] = vname
    out.update(gap_summary(ds))
    return out


def gap_summary(ds):
    """The walls' loads per unit length over the window (block means with standard errors) and
    what statics makes of them.

    ``S_top, P_top`` (the top wall's shear and normal load per length), ``S_bottom, P_bottom``
    (the bottom wall's, where the run recorded them: the gravity cells), ``wall_y`` (the top
    wall's centre height) and, with a body force, ``gravity`` (its magnitude), ``weight`` (the
    flowing grains' weight per unit length, M g / L), ``load_balance`` (the walls' loads along
    the body force less the weight, over the weight: 0 in steady flow) and ``mu_wall``: the
    stress ratio statics puts on the walls — planar shear under gravity: the top wall's S_top/P_w
    (uniform τ); the chute: (S_top + S_bottom)/(2 P_top), the mean of the two walls' shear over
    the measured normal stress.  ``flow_rate`` (∫ v_x dy over the gap of the window's mean
    profile) and ``v_max``.
    """
    kind = _check_kind(ds)
    L = float(ds.attrs["cell_width"])
    Pw = float(ds.attrs.get("cell_P_w", 1.0))
    out = {}
    blocks = {"S_top": np.abs(ds["block_wall_shear_force"].values) / L,
              "P_top": ds["block_wall_normal_force"].values / L}
    if "block_bottom_shear_force" in ds:
        blocks["S_bottom"] = np.abs(ds["block_bottom_shear_force"].values) / L
        blocks["P_bottom"] = -ds["block_bottom_normal_force"].values / L
    for k, b in blocks.items():
        out[k], out[k + "_err"] = mean_err(b)
    out["top_wall_y"], out["top_wall_y_err"] = mean_err(ds["block_wall_y"].values)
    gx, gy = float(ds.attrs.get("gravity_x", 0.0)), float(ds.attrs.get("gravity_y", 0.0))
    M = float(ds.attrs.get("flowing_mass", np.nan))
    if kind == "chute":
        wx = M * gx / L
        # steady: the walls carry the weight, F_1 + F_2 = M g (the loads on the walls)
        bal = (ds["block_wall_shear_force"].values + ds["block_bottom_shear_force"].values) / L - wx
        out.update(gravity=gx, weight=wx)
        out["load_balance"], out["load_balance_err"] = _over(mean_err(bal), wx)
        mu_b = (blocks["S_top"] + blocks["S_bottom"]) / (2.0 * blocks["P_top"])
        out["mu_wall"], out["mu_wall_err"] = mean_err(mu_b)
    elif kind == "gravity-shear":
        wy = -M * gy / L
        bal = (ds["block_wall_normal_force"].values + ds["block_bottom_normal_force"].values) / L + wy
        out.update(gravity=-gy, weight=wy)
        out["load_balance"], out["load_balance_err"] = _over(mean_err(bal), wy)
        out["mu_wall"], out["mu_wall_err"] = out["S_top"] / Pw, out["S_top_err"] / Pw
    else:
        mu_b = blocks["S_top"] / blocks["P_top"]
        out["mu_wall"], out["mu_wall_err"] = mean_err(mu_b)
    vname = "v_x_disp" if "v_x_disp" in ds else "v_x"
    y = ds["y"].values
    rw = float(ds.attrs.get("cell_wall_radius", 1.0))
    inside = (y >= rw) & (y <= out["top_wall_y"] - rw)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        v = np.nanmean(np.asarray(ds[vname].values, float), axis=0)[inside]
    v = np.where(np.isfinite(v), v, 0.0)
    out["flow_rate"] = float(np.trapezoid(v, y[inside])) if hasattr(np, "trapezoid") else float(np.trapz(v, y[inside]))
    out["v_max"] = float(np.max(v)) if v.size else float("nan")
    return out


def _over(pair, scale):
    """A (value, error) pair over ``scale`` (NaN without a body force)."""
    return tuple(v / scale if scale != 0 else float("nan") for v in pair)
