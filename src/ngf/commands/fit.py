"""``ngf fit local`` and ``ngf fit A``: the calibration steps on runs made by hand."""
from __future__ import annotations

import json
import math
from pathlib import Path

from ngf.errors import ParameterError


def register(sub):
    p = sub.add_parser("fit", help="fit the local law or A on DEM run files")
    fs = p.add_subparsers(dest="what", metavar="WHAT", parser_class=type(p))
    loc = fs.add_parser("local", help="planar runs -> the Eq. 5 fit, as JSON")
    loc.add_argument("runs", nargs="+", help="planar run files (.nc)")
    loc.add_argument("--out", default=None, help="also write the JSON to this file")
    loc.set_defaults(func=fit_local)
    a = fs.add_parser("A", help="annular runs -> A with its interval, as JSON")
    a.add_argument("runs", nargs="+", help="annular run files (.nc)")
    a.add_argument("--local", required=True, help="JSON of `ngf fit local` (mu_s, mu0, b, C)")
    a.add_argument("--I-range", type=float, nargs=2, default=(5e-4, 5e-2), help="I window (default 5e-4 5e-2)")
    a.add_argument("--bc", default="dirichlet", help="dirichlet | neumann")
    a.add_argument("--n-boot", type=int, default=200, help="bootstrap replicates (default 200)")
    a.add_argument("--out", default=None, help="also write the JSON to this file")
    a.set_defaults(func=fit_A)
    p.set_defaults(func=lambda args: p.print_help() or 2)


def _open(path, kind):
    import xarray as xr

    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"run = {str(path)!r}: no such file")
    try:
        with xr.open_dataset(p, engine="h5netcdf") as ds:
            ds = ds.load()
    except Exception:
        raise ParameterError(f"run = {str(path)!r}: not a readable NetCDF file") from None
    got = ds.attrs.get("cell_kind")
    if got != kind:
        raise ParameterError(f"run = {str(path)!r}: is a {got or 'non-ngf'} run, expected a {kind} run")
    return ds


def _emit(obj, out):
    from ngf.io import write_text

    text = json.dumps(obj, indent=2, allow_nan=False)
    if out:
        write_text(out, text + "\n")
    print(text)


def fit_local(args):
    from ngf.campaign.analysis import _clean, fit_local as fit, planar_point

    points = [planar_point(_open(p, "planar")) for p in args.runs]
    _, res = fit(points)
    res["points"] = points
    _emit(_clean(res), args.out)
    return 0 if res.get("status") == "ok" else 1


def _load_local(path):
    from ngf.rheology import LocalRheology

    try:
        d = json.loads(Path(path).read_text())
        return LocalRheology(d["mu_s"], d["mu0"], d["b"], d["C"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ParameterError(f"local = {str(path)!r}: not the JSON of `ngf fit local` ({exc.__class__.__name__})") from None


def fit_A(args):
    from ngf.calibrate import fit_A as fit
    from ngf.campaign.analysis import _clean, annular_profile

    loc = _load_local(args.local)
    profiles, summaries = [], []
    for p in args.runs:
        prof, summ, _ = annular_profile(_open(p, "annular"))
        profiles.append(prof)
        summaries.append(summ)
    res = fit(loc, profiles, I_range=tuple(args.I_range), bc=args.bc, n_boot=args.n_boot)
    out = {"A": res.A, "interval": list(res.interval), "objective": res.objective, "status": int(res.status),
           "message": res.message, "n_points": int(res.n_points), "annular": summaries,
           "local": {k: getattr(loc, k) for k in ("mu_s", "mu0", "b", "C")}}
    _emit(_clean(out), args.out)
    return 0 if res.success and math.isfinite(res.A) else 1
