"""``ngf bench``: DEM throughput in grain-steps per second."""
from __future__ import annotations

import json

from ngf.commands.common import add_output_flags


def register(sub):
    p = sub.add_parser("bench", help="DEM throughput (grain-steps/s) on a dense sheared cell")
    p.add_argument("--cell", default=None, help="planar | annular (default planar)")
    p.add_argument("--gap", type=float, default=None, help="planar: gap [d] (default 50: about 2,500 grains)")
    p.add_argument("--width", type=float, default=None, help="planar: width [d] (default 50)")
    p.add_argument("--radius", "--R", dest="R", type=float, default=None,
                   help="annular: inner radius, Table 1 (25, 50, 100; default 100: about 21,000 grains)")
    p.add_argument("--wall-speed", "--V", dest="V", type=float, default=None,
                   help="wall velocity (default 0.5 planar, 2.5 annular)")
    p.add_argument("--mu-surf", type=float, default=0.4, help="surface friction μ_surf")
    p.add_argument("--steps", type=int, default=None,
                   help="timed steps per repeat (default 10000 planar, 2000 annular)")
    p.add_argument("--repeats", type=int, default=None, help="timed repeats; the median is reported (default 3)")
    p.add_argument("--warmup", type=float, default=None,
                   help="sheared warm-up before timing [sqrt(m/P_w)] (default 10 planar, 2 annular)")
    p.add_argument("--threads", default="1",
                   help="engine threads: a number or 'auto' (default 1; results do not depend on it)")
    p.add_argument("--integrator", action="append", help="verlet and/or gear3 (default both)")
    p.add_argument("--cells", nargs="*", default=None, metavar="CELL",
                   help=f"the study's own cells instead, stepped as a run steps them, each with a profile "
                        f"of its step: {', '.join(STUDY_CELLS)} (no name: all four; the planar one at "
                        f"--wall-speed, default 0.5, one of the study's V; the material of --mu-surf)")
    p.add_argument("--records", type=int, default=None,
                   help="with --cells: record intervals of the cell's protocol timed (default 20)")
    add_output_flags(p, quiet="print nothing (with --json: the JSON only)")
    p.set_defaults(func=main)


#: the options of the plain bench that --cells does not use (its cells are the study's), and
#: the one of --cells that the plain bench does not use
PLAIN_ONLY = {"cell": "--cell", "gap": "--gap", "width": "--width", "R": "--radius",
              "steps": "--steps", "repeats": "--repeats", "integrator": "--integrator"}
CELLS_ONLY = {"records": "--records"}


def _unused(args, options, where):
    """One clear error for an option given where it is not used (it would be ignored)."""
    from ngf.errors import ParameterError

    for dest, flag in options.items():
        v = getattr(args, dest)
        if v is not None:
            raise ParameterError(f"{dest} = {v!r}: {flag} is not used {where}")


def _warmup(args, annular):
    """--warmup, or its default: 2 time units for an annulus, 10 for a planar cell."""
    return args.warmup if args.warmup is not None else (2.0 if annular else 10.0)


#: the study's cells ``ngf bench --cells`` runs: its planar cell and Table 1's three annuli
STUDY_CELLS = ("planar", "R25", "R50", "R100")


def study_cells(names, mu_surf, V):
    """(name, run specification) of each of the study preset's cells ``names`` for the
    material ``mu_surf`` (the planar one at ``V``): the cells, sectors and time steps its
    runs use."""
    from ngf.campaign import Campaign
    from ngf.errors import ParameterError, check_choice

    for n in names:
        check_choice("cells", n, STUDY_CELLS)
    specs = [s for s in Campaign.preset("study").runs() if s["material"]["mu_surf"] == mu_surf]
    if not specs:
        mus = sorted({s["material"]["mu_surf"] for s in Campaign.preset("study").runs()})
        raise ParameterError(f"mu_surf = {mu_surf!r}: --cells runs the study's materials, {mus}")
    planar = {s["cell"]["V"]: s for s in specs if s["kind"] == "planar"}
    if "planar" in names and V not in planar:
        raise ParameterError(f"wall_speed = {V!r}: the study's planar cell runs at V = {sorted(planar)}")
    annular = {f"R{s['cell']['R']:g}": s for s in specs if s["kind"] == "annular"}
    return [(n, planar[V] if n == "planar" else annular[n]) for n in names]


