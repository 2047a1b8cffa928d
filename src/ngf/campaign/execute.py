"""Running the DEM runs of a campaign: cache look-up, local processes or Dask.

Runs are started longest first (the critical path first).

Local execution (the default): one worker process per run, at most ``workers`` at a time.
Each worker simulates, seals and writes its run file atomically, checkpointing every
minute.  The campaign process holds two shared arrays, one slot per run: the threads the
run may use, which it rewrites whenever a run ends — the cores a finished run frees go to
the running runs that can use threads (cells of ``AUTO_THREADS_MIN_GRAINS`` grains or
more), most expensive first, and a run takes them at its next event (results do not depend
on the threads, to the last bit) — and the grain-steps the run has done, which the worker
updates at every event, so the campaign's progress bar and ETA move during long runs.  It
writes ``DIR/status.json`` every few seconds, which ``ngf campaign status DIR`` reads.

Stopping: SIGINT, SIGTERM or SIGHUP to the campaign process passes SIGTERM to every worker,
which checkpoints at its next event and exits; workers still there after
``STOP_GRACE`` seconds are killed.  A worker whose campaign process has died gets SIGTERM
from the kernel (Linux ``PR_SET_PDEATHSIG``) or notices it within a second, and stops the
same way.  The same command resumes from the checkpoints.

Dask (``scheduler``): workers only simulate and return the run's ``xarray.Dataset``; the
calling process seals it and writes it into the cache, so a cluster needs no shared file
system, and workers report their progress through a Dask ``Variable`` per run.

``ngf.dem.run``'s ``AUTO_THREADS_MIN_GRAINS`` and ``idle_cores`` are read from that module when
the threads are shared out (imported there, inside the functions), so that a change of them
(a test's) reaches the campaign; ngf.dem.run is also the name of the function, so the module
is not otherwise at hand here.
"""
from __future__ import annotations

import json
import logging
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ngf._kernel_cache import cache_dir
from ngf.campaign.cache import load_verified, run_path, seal
from ngf.dem import CELLS, run
from ngf.dem.run import schedule
from ngf.errors import ParameterError
from ngf.io import write_dataset, write_text
from ngf.material import Material

log = logging.getLogger("ngf.campaign")

#: seconds a stopping campaign waits for its workers to checkpoint before it kills them
STOP_GRACE = 20.0
#: seconds between two writes of status.json
STATUS_EVERY = 2.0
#: seconds between two progress lines where stderr is not a terminal (a log file)
PROGRESS_EVERY = 60.0
#: the attributes of a run file the campaign logs when the run is done
RUN_INFO = ("n_grains", "steps", "wall_time_s", "grain_steps_per_s")


def build(spec):
    """Material and cell objects of a run specification."""
    mat = Material(**spec["material"])
    return mat, CELLS[spec["kind"]](**spec["cell"])


def n_grains(spec):
    """Flowing grains of the run's cell."""
    mat, cell = build(spec)
    return cell.n_grains(mat)


def estimated_cost(spec):
    """Grain-steps the run will take (for ordering and the ETA; a run whose transient is
    extended takes more, and the bar grows when it reports so)."""
    mat, cell = build(spec)
    dt = mat.time_step(spec["dt_fraction"])
    return cell.n_grains(mat) * schedule(cell, dt).n_total


def simulate(spec, checkpoint=None, threads=1, control=None):
    """Run one specification; return the sealed Dataset (called in workers).

    With ``checkpoint`` (local execution) the run checkpoints there every minute and
    resumes from it, so a killed campaign loses minutes of a long run, not the run.
    ``threads`` and ``control`` (see :func:`ngf.dem.run`) do not change a number of the result.
    """
    mat, cell = build(spec)
    ds = run(cell, mat, seed=spec["seed"], integrator=spec["integrator"],
             dt_fraction=spec["dt_fraction"], skin=spec["skin"], threads=threads,
             checkpoint=checkpoint, checkpoint_every=60.0, resume=checkpoint is not None,
             control=control)
    return seal(ds, spec)


