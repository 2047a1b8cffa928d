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

    A start that fails before any run began (a scheduler that cannot be used, say) leaves
    the folder as it found it.
    """
    from ngf.campaign.execute import check_scheduler, execute
    from ngf.io import write_text

    folder = Path(folder)
    check_scheduler(scheduler)
    before = _snapshot(folder)
    h = _log_to(folder)
    try:
        write_text(folder / "campaign.toml", campaign.to_toml())
        return execute(campaign.runs(), folder, workers=workers, scheduler=scheduler, progress=progress,
                       rebalance=rebalance)
    except ParameterError:
        if not any((folder / "runs").glob("*.nc*")):      # nothing was run: leave no trace
            log.removeHandler(h)
            h.close()
            _restore(folder, before)
        raise
    finally:
        log.removeHandler(h)
        h.close()


def _snapshot(folder):
    """What ``folder`` holds now (None if it does not exist)."""
    return None if not folder.exists() else {p.name for p in folder.iterdir()}


def _restore(folder, before):
    """Remove what a failed start created in ``folder`` (and the folder, if it created that)."""
    import shutil

    if not folder.exists():
        return
    for p in folder.iterdir():
        if before is None or p.name not in before:
            if p.is_dir() and not any(p.rglob("*.nc")):
                shutil.rmtree(p, ignore_errors=True)
            elif p.is_file() and p.name in ("campaign.log", "campaign.toml", "status.json"):
                p.unlink()
    if before is None and not any(folder.iterdir()):
        folder.rmdir()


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
