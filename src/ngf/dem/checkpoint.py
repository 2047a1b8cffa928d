"""Checkpoints of one DEM run: everything its future depends on, bitwise.

A checkpoint is the pickled run: the :class:`~ngf.dem.run.Simulation` (positions,
velocities, spins, the gear3 derivatives, radii, masses, wall state and
parameters, the neighbour list with the tangential history of every contact and
its reference positions, accumulators, the random generator) and the
:class:`~ngf.dem.output.RunRecorder` (the sampling schedule, the time series and
the partial per-block sums), plus the position in the event schedule.  Python's
pickle stores numpy arrays byte for byte, so a resumed run continues exactly.

Files: ``PATH`` (newest) and ``PATH.prev`` (the one before), each written to a
temporary file and renamed, each with a SHA-256 of its payload and a key of the
run's inputs.  :func:`load` takes the newest one that is intact and made with the
same inputs.  Checkpoints are for the same ngf version on the same kind of
machine; pickles are not a format to accept from untrusted sources.
"""
from __future__ import annotations

import hashlib
import json
import os
import pickle
import signal
from pathlib import Path

from ngf import __version__
from ngf.errors import ParameterError
from ngf.io import atomic_path

MAGIC = b"NGFCKPT1"


def inputs_key(cell, material, seed, integrator, dt_fraction, skin):
    d = {"cell": cell.as_attrs(), "material": material.as_attrs(), "seed": int(seed),
         "integrator": integrator, "dt_fraction": float(dt_fraction), "skin": float(skin),
         "version": __version__}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def save(path, key, state):
    path = Path(path)
    payload = pickle.dumps({"key": key, **state}, protocol=pickle.HIGHEST_PROTOCOL)
    blob = MAGIC + hashlib.sha256(payload).digest() + payload
    if path.exists():
        os.replace(path, str(path) + ".prev")
    with atomic_path(path, suffix=".ckpt.part") as tmp:
        with open(tmp, "wb") as f:
            f.write(blob)
            f.flush()
            os.fsync(f.fileno())


def _read(path, key):
    try:
        blob = Path(path).read_bytes()
    except OSError:
        return None
    if len(blob) < 40 or blob[:8] != MAGIC:
        return None
    digest, payload = blob[8:40], blob[40:]
    if hashlib.sha256(payload).digest() != digest:
        return None
    state = pickle.loads(payload)
    if state.get("key") != key:
        raise ParameterError(f"checkpoint = {str(path)!r}: made with other inputs or another ngf version; "
                             f"remove it or run without --resume")
    return state


def load(path, key):
    """The newest intact checkpoint at ``path`` (or ``path.prev``), or None if there is none."""
    for p in (Path(path), Path(str(path) + ".prev")):
        if p.exists():
            state = _read(p, key)
            if state is not None:
                return state
    return None


def remove(path):
    for p in (Path(path), Path(str(path) + ".prev")):
        try:
            p.unlink()
        except FileNotFoundError:
            pass


class StopRequest:
    """SIGINT/SIGTERM set a flag (the run checkpoints at its next event and stops)."""

    def __init__(self):
        self.requested = 0
        self._old = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handler)
            except ValueError:      # not the main thread: no signal handling
                pass

    def _handler(self, signum, frame):
        self.requested = signum

    def restore(self):
        for sig, old in self._old.items():
            signal.signal(sig, old)