def allocate(running, cores, top):
    """Threads for each running run: one each, and the cores left over to those that can
    use threads, most remaining work first, as evenly as possible.

    ``running``: ``{key: (remaining grain-steps, can use threads)}``; ``cores``: the cores
    the campaign may use; ``top``: the most threads a run may have (numba's).  Returns
    ``{key: threads}``.
    """
    out = {k: 1 for k in running}
    spare = max(0, int(cores) - len(running))
    able = sorted((k for k, (_, ok) in running.items() if ok), key=lambda k: -running[k][0])
    while spare > 0 and able:
        given = False
        for k in able:
            if spare == 0:
                break
            if out[k] < top:
                out[k] += 1
                spare -= 1
                given = True
        if not given:
            break
    return out


def threads_per_run(n_grains, workers, cores):
    """Threads for one run when threads are fixed at its start (``rebalance=False``): the
    cores a worker has to itself, for cells large enough that threads pay
    (``ngf.dem.run.AUTO_THREADS_MIN_GRAINS``), else one."""
    import numba

    from ngf.dem.run import AUTO_THREADS_MIN_GRAINS     # read when called (module notes)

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


def check_scheduler(address):
    """Parse a scheduler address and make sure Dask is there to use it (before anything is
    written)."""
    sched = parse_scheduler(address)
    if sched is not None:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise ParameterError("scheduler: dask.distributed is not installed (pip install 'ngf[dask]')") from None
    return sched


class _Stop:
    """SIGINT, SIGTERM and SIGHUP to the campaign process: remember the signal, raise
    KeyboardInterrupt in the main loop (which stops the workers)."""

    SIGNALS = tuple(s for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)) if s)

    def __init__(self):
        self.signum = 0
        self._old = {}
        for sig in self.SIGNALS:
            try:
                self._old[sig] = signal.signal(sig, self._handler)
            except ValueError:      # not the main thread
                pass

    def _handler(self, signum, frame):
        self.signum = signum
        raise KeyboardInterrupt(f"stopped by signal {signum}")

    def restore(self):
        for sig, old in self._old.items():
            signal.signal(sig, old)


def execute(specs, folder, workers=None, scheduler=None, progress=True, rebalance=True):
    """Make sure every run of ``specs`` has a verified file in ``folder/runs``.

    Returns a list of dicts (spec, path, cached, wall_time) in the order of ``specs``.
    ``rebalance=False`` fixes each run's threads when it starts (for comparison).
    """
    folder = Path(folder)
    sched = check_scheduler(scheduler)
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
    todo.sort(key=lambda i: -cost[i])           # longest first: the critical path first
    connection = None if sched is None else connect(sched)   # (before the bar, which would wait at 0 %)
    bar = _Bar(sum(cost.values()), len(todo), progress)
    done = []

    def finish(i, ds=None, info=None):
        path = run_path(folder, specs[i])
        if ds is not None:
            write_dataset(ds, path)
            info = {k: ds.attrs[k] for k in RUN_INFO}
        done.append(i)
        results[i] = {"spec": specs[i], "path": str(path), "cached": False,
                      "wall_time": float(info.get("wall_time_s", float("nan")))}
        log.info("finished %s (%s, %d grains, %d steps, %.0f s, %.3g grain-steps/s)", path.name,
                 specs[i]["kind"], info["n_grains"], info["steps"], info["wall_time_s"],
                 info["grain_steps_per_s"])
        bar.finish(cost[i], info["n_grains"] * info["steps"], path.name)

    t0 = time.perf_counter()
    try:
        if connection is not None:
            _run_dask(specs, todo, connection, finish, bar, cost)
        else:
            workers = workers or min(len(todo), os.cpu_count() or 1)
            _run_local(specs, todo, folder, finish, bar, cost, workers=workers, rebalance=rebalance)
    finally:
        bar.close()
    log.info("%d runs done in %.0f s", len(done), time.perf_counter() - t0)
    return results


