"""Recording a run: wall time series, per-block profiles, final configuration.

:class:`RunRecorder` is fed by the run loop (``start()`` where sampling begins,
``record()`` every record interval, ``snapshot()`` at each snapshot) and turns
everything into one ``xarray.Dataset`` whose attributes hold every input parameter,
the seed and the package version.  Samplers coarse-grain the live state with the
functions of :mod:`ngf.measure` and keep only per-block sums.

Blocks.  Sampling runs in blocks of ``n_snapshots / n_blocks`` snapshots from the first
whole block inside the transient to the end of the run, one snapshot per record interval.
The last ``n_blocks`` blocks are the averaging window (dimension ``block``, the
variables every analysis uses); the blocks before it are kept as the record of the
transient (dimension ``transient_block``, the same variables with the prefix
``transient_``, the profiles and loads in single precision), from which the stationarity of the window is
judged and any later window can be analysed.

Mean flow.  Beside the snapshot means of the velocity (Eq. 7 at each snapshot,
``v_theta`` / ``v_x``), every block holds the time mean of the flow from the grains'
displacements between consecutive snapshots (``v_theta_disp`` / ``v_x_disp``,
:mod:`ngf.measure.cg`): each grain's velocity is
integrated over every step, so the thermal noise of the snapshots averages out and the
slow creep far from the driving wall is resolved.
"""
from __future__ import annotations

import numpy as np

from ngf import __version__
from ngf.dem.contact import P_GX, P_GY
from ngf.dem.schedule import Schedule
from ngf.dem.walls import W_ANGLE, W_RO, W_RO_RATE, W_TOP_VY, W_TOP_X, W_TOP_Y
from ngf.measure import cg
from ngf.measure.profiles import grain_stress, kinetic_stress
from ngf.measure.summaries import add_summaries
from ngf.metadata import annotate


KINETIC = "kinetic (streaming) stress {} about the block's mean flow (compression > 0)"
DISP = "time mean of the {} velocity over the block, from the grains' displacements between snapshots (centre velocity)"


class _Block:
    """The sums of one block of snapshots."""

    FIELDS = ("sums", "disp", "nsnap", "load_sums", "load_steps", "wall", "step_end")

    def __init__(self, n_rows, n_grid, n_loads):
        self.sums = np.zeros((n_rows, n_grid))
        self.disp = np.zeros((cg.FLOW_ROWS, n_grid))
        self.nsnap = 0
        self.load_sums = np.zeros(n_loads)
        self.load_steps = 0
        self.wall = 0.0          # sum of the controlled wall's position at the snapshots
        self.step_end = 0

    def fields(self):
        return {name: getattr(self, name) for name in self.FIELDS}

    @classmethod
    def from_fields(cls, f):
        b = cls.__new__(cls)
        for name in cls.FIELDS:
            setattr(b, name, f[name])
        return b


