"""``ngf bench``: DEM throughput in grain-steps per second."""
from __future__ import annotations

import json

from ngf.commands.common import add_output_flags


def register(sub):
    p = sub.add_parser("bench", help="DEM throughput (grain-steps/s) on a dense sheared cell")
    p.add_argument("--cell", default="planar", help="planar | annular (default planar)")
    p.add_argument("--gap", type=float, default=50.0, help="planar: gap [d] (default 50: about 2,500 grains)")
    p.add_argument("--width", type=float, default=50.0, help="planar: width [d] (default 50)")
    p.add_argument("--radius", "--R", dest="R", type=float, default=100.0,
                   help="annular: inner radius, Table 1 (25, 50, 100; default 100: about 21,000 grains)")
    p.add_argument("--wall-speed", "--V", dest="V", type=float, default=None,
                   help="wall velocity (default 0.5 planar, 2.5 annular)")
    p.add_argument("--mu-surf", type=float, default=0.4, help="surface friction μ_surf")
    p.add_argument("--steps", type=int, default=None,
                   help="timed steps per repeat (default 10000 planar, 2000 annular)")
    p.add_argument("--repeats", type=int, default=3, help="timed repeats; the median is reported (default 3)")
    p.add_argument("--warmup", type=float, default=None,
                   help="sheared warm-up before timing [sqrt(m/P_w)] (default 10 planar, 2 annular)")
    p.add_argument("--threads", default="1",
                   help="engine threads: a number or 'auto' (default 1; results do not depend on it)")
    p.add_argument("--integrator", action="append", help="verlet and/or gear3 (default both)")
    add_output_flags(p, quiet="print nothing (with --json: the JSON only)")
    p.set_defaults(func=main)


def main(args):
    from ngf.benchmark import throughput
    from ngf.commands.common import threads_from
    from ngf.errors import check_choice, check_number

    check_choice("cell", args.cell, ("planar", "annular"))
    annular = args.cell == "annular"
    steps = args.steps if args.steps is not None else (2000 if annular else 10000)
    warmup = args.warmup if args.warmup is not None else (2.0 if annular else 10.0)
    check_number("steps", steps, 1, 10**9, integer=True)
    check_number("repeats", args.repeats, 1, 100, integer=True)
    check_number("warmup", warmup, 0.0, 1e6)
    res = throughput(cell=args.cell, gap=args.gap, width=args.width, R=args.R, V=args.V,
                     mu_surf=args.mu_surf, steps=steps, repeats=args.repeats, warmup=warmup,
                     integrators=args.integrator or ["verlet", "gear3"],
                     threads=threads_from(args.threads))
    if args.json:
        print(json.dumps(res))
    elif not args.quiet:
        for k, v in res["grain_steps_per_s"].items():
            print(f"{k:7s} {v:.3g} grain-steps/s  ({res['n_grains']} grains, {res['cell']}, "
                  f"{res['steps']} steps × {res['repeats']}, median; {res['threads']} thread"
                  f"{'s' if res['threads'] > 1 else ''})")
