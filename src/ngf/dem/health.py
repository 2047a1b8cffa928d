"""Numerical health of a running simulation: cheap checks, clear stops.

:func:`check` is called by the run loop between compiled chunks of steps (at
every record and snapshot, i.e. a few hundred times per run); it costs O(N)
numpy work.  A failed check raises :class:`NumericalError` naming the step,
the grain and the quantity, instead of letting a broken run write results.
:func:`check_time_step` runs once at the start.

Checks and thresholds:

* non-finite position, velocity or spin of any grain;
* an overlap larger than ``MAX_OVERLAP`` (5 %) of the pair's mean diameter —
  with k_n/P_w = 1e4 a sheared dense packing has overlaps near 1e-4 d;
* a flowing grain outside the cell (planar: below the bottom wall centres or
  above the top wall; annular: inside the inner wall circle or beyond the
  outer wall);
* a runaway wall: the controlled wall beyond ``WALL_RUNAWAY`` (3×) its initial
  distance from the fixed wall, or closer than 2 d to it;
* a time step above a fifth of the shortest undamped contact time of the
  lightest pair, π sqrt(m_eff,min / k_n).
"""
from __future__ import annotations

import math

import numpy as np

from ngf.errors import ParameterError
from ngf.periodic import GEOM_PLANAR, P_L

MAX_OVERLAP = 0.05
WALL_RUNAWAY = 3.0


class NumericalError(RuntimeError):
    """The simulation has become unphysical; the message says where and how."""


def check_time_step(sim):
    """Refuse a time step too large for the stiffness (a ParameterError: it is bad input)."""
    st = sim.st
    flow = st.body == 0
    m = st.mass[flow]
    if m.size == 0:
        return
    m_sorted = np.sort(m)
    m_eff = m_sorted[0] * m_sorted[1] / (m_sorted[0] + m_sorted[1]) if m.size > 1 else m_sorted[0]
    tau = math.pi * math.sqrt(m_eff / sim.material.kn)
    if sim.dt > tau / 5:
        raise ParameterError(f"dt = {sim.dt:.3g}: too large for the stiffness (k_n = {sim.material.kn:g}); "
                             f"the lightest pair's contact time is {tau:.3g}, dt must stay below {tau / 5:.3g}")


def check(sim, initial_wall):
    """Raise NumericalError if the state is broken. ``initial_wall`` is the wall position at the start."""
    st, nl, cell = sim.st, sim.nl, sim.cell
    step = sim.step
    for name in ("x", "y", "vx", "vy", "w"):
        a = getattr(st, name)
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.argmax(bad))
            raise NumericalError(f"step {step}: grain {i} has a non-finite {name} ({a[i]!r})")
    # overlaps of touching pairs
    n = nl.npairs
    if n:
        rows = nl.row[:n]
        b = nl.nbr[:n]
        dx = st.x[rows] - st.x[b]
        dy = st.y[rows] - st.y[b]
        s = nl.img[:n]
        if cell.geom == GEOM_PLANAR:
            dx = dx - s * sim.p[P_L]
        else:
            ang = s * (2 * math.pi * cell.sector)
            xb = np.cos(ang) * st.x[b] - np.sin(ang) * st.y[b]
            yb = np.sin(ang) * st.x[b] + np.cos(ang) * st.y[b]
            dx = st.x[rows] - xb
            dy = st.y[rows] - yb
        dist = np.hypot(dx, dy)
        rs = st.rad[rows] + st.rad[b]
        frac = (rs - dist) / rs
        k = int(np.argmax(frac))
        if frac[k] > MAX_OVERLAP:
            raise NumericalError(f"step {step}: grains {int(rows[k])} and {int(b[k])} overlap by "
                                 f"{frac[k]:.1%} of their mean diameter (limit {MAX_OVERLAP:.0%}): "
                                 f"the time step is too large or the pressure too high")
    nf = st.n_flow
    if cell.across is None:
        return
    wall = cell.wall_position(sim.W)
    base = cell.wall_base
    coord = cell.across(st.x[:nf], st.y[:nf])
    out = (coord < base) | (coord > wall)
    if out.any():
        i = int(np.argmax(out))
        raise NumericalError(f"step {step}: grain {i} is outside the cell (at {coord[i]:.4g}, "
                             f"the controlled wall at {wall:.4g})")
    gap0 = initial_wall - base
    gap = wall - base
    if not math.isfinite(gap) or gap > WALL_RUNAWAY * gap0 or gap < 2.0:
        raise NumericalError(f"step {step}: the controlled wall ran away (at {wall:.4g}, started at "
                                 f"{initial_wall:.4g})")
