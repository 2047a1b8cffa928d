"""Derived radial profiles of the annular cell and its wall stress (SPEC §6).

From the per-block ψ-weighted profiles stored in a run (``v_theta_disp`` or
``v_theta``, ``sigma_rr``, ``sigma_tt``, ``sigma_rt``, ``phi`` on the grid ``r``), each
block smoothed by a central moving average of width d:

* the window means of the *linear* fields — velocity, stresses, packing fraction — over
  the blocks;
* from them, and only from them, the derived profiles::

      P = (σ_rr + σ_θθ)/2,   τ = |σ_rθ|,   μ = τ/P,
      s = dv_θ/dr − v_θ/r (signed),   γ̇ = |s|,   I = γ̇ d sqrt(m/P);

  so the noise of a block's velocity never passes through ``|·|`` (taking ``|dv/dr − v/r|``
  block by block and averaging would bias γ̇ upward wherever the noise is comparable to
  the signal, the creeping zone);
* standard errors of every profile by the delete-one-block jackknife;
* the noise floor of I, ``I_floor = Z_FLOOR · se(s) / sqrt(P)``: below it the measured
  shear rate does not differ from zero (at 91 % confidence for 8 independent blocks, t₇),
  and a point there says nothing about the creep (``creep_resolved`` is False).  The cut is
  made on the measured I, so the points kept just above the floor lean high; the
  calibration range starts well above the floor in ngf's runs (docs/calibration.md).  The
  errors and the floor take the blocks as independent; where blocks are correlated (the
  creep of the annulus over blocks of 25 travel) they are too small by up to sqrt(τ), which
  is why long windows should be analysed in batches (:func:`ngf.measure.blocks.rebin`).

The velocity is by default the time mean from the grains' displacements
(``flow="disp"``, files of ngf ≥ 0.2: every step of the window counts, not only the
snapshots); ``flow="snapshots"`` uses the snapshot means of Eq. 7 (the only choice for
older files).

The inner-wall shear stress is ``S_w = |T| / (R² Θ)`` from the torque T of the grains on
the inner wall about the axis; torque balance in steady flow reads ``r² Θ σ_rθ(r) = |T|``,
i.e. ``r² |σ_rθ(r)| = S_w R²`` (for the whole stress: with ``stress="total"`` the kinetic
stress recorded beside the contact stress is added; the default ``"contact"`` is the
paper's).  ``average="grains"`` divides the stress by the packing fraction φ(r) (the
stress per unit area of the grains, see :mod:`ngf.measure.bulk`; the window's stress over
the window's φ, so μ is the same); the default ``"area"`` is Eq. 9 as the paper writes it.
"""
from __future__ import annotations

import numpy as np

from ngf.errors import check_choice
from ngf.measure.bulk import AVERAGE, FLOWS, Z_FLOOR, mean_err, stress_fields  # noqa: F401  (public here too)
from ngf.measure.profiles import moving_average
from ngf.measure.windows import window_profiles
from ngf.metadata import to_dataset


def shear_rate_polar(r, v, axis=-1):
    """γ̇ = |dv/dr − v/r| on a uniform grid (second-order central differences)."""
    return np.abs(shear_rate_signed(r, v, axis))


def shear_rate_signed(r, v, axis=-1):
    """s = dv/dr − v/r on a uniform grid (second-order central differences)."""
    h = r[1] - r[0]
    return np.gradient(v, h, axis=axis) - v / r


def _blocks(ds, name):
    return np.asarray(ds[name].values, float)


def velocity_name(ds, flow="disp"):
    """The per-block velocity variable ``flow`` selects in ``ds`` (see the module notes)."""
    check_choice("flow", flow, FLOWS)
    if flow == "disp" and "v_theta_disp" in ds:
        return "v_theta_disp"
    return "v_theta"


