"""Campaign definitions: the TOML schema, validation, presets.

A campaign is a TOML file and the same thing as a :class:`Campaign` object::

    [campaign]            name, seed, integrator, dt_fraction, skin
    [[material]]          one table per material: mu_surf and any Material field
    [planar]              V = [...], gap, width, travel_steady, travel_average,
                          n_snapshots, n_blocks, exclude, t_min, steady, travel_max, start,
                          dt_fraction (the time step of these runs; the campaign's when absent)
    [[annular]]           one table per cell: R, sector, V, Ro_factor, travel_steady,
                          travel_average, n_snapshots, n_blocks, steady, travel_max, start,
                          dt_fraction
    [calibration]         I_range, bc, n_boot, A_bounds, stress ("contact": the paper's
                          contact stress; "total": contact + kinetic), average ("area":
                          the continuum stress in both cells; "grains": per unit grain
                          area, σ/φ, in both; "paper": grains in the planar cell, area in
                          the annulus, the conventions the paper's Table 2 and Eq. 9 imply),
                          transients, transient_window (A from the windows of that length
                          starting at each of these wall travels, cut from the runs' records),
                          batches (0: the annuli's blocks; k: merged into k batches first),
                          interval ("bootstrap": the batches resampled, the wall stress held;
                          "jackknife": A refitted without each batch of each annulus, every
                          quantity remade; see ngf.calibrate.fit_A)
    [[override]]          one material's runs of one cell with a protocol of their own:
                          mu_surf, cell ("planar" | "annular"), R (annular) or V (planar) to
                          pick one run (all of that cell when absent), and any of
                          travel_steady, travel_average, travel_max, n_snapshots, n_blocks,
                          dt_fraction (a material whose creeping zone needs a longer transient,
                          say: only the runs it names change, and with them their cache files);
                          or, for the planar cell, extra_V = [...]: this material's planar cell
                          also at these velocities (a material whose law needs a lower I),
                          with the [planar] protocol and any override that names that V;
                          for the chute, mu_w too (a material's chutes at their own stress ratio),
                          for planar shear under gravity, weight
    [[gravity_shear]]     one table per cell of planar shear under gravity (a run per material,
                          predicted, not fitted): V, gap, width, weight and the protocol keys;
                          mu_surf: this material's cell alone (every material's when absent)
    [[chute]]             one table per vertical chute: W, length, mu_w and the protocol keys
                          (times: the chute has no moving wall); mu_surf as above
    [[annular]] predict = true: an annulus the calibration leaves out, predicted instead
    [prediction]          how the prediction cells are predicted (ngf.prediction): constants
                          ("campaign": this campaign's own calibration of the material; "paper":
                          the paper's Table 2; or a path: a result folder, a folder of result
                          folders with its results.json, a campaign's results.json), bc, i_max,
                          pressure ("statics" | "measured")

A campaign needs [planar] only to calibrate: one of prediction cells alone, with constants
from elsewhere, has no [planar] table.

Every key is checked: an unknown key, a wrong type or an out-of-range value
raises :class:`ngf.errors.ParameterError` naming the key and what is allowed.
"""
from __future__ import annotations

import copy
import inspect
import json
import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from ngf.calibrate import fit_A
from ngf.dem import CELLS, AnnularCell, ChuteCell, GravityShearCell, PlanarCell
from ngf.dem import run as engine_run
from ngf.dem.cells.annular import TABLE1
from ngf.dem.cells.protocol import Protocol, check_start_material, start_path
from ngf.errors import ParameterError, check_choice, check_number
from ngf.material import Material, check_dt_fraction
from ngf.measure.bulk import STRESS
from ngf.published import I_WINDOW

PRESETS = ("quick", "study", "paper")
#: the shortest inner-wall arc of Table 1's sectors [d] (R = 25 and 50: 2π·25/4 = 39.3)
MIN_TABLE1_ARC = 2 * math.pi * 25.0 / 4

