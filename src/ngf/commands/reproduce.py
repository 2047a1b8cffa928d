"""``ngf reproduce``, ``ngf report``, ``ngf campaign show``: the whole study in one command."""
from __future__ import annotations

import sys
from pathlib import Path

from ngf.commands.common import add_output_flags
from ngf.errors import ParameterError, check_number


def register(sub):
    p = sub.add_parser("reproduce", help="run a campaign (default: the quick preset) and write its report")
    p.add_argument("--preset", default=None, help="quick (default) | study (Table 2 on one workstation) | paper (the full study, for a cluster)")
    p.add_argument("--campaign", default=None, help="a campaign TOML file instead of a preset")
    p.add_argument("--out", default=None, help="output folder (default: ngf-<campaign name>)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None,
                   help="a Dask scheduler address (tcp://host:8786), or local:N for a local Dask cluster")
    p.add_argument("--results", default=None,
                   help="a folder of result folders (one per material): run material by material, write each "
                        "material's small result folder there as soon as it is done, skip materials whose "
                        "result folder is current, and write the merged report there")
    _figure_flags(p)
    add_output_flags(p, quiet="no progress bar (the table is still printed)")
    p.set_defaults(func=reproduce)

    r = sub.add_parser("report", help="rebuild a report without simulating: from a campaign's cached runs, "
                                      "or by merging the result folders (*/result.json) under a folder")
    r.add_argument("folder", help="the output folder of `ngf reproduce`, or a folder of result folders")
    r.add_argument("--out", default=None, help="write the report into this folder (default: FOLDER itself)")
    _figure_flags(r)
    add_output_flags(r, quiet="no table on stdout")
    r.set_defaults(func=report)

    c = sub.add_parser("campaign", help="campaign presets")
    cs = c.add_subparsers(dest="action", metavar="ACTION", parser_class=type(c))
    show = cs.add_parser("show", help="print a preset as TOML (copy it, edit it, pass it with --campaign)")
    show.add_argument("preset", help="quick | study | paper")
    show.add_argument("--json", action="store_true", help="print the campaign as one JSON object instead of TOML")
    show.set_defaults(func=show_preset)
    st = cs.add_parser("status", help="what a campaign folder holds: runs done, running (with progress), missing")
    st.add_argument("folder", help="the output folder of `ngf reproduce`")
    st.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    st.set_defaults(func=campaign_status)
    c.set_defaults(func=lambda a: c.print_help() or 2)


def _figure_flags(p):
    p.add_argument("--fig-format", default="png",
                   help="figure formats, comma-separated: png, pdf, svg (png is always written: the HTML report "
                        "embeds it) (default png)")
    p.add_argument("--dpi", type=int, default=150, help="resolution of the PNG figures (default 150)")


def _configure_figures(args):
    from ngf.report import figures

    figures.configure(args.fig_format, args.dpi)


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
    from ngf.report.study import reproduce as run

    camp = _campaign(args)
    _configure_figures(args)
    if args.workers is not None:
        check_number("workers", args.workers, 1, 4096, integer=True)
    if args.scheduler is not None:
        from ngf.campaign.execute import check_scheduler

        check_scheduler(args.scheduler)
    out = _out_folder(args.out or f"ngf-{camp.campaign['name']}")
    res_dir = None if args.results is None else _out_folder(args.results)
    for w in camp.warnings():
        print(f"ngf: warning: {w}", file=sys.stderr)
    results, files = run(camp, out, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet,
                         results=res_dir)
    where = res_dir or out
    _print_report(args, where, results, table=True, predictions=camp.predicts and not camp.calibrates)


def _print_report(args, where, results, table=False, predictions=False):
    """The table and the report's path on stdout (``table``: even with --quiet, which for
    ``ngf reproduce`` silences the progress bar only), or the results as JSON; ``predictions``:
    a report of prediction cells alone (its prediction.md instead)."""
    import json

    if predictions:
        if args.json:
            print(json.dumps({"report": str(where / "prediction.md"), "materials": results}, allow_nan=False))
        elif table or not args.quiet:
            print((where / "prediction.md").read_text(), end="")
            print(f"report: {where / 'prediction.md'}")
        return
    if args.json:
        print(json.dumps({"report": str(where / "report.html"), "materials": results}, allow_nan=False))
    elif table or not args.quiet:
        print((where / "table2.md").read_text(), end="")
        print(f"report: {where / 'report.html'}")


