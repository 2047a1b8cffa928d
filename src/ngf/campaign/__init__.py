"""Campaigns: the whole study's runs (``ngf reproduce``).

:func:`run_campaign` runs (or finds in the cache) every DEM run of a :class:`Campaign`;
:mod:`ngf.campaign.analysis` and :mod:`ngf.campaign.predictions` turn them into results.
See :mod:`ngf.campaign.spec` for the TOML schema and the presets.  The whole study in one
call — run, analyse, write the report — is :func:`ngf.report.study.reproduce`, in the report
layer above this one (docs/architecture.md).
"""
from __future__ import annotations

import logging
import shutil
from pathlib import Path

from ngf.campaign import execute as ex   # called through the module: a patch of ex.check_scheduler reaches here
from ngf.campaign.cache import write_index
from ngf.campaign.spec import PRESETS, Campaign  # noqa: F401
from ngf.errors import ParameterError
from ngf.io import write_text

log = logging.getLogger("ngf.campaign")


def log_to(folder):
    """Log the campaign (the logger ``ngf.campaign``) to ``folder/campaign.log`` as well; returns
    the handler (remove it when done)."""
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
    folder = Path(folder)
    ex.check_scheduler(scheduler)
    before = _snapshot(folder)
    h = log_to(folder)
    try:
        write_text(folder / "campaign.toml", campaign.to_toml())
        done = ex.execute(campaign.runs(), folder, workers=workers, scheduler=scheduler, progress=progress,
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
