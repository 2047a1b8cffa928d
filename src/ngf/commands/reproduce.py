"""``ngf reproduce``, ``ngf report``, ``ngf campaign show``: the whole study in one command."""
from __future__ import annotations

import sys
from pathlib import Path

from ngf.errors import ParameterError, check_number


def register(sub):
    p = sub.add_parser("reproduce", help="run a campaign (default: the quick preset) and write its report")
    p.add_argument("--preset", default=None, help="quick (default) | paper")
    p.add_argument("--campaign", default=None, help="a campaign TOML file instead of a preset")
    p.add_argument("--out", default=None, help="output folder (default: ngf-<campaign name>)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None,
                   help="a Dask scheduler address (tcp://host:8786), or local:N for a local Dask cluster")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=reproduce)

    r = sub.add_parser("report", help="rebuild a campaign's report from its cached runs (no simulation)")
    r.add_argument("folder", help="the output folder of `ngf reproduce`")
    r.set_defaults(func=report)

    c = sub.add_parser("campaign", help="campaign presets")
    cs = c.add_subparsers(dest="action", metavar="ACTION", parser_class=type(c))
    show = cs.add_parser("show", help="print a preset as TOML (copy it, edit it, pass it with --campaign)")
    show.add_argument("preset", help="quick | paper")
    show.set_defaults(func=show_preset)
    c.set_defaults(func=lambda a: c.print_help() or 2)


def _campaign(args):
    from ngf.campaign import Campaign

    if args.campaign and args.preset:
        raise ParameterError("campaign: give either --preset or --campaign, not both")
    if args.campaign:
        return Campaign.load(args.campaign)
    return Campaign.preset(args.preset or "quick")


def _out_folder(path):
    from ngf.io import check_folder_writable

    return check_folder_writable(path)


def reproduce(args):
    from ngf.campaign import reproduce as run

    camp = _campaign(args)
    if args.workers is not None:
        check_number("workers", args.workers, 1, 4096, integer=True)
    if args.scheduler is not None:
        from ngf.campaign.execute import parse_scheduler

        parse_scheduler(args.scheduler)
    out = _out_folder(args.out or f"ngf-{camp.campaign['name']}")
    for w in camp.warnings():
        print(f"ngf: warning: {w}", file=sys.stderr)
    results, files = run(camp, out, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    print((out / "table2.md").read_text(), end="")
    print(f"report: {out / 'report.html'}")


def report(args):
    from ngf.campaign import Campaign
    from ngf.campaign import report as build

    folder = Path(args.folder)
    if not (folder / "campaign.toml").is_file():
        raise ParameterError(f"folder = {args.folder!r}: holds no campaign.toml (not an `ngf reproduce` output folder)")
    camp = Campaign.load(folder / "campaign.toml")
    build(camp, folder)
    print((folder / "table2.md").read_text(), end="")
    print(f"report: {folder / 'report.html'}")


def show_preset(args):
    from ngf.campaign import Campaign

    sys.stdout.write(Campaign.preset(args.preset).to_toml())
