"""Campaigns: the whole study in one call (``ngf reproduce``).

:func:`reproduce` runs (or finds in the cache) every DEM run of a
:class:`Campaign`, analyses them and writes the report.  See
:mod:`ngf.campaign.spec` for the TOML schema and the presets.
"""
from __future__ import annotations

import logging
from pathlib import Path

from ngf.errors import ParameterError

from ngf.campaign.spec import PRESETS, Campaign  # noqa: F401

log = logging.getLogger("ngf.campaign")


def _log_to(folder):
    folder.mkdir(parents=True, exist_ok=True)
    h = logging.FileHandler(folder / "campaign.log")
    h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(h)
    log.setLevel(logging.INFO)
    return h


def run_campaign(campaign, folder, workers=None, scheduler=None, progress=True, rebalance=True):
    """Execute the runs of ``campaign`` into ``folder/runs`` (cache-aware).

    A start that fails before any run began (a scheduler that cannot be used or does not
    answer, say) leaves the folder as it found it.
    """
    from ngf.campaign.execute import check_scheduler, execute
    from ngf.io import write_text

    folder = Path(folder)
    check_scheduler(scheduler)
    before = _snapshot(folder)
    h = _log_to(folder)
    try:
        from ngf.campaign.cache import write_index

        write_text(folder / "campaign.toml", campaign.to_toml())
        done = execute(campaign.runs(), folder, workers=workers, scheduler=scheduler, progress=progress,
                       rebalance=rebalance)
        write_index(campaign.runs(), folder)
        return done
    except ParameterError:
        if not _new_runs(folder, before):        # nothing was run: leave no trace
            log.removeHandler(h)
            h.close()
            _restore(folder, before)
        raise
    finally:
        log.removeHandler(h)
        h.close()


#: the files a campaign's start writes into its folder, besides ``runs/``
START_FILES = ("campaign.log", "campaign.toml", "status.json")


def _snapshot(folder):
    """What ``folder`` holds now (None if it does not exist): the names in it and in its
    ``runs/``, and the bytes of its START_FILES."""
    if not folder.exists():
        return None
    runs = folder / "runs"
    return {"names": {p.name for p in folder.iterdir()},
            "runs": {p.name for p in runs.iterdir()} if runs.is_dir() else set(),
            "files": {n: (folder / n).read_bytes() for n in START_FILES if (folder / n).is_file()}}


def _new_runs(folder, before):
    """The run files and checkpoints in ``folder/runs`` that were not there at ``before``."""
    old = set() if before is None else before["runs"]
    return [p for p in (folder / "runs").glob("*.nc*") if p.name not in old]


def _restore(folder, before):
    """Remove what a failed start created in ``folder`` (and the folder, if it created that),
    and give the START_FILES it rewrote or appended to their earlier bytes."""
    import shutil

    if not folder.exists():
        return
    names = set() if before is None else before["names"]
    for p in folder.iterdir():
        if p.name not in names:
            if p.is_dir() and not any(p.rglob("*.nc")):
                shutil.rmtree(p, ignore_errors=True)
            elif p.is_file() and p.name in START_FILES:
                p.unlink()
    for name, data in ({} if before is None else before["files"]).items():
        if (folder / name).read_bytes() != data:
            (folder / name).write_bytes(data)
    if before is None and not any(folder.iterdir()):
        folder.rmdir()


def report(campaign, folder, out=None):
    """Analyse the cached runs of ``folder`` and write table2.csv/.md, results.json, figures,
    report.html into ``out`` (default ``folder``) — and, for a campaign with prediction cells,
    prediction.csv/.md and their figures (:mod:`ngf.report.predictions`)."""
    from ngf.campaign import predictions
    from ngf.campaign.analysis import analyse
    from ngf.report import write_report
    from ngf.report.build import campaign_meta, snapshots_of
    from ngf.report.predictions import write_prediction_report
    from ngf.report.results import as_arrays, figure_data

    results, files = [], {}
    if campaign.calibrates:
        results, extras = analyse(campaign, folder)
        data = [as_arrays(figure_data(r, e)) for r, e in zip(results, extras)]
        files = write_report(campaign_meta(campaign), Path(out or folder), results, data, snapshots_of(extras))
    if campaign.predicts:
        files.update(write_prediction_report(predictions.analyse(campaign, folder, results), Path(out or folder)))
    return results, files


def _stored_result(campaign, results):
    """The calibration result of the (one-material) campaign stored in its result folder, if
    that folder is current (what a prediction with constants = "campaign" was made from)."""
    import json

    from ngf.report import results as rf

    if not campaign.calibrates or not rf.is_current(campaign, results):
        return None
    path = Path(results) / rf.tag(campaign.materials[0]["mu_surf"]) / rf.FILE
    return json.loads(path.read_text())["result"]


def reproduce(campaign, folder, workers=None, scheduler=None, progress=True, results=None):
    """Run, analyse and report a campaign. Returns (results, written files).

    With ``results`` (a folder), the campaign runs material by material: a material whose
    result folder there is current (:func:`ngf.report.results.is_current`) is skipped, the
    others are run into ``folder`` and their result folder is written as soon as their runs
    are done; the report is then the merged report of ``results``
    (:func:`ngf.report.results.merged_report`), written there.
    """
    if results is None:
        run_campaign(campaign, folder, workers=workers, scheduler=scheduler, progress=progress)
        return report(campaign, folder)
    from ngf.campaign import predictions as pr
    from ngf.campaign.analysis import analyse
    from ngf.report import results as rf
    from ngf.report.predictions import merged_prediction_report

    for mat in campaign.materials:
        one = campaign.only(mat)
        cal_current = not one.calibrates or rf.is_current(one, results)
        pred_current = not one.predicts or pr.is_current(one, results, _stored_result(one, results))
        if cal_current and pred_current:
            log.info("mu_surf = %g: result folder %s is current, skipped", mat["mu_surf"],
                     Path(results) / rf.tag(mat["mu_surf"]))
            continue
        run_campaign(one, folder, workers=workers, scheduler=scheduler, progress=progress)
        res, written = None, []
        if one.calibrates:
            (res,), (ex,) = analyse(one, folder)
            if not cal_current:
                written.append(rf.export(one, res, ex, folder, results))
        if one.predicts and not pr.is_current(one, results, res):
            (doc,) = pr.analyse(one, folder, None if res is None else [res])
            written.append(pr.export(one, doc, results, res))
        h = _log_to(Path(folder))
        for path in written:
            log.info("mu_surf = %g: result folder written to %s", mat["mu_surf"], path)
        log.removeHandler(h)
        h.close()
    out, files = [], {}
    if campaign.calibrates:
        out = [d["result"] for d in rf.load(results)]
        files = rf.merged_report(results)
    if campaign.predicts:
        files.update(merged_prediction_report(results))
    return out, files
