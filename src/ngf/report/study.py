"""The whole study in one call (``ngf reproduce``): a campaign's runs, analysed and reported.

:func:`reproduce` runs (or finds in the cache) every DEM run of a
:class:`~ngf.campaign.Campaign` (:func:`ngf.campaign.run_campaign`), analyses them
(:mod:`ngf.campaign.analysis`, :mod:`ngf.campaign.predictions`) and writes the report
(:func:`report`; with ``results``, material by material into result folders,
:mod:`ngf.report.results`).  It lives in the report layer because it writes reports: the
campaign layer below it never imports :mod:`ngf.report` (docs/architecture.md).
"""
from __future__ import annotations

import json
from pathlib import Path

from ngf.campaign import log, log_to, run_campaign
from ngf.campaign import predictions as pr
from ngf.campaign.analysis import analyse
from ngf.report import results as rf
from ngf.report.build import campaign_meta, snapshots_of, write_report
from ngf.report.predictions import merged_prediction_report, write_prediction_report


def report(campaign, folder, out=None):
    """Analyse the cached runs of ``folder`` and write table2.csv/.md, results.json, figures,
    report.html into ``out`` (default ``folder``) — and, for a campaign with prediction cells,
    prediction.csv/.md and their figures (:mod:`ngf.report.predictions`)."""
    results, files = [], {}
    if campaign.calibrates:
        results, extras = analyse(campaign, folder)
        data = [rf.as_arrays(rf.figure_data(r, e)) for r, e in zip(results, extras)]
        files = write_report(campaign_meta(campaign), Path(out or folder), results, data, snapshots_of(extras))
    if campaign.predicts:
        files.update(write_prediction_report(pr.analyse(campaign, folder, results), Path(out or folder)))
    return results, files


def _stored_result(campaign, results):
    """The calibration result of the (one-material) campaign stored in its result folder, if
    that folder is current (what a prediction with constants = "campaign" was made from)."""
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
        h = log_to(Path(folder))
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