# key -> (type, default); type is float, int, str, bool or "floats" (list of floats)
#: keys whose default None means "absent" (an annulus's sector: Table 1's; a cell's time step:
#: the campaign's; an annulus's predict: false), not "required"
OPTIONAL = {"sector", "dt_fraction", "predict"}
#: ... and in the prediction cells' tables, mu_surf (absent: every material's cell)
CELL_OPTIONAL = OPTIONAL | {"mu_surf"}
#: the TOML types of the dataclass fields' annotations
_TYPES = {"float": float, "int": int, "str": str, "bool": bool}


def _keys(cls, names):
    """The TOML keys ``names`` (space-separated) of a table whose values are fields of the
    dataclass ``cls``: key -> (type, default), both the field's, so that each default is
    written once, where the cell or the material declares it."""
    f = {x.name: x for x in fields(cls)}
    return {n: (_TYPES[f[n].type], f[n].default) for n in names.split()}


#: the engine's defaults of a run (the signature of ngf.dem.run)
_RUN = {k: v.default for k, v in inspect.signature(engine_run).parameters.items()}
CAMPAIGN_KEYS = {"name": (str, "campaign"), "seed": (int, _RUN["seed"]), "integrator": (str, _RUN["integrator"]),
                 "dt_fraction": (float, _RUN["dt_fraction"]), "skin": (float, _RUN["skin"])}
MATERIAL_KEYS = {"mu_surf": (float, None), **_keys(Material, "e kt_kn kn polydispersity damping")}
PLANAR_KEYS = {"V": ("floats0", None),
               **_keys(PlanarCell, "gap width travel_steady travel_average n_snapshots n_blocks exclude"),
               "t_min": (float, 0.0), **_keys(PlanarCell, "steady travel_max start"), "dt_fraction": (float, None)}
ANNULAR_KEYS = {"R": (float, None),
                **_keys(AnnularCell, "sector V Ro_factor travel_steady travel_average n_snapshots n_blocks "
                                     "steady travel_max start"),
                "dt_fraction": (float, None), "predict": (bool, None)}
#: the protocol keys of the prediction cells' tables, with the campaign's defaults where they
#: are not the cell's: the windows the prediction study measured steady
#: (validation/prediction/README.md)
_PROTOCOL = {"n_snapshots": (int, 1200), "n_blocks": (int, 12), "steady": (str, "test"),
             **_keys(Protocol, "travel_max start"), "dt_fraction": (float, None)}
GRAVITY_SHEAR_KEYS = {**_keys(GravityShearCell, "V gap width weight"),
                      "travel_steady": (float, 400.0), "travel_average": (float, 600.0), **_PROTOCOL,
                      "mu_surf": (float, None)}
CHUTE_KEYS = {"W": (float, None), **_keys(ChuteCell, "length"), "mu_w": (float, None),
              **_keys(ChuteCell, "travel_steady travel_average"), **_PROTOCOL,
              **_keys(ChuteCell, "n_snapshots n_blocks"), "travel_max": (float, 2000.0),
              "mu_surf": (float, None)}
PREDICTION_KEYS = {"constants": (str, "campaign"), "bc": (str, "dirichlet"), "i_max": (float, I_WINDOW[1]),
                   "i_min": (float, 0.0), "pressure": (str, "statics")}
#: the prediction cells: section -> (cell kind, the keys that pick one of its runs in an override)
PREDICTION_CELLS = {"gravity_shear": ("gravity-shear", ("V",)), "chute": ("chute", ("W",))}
#: the calibration's defaults (the signature of ngf.calibrate.fit_A)
_FIT = {k: v.default for k, v in inspect.signature(fit_A).parameters.items()}
CALIBRATION_KEYS = {"I_range": ("floats", list(_FIT["I_range"])), "bc": (str, _FIT["bc"]), "n_boot": (int, _FIT["n_boot"]),
                    "A_bounds": ("floats", list(_FIT["A_bounds"])), "stress": (str, "contact"),
                    "average": (str, "area"), "transients": ("floats0", []),
                    "transient_window": (float, 200.0), "batches": (int, 0), "interval": (str, "bootstrap")}
