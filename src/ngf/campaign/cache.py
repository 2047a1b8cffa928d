"""The content-addressed run cache.

Each DEM run of a campaign is named by a hash of its full parameter set (kind,
material, cell, seed, integrator, Δt fraction, skin and the engine revision):
``runs/<kind>-<hash>.nc``.  A file counts as a result only if it opens, carries
the same hash and its data checksum matches; anything else is treated as
missing and rerun (a half-written, truncated or edited file is never used).
Writes go through a temporary file and a rename.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from ngf.dem.revision import ENGINE_REVISION
from ngf.io import write_text


def canonical(spec):
    return json.dumps(spec, sort_keys=True, separators=(",", ":"))


def run_hash(spec):
    h = hashlib.sha256((canonical(spec) + f"|engine={ENGINE_REVISION}").encode())
    return h.hexdigest()[:20]


def run_path(folder, spec):
    return Path(folder) / "runs" / f"{spec['kind']}-{run_hash(spec)}.nc"


def data_checksum(ds):
    """SHA-256 over every data variable and coordinate (name, dtype, shape, bytes)."""
    h = hashlib.sha256()
    for name in sorted(list(ds.data_vars) + list(ds.coords)):
        a = np.ascontiguousarray(ds[name].values)
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def seal(ds, spec):
    """Attach the run hash, its specification and the data checksum to a Dataset."""
    ds.attrs["run_hash"] = run_hash(spec)
    ds.attrs["run_spec"] = canonical(spec)
    ds.attrs["data_sha256"] = data_checksum(ds)
    return ds


def load_verified(path, spec=None):
    """Open a run file and return it (loaded) if it is a complete, intact result, else None."""
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        return None
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except Exception:
        return None
    a = ds.attrs
    if "data_sha256" not in a or "run_hash" not in a:
        return None
    if spec is not None and a["run_hash"] != run_hash(spec):
        return None
    if data_checksum(ds) != a["data_sha256"]:
        return None
    return ds


#: the columns of runs/index.csv
INDEX_COLUMNS = ("file", "kind", "mu_surf", "V", "R", "sector", "gap", "width", "travel_steady",
                 "travel_average", "steady", "start", "seed", "done")


def write_index(specs, folder):
    """``folder/runs/index.csv``: one row per run of the campaign, its file and parameters
    (and whether its file is there), so that a sweep can be opened by parameter."""
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(INDEX_COLUMNS)
    for s in specs:
        c = s["cell"]
        path = run_path(folder, s)
        w.writerow([path.name, s["kind"], s["material"]["mu_surf"], c.get("V", ""), c.get("R", ""),
                    c.get("sector", ""), c.get("gap", ""), c.get("width", ""), c.get("travel_steady", ""),
                    c.get("travel_average", ""), c.get("steady", "fixed"), c.get("start", "loose"), s["seed"],
                    path.is_file()])
    return write_text(Path(folder) / "runs" / "index.csv", buf.getvalue())