class _BlockSampler:
    """What both samplers share: blocks of snapshots, the grain stresses, the displacement
    flow, and the time means of the wall loads ``LOADS`` over each block's stretch.

    The wall loads are integrated over every step of a block (from the interval means of
    the records, weighted by their lengths), not sampled at the snapshots: the load on a
    wall of rigid grains fluctuates by several times its mean from step to step.  Records
    fall on the snapshot steps, so each record interval lies inside one block.

    The profiles are the sums of :mod:`ngf.measure.cg` for the sampler's ``GEOMETRY``, over
    lines of measure ``norm`` (the cell's width or sector angle).
    """

    LOADS = ()
    GEOMETRY = None
    OLD_ROWS = ()      # where each row of the sums was in the 13 rows of ngf ≤ 15 Dec 2026

    def __setstate__(self, state):
        """Unpickling a format-1 checkpoint (:mod:`ngf.dem.checkpoint`): block sums in the rows
        of the samplers before :mod:`ngf.measure.cg` are put in its rows."""
        self.__dict__.update(state)
        for b in self.blocks + ([self.cur] if self.cur is not None else []):
            if b.sums.shape[0] == 13 and cg.N_ROWS != 13:
                b.sums = b.sums[list(self.OLD_ROWS)]

    def __init__(self, sim, per_block, interval_steps):
        self.sim = sim
        self.per_block = int(per_block)
        self.dt_snap = interval_steps * sim.dt
        self.blocks = []
        self.cur = None
        self.grid = None
        self.px = self.py = None

    def fields(self):
        """The sampler's state as named fields (a checkpoint's, :mod:`ngf.dem.checkpoint`)."""
        return {"blocks": [b.fields() for b in self.blocks],
                "cur": None if self.cur is None else self.cur.fields(),
                "grid": self.grid, "px": self.px, "py": self.py}

    def restore(self, f):
        """The state of :meth:`fields` ``f``."""
        self.blocks = [_Block.from_fields(b) for b in f["blocks"]]
        self.cur = None if f["cur"] is None else _Block.from_fields(f["cur"])
        self.grid, self.px, self.py = f["grid"], f["px"], f["py"]

    # -- the run loop's calls ------------------------------------------------------------
    def start(self):
        """Sampling begins: the grid of the profiles and the reference positions."""
        st = self.sim.st
        self.grid = self._grid()
        self.px = np.zeros(st.n_flow)
        self.py = np.zeros(st.n_flow)
        g = st.gid[:st.n_flow]
        self.px[g] = st.x[:st.n_flow]
        self.py[g] = st.y[:st.n_flow]

    def interval(self, loads, steps):
        """Add ``steps`` steps with the interval-mean ``loads`` (a dict) to the current block."""
        b = self._current()
        b.load_sums += [loads[k] * steps for k in self.LOADS]
        b.load_steps += steps

    def snapshot(self):
        sim = self.sim
        st, nl = sim.st, sim.nl
        if hasattr(sim.cell, "check_flow"):      # a cell without a driving wall (the chute)
            sim.cell.check_flow(st, self.dt_snap)
        b = self._current()
        sig = grain_stress(st.x, st.y, st.rad, st.rad_final, nl.start, nl.nbr, nl.img, nl.fn,
                           nl.ft, sim.p)
        b.sums += self.GEOMETRY.sums(self.grid, st.n_flow, st.x, st.y, st.rad_final, st.vx, st.vy, st.w,
                                     sig, st.mass, self.norm, True)
        self.GEOMETRY.flow_sums(self.grid, st.n_flow, st.x, st.y, st.gid, self.px, self.py, st.rad_final,
                                self.norm, b.disp)
        b.wall += sim.cell.wall_position(sim.W)     # the controlled wall
        b.nsnap += 1
        if b.nsnap == self.per_block:
            b.step_end = sim.step
            self.blocks.append(b)
            self.cur = None

    # -- helpers -------------------------------------------------------------------------
    def _current(self):
        if self.cur is None:
            self.cur = _Block(cg.N_ROWS, self.grid.size, len(self.LOADS))
        return self.cur

    def _load_means(self, blocks):
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.array([b.load_sums / b.load_steps if b.load_steps else
                             np.full(len(self.LOADS), np.nan) for b in blocks]).reshape(len(blocks), len(self.LOADS))

    def _disp_velocity(self, blocks):
        num = np.array([b.disp[1] for b in blocks])
        den = np.array([b.disp[0] for b in blocks]) * self.dt_snap
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)

    def split(self):
        """(window blocks, transient blocks): the last ``n_blocks`` complete blocks, the rest."""
        nb_ = self.sim.cell.n_blocks
        done = self.blocks
        return done[-nb_:], done[:-nb_] if len(done) > nb_ else []

    def _stack(self, blocks):
        """(snapshots per block as a column, the summed profile rows) of ``blocks``."""
        n = np.array([b.nsnap for b in blocks], float)[:, None]
        s = np.array([b.sums for b in blocks]).reshape(len(blocks), cg.N_ROWS, self.grid.size)
        return n, s

    @staticmethod
    def _flow(s):
        """The velocity profile along the flow at the snapshots (Eq. 7): FLOW / WEIGHT."""
        wt = s[:, cg.WEIGHT]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(wt > 0, s[:, cg.FLOW] / np.where(wt > 0, wt, 1), np.nan)


