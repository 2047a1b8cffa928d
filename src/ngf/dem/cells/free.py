"""A cell without walls: periodic along x with period L, open along y.

For tests and benchmarks of the bare engine (collisions, conservation laws,
the neighbour list against the all-pairs oracle).  Build the state yourself
with :func:`free_state` and pass it to :class:`ngf.dem.Simulation`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ngf.dem.contact import GEOM_PLANAR
from ngf.dem.state import State
from ngf.dem.walls import N_W, N_WP, WP_D, WP_GP, WP_L
from ngf.errors import ParameterError


@dataclass(frozen=True)
class FreeCell:
    L: float = 1.0e6
    kind = "free"
    geom = GEOM_PLANAR
    P_w = 1.0
    sorts = False      # the engine's tests follow grains by index
    across = None      # no walls: nothing to escape from

    def area(self, W):
        return None

    def dump_period(self):
        return None

    def check_engine(self, material, skin):
        if self.L <= 2 * (1 + material.polydispersity + skin):
            raise ParameterError(f"L = {self.L!r}: must exceed twice the neighbour cut-off")

    def period(self):
        return self.L, 0.0

    def wrap(self, st, W):
        np.mod(st.x, self.L, out=st.x)

    def as_attrs(self, prefix="cell_"):
        return {prefix + "kind": self.kind, prefix + "L": self.L}


def free_state(x, y, vx, vy, w, radius, mass=None, L=1.0e6):
    """State of flowing grains only, plus the (unused) wall arrays."""
    x = np.asarray(x, float)
    n = x.shape[0]
    radius = np.asarray(radius, float)
    if mass is None:
        mass = (2 * radius) ** 2
    st = State(x=x.copy(), y=np.asarray(y, float).copy(), vx=np.asarray(vx, float).copy(),
               vy=np.asarray(vy, float).copy(), w=np.asarray(w, float).copy(), rad=radius.copy(),
               rad_final=radius.copy(), mass=np.asarray(mass, float).copy(),
               body=np.zeros(n, np.int64), ranges=np.array([n, n, n], np.int64))
    W = np.zeros(N_W)
    wp = np.zeros(N_WP)
    wp[WP_L] = L
    wp[WP_GP] = 1.0
    wp[WP_D] = 1.0
    return st, (W, wp)
