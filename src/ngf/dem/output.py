"""Recording a run: wall time series, per-block profiles, final configuration.

:class:`RunRecorder` is fed by the run loop (``record()`` every record interval,
``snapshot()`` at each snapshot) and turns everything into one
``xarray.Dataset`` whose attributes hold every input parameter, the seed and
the package version.  Samplers coarse-grain the live state with the functions
of :mod:`ngf.measure` and keep only per-block sums.
"""
from __future__ import annotations

import numpy as np

from ngf import __version__
from ngf.dem.walls import W_F1X, W_F1Y, W_F2X, W_F2Y, W_VY, W_X, W_Y
from ngf.measure.profiles import grain_stress, strip_profiles


class PlanarSampler:
    """Chord-weighted profiles across the gap, summed per block."""

    def __init__(self, sim, n_blocks, per_block):
        self.sim = sim
        self.n_blocks = n_blocks
        self.per_block = per_block
        self.count = 0
        self.yg = None
        self.sums = None
        self.wall_y = np.zeros(n_blocks)
        self.nsnap = np.zeros(n_blocks)

    def snapshot(self):
        sim = self.sim
        st, nl = sim.st, sim.nl
        if self.yg is None:
            h = sim.cell.dy
            top = 1.25 * sim.W[W_Y] + 2.0
            self.yg = np.arange(0.0, top + h, h)
            self.sums = np.zeros((self.n_blocks, 7, self.yg.size))
        b = min(self.count // self.per_block, self.n_blocks - 1)
        sig = grain_stress(st.x, st.y, st.rad, st.rad_final, nl.start, nl.nbr, nl.img, nl.fn,
                           nl.ft, sim.p)
        self.sums[b] += strip_profiles(self.yg, st.n_flow, st.y, st.rad_final, st.vx, st.vy,
                                       sig, sim.cell.width)
        self.wall_y[b] += sim.W[W_Y]
        self.nsnap[b] += 1
        self.count += 1

    def variables(self):
        n = self.nsnap[:, None]
        s = self.sums
        with np.errstate(invalid="ignore", divide="ignore"):
            vx = np.where(s[:, 3] > 0, s[:, 1] / np.where(s[:, 3] > 0, s[:, 3], 1), np.nan)
        dims = ("block", "y")
        return {
            "phi": (dims, s[:, 0] / n, {"long_name": "packing fraction"}),
            "v_x": (dims, vx, {"long_name": "mean velocity along the flow", "units": "d sqrt(P_w/m)"}),
            "sigma_xx": (dims, s[:, 4] / n, {"long_name": "contact stress xx (compression > 0)", "units": "P_w"}),
            "sigma_xy": (dims, s[:, 5] / n, {"long_name": "contact shear stress (symmetric part)", "units": "P_w"}),
            "sigma_yy": (dims, s[:, 6] / n, {"long_name": "contact stress yy (compression > 0)", "units": "P_w"}),
            "block_wall_y": (("block",), self.wall_y / self.nsnap, {"long_name": "mean top-wall centre height", "units": "d"}),
            "block_snapshots": (("block",), self.nsnap.astype(np.int64), {}),
        }, {"y": ("y", self.yg, {"units": "d", "long_name": "height above the bottom wall centres"})}


class RunRecorder:
    def __init__(self, sim, sch):
        self.sim = sim
        self.sch = sch
        cell = sim.cell
        per_block = int(np.ceil(cell.n_snapshots / cell.n_blocks))
        self.sampler = PlanarSampler(sim, cell.n_blocks, per_block)
        self.series = []

    def record(self):
        sim = self.sim
        loads, nc = sim.take_loads()
        W = sim.W
        self.series.append([sim.step * sim.dt, W[W_X], W[W_Y], W[W_VY],
                            loads[W_F2X - W_F1X], loads[W_F2Y - W_F1X],
                            loads[W_F1X - W_F1X], loads[W_F1Y - W_F1X], nc])

    def snapshot(self):
        self.sampler.snapshot()

    def dataset(self, wall_time=float("nan")):
        import xarray as xr

        from ngf.measure.bulk import planar_bulk

        sim = self.sim
        st = sim.st
        ser = np.array(self.series) if self.series else np.zeros((0, 9))
        rec = ("record",)
        data_vars = {
            "t": (rec, ser[:, 0], {"units": "sqrt(m/P_w)", "long_name": "time at the end of the record interval"}),
            "wall_x": (rec, ser[:, 1], {"units": "d", "long_name": "top-wall travel"}),
            "wall_y": (rec, ser[:, 2], {"units": "d", "long_name": "top-wall centre height"}),
            "wall_vy": (rec, ser[:, 3], {"units": "d sqrt(P_w/m)"}),
            "wall_shear_force": (rec, ser[:, 4], {"units": "P_w d", "long_name": "x load on the top wall, interval mean"}),
            "wall_normal_force": (rec, ser[:, 5], {"units": "P_w d", "long_name": "y load on the top wall, interval mean"}),
            "bottom_shear_force": (rec, ser[:, 6], {"units": "P_w d"}),
            "bottom_normal_force": (rec, ser[:, 7], {"units": "P_w d"}),
            "contacts": (rec, ser[:, 8], {"long_name": "touching pairs, interval mean"}),
        }
        prof, coords = self.sampler.variables()
        data_vars.update(prof)
        g = ("grain",)
        data_vars.update({
            "final_x": (g, st.x.copy()), "final_y": (g, st.y.copy()),
            "final_vx": (g, st.vx.copy()), "final_vy": (g, st.vy.copy()),
            "final_omega": (g, st.w.copy()), "final_radius": (g, st.rad_final.copy()),
            "final_body": (g, st.body.astype(np.int8), {"long_name": "0 flowing, 1 bottom wall, 2 top wall"}),
        })
        attrs = run_attrs(sim)
        n_steps = sim.step
        attrs.update({"steps": int(n_steps), "n_grains": int(st.n_flow), "n_wall_grains": int(st.n - st.n_flow),
                      "wall_time_s": float(wall_time),
                      "grain_steps_per_s": float(st.n_flow * n_steps / wall_time) if wall_time > 0 else float("nan"),
                      "neighbor_rebuilds": int(sim.nl.builds)})
        ds = xr.Dataset(data_vars, coords=coords, attrs=attrs)
        bulk = planar_bulk(ds)
        for k in ("mu", "I", "P", "tau", "gamma_dot", "phi"):
            ds[f"bulk_{k}"] = ((), bulk[k])
            ds[f"bulk_{k}_err"] = ((), bulk[k + "_err"])
        win = ds["t"].values > sch_t0(self.sch, sim.dt)
        if win.any():
            ds["wall_mu"] = ((), float(abs(ds["wall_shear_force"].values[win].mean())
                                       / ds["wall_normal_force"].values[win].mean()))
        return ds


def sch_t0(sch, dt):
    return sch["n_steady"] * dt


def run_attrs(sim):
    a = {"ngf_version": __version__, "units": "d = 1 (mean diameter), m = 1 (mean mass), P_w = 1",
         "d": 1.0, "m": 1.0, "P_w": float(getattr(sim.cell, "P_w", 1.0)),
         "seed": int(sim.seed), "integrator": sim.integrator, "dt_fraction": sim.dt_fraction,
         "dt": sim.dt, "skin": sim.skin, "contact_time": sim.material.contact_time}
    a.update(sim.material.as_attrs())
    a.update(sim.cell.as_attrs())
    return a
