"""One kernel source, several compiled kernels.

:func:`specialise` compiles a plain Python function as a numba kernel of its own name,
optionally with some of its global names bound to other kernels (the parts it composes,
e.g. a geometry's frame and weight in :mod:`ngf.measure.cg`) or with threads
(``parallel=True``, as the time loop's phases in :mod:`ngf.dem.integrators`).  Each is its own
function object, named apart: numba's cache key is the function's name, line and source file,
not its compile flags or globals, so two kernels of one function object would share a cache
entry.
"""
from __future__ import annotations

import types

import numba as nb


def specialise(f, name, parallel=False, **bind):
    """``f`` compiled (``cache=True``) as the kernel ``name``, its globals ``bind`` replaced.

    Without ``bind`` the kernel reads ``f``'s module globals as ``f`` does; with it, a copy
    of them taken now, so the bound parts and everything ``f`` calls must be defined first."""
    glob = dict(f.__globals__, **bind) if bind else f.__globals__
    g = types.FunctionType(f.__code__, glob, name, f.__defaults__)
    g.__qualname__ = name
    g.__doc__ = f.__doc__
    return nb.njit(cache=True, parallel=parallel)(g)
