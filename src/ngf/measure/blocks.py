"""The blocks of a run file: the window's, the transient's, and any stretch of them.

A run file keeps the averaging window's blocks on the dimension ``block`` and the blocks
recorded during the transient on ``transient_block`` (the same variables, prefixed
``transient_``).  :func:`all_blocks` puts them together in time order, and
:func:`window_of` cuts any stretch of consecutive blocks out of them as a Dataset that
every function of :mod:`ngf.measure` accepts like a run file — to analyse a later or
earlier window than the run's own (how A depends on the transient, for instance).
"""
from __future__ import annotations

import numpy as np

PREFIX = "transient_"


def _block_vars(ds):
    return [v for v in ds.data_vars if ds[v].dims[:1] == ("block",)]


def all_blocks(ds):
    """Every block of the run, transient first, on ``block``; other variables and attrs kept."""
    import xarray as xr

    names = _block_vars(ds)
    if "transient_block" not in ds.dims:
        return ds
    tr = ds[[PREFIX + n for n in names if PREFIX + n in ds]]
    tr = tr.rename({PREFIX + n: n for n in names if PREFIX + n in ds}).rename_dims({"transient_block": "block"})
    for n in tr.data_vars:
        tr[n] = tr[n].astype(ds[n].dtype)
    both = xr.concat([tr, ds[names]], dim="block", data_vars="all", coords="minimal", compat="override")
    rest = ds.drop_vars(names + [PREFIX + n for n in names if PREFIX + n in ds])
    rest = rest.drop_dims([d for d in ("block", "transient_block") if d in rest.dims])
    out = xr.merge([rest, both], combine_attrs="override")
    out.attrs = dict(ds.attrs)
    return out


def window_of(ds, first, n=None):
    """The blocks ``first … first + n − 1`` of :func:`all_blocks` (default n: the run's n_blocks)
    as a run-like Dataset; ``first`` may be negative (from the end)."""
    allb = all_blocks(ds)
    nb = allb.sizes["block"]
    n = int(ds.attrs["cell_n_blocks"]) if n is None else int(n)
    first = first + nb if first < 0 else first
    if not (0 <= first and first + n <= nb):
        from ngf.errors import ParameterError

        raise ParameterError(f"blocks {first}..{first + n - 1}: the run holds blocks 0..{nb - 1}")
    out = allb.isel(block=slice(first, first + n))
    out.attrs["window_start_travel"] = float(block_start_travel(out)[0])
    return out


def block_start_travel(ds):
    """Wall travel [d] at the start of each block on ``block``."""
    V = float(ds.attrs["cell_V"])
    return (ds["block_time_end"].values - ds["block_duration"].values) * V


def growth_end_time(ds):
    """Time at which the grains reached full size (0 if the file does not say)."""
    return float(ds.attrs.get("growth_end_step", 0)) * float(ds.attrs.get("dt", 0.0))
