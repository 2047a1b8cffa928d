"""Campaigns: the whole study in one call (``ngf reproduce``).

:func:`reproduce` runs (or finds in the cache) every DEM run of a
:class:`Campaign`, analyses them and writes the report.  See
:mod:`ngf.campaign.spec` for the TOML schema and the presets.
"""
from __future__ import annotations

import logging
from pathlib import Path

from ngf.campaign.spec import PRESETS, Campaign  # noqa: F401

log = logging.getLogger("ngf.campaign")


def _log_to(folder):
    folder.mkdir(parents=True, exist_ok=True)
    h = logging.FileHandler(folder / "campaign.log")
    h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(h)
    log.setLevel(logging.INFO)
    return h


def run_campaign(campaign, folder, workers=None, scheduler=None, progress=True):
    """Execute the runs of ``campaign`` into ``folder/runs`` (cache-aware)."""
    from ngf.campaign.execute import execute
    from ngf.io import write_text

    folder = Path(folder)
    h = _log_to(folder)
    try:
        write_text(folder / "campaign.toml", campaign.to_toml())
        return execute(campaign.runs(), folder, workers=workers, scheduler=scheduler, progress=progress)
    finally:
        log.removeHandler(h)
        h.close()


def report(campaign, folder):
    """Analyse the cached runs and write table2.csv/.md, results.json, figures, report.html."""
    from ngf.campaign.analysis import analyse
    from ngf.report import write_report

    results, extras = analyse(campaign, folder)
    return results, write_report(campaign, folder, results, extras)


def reproduce(campaign, folder, workers=None, scheduler=None, progress=True):
    """Run, analyse and report a campaign. Returns (results, written files)."""
    run_campaign(campaign, folder, workers=workers, scheduler=scheduler, progress=progress)
    return report(campaign, folder)
