"""The time loop: preparation, transient, sampling schedule, progress.

The loop knows no physics: it calls the compiled :func:`ngf.dem.integrators.advance`
for as many steps as fit before the next event, and handles the events:

* ``REBUILD`` (some grain moved more than skin/2): wrap positions into the cell,
  rebuild the Verlet list (carrying tangential history), resume the step;
* growth (preparation): the contact radii grow from ``grow_fraction`` to 1
  over ``grow_time`` in 50 stages, a rebuild after each;
* record: every ``record_interval`` steps the wall state and the wall loads
  averaged since the last record go into the time series;
* snapshot: ``n_snapshots`` evenly over the averaging window; each one is
  coarse-grained at once by the cell's sampler into per-block sums.

Schedule: step 0 … ``n_steady`` transient (``travel_steady / V`` time), then
``n_snapshots`` snapshots every ``interval`` steps (``travel_average / V`` time).
"""
from __future__ import annotations

import math
import time

import numpy as np

from ngf.dem.contact import P_GX, P_GY, pack_params
from ngf.dem.integrators import ACC_NC, INTEGRATORS, N_ACC, N_ACC_LOADS, REBUILD, advance
from ngf.dem.neighbors import NeighborList
from ngf.errors import check_choice, check_number

DEFAULT_SKIN = 0.3
GROW_STAGES = 50


class Simulation:
    """A cell, a material and the engine state; :meth:`advance` steps it.

    This object is what the run loop, the tests and the benchmarks drive.
    """

    def __init__(self, cell, material, seed=0, integrator="verlet", dt_fraction=0.01,
                 skin=DEFAULT_SKIN, state=None, walls=None, gravity=(0.0, 0.0)):
        check_choice("integrator", integrator, tuple(INTEGRATORS))
        self.skin = check_number("skin", skin, 0.0, 2.0, lo_open=True)
        self.dt_fraction = check_number("dt_fraction", dt_fraction, 0.0, 0.2, lo_open=True)
        self.seed = check_number("seed", seed, 0, 2**63 - 1, integer=True)
        cell.check_engine(material, self.skin)
        self.cell = cell
        self.material = material
        self.integrator = integrator
        self.integ = INTEGRATORS[integrator]
        self.dt = material.time_step(dt_fraction)
        L, theta = cell.period()
        self.p = pack_params(material, self.dt, self.skin, cell.geom, L=L, theta=theta,
                             gravity=tuple(float(g) for g in gravity))
        self.rng = np.random.default_rng(self.seed)
        if state is None:
            state, W, wp = cell.initial_state(material, self.rng, self.p)
        else:
            W, wp = walls
        self.st, self.W, self.wp = state, W, wp
        self.nl = NeighborList(state.n, self.skin)
        self.acc = np.zeros(N_ACC)
        self.step = 0
        self._resume = False
        self.rebuild()
        self._prime_forces()

    def rebuild(self):
        st = self.st
        self.cell.wrap(st, self.W)
        self.nl.build(st.x, st.y, st.rad, st.body, self.p)

    def _prime_forces(self):
        """Forces (and accelerations) of the initial state, without moving."""
        from ngf.dem.contact import pair_forces
        from ngf.dem.walls import wall_loads

        st, nl = self.st, self.nl
        hist = nl.hist.copy()  # the priming evaluation must not advance the history
        pair_forces(st.x, st.y, st.vx, st.vy, st.w, st.rad, st.inv_m, nl.start, nl.nbr, nl.img,
                    hist, nl.fn, nl.ft, st.fx, st.fy, st.tq, self.p)
        wall_loads(self.cell.geom, st.x, st.y, st.fx, st.fy, st.ranges, self.W)
        flow = st.body == 0
        st.ax[:] = st.fx * st.inv_m + np.where(flow, self.p[P_GX], 0.0)
        st.ay[:] = st.fy * st.inv_m + np.where(flow, self.p[P_GY], 0.0)
        st.aw[:] = st.tq * st.inv_i

    def advance(self, nsteps):
        """Advance exactly ``nsteps`` whole steps, rebuilding the list as needed."""
        st, nl = self.st, self.nl
        left = int(nsteps)
        while left > 0:
            done, status = advance(
                self.integ, left, self._resume,
                st.x, st.y, st.vx, st.vy, st.w, st.ax, st.ay, st.aw, st.bx, st.by, st.bw,
                st.fx, st.fy, st.tq, st.rad, st.inv_m, st.inv_i, st.ranges,
                nl.start, nl.nbr, nl.img, nl.hist, nl.fn, nl.ft, nl.xref, nl.yref,
                self.p, self.W, self.wp, self.acc)
            left -= done
            self.step += done
            self._resume = status == REBUILD
            if self._resume:
                self.rebuild()

    def set_contact_radii(self, scale):
        """Preparation: contact radii = scale × final radii (flowing grains)."""
        st = self.st
        nf = st.n_flow
        st.rad[:nf] = st.rad_final[:nf] * scale
        if not self._resume:
            self.rebuild()

    def take_loads(self):
        """Wall loads averaged since the last call (and the mean contact count)."""
        a = self.acc
        n = max(a[0], 1.0)
        loads = a[1:1 + N_ACC_LOADS] / n
        nc = a[ACC_NC] / n
        a[:] = 0.0
        return loads, nc