class _Bar:
    """The campaign's progress: grain-steps of finished runs plus those reported by the
    running ones; the total grows when a run turns out longer than estimated.

    On a terminal, a bar that rewrites itself; where stderr is not a terminal (a log file),
    one line per finished run and one progress line every ``PROGRESS_EVERY`` seconds (runs
    done, grain-steps done, time elapsed, ETA)."""

    def __init__(self, total, n_runs, show):
        self.n_runs = n_runs
        self.n_done = 0
        self.base = 0.0           # grain-steps of finished runs
        self.total = float(total)
        self.shown = self.total   # the total as shown: never shrinks
        self.pos = 0.0            # grain-steps done, finished runs and running ones
        self.t0 = self.last = time.monotonic()
        self.lines = show and not sys.stderr.isatty()
        self.bar = None
        if show and not self.lines:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, unit="grain-step", unit_scale=True, dynamic_ncols=True,
                            desc=f"campaign 0/{n_runs} runs", smoothing=0.05)

    def update(self, running):
        """``running``: {key: (done grain-steps, total grain-steps of the run now, its estimate)}."""
        extra = sum(max(0.0, t - e) for d, t, e in running.values())
        self.shown = max(self.shown, self.total + extra)
        self.pos = min(self.base + sum(d for d, _, _ in running.values()), self.shown)
        if self.bar is not None:
            self.bar.total = self.shown
            self.bar.n = self.pos
            self.bar.refresh()
        elif self.lines and time.monotonic() - self.last >= PROGRESS_EVERY:
            self.last = time.monotonic()
            self._say(self._progress())

    def finish(self, estimate, actual, name):
        """Run ``name``, estimated at ``estimate`` grain-steps, is done after ``actual``."""
        self.n_done += 1
        self.base += actual
        self.total += max(0.0, actual - estimate)
        self.shown = max(self.shown, self.total)
        self.pos = min(max(self.pos, self.base), self.shown)   # (the running runs counted, not dropped)
        if self.bar is not None:
            self.bar.set_description(f"campaign {self.n_done}/{self.n_runs} runs")
            self.bar.total = self.shown
            self.bar.n = self.pos
            self.bar.refresh()
        elif self.lines:
            self._say(f"finished {name} ({self._progress()})")

    def _progress(self):
        from tqdm import tqdm

        elapsed = time.monotonic() - self.t0
        eta = "?" if self.pos <= 0 else tqdm.format_interval(elapsed * (self.shown - self.pos) / self.pos)
        return (f"{self.n_done}/{self.n_runs} runs, {tqdm.format_sizeof(self.pos)}/"
                f"{tqdm.format_sizeof(self.shown)} grain-steps, {tqdm.format_interval(elapsed)} elapsed, ETA {eta}")

    @staticmethod
    def _say(line):
        print(f"campaign: {line}", file=sys.stderr, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


class SharedControl:
    """The worker's side of the shared arrays (see the module notes)."""

    def __init__(self, slot, threads, progress, totals):
        self.slot = slot
        self._threads, self._progress, self._totals = threads, progress, totals

    def threads(self):
        return int(self._threads[self.slot])

    def report(self, steps, total, n_flow):
        self._progress[self.slot] = float(steps) * n_flow
        self._totals[self.slot] = float(total) * n_flow


def _watch_parent(parent):
    """Stop this worker (SIGTERM to itself) when the campaign process is gone."""
    import threading

    try:                                    # Linux: the kernel sends SIGTERM when the parent dies
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGTERM))     # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass

    def watch():
        while True:
            if os.getppid() != parent:
                os.kill(os.getpid(), signal.SIGTERM)
                return
            time.sleep(1.0)

    threading.Thread(target=watch, daemon=True).start()


