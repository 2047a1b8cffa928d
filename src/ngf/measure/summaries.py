"""The summary scalars of a run file, computed from its window's blocks.

:func:`add_summaries` is called by the engine's recorder when a run's window is complete
(:class:`ngf.dem.output.RunRecorder`); it uses only the run file's variables, so it works the
same on a file read back.
"""
from __future__ import annotations

import json

import numpy as np

from ngf.measure.bulk import planar_bulk
from ngf.measure.gap import gap_summary
from ngf.measure.radial import annular_summary
from ngf.measure import stationarity as measure_stationarity   # called through the module: a patch of it reaches here


def add_summaries(ds):
    """The summary scalars of a run file (its cell's bulk or wall values, with block errors)
    and the stationarity test of its window (attribute ``stationarity``, JSON; ``steady``)."""
    test = measure_stationarity.stationarity(ds)
    ds.attrs["stationarity"] = json.dumps(test, allow_nan=True)
    ds["steady"] = ((), np.int8(test["steady"]), {"long_name": "1: the window passed the stationarity test "
                                                  "(ngf.measure.stationarity), 0: a monitored quantity drifts"})
    if ds.attrs["cell_kind"] == "annular":
        for k, v in annular_summary(ds).items():
            ds[k] = ((), v)
        return
    if ds.attrs["cell_kind"] in ("gravity-shear", "chute"):
        for k, v in gap_summary(ds).items():
            ds[k] = ((), v)
        return
    bulk = planar_bulk(ds)
    for k in ("mu", "I", "P", "tau", "gamma_dot", "phi"):
        ds[f"bulk_{k}"] = ((), bulk[k])
        ds[f"bulk_{k}_err"] = ((), bulk[k + "_err"])
    total = planar_bulk(ds, stress="total")
    for k in ("mu", "I", "P", "tau"):
        ds[f"bulk_{k}_total"] = ((), total[k], {"long_name": f"bulk {k} of the contact + kinetic stress"})
        ds[f"bulk_{k}_total_err"] = ((), total[k + "_err"])
    grains = planar_bulk(ds, average="grains")
    for k in ("I", "P"):
        ds[f"bulk_{k}_grains"] = ((), grains[k], {"long_name": f"bulk {k} of the contact stress per unit grain area (σ/φ)"})
        ds[f"bulk_{k}_grains_err"] = ((), grains[k + "_err"])
    fx, fy = ds["block_wall_shear_force"].values, ds["block_wall_normal_force"].values
    if np.isfinite(fx).all() and np.isfinite(fy).all():
        w = ds["block_duration"].values
        mu_b = np.abs(fx) / fy
        ds["wall_mu"] = ((), float(abs(np.sum(w * fx)) / np.sum(w * fy)),
                         {"long_name": "top-wall shear over normal load, time means over the window"})
        ds["wall_mu_err"] = ((), float(mu_b.std(ddof=1) / np.sqrt(mu_b.size)) if mu_b.size > 1 else float("nan"))
