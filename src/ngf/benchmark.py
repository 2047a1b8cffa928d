"""Throughput measurement of the DEM engine (used by ``ngf bench`` and benchmarks/)."""
from __future__ import annotations

import copy
import statistics
import time

from ngf.errors import check_choice


def planar_throughput(gap=50.0, width=50.0, V=0.5, mu_surf=0.4, steps=10000, repeats=3,
                      warmup=10.0, integrators=("verlet", "gear3"), seed=0):
    """Prepare a dense sheared planar cell, then time ``steps`` steps per integrator.

    The preparation (growth of the loose start plus ``warmup`` time units of
    shear) is shared; each integrator starts from a copy of the same state.
    Returns a dict: n_grains, steps, repeats, threads, grain_steps_per_s
    (integrator → median figure), and every repeat's figure.
    """
    from ngf.dem import PlanarCell
    from ngf.dem.run import Simulation
    from ngf.material import Material

    for name in integrators:
        check_choice("integrator", name, ("verlet", "gear3"))
    mat = Material(mu_surf=mu_surf)
    cell = PlanarCell(V=V, gap=gap, width=width, exclude=min(5.0, gap / 4))
    base = Simulation(cell, mat, seed=seed, integrator="verlet")
    n_grow = int(cell.grow_time / base.dt)
    stages = 20
    for k in range(stages):
        base.advance(max(1, n_grow // stages))
        base.set_contact_radii(cell.grow_fraction + (1 - cell.grow_fraction) * (k + 1) / stages)
    base.advance(int(warmup / base.dt))
    out = {"n_grains": base.st.n_flow, "steps": int(steps), "repeats": int(repeats), "threads": 1,
           "cell": "planar", "V": V, "mu_surf": mu_surf, "grain_steps_per_s": {}, "all": {}}
    for name in integrators:
        sim = copy.deepcopy(base)
        sim.integrator = name
        from ngf.dem.integrators import INTEGRATORS

        sim.integ = INTEGRATORS[name]
        sim.advance(200)   # compile / settle
        figs = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            sim.advance(steps)
            figs.append(sim.st.n_flow * steps / (time.perf_counter() - t0))
        out["grain_steps_per_s"][name] = statistics.median(figs)
        out["all"][name] = figs
    return out
