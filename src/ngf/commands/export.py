"""``ngf export RUN.nc``: the frame a run file holds, for OVITO and other viewers."""
from __future__ import annotations

from pathlib import Path

from ngf.commands.common import add_output_flags
from ngf.errors import ParameterError


def register(sub):
    p = sub.add_parser("export", help="write the final configuration of a run or state file as extended XYZ "
                                      "or a LAMMPS dump")
    p.add_argument("run", help="a run or state file (.nc)")
    p.add_argument("--format", default="xyz", help="xyz (extended XYZ) | lammps (LAMMPS text dump) (default xyz)")
    p.add_argument("--out", default=None, help="the file to write (default: RUN with .xyz or .lammpstrj)")
    add_output_flags(p, quiet="no summary on stdout")
    p.set_defaults(func=main)


def main(args):
    import json

    import xarray as xr

    from ngf.dem.dump import FORMATS, SUFFIX, dataset_frame
    from ngf.errors import check_choice
    from ngf.io import check_writable, write_text

    check_choice("format", args.format, FORMATS)
    src = Path(args.run)
    if not src.is_file():
        raise ParameterError(f"run = {args.run!r}: no such file")
    out = Path(args.out) if args.out else src.with_suffix(SUFFIX[args.format])
    check_writable(out)
    try:
        with xr.open_dataset(src, engine="h5netcdf") as ds:
            text = dataset_frame(args.format, ds.load())
    except (OSError, ValueError, KeyError) as exc:
        raise ParameterError(f"run = {args.run!r}: not an ngf run or state file ({type(exc).__name__})") from None
    write_text(out, text)
    n = int(text.split("\n", 1)[0]) if args.format == "xyz" else int(text.split("\n")[5])
    if args.json:
        print(json.dumps({"out": str(out), "format": args.format, "frames": 1, "grains": n}))
    elif not args.quiet:
        print(f"1 frame of {n} grains ({args.format}) -> {out}")
