"""Input validation shared by every layer.

Every public entry point validates its parameters on entry and raises
:class:`ParameterError` with one line naming the parameter, its value and the
allowed range.  The command line turns it into that line on stderr and exit
status 2.
"""
from __future__ import annotations

import math


class ParameterError(ValueError):
    """A parameter is outside its allowed range (message: one line)."""


def _fmt(value):
    if isinstance(value, float):
        return repr(value)
    return repr(value)


def check_number(name, value, lo=None, hi=None, *, lo_open=False, hi_open=False,
                 integer=False):
    """Return ``value`` as float (or int) if it is finite and within range.

    ``lo``/``hi`` are inclusive unless ``lo_open``/``hi_open``.
    """
    if isinstance(value, bool):
        raise ParameterError(f"{name} = {value!r}: expected a number")
    try:
        x = int(value) if integer else float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {_fmt(value)}: expected {'an integer' if integer else 'a number'}") from None
    if integer and float(value) != x:
        raise ParameterError(f"{name} = {_fmt(value)}: expected an integer")
    if not integer and not math.isfinite(x):
        raise ParameterError(f"{name} = {_fmt(value)}: must be finite")
    lo_s = "(" if lo_open else "["
    hi_s = ")" if hi_open else "]"
    rng = f"{lo_s}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{hi_s}"
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise ParameterError(f"{name} = {_fmt(value)}: allowed range is {rng}")
    if hi is not None and (x > hi or (hi_open and x == hi)):
        raise ParameterError(f"{name} = {_fmt(value)}: allowed range is {rng}")
    return x


def check_choice(name, value, choices):
    """Return ``value`` if it is one of ``choices``."""
    if value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ParameterError(f"{name} = {value!r}: allowed values are {allowed}")
    return value
