"""``ngf fit local`` and ``ngf fit A``: the calibration steps on runs made by hand."""
from __future__ import annotations

import json
import math
from pathlib import Path

from ngf.commands.common import add_output_flags
from ngf.errors import ParameterError
from ngf.published import I_WINDOW


def register(sub):
    p = sub.add_parser("fit", help="fit the local law or A on DEM run files")
    fs = p.add_subparsers(dest="what", metavar="WHAT", parser_class=type(p))
    loc = fs.add_parser("local", help="planar runs -> the fit of the local law μ_loc(I) (Eq. 5 of the paper)")
    loc.add_argument("runs", nargs="+", help="planar run files (.nc)")
    loc.add_argument("--out", default=None, help="write the result as JSON to this file (the input of `ngf fit A --local`)")
    add_output_flags(loc, quiet="no summary on stdout")
    loc.set_defaults(func=fit_local)
    a = fs.add_parser("A", help="annular runs -> the nonlocal amplitude A with its interval and verdict")
    a.add_argument("runs", nargs="+", help="annular run files (.nc)")
    a.add_argument("--local", required=True, help="the JSON file of `ngf fit local --out` (mu_s, mu0, b, C)")
    a.add_argument("--i-range", "--I-range", dest="I_range", type=float, nargs=2, default=I_WINDOW,
                   help="window of the inertial number I fitted")
    a.add_argument("--bc", default="dirichlet", help="fluidity wall condition: dirichlet | neumann (default dirichlet)")
    a.add_argument("--n-boot", type=int, default=200, help="bootstrap replicates (default 200)")
    a.add_argument("--interval", default="bootstrap",
                   help="how A's interval is made: bootstrap (the blocks or batches resampled, the wall "
                        "stress held) | jackknife (A refitted without each batch of each run, every "
                        "quantity remade; default bootstrap)")
    a.add_argument("--batches", type=int, default=0,
                   help="merge each run's window into this many batches of consecutive blocks first "
                        "(0, the default: its blocks); batches of a wall travel of 50 or more make the "
                        "interval hold (validation/intervals), shorter ones are warned of")
    a.add_argument("--out", default=None, help="write the result as JSON to this file")
    add_output_flags(a, quiet="no summary on stdout")
    a.set_defaults(func=fit_A)
    p.set_defaults(func=lambda args: p.print_help() or 2)


def _open(path, kind):
    from ngf.commands.common import read_run

    ds = read_run(path)
    got = ds.attrs.get("cell_kind")
    if got != kind:
        raise ParameterError(f"run = {str(path)!r}: is a {got or 'non-ngf'} run, expected a {kind} run")
    return ds


def _emit(obj, args, summary):
    """The result: as JSON to ``--out``; on stdout the human summary, or with ``--json`` the
    JSON (one object), or nothing with ``--quiet``."""
    from ngf.io import write_text

    text = json.dumps(obj, indent=2, allow_nan=False)
    if args.out:
        write_text(args.out, text + "\n")
    if args.json:
        print(json.dumps(obj, allow_nan=False))
    elif not args.quiet:
        print(summary + (f"\n-> {args.out}" if args.out else ""))


def _pm(d, k, nd=3):
    v, e = d.get(k), (d.get("stderr") or {}).get(k)
    if v is None:
        return "–"
    return f"{v:.{nd}f}" + (f" ± {e:.{nd}f}" if e is not None else "")


def fit_local(args):
    from ngf.calibrate import planar_point
    from ngf.campaign.analysis import fit_local as fit
    from ngf.io import jsonable

    points = [planar_point(_open(p, "planar")) for p in args.runs]
    _, res = fit(points)
    res["points"] = points
    res = jsonable(res)
    lines = [f"local law μ_loc(I) = μ_0 + b I + (μ_s − μ_0) exp(−I/C) from {res['n_points']} planar runs: "
             + (f"μ_s = {_pm(res, 'mu_s')}, μ_0 = {_pm(res, 'mu0')}, b = {_pm(res, 'b', 2)}, C = {_pm(res, 'C', 4)} "
                f"({res['status']})" if res.get("mu_s") is not None else f"failed: {res.get('message')}")]
    for w in res.get("warnings", []):
        lines.append(f"warning: {w}")
    for pt in points:
        flag = "" if pt["steady"] else f"  not steady: drifting {', '.join(pt['drifting'])}"
        lines.append(f"  V = {pt['V']:g}: I = {pt['I']:.4g} ± {pt['I_err']:.2g}, μ = {pt['mu']:.4f} ± {pt['mu_err']:.4f}{flag}")
    _emit(res, args, "\n".join(lines))
    return 0 if res.get("status") == "ok" else 1


def _load_local(path):
    from ngf.rheology import LocalRheology

    try:
        d = json.loads(Path(path).read_text())
        return LocalRheology.from_dict(d)
    except (OSError, ValueError, TypeError) as exc:
        raise ParameterError(f"local = {str(path)!r}: not the JSON of `ngf fit local` ({exc.__class__.__name__})") from None


def fit_A(args):
    from ngf.calibrate import annular_profile, annulus_name, batch_travel, fit_A as fit
    from ngf.io import jsonable

    import numpy as np

    from ngf.campaign.spec import INTERVALS
    from ngf.errors import check_choice, check_number

    loc = _load_local(args.local)
    method = INTERVALS[check_choice("interval", args.interval, tuple(INTERVALS))]
    check_number("batches", args.batches, 0, 100000, integer=True)
    check_number("n_boot", args.n_boot, 0, 100000, integer=True)
    profiles, summaries, batches = [], [], []
    # each run its own bootstrap stream, as a campaign gives them
    seeds = np.random.SeedSequence(0).spawn(len(args.runs))
    for p, sd in zip(args.runs, seeds):
        ds = _open(p, "annular")
        prof, summ, _ = annular_profile(ds, n_boot=args.n_boot if method == "t" else 0, seed=sd, batches=args.batches)
        profiles.append(prof)
        summaries.append(summ)
        batches.append((annulus_name(summ["R"]), batch_travel(ds, args.batches)))
    res = fit(loc, profiles, I_range=tuple(args.I_range), bc=args.bc, n_boot=args.n_boot, interval_method=method)
    verdict = res.assess(steady=[(annulus_name(s["R"]), s["steady"]) for s in summaries],
                         batch_travel=batches)
    out = {**res.to_dict(), "interval_method": args.interval, "batches": args.batches,
           "verdict": verdict["verdict"], "reasons": verdict["reasons"], "summary": verdict["summary"],
           "annular": summaries, "local": loc.to_dict()}
    lines = [verdict["summary"]]
    for p in out["per_geometry"]:
        lines.append(f"  R = {p['R']:g}: {p['n_points']} points, rms ln I {p['rms']:.2f}, mean {p['bias']:+.2f}")
    _emit(jsonable(out), args, "\n".join(lines))
    return 0 if res.success and math.isfinite(res.A) else 1
