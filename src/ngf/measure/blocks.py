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

from ngf.errors import ParameterError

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
    """A run-like Dataset whose window is the blocks ``first … first + n − 1`` of
    :func:`all_blocks` (default n: the run's n_blocks; ``first`` may be negative, from the
    end) and whose transient record is every block before them — what the run would have
    written had its window started there.  Every function of :mod:`ngf.measure`, the
    stationarity test included, takes it like a run file."""
    import xarray as xr

    allb = all_blocks(ds)
    nb = allb.sizes["block"]
    n = int(ds.attrs["cell_n_blocks"]) if n is None else int(n)
    first = first + nb if first < 0 else first
    if not (0 <= first and first + n <= nb):
        raise ParameterError(f"blocks {first}..{first + n - 1}: the run holds blocks 0..{nb - 1}")
    names = _block_vars(allb)
    win = allb.isel(block=slice(first, first + n))
    if first > 0:
        before = allb[names].isel(block=slice(0, first))
        before = before.rename({v: PREFIX + v for v in names}).rename_dims({"block": "transient_block"})
        win = xr.merge([win, before], combine_attrs="override")
    win.attrs = dict(ds.attrs)
    win.attrs["cell_n_blocks"] = n
    win.attrs["window_start_travel"] = float(block_start_travel(win)[0])
    return win


def rebin(ds, k):
    """The window of ``ds`` (its ``block`` variables) merged into ``k`` batches of consecutive
    blocks (the earliest blocks left over when they do not divide evenly are dropped):
    profiles and loads are the means of equally long blocks, durations and snapshot counts
    add up, end times are the last block's.  For error bars from batches long enough to be
    independent where the blocks are not."""
    import xarray as xr

    nb = ds.sizes["block"]
    if not (1 <= k <= nb):
        raise ParameterError(f"k = {k!r}: allowed range is [1, {nb}] (the window's blocks)")
    m = nb // k
    src = ds.isel(block=slice(nb - k * m, nb))
    out = src.drop_vars(_block_vars(src)).drop_dims("block", errors="ignore")
    data = {}
    for v in _block_vars(src):
        a = src[v].values
        a = a.reshape((k, m) + a.shape[1:])
        if v in ("block_duration", "block_snapshots"):
            b = a.sum(axis=1)
        elif v in ("block_time_end", "block_travel_end"):
            b = a[:, -1]
        elif np.issubdtype(a.dtype, np.floating):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)     # all-NaN columns (no grain there)
                b = np.nanmean(a, axis=1)
        else:
            b = a[:, -1]
        data[v] = (src[v].dims, b, src[v].attrs)
    out = xr.merge([out, xr.Dataset(data, coords={c: src[c] for c in src[list(data)].coords if c != "block"})],
                   combine_attrs="override")
    out.attrs = dict(ds.attrs)
    out.attrs["cell_n_blocks"] = k
    out.attrs["window_start_travel"] = float(block_start_travel(out)[0])
    return out


def block_start_travel(ds):
    """Wall travel [d] at the start of each block on ``block``."""
    V = float(ds.attrs["cell_V"])
    return (ds["block_time_end"].values - ds["block_duration"].values) * V


def growth_end_time(ds):
    """Time at which the grains reached full size (0 if the file does not say)."""
    return float(ds.attrs.get("growth_end_step", 0)) * float(ds.attrs.get("dt", 0.0))