def schedule(cell, dt):
    """Steps of the transient, snapshot interval and growth for a cell and Δt."""
    t_steady = cell.travel_steady / cell.V
    t_avg = cell.travel_average / cell.V
    interval = max(1, int(round(t_avg / dt / cell.n_snapshots)))
    n_steady = int(round(t_steady / dt))
    grow_time = min(cell.grow_time, 0.25 * t_steady) if cell.grow_fraction < 1 else 0.0
    n_grow = int(round(grow_time / dt))
    return {"n_steady": n_steady, "interval": interval,
            "n_total": n_steady + interval * cell.n_snapshots, "n_grow": n_grow}


def run(cell, material, seed=0, integrator="verlet", dt_fraction=0.01, skin=DEFAULT_SKIN,
        progress=False, sim=None):
    """Run the whole protocol (SPEC §5) and return an ``xarray.Dataset``.

    Parameters
    ----------
    cell : PlanarCell
        Geometry and protocol.
    material : Material
        Grain properties.
    seed : int
        Seed of the random start; same inputs and seed give the same result.
    integrator : {"verlet", "gear3"}
    dt_fraction : float
        Δt / τ_c (default 1/100).
    skin : float
        Verlet-list skin [d].
    progress : bool
        Show a progress bar (grain-steps/s, ETA) on stderr.
    """
    from ngf.dem.output import RunRecorder

    sim = sim or Simulation(cell, material, seed=seed, integrator=integrator,
                            dt_fraction=dt_fraction, skin=skin)
    sch = schedule(cell, sim.dt)
    rec = RunRecorder(sim, sch)
    nf = sim.st.n_flow
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sch["n_total"] * nf, unit="grain-step", unit_scale=True,
                   dynamic_ncols=True, desc=f"{cell.kind} V={cell.V:g}", smoothing=0.1)
    t0 = time.perf_counter()
    events = _events(sch)
    grow_every = max(1, sch["n_grow"] // GROW_STAGES) if sch["n_grow"] else 0
    try:
        for target, kind in events:
            while sim.step < target:
                nxt = target
                if grow_every and sim.step < sch["n_grow"]:
                    nxt = min(nxt, (sim.step // grow_every + 1) * grow_every)
                before = sim.step
                sim.advance(nxt - sim.step)
                if bar is not None:
                    bar.update((sim.step - before) * nf)
                if grow_every and sim.step <= sch["n_grow"]:
                    f = cell.grow_fraction
                    scale = f + (1 - f) * min(1.0, sim.step / sch["n_grow"])
                    sim.set_contact_radii(scale)
            if kind == "record":
                rec.record()
            else:
                rec.record()
                rec.snapshot()
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    return rec.dataset(wall_time=wall)


def _events(sch):
    """Sorted (step, kind) events: records every interval, snapshots in the window."""
    iv = sch["interval"]
    ev = {}
    for s in range(iv, sch["n_total"] + 1, iv):
        ev[s] = "record"
    for k in range(1, sch["n_total"] // iv + 1):
        s = sch["n_steady"] + k * iv
        if s > sch["n_total"]:
            break
        ev[s] = "snapshot"
    return sorted(ev.items())
