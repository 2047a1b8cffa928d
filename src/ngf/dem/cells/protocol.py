"""The checks of the run protocol that both shear cells share (SPEC §5).

``steady``: ``"fixed"`` (the paper's protocol: the window starts after the wall has
travelled ``travel_steady``) or ``"test"`` (the same, then the transient is extended by half
a window at a time while the window fails the stationarity test of
:func:`ngf.measure.stationarity`, until the wall has travelled ``travel_max`` in all).
"""
from __future__ import annotations

from ngf.errors import ParameterError, check_choice, check_number

STEADY = ("fixed", "test")


def check_protocol(cell, period):
    """Validate the protocol fields of ``cell`` (a frozen dataclass; fields set in place).

    ``period`` [d]: the shortest length of the periodic direction the wall moves along
    (the planar width, the inner arc of the sector): the mean flow is measured from the
    grains' displacements between snapshots, unwrapped across the seam, so the wall must
    travel less than half of it between two snapshots.
    """
    def c(name, *a, **k):
        object.__setattr__(cell, name, check_number(name, getattr(cell, name), *a, **k))

    c("travel_steady", 0.0, 1e7)
    c("travel_average", 0.0, 1e7, lo_open=True)
    c("n_snapshots", 2, 10**6, integer=True)
    c("n_blocks", 2, 1000, integer=True)
    check_choice("steady", cell.steady, STEADY)
    c("travel_max", 0.0, 1e8)
    if cell.n_snapshots < cell.n_blocks or cell.n_snapshots % cell.n_blocks:
        raise ParameterError(f"n_snapshots = {cell.n_snapshots}: must be a multiple of n_blocks = {cell.n_blocks}")
    step = cell.travel_average / cell.n_snapshots
    if step >= 0.5 * period:
        lo = int(2 * cell.travel_average / period) + 1
        raise ParameterError(f"n_snapshots = {cell.n_snapshots}: the wall travels {step:.3g} d between snapshots, "
                             f"at least half the period ({period:.3g} d); allowed: n_snapshots ≥ {lo}")
    if cell.steady == "test" and cell.travel_max < cell.travel_steady + cell.travel_average:
        raise ParameterError(f"travel_max = {cell.travel_max!r}: with steady = 'test' it must be at least "
                             f"travel_steady + travel_average = {cell.travel_steady + cell.travel_average:g}")
