"""One schema: every default of a campaign table that is a field of a cell or the material is
that field's default (written once, in the dataclass), and the protocol fields are declared
once, in :class:`ngf.dem.cells.protocol.Protocol`."""
import ast
import dataclasses
from pathlib import Path

from ngf.campaign import spec
from ngf.dem import CELLS, AnnularCell, ChuteCell, GravityShearCell, PlanarCell
from ngf.dem.cells.protocol import Protocol
from ngf.material import Material

#: the campaign's own defaults, where a table's key is a field of the cell with another default
#: (required keys, and the prediction cells' windows: validation/prediction/README.md)
CAMPAIGN_OWN = {"material": {"mu_surf"}, "planar": {"V"}, "annular": {"R"},
                "gravity_shear": {"travel_steady", "travel_average", "n_snapshots", "n_blocks", "steady"},
                "chute": {"W", "mu_w", "steady", "travel_max"}}
TABLES = {"material": (spec.MATERIAL_KEYS, Material), "planar": (spec.PLANAR_KEYS, PlanarCell),
          "annular": (spec.ANNULAR_KEYS, AnnularCell), "gravity_shear": (spec.GRAVITY_SHEAR_KEYS, GravityShearCell),
          "chute": (spec.CHUTE_KEYS, ChuteCell)}


def test_campaign_defaults_are_the_dataclass_defaults():
    for name, (keys, cls) in TABLES.items():
        fields = {f.name: f.default for f in dataclasses.fields(cls)}
        shared = set(keys) & set(fields)
        assert shared, name
        for k in shared - CAMPAIGN_OWN[name]:
            assert keys[k][1] == fields[k], (name, k, keys[k][1], fields[k])
        for k in CAMPAIGN_OWN[name]:       # (listed only where it does differ)
            assert keys[k][1] != fields[k], (name, k)


def test_campaign_run_defaults_are_the_engine_defaults():
    import inspect

    from ngf.dem import run

    sig = inspect.signature(run).parameters
    for k in ("seed", "integrator", "dt_fraction", "skin"):
        assert spec.CAMPAIGN_KEYS[k][1] == sig[k].default, k


def test_protocol_fields_are_declared_once():
    names = {f.name for f in dataclasses.fields(Protocol)}
    assert len(names) == 12
    root = Path(spec.__file__).resolve().parents[1] / "dem" / "cells"
    for cls in CELLS.values():
        assert names <= {f.name for f in dataclasses.fields(cls)}, cls
        assert issubclass(cls, Protocol)
    declared = {}
    for path in root.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and node.name != "Protocol":
                for st in node.body:
                    if isinstance(st, ast.AnnAssign) and st.target.id in names:
                        declared.setdefault(st.target.id, []).append(node.name)
    # the chute alone has a protocol default of its own (its travel_steady is a time, 200)
    assert declared == {"travel_steady": ["ChuteCell"]}, declared
