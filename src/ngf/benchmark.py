"""Throughput measurement of the DEM engine (used by ``ngf bench`` and benchmarks/).

:func:`prepare` builds a dense, sheared cell (the loose start grown to full size while
the wall shears, then ``warmup`` time units of shear); :func:`time_steps` times whole
steps of a copy of it; :func:`throughput` does both for each integrator and returns the
figures ``ngf bench`` prints.  :func:`run_profile` times a cell as a run steps it (the
engine between records, then the record, the sampler's snapshot and the health check) and
splits its step into parts (``PARTS``): what ``ngf bench --cells`` prints for the study's
own cells.
"""
from __future__ import annotations

import copy
import statistics
import time

from ngf.dem import AnnularCell, PlanarCell
from ngf.dem.contact import P_GEOM
from ngf.dem.health import check as check_health
from ngf.dem.integrators import INTEGRATORS, _close_serial, _close_threaded, _constants, advance
from ngf.dem.output import RunRecorder
from ngf.dem.run import Simulation, schedule
from ngf.dem.walls import move_walls, wall_loads
from ngf.errors import ParameterError, check_choice
from ngf.material import DT_FRACTION, Material

#: the parts of a run's step :func:`run_profile` gives, in the order ``ngf bench --cells``
#: prints them
PARTS = ("forces", "neighbour list", "integration", "walls", "sampling and coarse-graining",
         "recording", "Python around the kernels")


def make_cell(cell="planar", gap=50.0, width=50.0, R=100.0, V=None, grow_time=2.0):
    """The cell a benchmark runs in (planar: gap × width; annular: Table 1 radius R)."""
    check_choice("cell", cell, ("planar", "annular"))
    if cell == "planar":
        return PlanarCell(V=0.5 if V is None else V, gap=gap, width=width,
                          exclude=min(5.0, gap / 4), grow_time=grow_time)
    return AnnularCell(R=R, V=2.5 if V is None else V, grow_time=grow_time)


def prepare(cell, material, *, seed=0, warmup=10.0, threads=1, skin=0.3, stages=20,
            integrator="verlet", sort=None, dt_fraction=DT_FRACTION):
    """A Simulation of ``cell`` in a dense sheared state (growth, then ``warmup`` of shear)."""
    sim = Simulation(cell, material, seed=seed, integrator=integrator, skin=skin,
                     threads=threads, sort=sort, dt_fraction=dt_fraction)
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


def per_call(fn, repeats):
    """Seconds per call of ``fn`` (after one untimed call)."""
    fn()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t0) / repeats


def _run_loop(sim, sch, records):
    """``records`` record intervals of a cell stepped as :func:`ngf.dem.run` steps its window:
    the engine to the next record, the health check, the record, the sampler's snapshot.
    Returns the seconds of the whole loop and of each of its parts, and the list rebuilds."""
    rec = RunRecorder(sim, sch)
    rec.start()
    wall0 = sim.cell.wall_position(sim.W)
    t = dict.fromkeys(("engine", "rebuild", "health", "record", "snapshot"), 0.0)
    rebuild, builds = sim.rebuild, sim.nl.builds

    def timed_rebuild():
        t0 = time.perf_counter()
        rebuild()
        t["rebuild"] += time.perf_counter() - t0

    sim.rebuild = timed_rebuild         # the engine's own rebuilds, timed where they happen
    start = time.perf_counter()
    for _ in range(records):
        t0 = time.perf_counter()
        sim.advance(sch.interval)
        t1 = time.perf_counter()
        check_health(sim, wall0)
        t2 = time.perf_counter()
        rec.record()
        t3 = time.perf_counter()
        rec.snapshot()
        t4 = time.perf_counter()
        for k, dt in zip(("engine", "health", "record", "snapshot"), (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
            t[k] += dt
    total = time.perf_counter() - start
    del sim.rebuild
    return total, t, sim.nl.builds - builds


def _kernel_parts(sim, repeats):
    """Seconds of the kernel's parts on a copy of ``sim``'s state (which they move): one call
    that does no step (the Python and the dispatch around a call), one integration pass (the
    closing pass of a step, with the next step's opening and the flowing grains' list check),
    and the walls' kinematics and loads of a step."""
    s = copy.deepcopy(sim)
    st = s.st
    kc, geom = _constants(s.p), int(s.p[P_GEOM])
    close = _close_threaded if s.threads > 1 else _close_serial
    call = per_call(lambda: advance(*s._kernel_args(0)), 10 * repeats)
    g, pr, bk = st.grains(), s.nl.pairs(), s.plan.parts(s.threads)
    integ = per_call(lambda: close(s.integ, True, kc, g, pr, bk), repeats)
    walls = per_call(lambda: (move_walls(geom, st.x, st.y, st.vx, st.vy, st.w, st.ranges, s.W, s.wp, 0.0),
                               wall_loads(geom, st.x, st.y, st.fx, st.fy, st.ranges, s.W)), repeats)
    return call, integ, walls


def run_profile(sim, *, records=20, repeats=200):
    """Grain-steps/s of ``sim`` stepped as a run steps it, and where its step's time goes.

    ``records`` record intervals of its cell's protocol (:func:`ngf.dem.run.schedule`) are timed
    as :func:`ngf.dem.run` runs them (:func:`_run_loop`; after one untimed interval), then the same steps of a copy of the
    starting state in one ``advance`` (the engine alone, as ``ngf bench`` times it).  The step
    is split into ``PARTS``: the neighbour list (the rebuilds as they happened), the sampling
    and coarse-graining (the snapshots), the recording (the records and the health checks), the
    integration and the walls (their passes timed alone, ``repeats`` times, on a copy), the
    Python around the kernels (the calls' dispatch and the loop's own Python), and the forces as
    the rest of the kernels' time.  Returns a dict of plain numbers (seconds per step).
    """
    sch = schedule(sim.cell, sim.dt)
    steps = records * sch.interval
    _run_loop(sim, sch, 1)              # untimed: the sampler's kernels load (or compile)
    bare = copy.deepcopy(sim)
    total, t, builds = _run_loop(sim, sch, records)
    t0 = time.perf_counter()
    bare.advance(steps)
    t_bare = time.perf_counter() - t0
    call, integ, walls = _kernel_parts(sim, repeats)
    calls = records + builds
    kernel = t["engine"] - t["rebuild"] - calls * call
    parts = {"neighbour list": t["rebuild"], "integration": steps * integ, "walls": steps * walls,
             "sampling and coarse-graining": t["snapshot"], "recording": t["record"] + t["health"],
             "Python around the kernels": calls * call + total - sum(t.values()) + t["rebuild"]}
    parts["forces"] = kernel - parts["integration"] - parts["walls"]
    nf = sim.st.n_flow
    return {"n_grains": nf, "dt": sim.dt, "interval": sch.interval, "records": records, "steps": steps,
            "rebuilds": builds, "grain_steps_per_s": nf * steps / total,
            "engine_alone_grain_steps_per_s": nf * steps / t_bare,
            "per_step_s": {k: parts[k] / steps for k in PARTS},
            "share": {k: parts[k] / total for k in PARTS}}
