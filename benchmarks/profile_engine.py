"""Where one DEM step spends its time: a breakdown of the engine's work.

    python benchmarks/profile_engine.py [--cell planar|annular] [--R 100] [--gap 50 --width 50]
                                        [--integrator verlet] [--steps 5000]

Prepares the dense sheared cell of ``ngf bench``, then times, on that state:
the whole step (``Simulation.advance``), the integration loops alone (the kick/drift or
predictor/corrector loops of the step on the same arrays), the wall kinematics and loads,
the Verlet-list check, one list rebuild (wrap + Hilbert renumbering + cell list + CSR list
+ history carry-over + per-pair constants + block slots), and a snapshot of the sampler.
The pair forces are the rest of the step (timing them alone on a frozen state is
misleading: the contacts then all slide and the branch pattern is not the real one).
Prints one JSON object (seconds per step of each part and its share of a step).
"""
from __future__ import annotations

import argparse
import copy
import json
import time

import numba as nb
import numpy as np

from ngf.dem.integrators import _constants, _gear_correct, _gear_predict, _verlet_drift, _verlet_kick


@nb.njit
def over_skin(x, y, xref, yref, lim2):
    """The list check of every grain (timing only)."""
    for i in range(x.shape[0]):
        dx = x[i] - xref[i]
        dy = y[i] - yref[i]
        if dx * dx + dy * dy > lim2:
            return True
    return False


@nb.njit
def integration_only(integ, nsteps, nf, p, x, y, vx, vy, w, ax, ay, aw, bx, by, bw, fx, fy, tq,
                     inv_m, inv_i):
    """The integration loops of one step of advance(), without forces (timing only)."""
    dt, hdt, dt2, dt3, c0, c1, c3, _, _, _ = _constants(p)
    for _ in range(nsteps):
        if integ == 0:
            for i in range(nf):
                _verlet_drift(i, hdt, dt, x, y, vx, vy, w, ax, ay, aw)
            for i in range(nf):
                _verlet_kick(i, hdt, 0.0, 0.0, vx, vy, w, ax, ay, aw, fx, fy, tq, inv_m, inv_i)
        else:
            for i in range(nf):
                _gear_predict(i, dt, dt2, dt3, x, y, vx, vy, w, ax, ay, aw, bx, by, bw)
            for i in range(nf):
                _gear_correct(i, c0, c1, c3, 0.0, 0.0, x, y, vx, vy, w, ax, ay, aw, bx, by, bw,
                              fx, fy, tq, inv_m, inv_i)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cell", default="planar")
    ap.add_argument("--R", type=float, default=100.0)
    ap.add_argument("--gap", type=float, default=50.0)
    ap.add_argument("--width", type=float, default=50.0)
    ap.add_argument("--V", type=float, default=None)
    ap.add_argument("--integrator", default="verlet")
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--warmup", type=float, default=5.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--sort", type=int, default=None, help="1/0: force the Hilbert renumbering on/off")
    a = ap.parse_args()

    from ngf.benchmark import make_cell, per_call, prepare, set_integrator
    from ngf.dem.contact import P_GEOM
    from ngf.dem.output import RunRecorder
    from ngf.dem.run import schedule
    from ngf.dem.walls import move_walls, wall_loads
    from ngf.material import Material

    cell = make_cell(a.cell, gap=a.gap, width=a.width, R=a.R, V=a.V)
    sim = prepare(cell, Material(), warmup=a.warmup, threads=a.threads,
                  sort=None if a.sort is None else bool(a.sort))
    set_integrator(sim, a.integrator)
    sim.advance(200)
    st, nl = sim.st, sim.nl
    b0 = nl.builds
    t0 = time.perf_counter()
    sim.advance(a.steps)
    t_step = (time.perf_counter() - t0) / a.steps
    builds = nl.builds - b0
    steps_per_build = a.steps / max(builds, 1)

    s2 = copy.deepcopy(sim)
    st2, nl2 = s2.st, s2.nl
    rep = max(50, a.steps // 10)
    t_forces_frozen = per_call(lambda: s2.compute_forces(), rep)
    s3 = copy.deepcopy(sim)
    a3 = s3.st
    t_integ = per_call(lambda: integration_only(s3.integ, 10, a3.n_flow, s3.p, a3.x, a3.y, a3.vx,
                                             a3.vy, a3.w, a3.ax, a3.ay, a3.aw, a3.bx, a3.by,
                                             a3.bw, a3.fx * 0, a3.fy * 0, a3.tq * 0, a3.inv_m,
                                             a3.inv_i), rep // 10 + 1) / 10
    geom = int(s2.p[P_GEOM])
    W = s2.W.copy()
    t_walls = per_call(lambda: (move_walls(geom, st2.x, st2.y, st2.vx, st2.vy, st2.w, st2.ranges, W,
                                        s2.wp, 0.0),
                             wall_loads(geom, st2.x, st2.y, st2.fx, st2.fy, st2.ranges, W)), rep)
    lim2 = (0.5 * s2.skin) ** 2
    t_check = per_call(lambda: over_skin(st2.x, st2.y, nl2.xref, nl2.yref, lim2), rep)
    t_build = per_call(lambda: s2.rebuild(), 20)
    rec = RunRecorder(s2, schedule(s2.cell, s2.dt))
    rec.start()                 # the sampler's grid (a snapshot before start has none)
    rec.record()
    t_snap = per_call(lambda: rec.snapshot(), 20)
    per_step = {
        "integration": t_integ,
        "walls": t_walls,
        "list_check": t_check,
        "rebuild (amortised)": t_build / steps_per_build,
    }
    per_step["forces (rest)"] = t_step - sum(per_step.values())
    out = {"cell": a.cell, "n_grains": st.n_flow, "integrator": a.integrator, "threads": sim.threads, "sort": sim.sort,
           "pairs_in_list": int(nl.npairs), "contacts": int(np.count_nonzero(nl.fn[:nl.npairs])),
           "steps_per_rebuild": steps_per_build, "step_s": t_step,
           "grain_steps_per_s": st.n_flow / t_step, "rebuild_s": t_build,
           "snapshot_s": t_snap, "pair_forces_frozen_state_s": t_forces_frozen,
           "per_step_s": per_step,
           "share": {k: v / t_step for k, v in per_step.items()}}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
