"""Atomic file output and run metadata.

Every result file is written to a temporary name in the destination folder
and renamed into place, so a reader never sees a half-written file;
:func:`jsonable` makes results JSON-ready (every layer that writes JSON uses it).
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from ngf import __version__
from ngf.errors import ParameterError


@contextlib.contextmanager
def atomic_path(path, suffix=None):
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=suffix or ".part", dir=folder)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_dataset(ds, path):
    """Write an xarray Dataset to NetCDF (h5netcdf engine) atomically."""
    with atomic_path(path, suffix=".nc.part") as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return Path(path)


def write_text(path, text):
    """Write text atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
    return Path(path)


def jsonable(x):
    """JSON-ready: numpy scalars as Python numbers, non-finite numbers as None."""
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    return x


def write_json(path, obj):
    return write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def check_writable(path, name="out"):
    """Raise ParameterError early if ``path`` cannot be written (before any work)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ParameterError(f"{name} = {str(path)!r}: is a directory, expected a file path")
    if folder.exists() and not folder.is_dir():
        raise ParameterError(f"{name} = {str(path)!r}: parent is not a directory")
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK):
        raise ParameterError(f"{name} = {str(path)!r}: folder is not writable")
    return path


def check_folder_writable(path, name="out"):
    """Raise ParameterError early if the folder ``path`` cannot be created or written."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{name} = {str(path)!r}: exists and is not a folder")
    probe = path
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK):
        raise ParameterError(f"{name} = {str(path)!r}: {str(probe)!r} is not a writable folder")
    return path


def version_attrs():
    return {"ngf_version": __version__}


#: run attributes that sweep_coords makes coordinates, with their units
SWEEP_INPUTS = {"material_mu_surf": ("1", "surface friction"), "cell_V": ("d sqrt(P_w/m)", "wall speed"),
                "cell_R": ("d", "inner-wall radius"), "cell_gap": ("d", "gap between the walls"),
                "cell_sector": ("1", "sector Θ/2π"), "seed": ("1", "random seed of the start")}


def sweep_coords(ds):
    """A run file as one member of a sweep: its scalar inputs (``mu_surf``, ``V``, ``R`` or
    ``gap``, ``sector``, ``seed``) as scalar coordinates, ``t`` as a coordinate on
    ``record``, and index coordinates on ``record``, ``block``, ``transient_block`` and
    ``grain`` (runs of different lengths are padded with NaN when concatenated).  Pass
    it as ``preprocess`` to ``xarray.open_mfdataset(files, preprocess=ngf.io.sweep_coords,
    combine="nested", concat_dim="run", join="outer")``, or map it over opened files before
    ``xarray.concat(..., dim="run", join="outer")``; a campaign's ``runs/index.csv`` says
    which file holds which run.  The data are not changed."""
    ds = ds.copy()
    coords = {}
    for key, (units, name) in SWEEP_INPUTS.items():
        if key in ds.attrs:
            coords[key.split("_", 1)[1] if key.startswith(("cell_", "material_")) else key] = (
                (), ds.attrs[key], {"units": units, "long_name": name})
    if "t" in ds.data_vars:
        ds = ds.set_coords("t")
    for dim in ("record", "block", "transient_block", "grain"):
        if dim in ds.dims and dim not in ds.indexes:
            coords[dim] = (dim, np.arange(ds.sizes[dim]), {"units": "1", "long_name": f"{dim.replace('_', ' ')} index"})
    return ds.assign_coords(coords)
