"""``ngf bench``: DEM throughput in grain-steps per second."""
from __future__ import annotations

import json


def register(sub):
    p = sub.add_parser("bench", help="DEM throughput (grain-steps/s) on the planar cell")
    p.add_argument("--gap", type=float, default=50.0, help="gap [d] (default 50: about 2,500 grains)")
    p.add_argument("--width", type=float, default=50.0, help="width [d] (default 50)")
    p.add_argument("--V", type=float, default=0.5, help="wall velocity (default 0.5)")
    p.add_argument("--mu-surf", type=float, default=0.4)
    p.add_argument("--steps", type=int, default=10000, help="timed steps per repeat (default 10000)")
    p.add_argument("--repeats", type=int, default=3, help="timed repeats; the median is reported (default 3)")
    p.add_argument("--warmup", type=float, default=10.0, help="sheared warm-up before timing [sqrt(m/P_w)] (default 10)")
    p.add_argument("--integrator", action="append", help="verlet and/or gear3 (default both)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=main)


def main(args):
    from ngf.benchmark import planar_throughput
    from ngf.errors import check_number

    check_number("steps", args.steps, 1, 10**9, integer=True)
    check_number("repeats", args.repeats, 1, 100, integer=True)
    res = planar_throughput(gap=args.gap, width=args.width, V=args.V, mu_surf=args.mu_surf,
                            steps=args.steps, repeats=args.repeats, warmup=args.warmup,
                            integrators=args.integrator or ["verlet", "gear3"])
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res["grain_steps_per_s"].items():
            print(f"{k:7s} {v:.3g} grain-steps/s  ({res['n_grains']} grains, {res['steps']} steps × "
                  f"{res['repeats']}, median; {res['threads']} thread)")