class PlanarSampler(_BlockSampler):
    """Chord-weighted profiles across the gap, summed per block; top-wall loads per block."""

    LOADS = ("F2X", "F2Y")
    GEOMETRY = cg.PLANAR
    OLD_ROWS = (0, 3, 1, 6, 5, 4, 7, 9, 8, 12, 11, 10)

    WALL_SLOTS = (W_TOP_X, W_TOP_Y, W_TOP_VY)     # the wall state on record

    def series_variables(self, col, rec):
        """The wall time series of the planar cell, from the record columns ``col``."""
        return {
            "wall_x": (rec, col["WX"], {"units": "d", "long_name": "top-wall travel"}),
            "wall_y": (rec, col["WY"], {"units": "d", "long_name": "top-wall centre height"}),
            "wall_vy": (rec, col["WVY"], {"units": "d sqrt(P_w/m)"}),
            "wall_shear_force": (rec, col["F2X"], {"units": "P_w d", "long_name": "x load on the top wall, interval mean"}),
            "wall_normal_force": (rec, col["F2Y"], {"units": "P_w d", "long_name": "y load on the top wall, interval mean"}),
            "bottom_shear_force": (rec, col["F1X"], {"units": "P_w d"}),
            "bottom_normal_force": (rec, col["F1Y"], {"units": "P_w d"}),
        }

    def _grid(self):
        h = self.sim.cell.dy
        top = 1.25 * self.sim.W[W_TOP_Y] + 2.0
        return np.arange(0.0, top + h, h)

    @property
    def norm(self):
        return self.sim.cell.width

    def variables(self, blocks):
        n, s = self._stack(blocks)
        vx = self._flow(s)
        kyy, kxy, kxx = kinetic_stress(s)
        loads = dict(zip(self.LOADS, self._load_means(blocks).T))
        fx, fy = loads["F2X"], loads["F2Y"]
        nsnap = n[:, 0]
        dims = ("block", "y")
        return {
            "phi": (dims, s[:, cg.PHI] / n, {"long_name": "packing fraction"}),
            "v_x": (dims, vx, {"long_name": "mean velocity along the flow at the snapshots (Eq. 7, rigid-body field)",
                               "units": "d sqrt(P_w/m)"}),
            "v_x_disp": (dims, self._disp_velocity(blocks), {"long_name": DISP.format("x"), "units": "d sqrt(P_w/m)"}),
            "sigma_xx": (dims, s[:, cg.T_FF] / n, {"long_name": "contact stress xx (compression > 0)", "units": "P_w"}),
            "sigma_xy": (dims, s[:, cg.T_AF] / n, {"long_name": "contact shear stress (symmetric part)", "units": "P_w"}),
            "sigma_yy": (dims, s[:, cg.T_AA] / n, {"long_name": "contact stress yy (compression > 0)", "units": "P_w"}),
            "sigma_k_xx": (dims, kxx / n, {"long_name": KINETIC.format("xx"), "units": "P_w"}),
            "sigma_k_xy": (dims, kxy / n, {"long_name": KINETIC.format("xy"), "units": "P_w"}),
            "sigma_k_yy": (dims, kyy / n, {"long_name": KINETIC.format("yy"), "units": "P_w"}),
            "block_wall_y": (("block",), np.array([b.wall for b in blocks]) / nsnap,
                             {"long_name": "mean top-wall centre height", "units": "d"}),
            "block_wall_shear_force": (("block",), fx, {"long_name": "x load on the top wall, time mean over the block", "units": "P_w d"}),
            "block_wall_normal_force": (("block",), fy, {"long_name": "y load on the top wall, time mean over the block", "units": "P_w d"}),
        }, ("y", self.grid, {"units": "d", "long_name": "height above the bottom wall centres"})


