"""Throughput measurement of the DEM engine (used by ``ngf bench`` and benchmarks/).

:func:`prepare` builds a dense, sheared cell (the loose start grown to full size while
the wall shears, then ``warmup`` time units of shear); :func:`time_steps` times whole
steps of a copy of it; :func:`throughput` does both for each integrator and returns the
figures ``ngf bench`` prints.
"""
from __future__ import annotations

import copy
import statistics
import time

from ngf.dem import AnnularCell, PlanarCell
from ngf.dem.integrators import INTEGRATORS
from ngf.dem.run import Simulation
from ngf.errors import ParameterError, check_choice
from ngf.material import Material


def make_cell(cell="planar", gap=50.0, width=50.0, R=100.0, V=None, grow_time=2.0):
    """The cell a benchmark runs in (planar: gap × width; annular: Table 1 radius R)."""
    check_choice("cell", cell, ("planar", "annular"))
    if cell == "planar":
        return PlanarCell(V=0.5 if V is None else V, gap=gap, width=width,
                          exclude=min(5.0, gap / 4), grow_time=grow_time)
    return AnnularCell(R=R, V=2.5 if V is None else V, grow_time=grow_time)


def prepare(cell, material, *, seed=0, warmup=10.0, threads=1, skin=0.3, stages=20,
            integrator="verlet", sort=None):
    """A Simulation of ``cell`` in a dense sheared state (growth, then ``warmup`` of shear)."""
    sim = Simulation(cell, material, seed=seed, integrator=integrator, skin=skin,
                     threads=threads, sort=sort)
    n_grow = int(cell.grow_time / sim.dt)
    for k in range(stages):
        sim.advance(max(1, n_grow // stages))
        sim.set_contact_radii(cell.grow_fraction + (1 - cell.grow_fraction) * (k + 1) / stages)
    sim.advance(int(warmup / sim.dt))
    return sim


def set_integrator(sim, name):
    check_choice("integrator", name, tuple(INTEGRATORS))
    sim.integrator = name
    sim.integ = INTEGRATORS[name]


def time_steps(sim, steps, repeats, settle=200):
    """Grain-steps/s of ``repeats`` timed runs of ``steps`` steps (after ``settle`` untimed)."""
    sim.advance(settle)
    figs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.advance(steps)
        figs.append(sim.st.n_flow * steps / (time.perf_counter() - t0))
    return figs


def throughput(cell="planar", *, gap=50.0, width=50.0, R=100.0, V=None, mu_surf=0.4, steps=10000,
               repeats=3, warmup=10.0, integrators=("verlet", "gear3"), seed=0, threads=1,
               skin=0.3, grow_time=2.0):
    """Prepare a dense sheared cell, then time ``steps`` steps per integrator.

    The preparation is shared; each integrator starts from a copy of the same state.
    Returns a dict: n_grains, steps, repeats, threads, cell, V, mu_surf,
    grain_steps_per_s (integrator → median figure), and every repeat's figure (all).
    """
    for name in integrators:
        check_choice("integrator", name, ("verlet", "gear3"))
    if not integrators:
        raise ParameterError("integrators = (): give at least one of verlet, gear3")
    c = make_cell(cell, gap=gap, width=width, R=R, V=V, grow_time=grow_time)
    mat = Material(mu_surf=mu_surf)
    base = prepare(c, mat, seed=seed, warmup=warmup, threads=threads, skin=skin)
    out = {"n_grains": base.st.n_flow, "steps": int(steps), "repeats": int(repeats),
           "threads": base.threads, "cell": cell, "V": c.V, "mu_surf": mu_surf,
           "grain_steps_per_s": {}, "all": {}}
    if cell == "annular":
        out["R"] = c.R
    else:
        out["gap"], out["width"] = c.gap, c.width
    for name in integrators:
        sim = copy.deepcopy(base)
        set_integrator(sim, name)
        figs = time_steps(sim, steps, repeats)
        out["grain_steps_per_s"][name] = statistics.median(figs)
        out["all"][name] = figs
    return out


def planar_throughput(gap=50.0, width=50.0, V=0.5, mu_surf=0.4, steps=10000, repeats=3,
                      warmup=10.0, integrators=("verlet", "gear3"), *, seed=0, threads=1):
    """:func:`throughput` of the planar cell (kept for existing callers)."""
    return throughput("planar", gap=gap, width=width, V=V, mu_surf=mu_surf, steps=steps,
                      repeats=repeats, warmup=warmup, integrators=integrators, seed=seed,
                      threads=threads)
