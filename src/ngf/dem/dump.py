"""Trajectories: frames of a run for OVITO, ParaView or any reader of extended XYZ or LAMMPS dumps.

Two text formats, one frame after another in one file (2D runs as 3D with z = 0):

* ``xyz`` — extended XYZ: a line with the number of grains, then a comment line with
  ``Lattice``, ``Origin``, ``pbc``, ``Properties=id:I:1:type:I:1:pos:R:3:velo:R:3:radius:R:1:
  omega:R:1``, ``Time`` and ``Step``, then one line per grain;
* ``lammps`` — LAMMPS text dump (``ITEM: TIMESTEP``, ``ITEM: TIME``, ``ITEM: NUMBER OF
  ATOMS``, ``ITEM: BOX BOUNDS``, ``ITEM: ATOMS id type x y z vx vy vz radius omegaz``).

Each grain's ``id`` is its number at the start plus 1 (the engine renumbers grains along a
space-filling curve, the id stays); ``type`` is 1 for flowing grains, 2 for the grains of
wall 1 (bottom / inner) and 3 for wall 2 (top / outer).  Frames are sorted by id.  The box:
planar cells are periodic in x over their length (``pbc="T F F"``, LAMMPS ``pp ff pp``)
between the lowest and highest grain surfaces; annular sectors get their bounding box, not
periodic (``F F F``, ``ff ff pp``): the sector's periodicity is a rotation, which neither
format describes.  Units are ngf's (d = m = P_w = 1).

A run (:func:`ngf.dem.run`, ``dump=``) appends a frame at every ``k``-th record step, and
a checkpoint stores the dump's length, so a resumed run cuts the file back to it and
continues: no frame is missing or written twice.  ``ngf export RUN.nc`` writes the frame a
run file holds (its final configuration).
"""
from __future__ import annotations

import io
import os
import shlex
from pathlib import Path

import numpy as np

from ngf.errors import ParameterError
from ngf.periodic import PLANAR_KINDS

FORMATS = ("xyz", "lammps")
SUFFIX = {"xyz": ".xyz", "lammps": ".lammpstrj"}
COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "omega")


def box_of(kind, x, y, radius, L=None):
    """``(lo, hi, periodic)``: the frame's box in x, y, z and which directions are periodic."""
    ylo, yhi = float(np.min(y - radius)), float(np.max(y + radius))
    if kind in PLANAR_KINDS and L is not None:
        return (0.0, ylo, -0.5), (float(L), yhi, 0.5), (True, False, False)
    xlo, xhi = float(np.min(x - radius)), float(np.max(x + radius))
    return (xlo, ylo, -0.5), (xhi, yhi, 0.5), (False, False, False)


def frame(fmt, step, time, *, ids, body, x, y, vx, vy, omega, radius, box):
    """One frame as text (see the module docstring), grains sorted by id."""
    if fmt not in FORMATS:
        raise ParameterError(f"dump_format = {fmt!r}: allowed values are {', '.join(FORMATS)}")
    o = np.argsort(ids, kind="stable")
    n = o.size
    zeros = np.zeros(n)
    cols = np.column_stack([ids[o] + 1, body[o] + 1, x[o], y[o], zeros, vx[o], vy[o], zeros, radius[o], omega[o]])
    lo, hi, pbc = box
    buf = io.StringIO()
    if fmt == "xyz":
        lat = f"{hi[0] - lo[0]!r} 0 0 0 {hi[1] - lo[1]!r} 0 0 0 {hi[2] - lo[2]!r}"
        buf.write(f"{n}\n")
        buf.write(f'Lattice="{lat}" Origin="{lo[0]!r} {lo[1]!r} {lo[2]!r}" pbc="{" ".join("T" if p else "F" for p in pbc)}" '
                  "Properties=id:I:1:type:I:1:pos:R:3:velo:R:3:radius:R:1:omega:R:1 "
                  f"Time={time!r} Step={int(step)}\n")
    else:
        b = " ".join("pp" if p else "ff" for p in pbc[:2]) + " pp"
        buf.write(f"ITEM: TIMESTEP\n{int(step)}\nITEM: TIME\n{time!r}\nITEM: NUMBER OF ATOMS\n{n}\n"
                  f"ITEM: BOX BOUNDS {b}\n")
        for k in range(3):
            buf.write(f"{lo[k]!r} {hi[k]!r}\n")
        buf.write("ITEM: ATOMS id type x y z vx vy vz radius omegaz\n")
    np.savetxt(buf, cols, fmt=["%d", "%d"] + ["%.10g"] * 8)
    return buf.getvalue()


