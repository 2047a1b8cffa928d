"""CF-style metadata of ngf's files: ``units`` and ``long_name`` on every variable.

ngf's units are those of the paper: the mean grain diameter d, the mean grain mass m and
the wall pressure P_w are 1 (in 2D a pressure is a force per length); time is in
sqrt(m/P_w), speeds in d sqrt(P_w/m), rates in sqrt(P_w/m).  Dimensionless quantities have
``units = "1"`` (the CF convention).  :func:`annotate` fills in what a variable lacks from
:data:`VARIABLES`, by its name: ``X_err`` is the standard error of ``X``, ``transient_X``
the block ``X`` of the transient, and sets the file's ``Conventions`` and ``units_system``.
It never touches data, so a run file's checksum is the same with or without it.
"""
from __future__ import annotations

SPEED = "d sqrt(P_w/m)"
RATE = "sqrt(P_w/m)"
TIME = "sqrt(m/P_w)"
UNITS_SYSTEM = ("d = 1 (mean grain diameter), m = 1 (mean grain mass), P_w = 1 (wall pressure, a force per "
                f"length in 2D); time in {TIME}, speed in {SPEED}, force in P_w d, torque in P_w d^2")
CONVENTIONS = "CF-1.10"

#: name -> (units, long_name) of the variables whose writer does not say
VARIABLES = {
    "contacts": ("1", "touching pairs, interval mean"),
    "wall_vy": (SPEED, "top-wall vertical speed"),
    "Ro_rate": (SPEED, "outer-wall radial speed"),
    "bottom_shear_force": ("P_w d", "x load on the bottom wall, interval mean"),
    "bottom_normal_force": ("P_w d", "y load on the bottom wall, interval mean"),
    "phi": ("1", "packing fraction"),
    "block_snapshots": ("1", "snapshots in the block"),
    "final_x": ("d", "grain centre x at the end of the run"),
    "final_y": ("d", "grain centre y at the end of the run"),
    "final_vx": (SPEED, "grain velocity x at the end of the run"),
    "final_vy": (SPEED, "grain velocity y at the end of the run"),
    "final_omega": ("rad " + RATE, "grain angular velocity at the end of the run"),
    "final_radius": ("d", "grain radius"),
    "final_body": ("1", "0 flowing, 1 wall 1 (bottom/inner), 2 wall 2 (top/outer)"),
    "steady": ("1", "1: the window passed the stationarity test (ngf.measure.stationarity), 0: a monitored "
                    "quantity drifts"),
    "bulk_mu": ("1", "bulk stress ratio tau/P (contact stress)"),
    "bulk_I": ("1", "bulk inertial number gamma_dot d sqrt(m/P) (contact stress)"),
    "bulk_P": ("P_w", "bulk pressure (contact stress)"),
    "bulk_tau": ("P_w", "bulk shear stress |sigma_xy| (contact stress)"),
    "bulk_gamma_dot": (RATE, "bulk shear rate"),
    "bulk_phi": ("1", "bulk packing fraction"),
    "bulk_mu_total": ("1", "bulk stress ratio of the contact + kinetic stress"),
    "bulk_I_total": ("1", "bulk inertial number of the contact + kinetic stress"),
    "bulk_P_total": ("P_w", "bulk pressure of the contact + kinetic stress"),
    "bulk_tau_total": ("P_w", "bulk shear stress of the contact + kinetic stress"),
    "bulk_I_grains": ("1", "bulk inertial number of the contact stress per unit grain area (sigma/phi)"),
    "bulk_P_grains": ("P_w", "bulk pressure of the contact stress per unit grain area (sigma/phi)"),
    "wall_mu": ("1", "top-wall shear over normal load, time means over the window"),
    "S_w": ("P_w", "inner-wall shear stress, window mean (torque / (R^2 Theta))"),
    "mu_wall": ("1", "inner-wall stress ratio S_w / P_w"),
    "Ro_mean": ("d", "outer-wall radius, window mean"),
    "P_outer": ("P_w", "pressure on the outer wall, window mean"),
    "Ro": ("d", "outer-wall radius"),
}