#: the ways the calibration makes A's interval: calibration.interval -> fit_A's interval_method
INTERVALS = {"bootstrap": "t", "jackknife": "jackknife"}
#: calibration.average -> (planar, annular) stress averages (see ngf.measure.bulk)
AVERAGES = {"area": ("area", "area"), "grains": ("grains", "grains"), "paper": ("grains", "area")}
#: the keys an [[override]] may change (the selectors mu_surf, cell, R and V pick the runs)
OVERRIDE_KEYS = {"travel_steady": float, "travel_average": float, "travel_max": float,
                 "n_snapshots": int, "n_blocks": int, "dt_fraction": float, "mu_w": float, "weight": float}
#: the cells an override may name, with the keys that pick one of its runs
OVERRIDE_CELLS = {"planar": ("V",), "annular": ("R",), "gravity-shear": ("V",), "chute": ("W",)}
#: an [[override]] of the planar cell may instead add velocities for its material
EXTRA_V = "extra_V"
OVERRIDE_SELECTORS = {"mu_surf": float, "cell": str, "R": float, "V": float, "W": float}
SECTIONS = {"campaign": CAMPAIGN_KEYS, "material": MATERIAL_KEYS, "planar": PLANAR_KEYS,
            "annular": ANNULAR_KEYS, "calibration": CALIBRATION_KEYS, "override": OVERRIDE_KEYS,
            "gravity_shear": GRAVITY_SHEAR_KEYS, "chute": CHUTE_KEYS, "prediction": PREDICTION_KEYS}


def _coerce(where, key, value, kind):
    name = f"{where}.{key}"
    if kind in ("floats", "floats0"):
        if not isinstance(value, list) or (kind == "floats" and not value):
            raise ParameterError(f"{name} = {value!r}: expected a {'non-empty ' * (kind == 'floats')}list of numbers")
        return [_coerce(where, f"{key}[{i}]", v, float) for i, v in enumerate(value)]
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{name} = {value!r}: expected a number")
        if not math.isfinite(value):
            raise ParameterError(f"{name} = {value!r}: must be finite")
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"{name} = {value!r}: expected an integer")
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(f"{name} = {value!r}: expected true or false")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise ParameterError(f"{name} = {value!r}: expected a string")
        return value
    raise AssertionError(kind)


def _table(where, data, keys, optional=OPTIONAL):
    if not isinstance(data, dict):
        raise ParameterError(f"{where} = {data!r}: expected a table")
    out = {}
    for k, v in data.items():
        if k not in keys:
            raise ParameterError(f"{where}.{k}: unknown key; allowed keys are {', '.join(sorted(keys))}")
        if v is None and k in optional:        # (as to_dict writes an absent one)
            continue
        out[k] = _coerce(where, k, v, keys[k][0])
    for k, (kind, default) in keys.items():
        if k not in out:
            if default is None and k not in optional:
                raise ParameterError(f"{where}.{k}: missing (required)")
            out[k] = copy.deepcopy(default)
    return out


def _override(where, data):
    """One [[override]] table, checked for its keys and types (what it selects is checked by
    :meth:`Campaign.validate`)."""
    if not isinstance(data, dict):
        raise ParameterError(f"{where} = {data!r}: expected a table")
    allowed = {**OVERRIDE_SELECTORS, **OVERRIDE_KEYS, EXTRA_V: "floats"}
    out = {}
    for k, v in data.items():
        if k not in allowed:
            raise ParameterError(f"{where}.{k}: unknown key; allowed keys are {', '.join(allowed)}")
        out[k] = _coerce(where, k, v, allowed[k])
    if EXTRA_V in out:
        if out.get("cell") != "planar" or "V" in out or set(out) & set(OVERRIDE_KEYS):
            raise ParameterError(f"{where}.{EXTRA_V}: adds planar velocities to one material, so its table "
                                 "has mu_surf, cell = 'planar' and extra_V alone (an override with V = ... "
                                 "gives such a run a protocol of its own)")
        return out
    for k in ("mu_surf", "cell"):
        if k not in out:
            raise ParameterError(f"{where}.{k}: missing (required)")
    if out["cell"] not in OVERRIDE_CELLS:
        raise ParameterError(f"{where}.cell = {out['cell']!r}: allowed values are "
                             f"{', '.join(repr(c) for c in OVERRIDE_CELLS)}")
    mine = OVERRIDE_CELLS[out["cell"]]
    for k in set(out) & {"R", "V", "W"} - set(mine):
        raise ParameterError(f"{where}: a {out['cell']} override picks its run by {' or '.join(mine)}, not by {k}")
    for k, cell in (("mu_w", "chute"), ("weight", "gravity-shear")):
        if k in out and out["cell"] != cell:
            raise ParameterError(f"{where}.{k}: only a {cell} override sets {k} (this one names cell = {out['cell']!r})")
    if not set(out) & set(OVERRIDE_KEYS):
        raise ParameterError(f"{where}: changes nothing; give at least one of {', '.join(OVERRIDE_KEYS)} "
                             f"(or {EXTRA_V} for the planar cell)")
    return out