def report(args):
    from ngf.campaign import Campaign
    from ngf.report.results import FILE
    from ngf.report.study import report as build

    _configure_figures(args)
    folder = Path(args.folder)
    out = folder if args.out is None else _out_folder(args.out)
    if (folder / "campaign.toml").is_file() and not (folder / FILE).is_file():
        camp = Campaign.load(folder / "campaign.toml")
        results, _ = build(camp, folder, out=out)
        predicts = camp.predicts and not camp.calibrates
    else:
        from ngf.campaign.predictions import load as load_predictions
        from ngf.report.predictions import merged_prediction_report
        from ngf.report.results import load, merged_report

        predicts = bool(load_predictions(folder))
        results = []
        if not predicts or list(folder.glob(f"*/{FILE}")):
            merged_report(folder, out)          # ParameterError if there are no result folders either
            results = [d["result"] for d in load(folder)]
        merged_prediction_report(folder, out)
    _print_report(args, out, results, predictions=predicts)


def show_preset(args):
    from ngf.campaign import Campaign

    c = Campaign.preset(args.preset)
    if args.json:
        import json

        print(json.dumps(c.to_dict()))
    else:
        sys.stdout.write(c.to_toml())


def campaign_status(args):
    """``ngf campaign status DIR``: done, running (from the campaign's status.json while its
    process lives), interrupted (a checkpoint to resume from) or missing, run by run."""
    import json
    import os
    import time

    from ngf.campaign import Campaign
    from ngf.campaign.cache import load_verified, run_path
    from ngf.campaign.execute import estimated_cost
    from ngf.campaign.spec import OVERRIDE_CELLS

    folder = Path(args.folder)
    if not (folder / "campaign.toml").is_file():
        raise ParameterError(f"folder = {args.folder!r}: holds no campaign.toml (not an `ngf reproduce` output folder)")
    camp = Campaign.load(folder / "campaign.toml")
    running, alive = {}, False
    try:
        st = json.loads((folder / "status.json").read_text())
        os.kill(int(st["pid"]), 0)
        alive = time.time() - float(st["updated"]) < 60
        running = st["running"] if alive else {}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    rows, n = [], {"done": 0, "running": 0, "interrupted": 0, "missing": 0}
    for s in camp.runs():
        path = run_path(folder, s)
        key = OVERRIDE_CELLS[s["kind"]][0]
        what = f"{s['kind']} {key} = {s['cell'][key]:g}"
        what = f"μ_surf = {s['material']['mu_surf']:g}, {what}"
        if load_verified(path, s) is not None:
            state, extra = "done", ""
        elif path.name in running:
            r = running[path.name]
            state = "running"
            extra = f"{100 * r['grain_steps'] / max(r['of'], 1):.0f} % of {r['of']:.3g} grain-steps, {r['threads']} thread(s)"
        elif Path(str(path) + ".ckpt").exists():
            state, extra = "interrupted", "checkpoint kept: `ngf reproduce` with the same options resumes it"
        else:
            state, extra = "missing", f"{estimated_cost(s):.3g} grain-steps"
        n[state] += 1
        rows.append({"state": state, "run": what, "file": path.name, "detail": extra})
    if args.json:
        print(json.dumps({"runs": rows, "counts": n, "campaign_running": alive}))
        return
    print("\n".join(f"{r['state']:12s} {r['run']:34s} {r['file']}  {r['detail']}".rstrip() for r in rows))
    head = "a campaign process is running" if alive else "no campaign process is running"
    print(f"{n['done']} done, {n['running']} running, {n['interrupted']} interrupted, {n['missing']} missing; {head}")
