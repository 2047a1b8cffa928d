"""Bulk averages of the planar cell (SPEC §6).

Over the bulk — the gap without ``exclude`` diameters next to each wall surface —
per block of snapshots: shear stress ⟨σ_xy⟩, pressure P = ⟨(σ_xx + σ_yy)/2⟩,
the slope of a straight-line fit of v_x(y), packing fraction φ; the window values are
the means of these over the blocks, and from them τ = |⟨σ_xy⟩|, γ̇ = |slope|, μ = τ/P
and I = γ̇ d sqrt(m/P) (2D; d = m = 1), with delete-one-block jackknife errors.

``stress="contact"`` (the default, SPEC §6 and the paper) uses the contact stress
alone; ``stress="total"`` adds the kinetic (streaming) stress ⟨ρ v'⊗v'⟩ recorded
beside it, the momentum flux of the velocity fluctuations, so that τ and P are
the whole stress the walls carry.

``average="area"`` (the default) is the continuum (Cauchy) stress: the grains'
Σ A^i σ^i over the area of the region, voids included — the stress that balances
the wall loads (P = P_w in steady planar shear) and the one Eq. 9 of the paper
defines for the annulus.  ``average="grains"`` divides by the grains' own area
instead (the mean stress inside the grains, Σ A^i σ^i / Σ A^i = σ/φ): P and τ are
larger by 1/φ, μ is the same and I smaller by sqrt(φ).  The paper's planar
"space averages of the whole sample" do not say which; its Table 2 fit of μ_loc(I)
matches ngf's planar runs at the paper's velocities only with ``"grains"`` (validation/README.md).
"""
from __future__ import annotations

import numpy as np

from ngf.errors import ParameterError, check_choice
from ngf.metadata import CONVENTIONS, FIELDS, UNITS_SYSTEM

STRESS = ("contact", "total")
AVERAGE = ("area", "grains")
#: the velocity profiles: the time mean from the grains' displacements, or the snapshot means
#: (the ``flow`` of the bulk, the radial and the gap profiles)
FLOWS = ("disp", "snapshots")
#: the noise floor of I in standard errors of the shear rate (the bulk's, and the radial and gap
#: profiles' through ngf.measure.windows, which imports it from here)
Z_FLOOR = 2.0


def _bulk_mask(y, lo, hi):
    return (y >= lo) & (y <= hi)


def block_bulk(y, vx, sxx, sxy, syy, phi, y_lo, y_hi, *, average="area"):
    """Bulk values of one block of profiles (1-D arrays on the grid y).

    Besides the derived ``mu, I, gamma_dot`` of the block alone, returns the linear ones
    the window means are taken of: ``slope`` (signed dv_x/dy), ``sigma_xy`` (signed),
    ``P``, ``phi``.
    """
    m = _bulk_mask(y, y_lo, y_hi)
    if m.sum() < 3:
        raise ValueError("bulk region holds fewer than 3 grid points")
    # the profiles are per unit area of the cell; per unit area of the grains, divide by φ
    per = float(np.mean(phi[m])) if average == "grains" else 1.0
    P = float(np.mean(0.5 * (sxx[m] + syy[m]))) / per
    sig = float(np.mean(sxy[m])) / per
    ok = m & np.isfinite(vx)
    slope = float(np.polyfit(y[ok], vx[ok], 1)[0]) if ok.sum() >= 3 else float("nan")
    return {"tau": abs(sig), "sigma_xy": sig, "P": P, "slope": slope, "gamma_dot": abs(slope),
            "phi": float(np.mean(phi[m])), "mu": abs(sig) / P, "I": abs(slope) / np.sqrt(P)}


def mean_err(v):
    v = np.asarray(v, float)
    if v.size < 2:
        return float(v.mean()), float("nan")
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size))


def jackknife(fn, n):
    """Delete-one jackknife standard errors of the values of ``fn(index array)``.

    ``fn`` maps the indices of the blocks to use to a dict of arrays (or numbers); returns
    the dict of their standard errors, ``sqrt((n−1)/n Σ_j (x_(j) − x̄)²)`` over the n
    leave-one-out estimates ``x_(j)`` (NaN with fewer than 2 blocks).
    """
    idx = np.arange(n)
    if n < 2:
        return {k: np.full(np.shape(v), np.nan) for k, v in fn(idx).items()}
    loo = [fn(np.delete(idx, j)) for j in range(n)]
    out = {}
    for k in loo[0]:
        x = np.array([np.asarray(d[k], float) for d in loo])
        with np.errstate(invalid="ignore"):
            out[k] = np.sqrt((n - 1) / n * np.sum((x - x.mean(axis=0)) ** 2, axis=0))
    return out


def stress_fields(ds, names, stress):
    """Per-block stress profiles ``names`` (e.g. ``("xx", "xy", "yy")``) of a run:
    the contact part, plus the kinetic part when ``stress == "total"``."""
    check_choice("stress", stress, STRESS)
    out = []
    for c in names:
        f = np.asarray(ds[f"sigma_{c}"].values, float)
        if stress == "total":
            if f"sigma_k_{c}" not in ds:
                raise ParameterError(f"stress='total' needs the kinetic stress (sigma_k_{c}), which this "
                                     f"run file (ngf {ds.attrs.get('ngf_version', '?')}) does not hold; "
                                     "rerun it or use stress='contact'")
            f = f + np.asarray(ds[f"sigma_k_{c}"].values, float)
        out.append(f)
    return out


