"""Profiles from the blocks of a window: what the radial and the gap profiles share.

From per-block profiles of the *linear* fields (velocity, stresses, packing fraction) on a
grid, :func:`window_profiles` takes the window means over the blocks and only from them the
derived profiles (μ, I, the shear rate: a function of the cell's geometry), their
delete-one-block jackknife errors, the noise floor of I and, on request, bootstrap replicates of
μ and I.  See :mod:`ngf.measure.radial` for why the derived profiles come from the means.
"""
from __future__ import annotations

import warnings

import numpy as np

from ngf.measure.bulk import Z_FLOOR, jackknife  # noqa: F401  (Z_FLOOR: public here too)


def per_grain_area(fields, stress_keys):
    """``fields`` with the stresses ``stress_keys`` divided by the packing fraction ``phi``
    (the stress per unit area of the grains, σ/φ; NaN where φ = 0)."""
    out = dict(fields)
    with np.errstate(invalid="ignore", divide="ignore"):
        ph = np.where(fields["phi"] > 0, fields["phi"], np.nan)
        for k in stress_keys:
            out[k] = fields[k] / ph
    return out


def window_profiles(linear, derive, keep, stress_keys, grains, block_keys, *, n_boot=0, seed=0):
    """Window profiles, errors, noise floor, per-block and bootstrap profiles.

    Parameters
    ----------
    linear : dict of ndarray, shape (n_blocks, n_grid)
        The block profiles of the linear fields (smoothed), ``phi`` and ``P`` among them.
    derive : callable
        ``derive(m)`` → dict of the derived profiles (``tau, mu, I, gamma_dot, shear_rate``)
        from profiles ``m`` of the linear fields, with any leading axes.
    keep : ndarray of bool, shape (n_grid,)
        The grid points returned (between the walls' surfaces).
    stress_keys : tuple of str
        The stresses divided by φ with ``grains`` (the window's stress over the window's φ).
    grains : bool
        The stress per unit area of the grains (σ/φ) instead of per unit area.
    block_keys : tuple of str
        The linear fields whose per-block profiles are returned (``<name>_blocks``), beside
        the per-block ``mu`` and ``I`` (each block on its own: noisy, for diagnostics).
    n_boot, seed : int
        Bootstrap replicates ``mu_boot, I_boot`` (shape (n_boot, n_kept)) of the blocks
        resampled with replacement (``numpy.random.default_rng(seed)``).

    Returns
    -------
    dict: every window profile and its ``<name>_err`` on the kept points, ``I_floor`` (the
    noise floor of I, ``Z_FLOOR`` standard errors of the shear rate over sqrt(P)),
    ``creep_resolved`` (I finite and above its floor), the per-block and bootstrap profiles.
    """
    nb = next(iter(linear.values())).shape[0]
    profiles = _window_means(linear, derive, stress_keys, grains)
    out = _window_and_errors(profiles, nb, keep)
    out.update(_block_profiles(linear, derive, keep, stress_keys, grains, block_keys))
    if n_boot > 0:
        out.update(_bootstrap(profiles, nb, keep, n_boot, seed))
    out["n_blocks"] = int(nb)
    return out


def _window_means(linear, derive, stress_keys, grains):
    """``profiles(sel)``: every profile from the window means of ``linear`` over the blocks
    ``sel`` (an index array), the derived ones (``derive``) only from those means."""
    def profiles(sel):
        """Every profile from the window means over the blocks ``sel`` (an index array)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            m = {k: np.nanmean(f[sel], axis=0) for k, f in linear.items()}
            if grains:       # the window's stress over the window's packing fraction
                m = per_grain_area(m, stress_keys)
        m.update(derive(m))
        return m

    return profiles


def _window_and_errors(profiles, nb, keep):
    """The window's profiles over all ``nb`` blocks and their ``<name>_err`` (delete-one-block
    jackknife) on the ``keep`` points, the noise floor ``I_floor`` and ``creep_resolved``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # all-NaN columns outside the packing
        full = profiles(np.arange(nb))
        err = jackknife(profiles, nb)
    out = {}
    for k, f in full.items():
        out[k] = f[keep]
        if k in err:
            out[k + "_err"] = err[k][keep]
    with np.errstate(invalid="ignore", divide="ignore"):
        out["I_floor"] = Z_FLOOR * out["shear_rate_err"] / np.sqrt(out["P"])
    out["creep_resolved"] = np.isfinite(out["I"]) & (out["I"] > out["I_floor"])
    return out


def _block_profiles(linear, derive, keep, stress_keys, grains, block_keys):
    """``<name>_blocks``: the per-block profiles of the linear fields ``block_keys`` and of
    ``mu`` and ``I`` (each block on its own), on the ``keep`` points."""
    blocks = per_grain_area(linear, stress_keys) if grains else linear
    with np.errstate(invalid="ignore", divide="ignore"):
        d = derive(blocks)
    out = {}
    for k, f in [(k, blocks[k]) for k in block_keys] + [("mu", d["mu"]), ("I", d["I"])]:
        out[k + "_blocks"] = f[:, keep]
    return out


def _bootstrap(profiles, nb, keep, n_boot, seed):
    """``mu_boot, I_boot``: ``n_boot`` window profiles of μ and I (on the ``keep`` points) of
    the ``nb`` blocks resampled with replacement (``numpy.random.default_rng(seed)``)."""
    rng = np.random.default_rng(seed)
    mb, ib = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for _ in range(int(n_boot)):
            p = profiles(rng.integers(0, nb, nb))
            mb.append(p["mu"][keep])
            ib.append(p["I"][keep])
    return {"mu_boot": np.array(mb), "I_boot": np.array(ib)}