def _applies(o, material, cell, value):
    """Whether override ``o`` changes the run of ``material`` in ``cell`` whose selector (V, R
    or W: ``OVERRIDE_CELLS``) is ``value``."""
    key = OVERRIDE_CELLS[cell][0]
    return (o["mu_surf"] == material["mu_surf"] and o["cell"] == cell
            and (key not in o or o[key] == value))


def _overridden(table, overrides, material, cell, value):
    """``table`` (a [planar] or [[annular]] table) with the overrides of this run applied."""
    out = dict(table)
    for o in overrides:
        if _applies(o, material, cell, value):
            out.update({k: v for k, v in o.items() if k in OVERRIDE_KEYS})
    return out


def _predicts(d):
    """Whether a campaign's raw tables have prediction cells."""
    return any(d.get(sec) for sec in PREDICTION_CELLS) or any(
        isinstance(a, dict) and a.get("predict") for a in d.get("annular", []) or [])


def _extra_V(overrides, mu_surf):
    """The planar velocities the overrides add for the material of ``mu_surf``."""
    return [V for o in overrides if o["mu_surf"] == mu_surf for V in o.get(EXTRA_V, [])]


@dataclass
class Campaign:
    """A validated campaign (see the module docstring for the schema)."""

    campaign: dict
    materials: list
    planar: dict
    annular: list
    calibration: dict = field(default_factory=dict)
    overrides: list = field(default_factory=list)
    gravity_shear: list = field(default_factory=list)
    chute: list = field(default_factory=list)
    #: the [prediction] table (None when absent: the defaults of PREDICTION_KEYS apply)
    prediction: dict | None = None

    @classmethod
    def from_dict(cls, d):
        if not isinstance(d, dict):
            raise ParameterError("campaign: expected a TOML table at the top level")
        for k in d:
            if k not in SECTIONS:
                raise ParameterError(f"{k}: unknown section; allowed sections are {', '.join(SECTIONS)}")
        camp = _table("campaign", d.get("campaign", {}), CAMPAIGN_KEYS)
        mats = d.get("material")
        if not isinstance(mats, list) or not mats:
            raise ParameterError("material: at least one [[material]] table is required")
        materials = [_table(f"material[{i}]", m, MATERIAL_KEYS) for i, m in enumerate(mats)]
        cells = {}
        # a campaign of prediction cells alone needs no [planar] table (no planar runs)
        planar = _table("planar", d.get("planar", {} if "planar" in d or not _predicts(d) else {"V": []}),
                        PLANAR_KEYS)
        for sec in ("annular",) + tuple(PREDICTION_CELLS):
            t = d.get(sec, [])
            if not isinstance(t, list):
                raise ParameterError(f"{sec}: expected [[{sec}]] tables")
            opt = CELL_OPTIONAL if sec in PREDICTION_CELLS else OPTIONAL
            cells[sec] = [_table(f"{sec}[{i}]", a, SECTIONS[sec], opt) for i, a in enumerate(t)]
        calib = _table("calibration", d.get("calibration", {}), CALIBRATION_KEYS)
        if calib["interval"] == CALIBRATION_KEYS["interval"][1]:
            del calib["interval"]           # (the default stays out of earlier results' keys)
        ov = d.get("override", [])
        if not isinstance(ov, list):
            raise ParameterError("override: expected [[override]] tables")
        overrides = [_override(f"override[{i}]", o) for i, o in enumerate(ov)]
        pred = _table("prediction", d["prediction"], PREDICTION_KEYS) if "prediction" in d else None
        c = cls(camp, materials, planar, cells["annular"], calib, overrides, cells["gravity_shear"],
                cells["chute"], pred)
        c.validate()
        return c

    @classmethod
    def from_toml(cls, text, source="campaign file"):
        try:
            d = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError(f"{source}: not valid TOML ({exc})") from None
        return cls.from_dict(d)

    @classmethod
    def load(cls, path):
        p = Path(path)
        if not p.is_file():
            raise ParameterError(f"campaign = {str(path)!r}: no such file")
        try:
            text = p.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"campaign = {str(path)!r}: cannot be read ({exc})") from None
        return cls.from_toml(text, source=f"campaign = {str(path)!r}")

    @classmethod
    def preset(cls, name):
        if name not in PRESETS:
            raise ParameterError(f"preset = {name!r}: allowed values are {', '.join(map(repr, PRESETS))}")
        text = resources.files("ngf.campaign").joinpath("presets", f"{name}.toml").read_text()
        return cls.from_toml(text, source=f"preset {name!r}")

    def only(self, material):
        """This campaign for one of its materials: its runs are the full campaign's runs of
        that material (the same specifications, the same cache files)."""
        if material not in self.materials:
            raise ParameterError(f"material = {material!r}: not one of the campaign's materials")
        return Campaign(copy.deepcopy(self.campaign), [copy.deepcopy(material)], copy.deepcopy(self.planar),
                        copy.deepcopy(self.annular), copy.deepcopy(self.calibration),
                        [copy.deepcopy(o) for o in self.overrides if o["mu_surf"] == material["mu_surf"]],
                        *([copy.deepcopy(t) for t in getattr(self, sec)
                           if t.get("mu_surf") in (None, material["mu_surf"])] for sec in PREDICTION_CELLS),
                        copy.deepcopy(self.prediction))

    def to_dict(self):
        """The campaign as plain data (a copy: editing it leaves the campaign as it is)."""
        # (the keys added since the first result folders stay out while absent, so that the
        # dict of a campaign without them is what it was)
        d = {"campaign": self.campaign, "material": self.materials, "planar": self.planar,
             "annular": [{k: v for k, v in a.items() if not (k == "predict" and v is None)} for a in self.annular],
             "calibration": self.calibration}
        if self.overrides:          # (absent when there are none, as in the files before them)
            d["override"] = self.overrides
        for sec in PREDICTION_CELLS:    # (likewise the prediction cells and settings)
            if getattr(self, sec):
                d[sec] = [{k: v for k, v in t.items() if not (k == "mu_surf" and v is None)}
                          for t in getattr(self, sec)]
        if self.prediction is not None:
            d["prediction"] = self.prediction
        return copy.deepcopy(d)

    @property
    def calibrates(self):
        """Whether the campaign calibrates its materials (planar runs and annuli to fit A on)."""
        return bool(self.planar["V"]) or any(not a.get("predict") for a in self.annular)

    @property
    def predicts(self):
        """Whether the campaign has prediction cells (gravity shear, chutes, predicted annuli)."""
        return bool(self.gravity_shear or self.chute or any(a.get("predict") for a in self.annular))

    def prediction_settings(self):
        """The [prediction] table, or its defaults."""
        return dict(self.prediction) if self.prediction is not None else {k: v for k, (_, v) in PREDICTION_KEYS.items()}

    def to_toml(self):
        return dump_toml(self.to_dict())

    def validate(self):
        """Build every object once, so range errors surface before anything runs."""
        self._check_run_settings()
        for m in self.materials:
            Material(**m)
        self._check_overrides()
        self._check_prediction_cells()
        self._check_runs()
        self._check_calibration()
        self._check_prediction()

    def _check_run_settings(self):
        """The run-wide settings, and the time step any cell table sets for its own runs."""
        check_choice("campaign.integrator", self.campaign["integrator"], ("verlet", "gear3"))
        check_dt_fraction(self.campaign["dt_fraction"], "campaign.dt_fraction")
        tables = [("planar", self.planar)] + [(f"annular[{i}]", a) for i, a in enumerate(self.annular)]
        tables += [(f"{sec}[{i}]", t) for sec in PREDICTION_CELLS for i, t in enumerate(getattr(self, sec))]
        for where, t in tables:
            if t.get("dt_fraction") is not None:
                check_dt_fraction(t["dt_fraction"], f"{where}.dt_fraction")
        check_number("campaign.skin", self.campaign["skin"], 0.0, 2.0, lo_open=True)
        check_number("campaign.seed", self.campaign["seed"], 0, 2**63 - 1, integer=True)
        check_number("planar.t_min", self.planar["t_min"], 0.0, 1e7)

    def _check_overrides(self):
        """Each [[override]] names a material, and a velocity or radius, of the campaign."""
        mus = [m["mu_surf"] for m in self.materials]
        for i, o in enumerate(self.overrides):
            if o["mu_surf"] not in mus:
                raise ParameterError(f"override[{i}].mu_surf = {o['mu_surf']!r}: not one of the campaign's "
                                     f"materials ({', '.join(f'{m:g}' for m in mus)})")
            Vs = self.planar["V"] + _extra_V(self.overrides, o["mu_surf"])
            if o["cell"] == "planar" and "V" in o and o["V"] not in Vs:
                raise ParameterError(f"override[{i}].V = {o['V']!r}: not one of planar.V or this material's "
                                     f"extra_V ({', '.join(f'{v:g}' for v in Vs)})")
            if "dt_fraction" in o:
                check_dt_fraction(o["dt_fraction"], f"override[{i}].dt_fraction")
            for j, V in enumerate(o.get(EXTRA_V, [])):
                check_number(f"override[{i}].{EXTRA_V}[{j}]", V, 0.0, None, lo_open=True)
                before = _extra_V(self.overrides[:i], o["mu_surf"]) + o[EXTRA_V][:j]
                if V in self.planar["V"] or V in before:
                    raise ParameterError(f"override[{i}].{EXTRA_V}[{j}] = {V!r}: already one of this "
                                         "material's planar velocities")
            Rs = [a["R"] for a in self.annular]
            if o["cell"] == "annular" and "R" in o and o["R"] not in Rs:
                raise ParameterError(f"override[{i}].R = {o['R']!r}: not the R of an [[annular]] table "
                                     f"({', '.join(f'{R:g}' for R in Rs) or 'there are none'})")

    def _check_prediction_cells(self):
        """The prediction cells' materials, and the overrides that name a prediction cell."""
        mus = [m["mu_surf"] for m in self.materials]
        for sec in PREDICTION_CELLS:
            for i, t in enumerate(getattr(self, sec)):
                if t.get("mu_surf") is not None and t["mu_surf"] not in mus:
                    raise ParameterError(f"{sec}[{i}].mu_surf = {t['mu_surf']!r}: not one of the campaign's "
                                         f"materials ({', '.join(f'{m:g}' for m in mus)})")
        for i, o in enumerate(self.overrides):
            if o["cell"] in ("gravity-shear", "chute"):
                sec = o["cell"].replace("-", "_")
                key = OVERRIDE_CELLS[o["cell"]][0]
                have = [t[key] for t in getattr(self, sec)]
                if not have:
                    raise ParameterError(f"override[{i}].cell = {o['cell']!r}: the campaign has no [[{sec}]] table")
                if key in o and o[key] not in have:
                    raise ParameterError(f"override[{i}].{key} = {o[key]!r}: not the {key} of a [[{sec}]] table "
                                         f"({', '.join(f'{v:g}' for v in have)})")

    def _check_runs(self):
        """Every run's cell and start, built once; no run made twice."""
        seen = {}
        for run in self.runs():
            cell = CELLS[run["kind"]](**run["cell"])
            check_start_material(cell, Material(**run["material"]))
            key = json.dumps(run, sort_keys=True)
            if key in seen:
                raise ParameterError(f"{run['kind']} cell of mu_surf = {run['material']['mu_surf']:g}: "
                                     f"{seen[key]} and another table (or an override) make the same run twice; "
                                     "give each table its own parameters")
            seen[key] = ", ".join(f"{k} = {v!r}" for k, v in run["cell"].items() if k in ("V", "R", "W", "mu_w"))

    def _check_calibration(self):
        """The [calibration] table, and the planar velocities the local fit needs."""
        cal = self.calibration
        lo, hi = (cal["I_range"] + [None, None])[:2]
        if len(cal["I_range"]) != 2 or not (0 < lo < hi):
            raise ParameterError(f"calibration.I_range = {cal['I_range']!r}: expected [low, high] with 0 < low < high")
        check_choice("calibration.bc", cal["bc"], ("dirichlet", "neumann"))
        check_choice("calibration.stress", cal["stress"], STRESS)
        check_choice("calibration.average", cal["average"], tuple(AVERAGES))
        check_number("calibration.n_boot", cal["n_boot"], 0, 100000, integer=True)
        check_number("calibration.batches", cal["batches"], 0, 100000, integer=True)
        check_choice("calibration.interval", cal.get("interval", CALIBRATION_KEYS["interval"][1]), tuple(INTERVALS))
        check_number("calibration.transient_window", cal["transient_window"], 0.0, 1e6, lo_open=True)
        for i, T in enumerate(cal["transients"]):
            check_number(f"calibration.transients[{i}]", T, 0.0, 1e6)
        if (self.calibrates or not self.predicts) and len(self.planar["V"]) < 4:
            raise ParameterError(f"planar.V = {self.planar['V']!r}: the local fit (Eq. 5, 4 parameters) needs at least 4 velocities")

    def _check_prediction(self):
        """The [prediction] settings, and where the prediction's constants come from."""
        pred = self.prediction_settings()
        check_choice("prediction.bc", pred["bc"], ("dirichlet", "neumann"))
        check_choice("prediction.pressure", pred["pressure"], ("statics", "measured"))
        check_number("prediction.i_max", pred["i_max"], 0.0, None, lo_open=True)
        check_number("prediction.i_min", pred["i_min"], 0.0, pred["i_max"], hi_open=True)
        if self.predicts and pred["constants"] == "campaign" and not self.calibrates:
            raise ParameterError("prediction.constants = 'campaign': this campaign calibrates nothing (no planar "
                                 "runs, no annulus to fit A on); give 'paper' or the path of a result folder")
        if pred["constants"] not in ("campaign", "paper") and not Path(pred["constants"]).exists():
            raise ParameterError(f"prediction.constants = {pred['constants']!r}: no such file or folder (expected "
                                 "'campaign', 'paper', or a result folder, a folder of result folders or a "
                                 "results.json)")

    def warnings(self):
        """Lines to read before trusting the campaign's A (printed by ``ngf reproduce``, and
        in the report): annular sectors narrower than Table 1's, which change the creeping
        zone (SPEC §4: R = 100 in a 1/48 sector gives A = 5 where 1/12 gives 0.89)."""
        out = []
        for a in self.annular:
            R, sector = a["R"], a.get("sector")
            ref = TABLE1.get(R)
            if sector is None:
                continue
            if ref is not None and sector < ref * (1 - 1e-9):
                out.append(f"annular R = {R:g}: sector {sector:.4g} is narrower than Table 1's {ref:.4g}; "
                           "a narrower sector changes the creeping zone and A (SPEC §4)")
            elif ref is None and 2 * math.pi * R * sector < MIN_TABLE1_ARC * (1 - 1e-9):
                out.append(f"annular R = {R:g}: sector {sector:.4g} has an inner arc of "
                           f"{2 * math.pi * R * sector:.3g} d, narrower than Table 1's sectors "
                           f"(at least {MIN_TABLE1_ARC:.3g} d); it may change the creeping zone and A")
        return out

    def planar_V(self, material):
        """The planar velocities of ``material``: [planar].V as given, then its overrides'
        extra_V in increasing order (a material without extra_V keeps the runs, and run
        order, it had)."""
        return list(self.planar["V"]) + sorted(_extra_V(self.overrides, material["mu_surf"]))

    def runs(self):
        """Every DEM run of the campaign as a plain, hashable specification."""
        out = []
        common = {k: self.campaign[k] for k in ("seed", "integrator", "dt_fraction", "skin")}
        for mi, m in enumerate(self.materials):
            for V in self.planar_V(m):
                pl = _overridden(self.planar, self.overrides, m, "planar", V)
                ts = max(pl["travel_steady"], V * pl["t_min"])
                cap = max(pl["travel_max"], ts + pl["travel_average"])
                if pl["steady"] == "test":
                    # a run whose transient V t_min is longer than travel_steady keeps the room to
                    # be extended that the table gives the others (its cap moves with it)
                    cap = max(cap, pl["travel_max"] + ts - pl["travel_steady"])
                cell = {"V": V, "gap": pl["gap"], "width": pl["width"], "travel_steady": ts,
                        "travel_average": pl["travel_average"], "n_snapshots": pl["n_snapshots"],
                        "n_blocks": pl["n_blocks"], "exclude": pl["exclude"], "steady": pl["steady"],
                        "travel_max": cap}
                if pl["start"] != "loose":       # (the default stays out of the hash of earlier runs)
                    cell["start"] = pl["start"]
                out.append(_with_start({"kind": "planar", "material": dict(m), "cell": cell,
                                        **_time_step(common, pl)}))
            for a in self.annular:
                cell = _overridden(a, self.overrides, m, "annular", a["R"])
                if cell.get("sector") is None:
                    cell.pop("sector")
                if cell.get("start") == "loose":
                    cell.pop("start")
                dt = {"dt_fraction": cell.pop("dt_fraction")}
                role = {"role": "predict"} if cell.pop("predict", None) else {}
                out.append(_with_start({"kind": "annular", "material": dict(m), "cell": cell,
                                        **_time_step(common, dt), **role}))
            for sec, (kind, (key, *_)) in PREDICTION_CELLS.items():
                for t in getattr(self, sec):
                    if t.get("mu_surf") is not None and t["mu_surf"] != m["mu_surf"]:
                        continue                  # a cell of another material's alone
                    cell = _overridden(t, self.overrides, m, kind, t[key])
                    cell.pop("mu_surf", None)
                    if cell.get("start") == "loose":
                        cell.pop("start")
                    dt = {"dt_fraction": cell.pop("dt_fraction")}
                    out.append(_with_start({"kind": kind, "material": dict(m), "cell": cell,
                                            **_time_step(common, dt), "role": "predict"}))
        return out