class GravitySampler(PlanarSampler):
    """The planar sampler with the bottom wall's loads per block as well (the cells of
    :mod:`ngf.dem.cells.gravity`: the walls' loads balance the weight together)."""

    LOADS = ("F1X", "F1Y", "F2X", "F2Y")

    def variables(self, blocks):
        out, grid = super().variables(blocks)
        f1x, f1y = self._load_means(blocks).T[:2]
        out["block_bottom_shear_force"] = (("block",), f1x, {
            "long_name": "x load on the bottom wall, time mean over the block", "units": "P_w d"})
        out["block_bottom_normal_force"] = (("block",), f1y, {
            "long_name": "y load on the bottom wall, time mean over the block", "units": "P_w d"})
        return out, grid


class AnnularSampler(_BlockSampler):
    """ψ-weighted radial profiles (Appendix, Eq. 7 and 9), summed per block,
    and the inner-wall torque and outer-wall load per block."""

    LOADS = ("T1", "P2")
    GEOMETRY = cg.ANNULAR
    OLD_ROWS = (0, 2, 1, 3, 5, 4, 7, 8, 9, 10, 11, 12)

    WALL_SLOTS = (W_ANGLE, W_RO, W_RO_RATE)      # the wall state on record

    def series_variables(self, col, rec):
        """The wall time series of the annulus, from the record columns ``col``."""
        cell = self.sim.cell
        return {
            "wall_angle": (rec, col["WX"], {"units": "rad", "long_name": "inner-wall turn angle"}),
            "Ro": (rec, col["WY"], {"units": "d", "long_name": "outer-wall radius"}),
            "Ro_rate": (rec, col["WVY"], {"units": "d sqrt(P_w/m)"}),
            "inner_torque": (rec, col["T1"], {"units": "P_w d²", "long_name": "torque on the inner wall, interval mean"}),
            "outer_pressure": (rec, col["P2"] / (col["WY"] * cell.theta), {"units": "P_w", "long_name": "radial load on the outer wall per arc length, interval mean"}),
        }

    def _grid(self):
        h = self.sim.cell.dr
        return np.arange(self.sim.cell.R, 1.1 * self.sim.W[W_RO] + 2.0 + h, h)

    @property
    def norm(self):
        return self.sim.cell.theta

    def variables(self, blocks):
        n, s = self._stack(blocks)
        vt = self._flow(s)
        krr, krt, ktt = kinetic_stress(s)
        torque, radial = self._load_means(blocks).T
        nsnap = n[:, 0]
        dims = ("block", "r")
        return {
            "phi": (dims, s[:, cg.PHI] / n, {"long_name": "packing fraction"}),
            "v_theta": (dims, vt, {"long_name": "orthoradial velocity at the snapshots (Eq. 7, rigid-body field)",
                                   "units": "d sqrt(P_w/m)"}),
            "v_theta_disp": (dims, self._disp_velocity(blocks), {"long_name": DISP.format("orthoradial"),
                                                                  "units": "d sqrt(P_w/m)"}),
            "sigma_rr": (dims, s[:, cg.T_AA] / n, {"long_name": "contact stress rr (Eq. 9, compression > 0)", "units": "P_w"}),
            "sigma_tt": (dims, s[:, cg.T_FF] / n, {"long_name": "contact stress θθ", "units": "P_w"}),
            "sigma_rt": (dims, s[:, cg.T_AF] / n, {"long_name": "contact stress rθ (symmetric part)", "units": "P_w"}),
            "sigma_k_rr": (dims, krr / n, {"long_name": KINETIC.format("rr"), "units": "P_w"}),
            "sigma_k_tt": (dims, ktt / n, {"long_name": KINETIC.format("θθ"), "units": "P_w"}),
            "sigma_k_rt": (dims, krt / n, {"long_name": KINETIC.format("rθ"), "units": "P_w"}),
            "block_Ro": (("block",), np.array([b.wall for b in blocks]) / nsnap,
                         {"long_name": "mean outer-wall radius", "units": "d"}),
            "block_torque": (("block",), torque, {"long_name": "torque of the grains on the inner wall about the axis, time mean over the block", "units": "P_w d²"}),
            "block_radial_load": (("block",), radial, {"long_name": "outward radial load on the outer wall, time mean over the block", "units": "P_w d"}),
        }, ("r", self.grid, {"units": "d", "long_name": "distance from the axis"})


