# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # From grains to the nonlocal amplitude A, in Python
#
# A small version of the paper's pipeline, end to end in about a minute on a laptop:
#
# 1. planar shear runs at four wall speeds → the local law μ_loc(I) (Eq. 5);
# 2. one annular shear run → its radial profiles of μ and I;
# 3. the NGF model with the fitted law → the calibration of A against the annulus.
#
# The cells here are tiny and the runs short, so the numbers are **not** physics: the study's
# runs are ~100× longer and larger (`ngf reproduce`, docs/campaigns.md). Open this file as a
# notebook with jupytext (`jupytext --to notebook calibrate_A.py`), or run it as a script.
# Units: grain diameter d = 1, grain mass m = 1, wall pressure P_w = 1.

# %%
import os

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt
import numpy as np

import ngf
from ngf.calibrate import fit_A, point_of_run, profile_of_run
from ngf.dem import AnnularCell, PlanarCell, run
from ngf.rheology import LocalRheology

material = ngf.Material(mu_surf=0.4)          # e = 0.1, polydispersity 0.2: the paper's grains
short = dict(travel_steady=4.0, travel_average=4.0, n_snapshots=16, n_blocks=4)

# %% [markdown]
# ## 1. Planar shear: the local law
# Each run returns an `xarray.Dataset` (the same as the file `ngf dem planar` writes).
# `point_of_run` gives its bulk (μ, I) with block errors and whether its window is steady.

# %%
points = []
for V in (0.5, 1.0, 2.0, 4.0):
    ds = run(PlanarCell(V=V, gap=10.0, width=10.0, exclude=2.0, **short), material, seed=1)
    points.append(point_of_run(ds))
    print(f"V = {V:g}: I = {points[-1]['I']:.3g} ± {points[-1]['I_err']:.1g}, "
          f"mu = {points[-1]['mu']:.3f} ± {points[-1]['mu_err']:.3f}, steady: {points[-1]['steady']}")

I = np.array([p["I"] for p in points])
mu = np.array([p["mu"] for p in points])
# Four short runs do not determine Eq. 5's four parameters: the fit says so in an
# UndeterminedParameterWarning (the curve over the points is determined, its parameters are
# not). The study preset's eight planar runs down to I ~ 7e-4 are what pin them.
local = LocalRheology.fit(I, mu, sigma=np.array([p["mu_err"] for p in points]))
print(local, local.stderr)

# %% [markdown]
# ## 2. An annulus: radial profiles
# `radial_profiles(..., as_dataset=True)` gives the coarse-grained fields on `r` with units;
# `profile_of_run` the calibration input that `fit_A` takes (points 2 d from the walls,
# with bootstrap replicates over the blocks).

# %%
from ngf.measure import radial_profiles

ann = run(AnnularCell(R=10.0, sector=0.25, V=1.0, travel_steady=20.0, travel_average=10.0,
                      n_snapshots=16, n_blocks=4), material, seed=1)
fields = radial_profiles(ann, as_dataset=True)
print(fields[["v_theta", "mu", "I"]])
profile = profile_of_run(ann, n_boot=20)

# %% [markdown]
# ## 3. NGF and the calibration of A

# %%
cal = fit_A(local, [profile], n_boot=20, seed=0)
verdict = cal.assess(steady=[("the annulus", bool(ann["steady"]))])
print(verdict["summary"])

from ngf.continuum import solve_annular

sol = solve_annular(R=profile["R"], Ro=profile["Ro"], mu_wall=profile["mu_wall"], rheology=local,
                    A=cal.A if np.isfinite(cal.A) else 1.0)
ngf_profile = sol.to_xarray()            # the NGF solution as a Dataset with units

fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
Ig = np.logspace(-4, 0, 200)
a.plot(I, mu, "ks", label="planar DEM")
a.plot(Ig, local.mu(Ig), "k-", lw=1, label=r"$\mu_{loc}(I)$")
a.plot(profile["I"], profile["mu"], ".", label="annulus DEM")
a.plot(sol.I[sol.I > 1e-6], sol.mu[sol.I > 1e-6], "-", label=f"NGF, A = {sol.info['A']:.2f}")
a.set_xscale("log")
a.set_xlabel("inertial number $I$")
a.set_ylabel(r"stress ratio $\mu$")
a.legend(fontsize=7)
b.plot(fields["r"] - profile["R"], fields["v_theta"], label="DEM")
b.plot(ngf_profile["r"] - profile["R"], ngf_profile["v"], "--", label="NGF")
b.set_xlabel("$r - R$ [$d$]")
b.set_ylabel(r"$v_\theta$ [$d\sqrt{P_w/m}$]")
b.legend(fontsize=7)
fig.tight_layout()
fig.savefig("calibrate_A.png", dpi=120)