def material_tag(mu_surf):
    """The folder name of a material's results: ``musurf0p4`` for μ_surf = 0.4."""
    return "musurf" + f"{mu_surf:g}".replace(".", "p")


def is_calibration(spec):
    """Whether a run specification is one the calibration fits on (planar runs and the annuli
    not marked ``predict``), not one it predicts."""
    return spec.get("role") != "predict"


def _time_step(common, table):
    """The run-wide settings of a run whose cell table may set its own time step: the same
    specification (and cache file) as a campaign whose dt_fraction is that one."""
    dt = table.get("dt_fraction")
    return dict(common) if dt is None else {**common, "dt_fraction": dt}


def _with_start(spec):
    """A run specification with the SHA-256 of its start file (so that the cache reruns a warm
    start whose file changed)."""
    start = spec["cell"].get("start", "loose")
    if start != "loose":
        import hashlib

        try:
            data = start_path(start).read_bytes()
        except OSError as e:
            raise ParameterError(f"start = {start!r}: cannot read it ({e.strerror or e}); allowed "
                                 f"values are 'loose', the path of a run or state file, or a "
                                 f"state shipped with ngf ('ngf:NAME')") from None
        spec["start_sha256"] = hashlib.sha256(data).hexdigest()
    return spec


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(v)


def dump_toml(d):
    """Write the campaign dict as TOML (tables and arrays of tables only)."""
    lines = []
    for sec in ("campaign", "material", "planar", "annular", "calibration", "override", "gravity_shear", "chute",
                "prediction"):
        val = d.get(sec)
        if val is None:
            continue
        tables = val if isinstance(val, list) else [val]
        for t in tables:
            lines.append(f"[[{sec}]]" if isinstance(val, list) else f"[{sec}]")
            for k, v in t.items():
                if v is None:
                    continue
                lines.append(f"{k} = {_toml_value(v)}")
            lines.append("")
    return "\n".join(lines)