def derived(r, v, srt, P):
    """(μ, I, s) from window means of v_θ, σ_rθ and P on the grid r (any leading axes)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        s = shear_rate_signed(r, v)
        return np.abs(srt) / P, np.abs(s) / np.sqrt(P), s


def radial_profiles(ds, smooth=None, stress="contact", average="area", flow="disp", n_boot=0,
                    seed=0, as_dataset=False):
    """Smoothed radial profiles with jackknife errors from an annular run Dataset.

    Returns a dict of 1-D arrays on ``r`` (restricted to the gap between the wall
    surfaces, ``R + r_wall ≤ r ≤ min(R_o) − r_wall``): ``v_theta, sigma_rr, sigma_tt,
    sigma_rt, P, tau, mu, gamma_dot, I, phi`` and ``<name>_err``; ``shear_rate`` (signed
    s) and ``I_floor``, ``creep_resolved``; per-block arrays ``<name>_blocks`` (shape
    (n_blocks, n_r)) of the linear fields ``v_theta, sigma_rt, P`` and of the per-block
    ``mu, I`` (each block on its own: noisy, for diagnostics only); with ``n_boot > 0``,
    ``mu_boot, I_boot`` (shape (n_boot, n_r)), the profiles of ``n_boot`` resamplings of
    the blocks with replacement (``numpy.random.default_rng(seed)``; give each run its own
    seed, e.g. from ``numpy.random.SeedSequence.spawn``), for the calibration's
    bootstrap; and the scalars of :func:`annular_summary` plus ``n_blocks`` and ``flow``
    (the velocity variable used).
    ``stress``: ``"contact"`` (default) or ``"total"`` (contact + kinetic);
    ``average``: ``"area"`` (default, Eq. 9) or ``"grains"`` (σ/φ).
    ``as_dataset=True``: the same as an ``xarray.Dataset`` on ``r`` (per-block arrays on
    ``block``, bootstrap replicates on ``boot``) with units (:func:`ngf.metadata.to_dataset`).
    """
    if as_dataset:
        return to_dataset(radial_profiles(ds, smooth, stress, average, flow, n_boot, seed), "r")
    check_choice("average", average, AVERAGE)
    vname = velocity_name(ds, flow)
    r = ds["r"].values
    h = r[1] - r[0]
    width = float(ds.attrs.get("cell_smooth", 1.0)) if smooth is None else float(smooth)
    sm = (lambda f: moving_average(f, h, width, axis=-1)) if width > 0 else (lambda f: f)
    R = float(ds.attrs["cell_R"])
    rw = float(ds.attrs.get("cell_wall_radius", 1.0))
    ro_min = float(np.min(ds["block_Ro"].values))
    keep = (r >= R + rw) & (r <= ro_min - rw)
    vt = sm(_blocks(ds, vname))
    srr, stt, srt = (sm(f) for f in stress_fields(ds, ("rr", "tt", "rt"), stress))
    phi = sm(_blocks(ds, "phi"))
    P = 0.5 * (srr + stt)
    linear = {"v_theta": vt, "sigma_rr": srr, "sigma_tt": stt, "sigma_rt": srt, "P": P, "phi": phi}

    def derive(m):
        mu, I, s = derived(r, m["v_theta"], m["sigma_rt"], m["P"])
        return {"tau": np.abs(m["sigma_rt"]), "mu": mu, "I": I, "gamma_dot": np.abs(s), "shear_rate": s}

    out = {"r": r[keep]}
    out.update(window_profiles(linear, derive, keep, ("sigma_rr", "sigma_tt", "sigma_rt", "P"),
                               average == "grains", ("v_theta", "sigma_rt", "P"), n_boot=n_boot, seed=seed))
    out["flow"] = vname
    out.update(annular_summary(ds))
    return out


def wall_stress_blocks(ds):
    """The inner-wall shear stress of each block, ``S_w = |T| / (R² Θ)``."""
    R = float(ds.attrs["cell_R"])
    return np.abs(ds["block_torque"].values) / (R * R * float(ds.attrs["cell_theta"]))


def annular_summary(ds):
    """S_w, μ_wall = S_w/P_w, mean outer radius and outer pressure, with block errors."""
    theta = float(ds.attrs["cell_theta"])
    Pw = float(ds.attrs.get("cell_P_w", 1.0))
    sw, sw_err = mean_err(wall_stress_blocks(ds))
    ro, ro_err = mean_err(ds["block_Ro"].values)
    po_blocks = ds["block_radial_load"].values / (ds["block_Ro"].values * theta)
    po, po_err = mean_err(po_blocks)
    return {"S_w": sw, "S_w_err": sw_err, "mu_wall": sw / Pw, "mu_wall_err": sw_err / Pw,
            "Ro_mean": ro, "Ro_err": ro_err, "P_outer": po, "P_outer_err": po_err}