def cells_main(args):
    """``ngf bench --cells``: :func:`ngf.benchmark.run_profile` of each study cell."""
    from ngf.benchmark import PARTS, prepare, run_profile
    from ngf.campaign.execute import build
    from ngf.commands.common import threads_from
    from ngf.errors import check_number

    _unused(args, PLAIN_ONLY, "with --cells (the study's own cells, verlet, as a run steps them)")
    records = 20 if args.records is None else check_number("records", args.records, 1, 10**6,
                                                           integer=True)
    if args.warmup is not None:
        check_number("warmup", args.warmup, 0.0, 1e6)
    out = []
    for name, spec in study_cells(args.cells or list(STUDY_CELLS), args.mu_surf,
                                  0.5 if args.V is None else args.V):
        mat, cell = build(spec)
        warmup = _warmup(args, spec["kind"] == "annular")
        sim = prepare(cell, mat, warmup=warmup, threads=threads_from(args.threads),
                      dt_fraction=spec["dt_fraction"], skin=spec["skin"])
        res = {"cell": name, "V": cell.V, "mu_surf": mat.mu_surf, "dt_fraction": spec["dt_fraction"],
               "threads": sim.threads, **run_profile(sim, records=records)}
        out.append(res)
        if not args.json and not args.quiet:
            print(f"{name:7s} {res['grain_steps_per_s']:.3g} grain-steps/s as a run "
                  f"({res['engine_alone_grain_steps_per_s']:.3g} the engine alone, ratio "
                  f"{res['grain_steps_per_s'] / res['engine_alone_grain_steps_per_s']:.2f}); {res['n_grains']} "
                  f"grains, V = {cell.V:g}, dt = tau_c × {spec['dt_fraction']:g}, {res['steps']} steps "
                  f"({res['records']} records of {res['interval']}), {res['rebuilds']} list rebuilds", flush=True)
            print("        " + ", ".join(f"{k} {100 * res['share'][k]:.0f} %" for k in PARTS), flush=True)
    if args.json:
        print(json.dumps(out))
    return 0


def main(args):
    from ngf.benchmark import throughput
    from ngf.commands.common import threads_from
    from ngf.errors import check_choice, check_number

    if args.cells is not None:
        return cells_main(args)
    _unused(args, CELLS_ONLY, "without --cells")
    cell = args.cell or "planar"
    check_choice("cell", cell, ("planar", "annular"))
    annular = cell == "annular"
    steps = args.steps if args.steps is not None else (2000 if annular else 10000)
    warmup = _warmup(args, annular)
    check_number("steps", steps, 1, 10**9, integer=True)
    repeats = check_number("repeats", 3 if args.repeats is None else args.repeats, 1, 100,
                           integer=True)
    check_number("warmup", warmup, 0.0, 1e6)
    res = throughput(cell=cell, gap=50.0 if args.gap is None else args.gap,
                     width=50.0 if args.width is None else args.width,
                     R=100.0 if args.R is None else args.R, V=args.V,
                     mu_surf=args.mu_surf, steps=steps, repeats=repeats, warmup=warmup,
                     integrators=args.integrator or ["verlet", "gear3"],
                     threads=threads_from(args.threads))
    if args.json:
        print(json.dumps(res))
    elif not args.quiet:
        for k, v in res["grain_steps_per_s"].items():
            print(f"{k:7s} {v:.3g} grain-steps/s  ({res['n_grains']} grains, {res['cell']}, "
                  f"{res['steps']} steps × {res['repeats']}, median; {res['threads']} thread"
                  f"{'s' if res['threads'] > 1 else ''})")
