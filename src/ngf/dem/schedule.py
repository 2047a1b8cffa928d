"""The steps of a run's protocol: the transient, the window, the records and snapshots, the
blocks, the growth of the radii and the extensions of the transient (:func:`schedule`)."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Schedule:
    """The steps of a run's protocol (:func:`schedule`); every field a step count."""
    n_steady: int          # the transient (the window starts here)
    interval: int          # steps between records and between snapshots
    n_total: int           # the end of the window
    n_grow: int            # the preparation's growth of the radii (0: none)
    per_block: int         # snapshots per block
    block_steps: int       # steps per block
    sample_start: int      # sampling starts (the first whole block inside the transient)
    window_start: int      # = n_steady
    extend_steps: int      # an extension of the transient (steady = "test")
    n_max: int             # the latest end, at travel_max

    def fields(self):
        """The schedule as named fields (a checkpoint's)."""
        return asdict(self)

    @classmethod
    def from_fields(cls, f):
        """The schedule of :meth:`fields` ``f`` (also a format-1 checkpoint's dict)."""
        return cls(**{k: int(v) for k, v in f.items()})


def schedule(cell, dt):
    """Steps of the protocol for a cell and Δt (a :class:`Schedule`).

    ``n_steady`` transient steps, then ``n_snapshots`` snapshots every ``interval`` steps
    (the window, ``n_total`` steps in all).  Snapshots are grouped in blocks of
    ``per_block``; sampling starts at ``sample_start``, the earliest step from which whole
    blocks fill the transient up to the window (the transient's blocks).  Records (the wall
    time series) fall every ``interval`` steps on the same lattice.  With
    ``cell.steady == "test"`` the run may go on past ``n_total`` by ``extend_steps`` at a
    time, up to ``n_max`` (the wall travel ``travel_max``).
    """
    t_steady = cell.travel_steady / cell.V
    t_avg = cell.travel_average / cell.V
    interval = max(1, int(round(t_avg / dt / cell.n_snapshots)))
    n_steady = int(round(t_steady / dt))
    per_block = cell.n_snapshots // cell.n_blocks
    block_steps = per_block * interval
    sample_start = n_steady - (n_steady // block_steps) * block_steps
    n_total = n_steady + interval * cell.n_snapshots
    extend_blocks = max(1, cell.n_blocks // 2)
    n_max = n_total
    if cell.steady == "test":
        n_cap = int(round(cell.travel_max / cell.V / dt))
        # whole blocks up to the cap (the tolerance absorbs the rounding of travel to steps)
        n_max = max(n_total, sample_start + int(math.floor((n_cap - sample_start) / block_steps + 1e-6)) * block_steps)
    grow = cell.grow_fraction < 1 and getattr(cell, "start", "loose") == "loose"
    grow_time = min(cell.grow_time, 0.25 * t_steady) if grow else 0.0
    n_grow = int(round(grow_time / dt))
    return Schedule(n_steady=n_steady, interval=interval, n_total=n_total, n_grow=n_grow,
                    per_block=per_block, block_steps=block_steps, sample_start=sample_start,
                    window_start=n_steady, extend_steps=extend_blocks * block_steps, n_max=n_max)