def planar_bulk(ds, exclude=None, stress="contact", average="area", flow="disp", as_dataset=False):
    """Bulk μ, I, P, γ̇, φ with jackknife errors from a planar run Dataset.

    Parameters
    ----------
    ds : xarray.Dataset
        The output of :func:`ngf.dem.run` for a :class:`ngf.dem.PlanarCell`.
    exclude : float, optional
        Distance [d] excluded next to each wall surface; defaults to the value
        the run was made with (attribute ``cell_exclude``).
    stress : {"contact", "total"}
        Contact stress only (default, as in the paper) or contact + kinetic.
    average : {"area", "grains"}
        Stress per unit area of the region (default, the continuum stress) or per
        unit area of the grains (σ/φ); see the module docstring.
    flow : {"disp", "snapshots"}
        The velocity profile: the time mean from the grains' displacements (default,
        files of ngf ≥ 0.2) or the snapshot means.

    Returns
    -------
    dict with ``mu, mu_err, I, I_err, P, P_err, tau, tau_err, gamma_dot,
    gamma_dot_err, phi, phi_err, I_floor, n_blocks`` and ``blocks`` (per-block values).
    The window values come from the window means of the linear quantities (the velocity
    slope, σ_xy, P, φ; with ``average="grains"`` the window's stress over the window's φ),
    never from means of per-block ratios or ``|·|``; errors are
    delete-one-block jackknife errors; ``I_floor`` is the noise floor of I (as in
    :mod:`ngf.measure.radial`).  ``as_dataset=True``: the same as an ``xarray.Dataset`` (the
    window values as scalars, the per-block values on ``block``) with units.
    """
    if as_dataset:
        return _bulk_dataset(planar_bulk(ds, exclude, stress, average, flow))
    if exclude is None:
        exclude = float(ds.attrs["cell_exclude"])
    check_choice("average", average, AVERAGE)
    check_choice("flow", flow, FLOWS)
    vname = "v_x_disp" if flow == "disp" and "v_x_disp" in ds else "v_x"
    blocks, lin = _planar_blocks(ds, exclude, stress, average, vname)
    window = _window_values(lin, average)
    nb = len(blocks)
    full = window(np.arange(nb))
    err = jackknife(window, nb)
    out = {"n_blocks": nb, "exclude": float(exclude), "stress": stress, "average": average, "flow": vname}
    for key in ("mu", "I", "P", "tau", "gamma_dot", "phi"):
        out[key] = float(full[key])
        out[key + "_err"] = float(err[key])
    out["I_floor"] = float(Z_FLOOR * err["slope"] / np.sqrt(full["P"]))
    out["blocks"] = blocks
    return out


def _planar_blocks(ds, exclude, stress, average, vname):
    """The bulk values of each block of a planar run (:func:`block_bulk`, the bulk ``exclude``
    diameters from each wall surface, the velocity ``vname``), and the per-unit-area linear
    ones the window means are taken of: ``slope, sigma_xy, P, phi`` (arrays over the blocks)."""
    y = ds["y"].values
    r_wall = float(ds.attrs.get("cell_wall_radius", 1.0))
    sxx, sxy, syy = stress_fields(ds, ("xx", "xy", "yy"), stress)
    blocks, area = [], []
    for b in range(ds.sizes["block"]):
        y_top = float(ds["block_wall_y"].values[b])
        lo = r_wall + exclude                 # bottom wall centres at y = 0
        hi = y_top - r_wall - exclude
        args = (y, ds[vname].values[b], sxx[b], sxy[b], syy[b], ds["phi"].values[b], lo, hi)
        blocks.append(block_bulk(*args, average=average))
        area.append(blocks[-1] if average == "area" else block_bulk(*args, average="area"))
    lin = {k: np.array([b[k] for b in area]) for k in ("slope", "sigma_xy", "P", "phi")}
    return blocks, lin


def _window_values(lin, average):
    """``window(sel)``: the window values (``mu, I, P, tau, gamma_dot, phi, slope``) from the
    means of the linear block values ``lin`` over the blocks ``sel`` (an index array); with
    ``average="grains"`` the window's stress over the window's packing fraction."""
    def window(sel):
        m = {k: float(np.mean(v[sel])) for k, v in lin.items()}
        if average == "grains":          # the window's stress over the window's packing fraction
            m["P"] /= m["phi"]
            m["sigma_xy"] /= m["phi"]
        return {"mu": abs(m["sigma_xy"]) / m["P"], "I": abs(m["slope"]) / np.sqrt(m["P"]),
                "P": m["P"], "tau": abs(m["sigma_xy"]), "gamma_dot": abs(m["slope"]), "phi": m["phi"],
                "slope": m["slope"]}

    return window


def _bulk_dataset(b):
    """:func:`planar_bulk`'s dict as a Dataset with units (see ngf.metadata)."""
    import xarray as xr

    def meta(k, what):
        base = k[:-4] if k.endswith("_err") else k
        return {"units": FIELDS.get(base, "d" if base == "exclude" else "1"), "long_name": f"{what} {k.replace('_', ' ')}"}

    data = {k: ((), v, meta(k, "bulk")) for k, v in b.items() if isinstance(v, (int, float))}
    keys = [k for k, v in b["blocks"][0].items() if isinstance(v, (int, float, np.floating))] if b["blocks"] else []
    for k in keys:
        data[f"block_{k}"] = (("block",), np.array([blk[k] for blk in b["blocks"]], float), meta(k, "per-block"))
    attrs = {k: v for k, v in b.items() if isinstance(v, str)}
    attrs.update(Conventions=CONVENTIONS, units_system=UNITS_SYSTEM)
    out = xr.Dataset(data, attrs=attrs)
    if "block" in out.dims:
        out = out.assign_coords(block=("block", np.arange(out.sizes["block"]), {"units": "1", "long_name": "block index"}))
    return out