LOAD_NAMES = ("F1X", "F1Y", "F2X", "F2Y", "T1", "T2", "P2")
#: the columns of a record: time, the three wall slots, the loads, the contact count
N_SERIES = 4 + len(LOAD_NAMES) + 1
#: the sampler of each cell kind: the one place where the recorder looks at the kind
SAMPLERS = {"planar": PlanarSampler, "annular": AnnularSampler, "gravity-shear": GravitySampler,
            "chute": GravitySampler}


class RunRecorder:
    def __init__(self, sim, sch):
        self.sim = sim
        self.sch = sch
        cell = sim.cell
        self.sampler = SAMPLERS[cell.kind](sim, sch.per_block, sch.interval)
        self.series = []
        self.grow_end = 0          # step at which the grains reached full size
        self.last_step = 0         # step of the previous record
        self.decisions = []        # the stationarity tests of an extended transient

    def fields(self):
        """The recorder's state as named fields (a checkpoint's ``rec``,
        :mod:`ngf.dem.checkpoint`); :meth:`from_fields` makes it again, bit for bit."""
        sch = self.sch.fields() if hasattr(self.sch, "fields") else dict(self.sch)   # format 1: a dict
        return {"sch": sch, "series": np.array(self.series, float).reshape(-1, N_SERIES),
                "grow_end": int(self.grow_end), "last_step": int(self.last_step),
                "decisions": list(self.decisions), "sampler": self.sampler.fields()}

    @classmethod
    def from_fields(cls, sim, f):
        """The recorder of :meth:`fields` ``f`` for the Simulation ``sim``."""
        rec = cls(sim, Schedule.from_fields(f["sch"]))
        rec.series = [list(row) for row in f["series"]]
        rec.grow_end, rec.last_step = f["grow_end"], f["last_step"]
        rec.decisions = list(f["decisions"])
        rec.sampler.restore(f["sampler"])
        return rec

    def start(self):
        self.sampler.start()
        self.last_step = self.sim.step

    def record(self):
        sim = self.sim
        loads, nc = sim.take_loads()
        W = sim.W
        a, b, c = self.sampler.WALL_SLOTS    # the moving walls' position, the controlled wall's rate
        self.series.append([sim.step * sim.dt, W[a], W[b], W[c], *loads, nc])
        # the part of this record's interval inside the sampled stretch
        inside = sim.step - max(self.last_step, self.sch.sample_start)
        self.last_step = sim.step
        if inside > 0 and self.sampler.grid is not None:
            self.sampler.interval(dict(zip(LOAD_NAMES, loads)), inside)

    def snapshot(self):
        self.sampler.snapshot()

    def dataset(self, wall_time=float("nan"), summaries=True):
        import xarray as xr

        sim = self.sim
        st = sim.st
        cell = sim.cell
        ser = np.array(self.series) if self.series else np.zeros((0, N_SERIES))
        rec = ("record",)
        col = dict(zip(("t", "WX", "WY", "WVY", *LOAD_NAMES, "nc"), ser.T))
        data_vars = {"t": (rec, col["t"], {"units": "sqrt(m/P_w)", "long_name": "time at the end of the record interval"}),
                     "contacts": (rec, col["nc"], {"long_name": "touching pairs, interval mean"})}
        data_vars.update(self.sampler.series_variables(col, rec))
        smp = self.sampler
        window, transient = smp.split()
        coords = {}
        for blocks, prefix, dim in ((window, "", "block"), (transient, "transient_", "transient_block")):
            if not blocks:
                continue
            prof, grid = smp.variables(blocks)
            coords[grid[0]] = (grid[0], grid[1], grid[2])
            for name, (dims, arr, attrs) in prof.items():
                arr = np.asarray(arr)
                if prefix:
                    arr = arr.astype(np.float32)
                data_vars[prefix + name] = ((dim,) + tuple(dims[1:]), arr, attrs)
            ends = np.array([b.step_end for b in blocks])
            steps = np.array([b.load_steps for b in blocks], float)
            data_vars[prefix + "block_snapshots"] = ((dim,), np.array([b.nsnap for b in blocks], np.int64), {})
            data_vars[prefix + "block_duration"] = ((dim,), steps * sim.dt, {
                "long_name": "time of the block (its wall-load means)", "units": "sqrt(m/P_w)"})
            data_vars[prefix + "block_time_end"] = ((dim,), ends * sim.dt, {
                "long_name": "time at the block's last snapshot", "units": "sqrt(m/P_w)"})
            data_vars[prefix + "block_travel_end"] = ((dim,), ends * sim.dt * cell.V, {
                "long_name": "wall travel at the block's last snapshot", "units": "d"})
        g = ("grain",)
        data_vars.update({
            "final_x": (g, st.x.copy()), "final_y": (g, st.y.copy()),
            "final_vx": (g, st.vx.copy()), "final_vy": (g, st.vy.copy()),
            "final_omega": (g, st.w.copy()), "final_radius": (g, st.rad_final.copy()),
            "final_body": (g, st.body.astype(np.int8), {"long_name": "0 flowing, 1 wall 1 (bottom/inner), 2 wall 2 (top/outer)"}),
        })
        attrs = run_attrs(sim)
        n_steps = sim.step
        per = smp.per_block * self.sch.interval
        start = window[0].step_end - per if window else self.sch.window_start
        attrs.update({"steps": int(n_steps), "n_grains": int(st.n_flow), "n_wall_grains": int(st.n - st.n_flow),
                      "wall_time_s": float(wall_time),
                      "grain_steps_per_s": float(st.n_flow * n_steps / wall_time) if wall_time > 0 else float("nan"),
                      "neighbor_rebuilds": int(sim.nl.builds), "growth_end_step": int(self.grow_end),
                      "window_start_travel": float(start * sim.dt * cell.V),
                      "transient_extensions": int(len(self.decisions))})
        import json

        attrs["transient_tests"] = json.dumps(self.decisions)
        ds = xr.Dataset(data_vars, coords=coords, attrs=attrs)
        if summaries and window and len(window) == cell.n_blocks:
            add_summaries(ds)
        return annotate(ds)


