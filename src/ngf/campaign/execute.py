"""Running the DEM runs of a campaign: cache look-up, local processes or Dask.

Workers only simulate and return the run's ``xarray.Dataset``; the calling
process seals it (hash, specification, checksum) and writes it atomically into
the cache.  So a cluster needs no shared file system, and an interrupted
campaign loses only the runs in flight.  Runs are started longest first.
"""
from __future__ import annotations

import logging
import time
from pathlib import Path

from ngf.campaign.cache import load_verified, run_path, seal
from ngf.errors import ParameterError

log = logging.getLogger("ngf.campaign")


def build(spec):
    """Material and cell objects of a run specification."""
    from ngf.dem import AnnularCell, PlanarCell
    from ngf.material import Material

    mat = Material(**spec["material"])
    cell = PlanarCell(**spec["cell"]) if spec["kind"] == "planar" else AnnularCell(**spec["cell"])
    return mat, cell


def n_grains(spec):
    """Flowing grains of the run's cell."""
    mat, cell = build(spec)
    return cell.n_grains(mat)


def estimated_cost(spec):
    """Grain-steps the run will take (for ordering and the ETA)."""
    from ngf.dem.run import schedule

    mat, cell = build(spec)
    dt = mat.time_step(spec["dt_fraction"])
    return cell.n_grains(mat) * schedule(cell, dt)["n_total"]


def simulate(spec, checkpoint=None, threads=1):
    """Run one specification; return the sealed Dataset (called in workers).

    With ``checkpoint`` (local execution) the run checkpoints there every minute and
    resumes from it, so a killed campaign loses minutes of a long run, not the run.
    ``threads`` does not change a number of the result (see ngf.dem.run.Simulation).
    """
    from ngf.dem import run

    mat, cell = build(spec)
    ds = run(cell, mat, seed=spec["seed"], integrator=spec["integrator"],
             dt_fraction=spec["dt_fraction"], skin=spec["skin"], threads=threads,
             checkpoint=checkpoint, checkpoint_every=60.0, resume=checkpoint is not None)
    return seal(ds, spec)


def threads_per_run(n_grains, workers, cores):
    """Threads for one run of a local campaign with ``workers`` runs at a time on ``cores``
    idle cores: the cores a worker has to itself, for cells large enough that threads pay
    (``ngf.dem.run.AUTO_THREADS_MIN_GRAINS``), else one.

    Processes beat threads whenever there are runs enough for every core (no waits between
    threads, nothing shared), so threads only take up cores that no run would use: a campaign
    with fewer runs to do than cores, or one run at a time (``--workers 1``).
    """
    import numba

    from ngf.dem.run import AUTO_THREADS_MIN_GRAINS

    if n_grains < AUTO_THREADS_MIN_GRAINS:
        return 1
    return max(1, min(numba.config.NUMBA_NUM_THREADS, cores // max(1, workers)))


def _ckpt(folder, spec):
    return str(run_path(folder, spec)) + ".ckpt"


def parse_scheduler(address):
    if address is None:
        return None
    if address.startswith("local:"):
        try:
            n = int(address.split(":", 1)[1])
        except ValueError:
            n = 0
        if n < 1:
            raise ParameterError(f"scheduler = {address!r}: 'local:N' needs N >= 1 workers")
        return ("local", n)
    return ("remote", address)


def execute(specs, folder, workers=None, scheduler=None, progress=True):
    """Make sure every run of ``specs`` has a verified file in ``folder/runs``.

    Returns a list of dicts (spec, path, cached, wall_time) in the order of ``specs``.
    """
    import os

    from ngf.io import write_dataset

    folder = Path(folder)
    (folder / "runs").mkdir(parents=True, exist_ok=True)
    todo = []
    results = [None] * len(specs)
    for i, spec in enumerate(specs):
        path = run_path(folder, spec)
        if load_verified(path, spec) is not None:
            results[i] = {"spec": spec, "path": str(path), "cached": True}
        else:
            if path.exists():
                log.warning("cached file %s is incomplete or corrupted: rerunning", path.name)
            todo.append(i)
    n_cached = len(specs) - len(todo)
    log.info("%d runs in the campaign, %d found in the cache, %d to run", len(specs), n_cached, len(todo))
    if not todo:
        return results
    cost = {i: estimated_cost(specs[i]) for i in todo}
    todo.sort(key=lambda i: -cost[i])           # longest first
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sum(cost.values()), unit="grain-step", unit_scale=True, dynamic_ncols=True,
                   desc=f"campaign 0/{len(todo)} runs")
    done = 0

    def finish(i, ds):
        nonlocal done
        path = run_path(folder, specs[i])
        write_dataset(ds, path)
        done += 1
        results[i] = {"spec": specs[i], "path": str(path), "cached": False,
                      "wall_time": float(ds.attrs.get("wall_time_s", float("nan")))}
        log.info("finished %s (%s, %d grains, %d steps, %.0f s, %.3g grain-steps/s)", path.name,
                 specs[i]["kind"], ds.attrs["n_grains"], ds.attrs["steps"], ds.attrs["wall_time_s"],
                 ds.attrs["grain_steps_per_s"])
        if bar is not None:
            bar.set_description(f"campaign {done}/{len(todo)} runs")
            bar.update(cost[i])

    sched = parse_scheduler(scheduler)
    t0 = time.perf_counter()
    try:
        if sched is not None:
            _run_dask(specs, todo, sched, finish)
        else:
            from ngf.dem.run import idle_cores

            workers = workers or min(len(todo), os.cpu_count() or 1)
            cores = idle_cores()
            threads = {i: threads_per_run(n_grains(specs[i]), workers, cores) for i in todo}
            if workers <= 1:
                for i in todo:
                    log.info("running %s (%d thread%s)", run_path(folder, specs[i]).name,
                             threads[i], "" if threads[i] == 1 else "s")
                    finish(i, simulate(specs[i], _ckpt(folder, specs[i]), threads[i]))
            else:
                _run_pool(specs, todo, workers, finish, folder, threads)
    finally:
        if bar is not None:
            bar.close()
    log.info("%d runs done in %.0f s", done, time.perf_counter() - t0)
    return results


def _run_pool(specs, todo, workers, finish, folder, threads):
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        futs = {}
        for i in todo:
            log.info("submitting %s (%d thread%s)", run_path(folder, specs[i]).name, threads[i],
                     "" if threads[i] == 1 else "s")
            futs[ex.submit(simulate, specs[i], _ckpt(folder, specs[i]), threads[i])] = i
        pending = set(futs)
        try:
            while pending:
                ready, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in ready:
                    finish(futs[f], f.result())
        except BaseException:
            for f in pending:
                f.cancel()
            raise


def _run_dask(specs, todo, sched, finish):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ParameterError("scheduler: dask.distributed is not installed (pip install 'ngf[dask]')") from None
    cluster = None
    if sched[0] == "local":
        cluster = LocalCluster(n_workers=sched[1], threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(sched[1])
    try:
        futs = {}
        for rank, i in enumerate(todo):
            futs[client.submit(simulate, specs[i], pure=False, priority=len(todo) - rank,
                               retries=2, key=f"ngf-run-{i}-{specs[i]['kind']}")] = i
        for fut in as_completed(list(futs)):
            finish(futs[fut], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