@dataclass(frozen=True)
class _Job:
    """One run for a worker process: its specification, checkpoint and run file, its slot in
    the shared arrays, and the campaign process's pid (pickled to the worker under 'spawn')."""

    spec: dict
    checkpoint: str
    path: str
    slot: int
    parent: int


@dataclass(frozen=True, eq=False)
class _Shared:
    """What the campaign process shares with its workers: the arrays of threads, grain-steps
    done and grain-steps in all, one slot per run (module notes), and the queue the workers
    report to."""

    threads: object
    progress: object
    totals: object
    queue: object


def _worker(job, shared):
    """One run in a worker process (the target of its Process: a :class:`_Job` and the
    :class:`_Shared`): simulate, seal, write atomically, report to ``shared.queue``."""
    _watch_parent(job.parent)
    try:
        ds = simulate(job.spec, job.checkpoint, threads=int(shared.threads[job.slot]),
                      control=SharedControl(job.slot, shared.threads, shared.progress, shared.totals))
        write_dataset(ds, job.path)
        shared.queue.put((job.slot, "ok", {k: ds.attrs[k] for k in RUN_INFO}))
    except KeyboardInterrupt as exc:
        shared.queue.put((job.slot, "stopped", str(exc)))
    except BaseException as exc:            # noqa: BLE001 - reported to the campaign process
        import traceback

        shared.queue.put((job.slot, "error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))


def _death_hint(exitcode):
    """What a worker's exit code suggests.  A segmentation fault in a kernel is most often numba's
    cache left inconsistent by two processes that compiled the same parallel kernel into it at
    once (numba issue 10128: a parallel kernel's cache is two files, written one after the
    other); from then on every process that loads it crashes, until the folder is removed."""
    import signal

    if exitcode != -signal.SIGSEGV:
        return ""
    return (f": a segmentation fault. If it happens again, the cache of compiled kernels may be "
            f"corrupt (two processes compiling into an empty cache at once can leave it so): remove "
            f"{cache_dir()} and run the same command again (finished runs are kept)")


def _run_local(specs, todo, folder, finish, bar, cost, *, workers, rebalance):
    """Run ``todo`` (indices into ``specs``, longest first) in worker processes, at most
    ``workers`` at a time; ``finish(i, info=...)`` for each run done.  A signal, a failed run or a
    dead worker stops the others (:func:`_stop_workers`) and raises."""
    runs = _LocalRuns(specs, todo, folder, finish, cost, workers=workers, rebalance=rebalance)
    status = _Status(folder, specs, todo)
    stop = _Stop()
    last = 0.0
    try:
        while runs.pending or runs.running:
            runs.start_waiting()
            if rebalance:
                runs.share_threads()
            runs.collect()
            last = runs.report(bar, status, last)
    except BaseException:
        _stop_workers(runs.running)
        raise
    finally:
        stop.restore()
        status.close()


class _LocalRuns:
    """The runs of a local execution: the shared arrays and queue (:class:`_Shared`), the
    slots waiting to start (``pending``, longest first) and the workers running (``running``,
    slot -> process).  Slot ``k`` is the run ``specs[todo[k]]``."""

    def __init__(self, specs, todo, folder, finish, cost, *, workers, rebalance):
        import multiprocessing as mp

        import numba

        from ngf.dem.run import idle_cores     # read when called (module notes)

        self.specs, self.todo, self.folder, self.finish, self.cost = specs, todo, folder, finish, cost
        self.workers, self.rebalance = workers, rebalance
        self.ctx = mp.get_context("spawn")
        n = len(todo)
        self.shared = _Shared(self.ctx.Array("i", n, lock=False), self.ctx.Array("d", n, lock=False),
                              self.ctx.Array("d", n, lock=False), self.ctx.Queue())
        self.threads, self.progress, self.totals = self.shared.threads, self.shared.progress, self.shared.totals
        self.cores = idle_cores()
        self.top = numba.config.NUMBA_NUM_THREADS
        self.grains = {k: n_grains(specs[i]) for k, i in enumerate(todo)}
        self.pending = list(range(n))
        self.running = {}

    def _spec(self, k):
        """The run specification of slot ``k``."""
        return self.specs[self.todo[k]]

    def _name(self, k):
        """The run file's name of slot ``k``."""
        return run_path(self.folder, self._spec(k)).name

    def _total(self, k):
        """The grain-steps of slot ``k`` in all: as its run reports them, its estimate until then."""
        return self.totals[k] or self.cost[self.todo[k]]

    def start_waiting(self):
        """Start the waiting runs, longest first, while fewer than ``workers`` run."""
        while self.pending and len(self.running) < self.workers:
            self._start(self.pending.pop(0))

    def _start(self, k):
        """Start the worker of slot ``k``: one thread until the next share (``rebalance``), else
        its threads for good (:func:`threads_per_run`)."""
        spec = self._spec(k)
        self.threads[k] = (threads_per_run(self.grains[k], self.workers, self.cores) if not self.rebalance else 1)
        path = run_path(self.folder, spec)
        job = _Job(spec, _ckpt(self.folder, spec), str(path), k, os.getpid())
        p = self.ctx.Process(target=_worker, daemon=False, name=f"ngf-run-{path.stem}", args=(job, self.shared))
        p.start()
        self.running[k] = p
        log.info("started %s (pid %d)", path.name, p.pid)

    def share_threads(self):
        """Share the cores out among the running runs (:func:`allocate`, by the work each has
        left); each takes its new count at its next event."""
        from ngf.dem.run import AUTO_THREADS_MIN_GRAINS     # read when called (module notes)

        share = allocate({k: (max(self._total(k), self.cost[self.todo[k]]) - self.progress[k],
                              self.grains[k] >= AUTO_THREADS_MIN_GRAINS) for k in self.running},
                         self.cores, self.top)
        for k, t in share.items():
            if self.threads[k] != t:
                self.threads[k] = t
                log.info("%s now has %d thread%s", self._name(k), t, "" if t == 1 else "s")

    def collect(self):
        """Take a worker's message (waiting half a second for one), then the last messages of
        the workers that have exited (a worker's last message arrives after it exits)."""
        import queue as queue_mod

        try:
            self._take(self.shared.queue.get(timeout=0.5))
        except queue_mod.Empty:
            pass
        for k, proc in list(self.running.items()):
            if k in self.running and not proc.is_alive():
                self._last_words(k, proc)

    def _last_words(self, k, proc):
        """The messages of the workers, until that of slot ``k``, whose worker has exited;
        RuntimeError (with what its exit code suggests) where none comes within 2 s: it died."""
        import queue as queue_mod

        try:
            while k in self.running:
                self._take(self.shared.queue.get(timeout=2.0))
        except queue_mod.Empty:
            self.running.pop(k)
            raise RuntimeError(f"the worker of {self._name(k)} died (exit code {proc.exitcode})"
                               f"{_death_hint(proc.exitcode)}") from None

    def _take(self, msg):
        """One worker's message ``(slot, what, info)``: its process is joined; a run done goes
        to ``finish``, a stopped one raises KeyboardInterrupt, a failed one RuntimeError."""
        k, what, info = msg
        proc = self.running.pop(k, None)
        if proc is not None:
            proc.join()
        if what == "ok":
            self.finish(self.todo[k], info=info)
        elif what == "stopped":
            raise KeyboardInterrupt(info)
        else:
            raise RuntimeError(f"run {self._name(k)} failed: {info}")

    def report(self, bar, status, last):
        """The running runs' progress to the bar, and to ``status`` (status.json) where
        ``STATUS_EVERY`` seconds have passed since ``last``; returns the time of its last write."""
        now = time.perf_counter()
        bar.update({k: (self.progress[k], self._total(k), self.cost[self.todo[k]]) for k in self.running})
        if now - last < STATUS_EVERY:
            return last
        status.write({self.todo[k]: (p.pid, self.threads[k], self.progress[k], self._total(k))
                      for k, p in self.running.items()})
        return now


def _stop_workers(running):
    """SIGTERM to every running worker (each checkpoints at its next event and exits), then
    SIGKILL to those still there after STOP_GRACE seconds."""
    for proc in running.values():
        if proc.is_alive():
            try:
                os.kill(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    t_end = time.monotonic() + STOP_GRACE
    for proc in running.values():
        proc.join(max(0.0, t_end - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join()
    if running:
        log.info("stopped %d running run%s (checkpoints kept)", len(running), "" if len(running) == 1 else "s")


class _Status:
    """``DIR/status.json``: the campaign process, and each running run's progress."""

    def __init__(self, folder, specs, todo):
        self.path = Path(folder) / "status.json"
        self.specs = specs

    def write(self, running):
        runs = {run_path(self.path.parent, self.specs[i]).name: {
            "pid": int(pid), "threads": int(t), "grain_steps": float(d), "of": float(tot)}
            for i, (pid, t, d, tot) in running.items()}
        try:
            write_text(self.path, json.dumps({"pid": os.getpid(), "updated": time.time(), "running": runs}))
        except OSError:
            pass

    def close(self):
        try:
            self.path.unlink()
        except OSError:
            pass


def connect(sched):
    """A Dask client of a parsed scheduler address, and the local cluster it started (None
    for a remote scheduler).  ParameterError naming the address when no scheduler answers
    there (after Dask's connection timeout) or Dask cannot read it."""
    from dask.distributed import Client, LocalCluster

    if sched[0] == "local":
        cluster = LocalCluster(n_workers=sched[1], threads_per_worker=1, processes=True,
                               dashboard_address=None)
        return Client(cluster), cluster
    try:
        return Client(sched[1]), None
    except (OSError, ValueError) as exc:
        raise ParameterError(f"scheduler = {sched[1]!r}: no Dask scheduler answers there ({exc})") from None


def _run_dask(specs, todo, connection, finish, bar, cost):
    """Run ``todo`` on Dask; ``connection``: the client and cluster of :func:`connect`
    (closed at the end)."""
    from dask.distributed import Variable, wait

    client, cluster = connection
    try:
        futs = {}
        for rank, i in enumerate(todo):
            key = f"ngf-run-{i}-{specs[i]['kind']}"
            futs[client.submit(_dask_simulate, specs[i], key, pure=False, priority=len(todo) - rank,
                               retries=2, key=key)] = i
        pending = set(futs)
        while pending:
            try:
                ready, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
            except TimeoutError:              # none finished within the second
                ready = set()
            for f in ready:
                finish(futs[f], f.result())
            seen = {}
            for f in pending:
                try:
                    d, tot = Variable(f"progress-{f.key}", client=client).get(timeout=0.01)
                except Exception:       # noqa: BLE001 - not reported yet
                    continue
                seen[f] = (d, tot, cost[futs[f]])
            bar.update(seen)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


class _DaskControl:
    """A Dask task's progress, in a Variable the campaign process polls (every 2 s of wall)."""

    def __init__(self, key):
        from dask.distributed import Variable

        self.var = Variable(f"progress-{key}")
        self.last = 0.0

    def threads(self):
        return None

    def report(self, steps, total, n_flow):
        now = time.monotonic()
        if now - self.last >= STATUS_EVERY:
            self.last = now
            try:
                self.var.set((float(steps) * n_flow, float(total) * n_flow))
            except Exception:       # noqa: BLE001 - progress is best effort
                pass


def _dask_simulate(spec, key):
    """A Dask task: the run, with its progress reported as it goes."""
    return simulate(spec, control=_DaskControl(key))