def run_attrs(sim):
    a = {"ngf_version": __version__, "units": "d = 1 (mean diameter), m = 1 (mean mass), P_w = 1",
         "d": 1.0, "m": 1.0, "P_w": float(getattr(sim.cell, "P_w", 1.0)),
         "seed": int(sim.seed), "integrator": sim.integrator, "dt_fraction": sim.dt_fraction,
         "dt": sim.dt, "skin": sim.skin, "contact_time": sim.material.contact_time,
         "threads": int(getattr(sim, "threads", 1))}
    a.update(sim.material.as_attrs())
    a.update(sim.cell.as_attrs())
    if hasattr(sim.cell, "gravity"):       # the body force the cell's statics set (ngf.dem.cells.gravity)
        a.update(gravity_x=float(sim.p[P_GX]), gravity_y=float(sim.p[P_GY]),
                 flowing_mass=float(np.sum(sim.st.mass[:sim.st.n_flow])))
    return a


def state_file(ds):
    """The final configuration of a run as a small Dataset (a *state file*): the ``final_*``
    variables and every attribute of the run, plus the source run's hash and end.  A cell with
    ``start`` = its path begins from it (a warm start, :mod:`ngf.dem.cells.protocol`).
    Velocities and spins are kept in single precision, positions and radii in double."""
    import xarray as xr

    keep = {}
    for k in ("final_x", "final_y", "final_radius", "final_body"):
        keep[k] = ds[k]
    for k in ("final_vx", "final_vy", "final_omega"):
        keep[k] = ds[k].astype(np.float32)
    out = xr.Dataset(keep)
    out.attrs = {k: v for k, v in ds.attrs.items() if k not in ("stationarity", "transient_tests", "data_sha256")}
    out.attrs["state_of_run"] = str(ds.attrs.get("run_hash", ""))
    out.attrs["state_travel"] = float(ds.attrs.get("steps", 0)) * float(ds.attrs.get("dt", 0.0)) * float(ds.attrs.get("cell_V", 0.0))
    return annotate(out)