def sim_frame(fmt, sim):
    """The frame of a running :class:`~ngf.dem.run.Simulation` (full radii)."""
    st = sim.st
    n = st.n
    box = box_of(sim.cell.kind, st.x[:n], st.y[:n], st.rad_final[:n], sim.cell.dump_period())
    return frame(fmt, sim.step, sim.step * sim.dt, ids=st.gid[:n], body=st.body[:n], x=st.x[:n],
                 y=st.y[:n], vx=st.vx[:n], vy=st.vy[:n], omega=st.w[:n], radius=st.rad_final[:n],
                 box=box)


def dataset_frame(fmt, ds):
    """The frame of a run file's final configuration (``final_*``)."""
    x, y, r = (ds[f"final_{k}"].values for k in ("x", "y", "radius"))
    kind = ds.attrs["cell_kind"]
    L = ds.attrs.get("cell_width") if kind in PLANAR_KINDS else None
    ids = np.arange(x.size)
    steps = int(ds.attrs.get("steps", 0))
    return frame(fmt, steps, steps * float(ds.attrs.get("dt", 0.0)), ids=ids,
                 body=ds["final_body"].values.astype(int), x=x, y=y, vx=ds["final_vx"].values,
                 vy=ds["final_vy"].values, omega=ds["final_omega"].values, radius=r,
                 box=box_of(kind, x, y, r, L))


def parse_every(value, dt, interval):
    """``(record steps between frames, steps between frames)`` from ``dump_every``: a time
    in sqrt(m/P_w) (``"10"``) or a number of steps (``"5000steps"``), rounded to a whole
    number of the run's record intervals (at least one)."""
    s = str(value).strip().lower()
    try:
        steps = int(s[:-5]) if s.endswith("steps") else float(s) / dt
    except ValueError:
        raise ParameterError(f"dump_every = {value!r}: expected a time (e.g. 10) or a number of steps "
                             "(e.g. 5000steps)") from None
    if not (steps > 0 and np.isfinite(steps)):
        raise ParameterError(f"dump_every = {value!r}: allowed range is (0, inf) (a time, or a number of steps)")
    k = max(1, int(round(steps / interval)))
    return k, k * interval


class Dump:
    """A trajectory file written as a run goes (see the module docstring)."""

    def __init__(self, path, fmt="xyz", every="10"):
        if fmt not in FORMATS:
            raise ParameterError(f"dump_format = {fmt!r}: allowed values are {', '.join(FORMATS)}")
        self.path, self.fmt, self.every = Path(path), fmt, every
        self.k = None

    def start(self, sim, interval, size=None):
        """Open for a run whose records fall every ``interval`` steps: a new file, or with
        ``size`` (a resumed run) the file cut back to that many bytes."""
        self.k, self.every_steps = parse_every(self.every, sim.dt, interval)
        if size is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_bytes(b"")
        else:
            have = self.path.stat().st_size if self.path.exists() else -1
            if have < size:
                raise ParameterError(f"dump = {str(self.path)!r}: holds {max(have, 0)} bytes, the checkpoint "
                                     f"expects {size}; the trajectory cannot be continued")
            with open(self.path, "r+b") as f:
                f.truncate(size)

    def due(self, record_index):
        return record_index % self.k == 0

    def write(self, sim):
        with open(self.path, "a") as f:
            f.write(sim_frame(self.fmt, sim))

    def size(self):
        """Bytes written so far, on disk (for the checkpoint)."""
        with open(self.path, "rb+") as f:
            os.fsync(f.fileno())
        return self.path.stat().st_size


def read_frames(path, fmt):
    """The frames of a dump written by ngf as a list of dicts (``step``, ``time``, ``box``
    and the columns of :data:`COLUMNS`): for tests and quick looks (OVITO reads the files
    with its own readers)."""
    lines = Path(path).read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        if fmt == "xyz":
            n = int(lines[i])
            kv = dict(tok.split("=", 1) for tok in shlex.split(lines[i + 1]))
            fr = {"step": int(kv["Step"]), "time": float(kv["Time"])}
            body = lines[i + 2:i + 2 + n]
            i += 2 + n
        else:
            fr = {"step": int(lines[i + 1]), "time": float(lines[i + 3])}
            n = int(lines[i + 5])
            fr["box"] = [tuple(map(float, lines[i + 7 + k].split())) for k in range(3)]
            body = lines[i + 11:i + 11 + n]
            i += 11 + n
        a = np.loadtxt(io.StringIO("\n".join(body)), ndmin=2)
        fr.update({c: a[:, j] for j, c in enumerate(COLUMNS)})
        out.append(fr)
    return out
