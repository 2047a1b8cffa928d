"""The cells driven by a body force (SPEC §11): planar shear under gravity, the vertical chute.

Both are the planar cell's geometry — two rough walls of touching glued grains of diameter 2d,
periodic along x, wall 1 (bottom, centres on y = 0) fixed, wall 2 (top) held at the pressure
P_w normal to itself, ``dy_top/dt = (P_meas − P_w) d / g_p`` — with a body force ``m_i g`` on
every flowing grain.  The body force is given by what statics makes of it, so that it is exact
whatever grains the seed draws: ``g`` is set from the flowing grains' total mass M.

**Planar shear under gravity** (:class:`GravityShearCell`): gravity along −y, towards the
fixed wall; the top wall is driven at V_w along x.  Statics: the shear stress is uniform,
τ = the top wall's S_w, and the pressure grows with depth, ``P(y) = P_w + ∫_y^H φ ρ_s g dy'``,
from P_w under the top wall to ``P_w + weight`` on the bottom wall: ``weight = M g / (L P_w)``
is the layer's weight per unit length in units of P_w (``g = weight P_w L / M``).  So
μ(y) = τ/P(y) is largest at the top, and the local law predicts no flow below the depth where
μ = μ_s.

**The vertical chute** (:class:`ChuteCell`): gravity along +x, the periodic direction; no wall
moves along x, the flow is driven by its weight alone.  Statics: the pressure across is uniform
and the walls carry the weight, each half of it: ``τ_w = M g / (2 L)``.  The cell is given the
walls' stress ratio ``mu_w = τ_w / P_w`` (so ``g = 2 mu_w P_w L / M``); τ(y) grows linearly from
0 at the centre to τ_w at the walls.  The local law predicts a rigid central plug of width
``W mu_s / mu_w``, and no flow at all for ``mu_w ≤ mu_s``; a chute narrow against the
cooperativity length stops flowing at a ``mu_w`` where a wide one flows (the size effect the
nonlocal model claims to capture).

The chute has no driving wall, so its protocol is in *time*: its clock speed is ``V = 1``
(d per unit time), and ``travel_steady``, ``travel_average`` and ``travel_max`` are times
[sqrt(m/P_w)], the lengths the wall of a cell with V = 1 would travel; ``cell_V = 1`` in its
files, so that every function that turns the records' times into travel works unchanged.
The mean flow from the grains' displacements needs every grain to move less than half the
period ``length`` between two snapshots; the run stops with a clear message when the fastest
grain would not (:meth:`ChuteCell.check_flow`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ngf.dem.cells.planar import WALL_RADIUS, PlanarCell, PlanarWalls, check_walls
from ngf.dem.cells.protocol import Protocol, check_protocol
from ngf.dem.health import NumericalError
from ngf.errors import check_number


def flowing_mass(st):
    """M: the total mass of the flowing grains of a state."""
    return float(np.sum(st.mass[:st.n_flow]))


@dataclass(frozen=True)
class GravityShearCell(PlanarCell):
    """Planar shear under gravity (see the module notes): the planar cell with gravity towards
    the fixed wall.  Parameters as :class:`~ngf.dem.cells.planar.PlanarCell`, and

    weight : float
        The layer's weight per unit length in units of P_w, ``M g / (L P_w)`` ≥ 0: the
        bottom wall carries ``P_w + weight``.

    The defaults (gap 60, width 20, weight 1, V = 1) put the local law's yield depth inside the
    gap with room below it: measured at μ_surf = 0.4 (μ_s = 0.25), the top wall carries
    τ = 0.37 P_w, so μ = μ_s about 28 d below the top wall, and the creep below that is resolved
    (I above its noise floor) down to about 10 d above the bottom wall, with I from 10⁻³ to
    below 10⁻⁴ (a window of 600 after a transient of 400 from rest).  The layer starts at rest.  The planar cell's bulk averages
    play no part here (``exclude`` is 0): the run is read as profiles across the gap
    (:func:`ngf.measure.gap.gap_profiles`).
    """

    V: float = 1.0
    gap: float = 60.0
    width: float = 20.0
    exclude: float = 0.0
    weight: float = 1.0

    kind = "gravity-shear"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "weight", check_number("weight", self.weight, 0.0, 1e3))

    def initial_vx(self, y):
        """The layer starts at rest (the planar cell's linear profile would put momentum into
        the whole gap that only a long transient takes out through the fixed wall: measured at
        μ_surf = 0.4, after a travel of 100 the bottom wall still carried 1.6 times the top
        wall's shear)."""
        return np.zeros_like(y)

    def gravity(self, st):
        """The body acceleration (g_x, g_y) on the flowing grains of state ``st``."""
        return 0.0, -self.weight * self.P_w * self.width / flowing_mass(st)

    def growth_pressure(self):
        """The mean pressure of the settled layer, P_w + weight/2 (the loose start's growth
        stops below it; the planar cell's P_w would stop it half-grown under its own weight)."""
        return self.P_w + 0.5 * self.weight


@dataclass(frozen=True)
class ChuteCell(PlanarWalls, Protocol):
    """The vertical chute (see the module notes): two fixed rough walls a distance ``W`` apart,
    gravity along the periodic direction x, the top wall held at P_w normal to itself.

    Parameters
    ----------
    W : float
        Distance between the walls' tangent lines [d] (the chute's width), in [4, 10⁴].
    length : float
        Period along the flow [d], in [8, 10⁵].
    mu_w : float
        The walls' stress ratio τ_w / P_w that gravity imposes (≥ 0; 0: no gravity):
        ``g = 2 mu_w P_w length / M``.
    dy : float
        As for :class:`~ngf.dem.cells.planar.PlanarCell`.
    travel_steady, travel_average, n_snapshots, n_blocks, gp, P_w, packing, grow_fraction,
    grow_time, steady, travel_max, start
        The protocol (keyword-only): :class:`~ngf.dem.cells.protocol.Protocol`, its lengths as
        times [sqrt(m/P_w)] (the clock speed is 1: module notes); ``travel_steady`` 200 by default.
    """

    W: float = 40.0
    length: float = 20.0
    mu_w: float = 0.35
    dy: float = 0.1
    travel_steady: float = field(default=200.0, kw_only=True)

    kind = "chute"
    SIZE_KEYS = ("length", "W")
    #: the protocol's clock: travel = V t (the chute has no driving wall)
    V = 1.0
    #: the fastest grain may move at most this fraction of the period between two snapshots
    FLOW_LIMIT = 0.4

    def __post_init__(self):
        def c(name, *a, **k):
            object.__setattr__(self, name, check_number(name, getattr(self, name), *a, **k))

        c("W", 4.0, 10000.0)
        c("length", 8.0, 100000.0)
        c("mu_w", 0.0, 10.0)
        check_walls(self)
        check_protocol(self, self.length)

    # the planar geometry's names (PlanarWalls)
    @property
    def gap(self):
        return self.W

    @property
    def width(self):
        return self.length

    @property
    def wall_speed(self):
        return 0.0

    def initial_vx(self, y):
        return np.zeros_like(y)

    def as_attrs(self, prefix="cell_"):
        a = {prefix + k: (int(v) if isinstance(v, bool) else v) for k, v in asdict(self).items()}
        a.update({prefix + "kind": self.kind, prefix + "wall_radius": WALL_RADIUS, prefix + "V": self.V,
                  # the planar names, for the readers the cells share
                  prefix + "gap": self.W, prefix + "width": self.length})
        return a

    def gravity(self, st):
        """The body acceleration (g_x, g_y) on the flowing grains of state ``st``."""
        return 2.0 * self.mu_w * self.P_w * self.length / flowing_mass(st), 0.0

    def check_flow(self, st, dt_snap):
        """Raise NumericalError when the fastest flowing grain moves more than ``FLOW_LIMIT``
        of the period in ``dt_snap`` (the displacement flow would fold it back)."""
        vmax = float(np.max(np.abs(st.vx[:st.n_flow]))) if st.n_flow else 0.0
        if vmax * dt_snap > self.FLOW_LIMIT * self.length:
            need = int(math.ceil(vmax * self.travel_average / (self.FLOW_LIMIT * self.length)))
            raise NumericalError(f"the chute flows at up to {vmax:.3g} d per unit time: between two snapshots "
                                 f"({dt_snap:.3g}) a grain moves more than {self.FLOW_LIMIT:g} of the length "
                                 f"{self.length:g}, and its mean flow cannot be measured; raise n_snapshots "
                                 f"(at least {need}) or the length, or lower mu_w")