def _lookup(name, attrs_of):
    """(units, long_name) for a variable name, or None."""
    if name in VARIABLES:
        return VARIABLES[name]
    for prefix, what in (("transient_", "{} (a block of the transient)"),):
        if name.startswith(prefix):
            base = name[len(prefix):]
            got = attrs_of(base) or _lookup(base, attrs_of)
            return None if got is None else (got[0], what.format(got[1]))
    if name.endswith("_err"):
        base = name[:-4]
        got = attrs_of(base) or _lookup(base, attrs_of)
        return None if got is None else (got[0], f"standard error of: {got[1]}")
    return None


def annotate(ds):
    """Fill in ``units`` and ``long_name`` where a variable of ``ds`` lacks them, and set
    ``Conventions`` and ``units_system``; returns ``ds`` (changed in place)."""
    def attrs_of(name):
        if name in ds.variables:
            a = ds[name].attrs
            if "units" in a and "long_name" in a:
                return a["units"], a["long_name"]
        return None

    for name in list(ds.variables):
        a = ds[name].attrs
        if "units" in a and "long_name" in a:
            continue
        got = _lookup(name, attrs_of) if name not in VARIABLES else VARIABLES[name]
        if got is None:
            continue
        a.setdefault("units", got[0])
        a.setdefault("long_name", got[1])
    ds.attrs.setdefault("Conventions", CONVENTIONS)
    ds.attrs["units_system"] = UNITS_SYSTEM
    return ds


def missing(ds):
    """Names of the variables of ``ds`` without ``units`` or ``long_name``."""
    return [n for n in ds.variables if not {"units", "long_name"} <= set(ds[n].attrs)]


#: units of the fields of ngf.measure's results (radial_profiles, planar_bulk), by name
FIELDS = {"v_theta": SPEED, "v_x": SPEED, "sigma_rr": "P_w", "sigma_tt": "P_w", "sigma_rt": "P_w", "P": "P_w",
          "tau": "P_w", "mu": "1", "gamma_dot": RATE, "shear_rate": RATE, "I": "1", "phi": "1", "I_floor": "1",
          "creep_resolved": "1", "S_w": "P_w", "mu_wall": "1", "Ro_mean": "d", "Ro": "d", "P_outer": "P_w",
          "n_blocks": "1", "slope": RATE}


def to_dataset(result, dim, long_names=None):
    """A result dict of :mod:`ngf.measure` (1-D arrays on ``dim``, per-block arrays (block,
    dim), bootstrap arrays (boot, dim), scalars) as an ``xarray.Dataset`` with units
    (``X_err``: those of X) and ``Conventions``; strings become attributes."""
    import numpy as np
    import xarray as xr

    coord = np.asarray(result[dim], float)
    n = coord.size
    data, attrs = {}, {"Conventions": CONVENTIONS, "units_system": UNITS_SYSTEM}
    for k, v in result.items():
        if k == dim:
            continue
        if isinstance(v, str):
            attrs[k] = v
            continue
        a = np.asarray(v)
        base = k[:-4] if k.endswith("_err") else k.split("_blocks")[0].split("_boot")[0]
        meta = {"units": FIELDS.get(base, "1"), "long_name": (long_names or {}).get(k, k.replace("_", " "))}
        if a.ndim == 0:
            data[k] = ((), a.item() if a.dtype != bool else bool(a), meta)
        elif a.ndim == 1 and a.size == n:
            data[k] = ((dim,), a, meta)
        elif a.ndim == 2 and a.shape[1] == n:
            data[k] = (("boot" if k.endswith("_boot") else "block", dim), a, meta)
    ds = xr.Dataset(data, coords={dim: (dim, coord, {"units": "d", "long_name": dim})}, attrs=attrs)
    for d in ("block", "boot"):
        if d in ds.dims:
            ds = ds.assign_coords({d: (d, np.arange(ds.sizes[d]), {"units": "1", "long_name": f"{d} index"})})
    return ds
