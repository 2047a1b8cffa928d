"""The package's layers import only downwards (docs/architecture.md, "Layers").

Every module of ``src/ngf`` is read with :mod:`ast` — its imports at the top and inside
functions alike, so an import hidden in a function body counts — and placed in its layer.
The test fails on an import of a layer the importer may not use, on an import cycle
between modules (any length, within a layer too), and on a private name (a leading
underscore, not a dunder) taken from a module of another layer.  Nothing is imported.
"""
from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

#: each layer: the modules it holds (a name holds its sub-modules too; "ngf" is the package's
#: __init__ alone) and the layers right below it (the lines of the diagram in
#: docs/architecture.md); a layer may import its own modules and every layer below it
LAYERS = {
    "base": (("ngf", "ngf.errors", "ngf.io", "ngf.metadata", "ngf.periodic", "ngf.material",
              "ngf._compile", "ngf._kernel_cache"), ()),
    "measure": (("ngf.measure",), ("base",)),
    "dem": (("ngf.dem", "ngf.benchmark"), ("measure",)),
    "model": (("ngf.rheology", "ngf.continuum", "ngf.published"), ("base",)),
    "calibrate": (("ngf.calibrate", "ngf.prediction"), ("model", "measure")),
    "campaign": (("ngf.campaign",), ("calibrate", "dem")),
    "report": (("ngf.report",), ("campaign",)),
    "commands": (("ngf.commands", "ngf.cli"), ("report",)),
}


def below(layer):
    """Every layer under ``layer`` (the lines of the diagram followed down)."""
    out = set()
    for lower in LAYERS[layer][1]:
        out |= {lower} | below(lower)
    return out


def module_files():
    """{module name: (path, is a package)} for every module of src/ngf."""
    out = {}
    for p in sorted((SRC / "ngf").rglob("*.py")):
        parts = list(p.relative_to(SRC).with_suffix("").parts)
        pkg = parts[-1] == "__init__"
        if pkg:
            parts = parts[:-1]
        out[".".join(parts)] = (p, pkg)
    return out


MODULES = module_files()


def layer_of(mod):
    best = None
    for layer, (names, _) in LAYERS.items():
        for n in names:
            if mod == n or (n != "ngf" and mod.startswith(n + ".")):
                if best is None or len(n) > len(best[1]):
                    best = (layer, n)
    return best[0] if best else None


def imports_of(mod):
    """[(target module, imported name or None, line)] of every import of an ngf module in
    ``mod`` (``from P import n``: P.n when that is a module, else P with the name n), and
    [(module, attribute, line)] of every ``alias.attr`` where alias names such a module."""
    return _imports(mod, *MODULES[mod])


@functools.lru_cache(maxsize=None)
def _imports(mod, path, pkg):
    tree = ast.parse(path.read_text(), str(path))
    found, aliases = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "ngf":
                    found.append((a.name, None, node.lineno))
                    if a.asname:
                        aliases[a.asname] = a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = mod.split(".") if pkg else mod.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "ngf":
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:
                    found.append((sub, None, node.lineno))
                    aliases[a.asname or a.name] = sub
                else:
                    found.append((target, a.name, node.lineno))
    attrs = [(aliases[n.value.id], n.attr, n.lineno) for n in ast.walk(tree)
             if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id in aliases]
    return found, attrs


def private(name):
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_module_part(importer, target):
    """A private component of ``target``'s path whose package does not hold ``importer``."""
    parts = target.split(".")
    for i, p in enumerate(parts):
        if private(p):
            owner = ".".join(parts[:i])
            if not (importer == owner or importer.startswith(owner + ".")):
                return ".".join(parts[:i + 1])
    return None


def graph():
    edges = {m: set() for m in MODULES}
    for m in MODULES:
        for target, _, _ in imports_of(m)[0]:
            if target != m and target in MODULES:
                edges[m].add(target)
    return edges


def cycles(edges):
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_every_module_has_a_layer():
    assert [m for m in MODULES if layer_of(m) is None] == []
    assert [m for names, _ in LAYERS.values() for m in names if m not in MODULES] == []


def test_imports_go_only_down():
    bad = []
    for m in MODULES:
        mine = layer_of(m)
        allowed = {mine} | below(mine)
        for target, name, line in imports_of(m)[0]:
            theirs = layer_of(target)
            if theirs is None:
                bad.append(f"{m}:{line} imports {target}, which is no module of ngf")
            elif theirs not in allowed:
                bad.append(f"{m}:{line} ({mine}) imports {target} ({theirs})")
    assert not bad, "imports of a layer not below:\n" + "\n".join(dict.fromkeys(bad))


def test_no_import_cycles():
    found = cycles(graph())
    assert not found, ("import cycles (modules that import each other, directly or through the others):\n"
                       + "\n".join(" <-> ".join(c) for c in found))


def test_no_private_names_across_layers():
    bad = []
    for m in MODULES:
        found, attrs = imports_of(m)
        for target, name, line in found + attrs:
            part = private_module_part(m, target)
            if part:
                bad.append(f"{m}:{line} imports the private module {part}")
            if name and private(name) and layer_of(target) != layer_of(m):
                bad.append(f"{m}:{line} ({layer_of(m)}) uses {target}.{name} ({layer_of(target)})")
    assert not bad, "private names across layers:\n" + "\n".join(dict.fromkeys(bad))


@pytest.mark.parametrize("probes, check, message", [
    ({"ngf.measure._probe": "def f():\n    from ngf.report.build import write_report\n"},
     test_imports_go_only_down, r"ngf.measure._probe:2 \(measure\) imports ngf.report.build \(report\)"),
    ({"ngf.calibrate_probe": "def f():\n    from ngf.continuum.annular import _x\n"},
     test_no_private_names_across_layers, r"uses ngf.continuum.annular._x \(model\)"),
    ({"ngf.measure._a": "def f():\n    from ngf.measure import _b\n", "ngf.measure._b": "import ngf.measure._a\n"},
     test_no_import_cycles, r"ngf.measure._a <-> ngf.measure._b"),
])
def test_the_checks_see_imports_inside_functions(tmp_path, monkeypatch, probes, check, message):
    """Each check catches a bad import hidden in a function body."""
    for name, code in probes.items():
        p = tmp_path / (name.replace(".", "_") + ".py")
        p.write_text(code)
        monkeypatch.setitem(MODULES, name, (p, False))
    if "ngf.calibrate_probe" in probes:
        monkeypatch.setitem(LAYERS, "calibrate", (LAYERS["calibrate"][0] + ("ngf.calibrate_probe",),
                                                  LAYERS["calibrate"][1]))
    with pytest.raises(AssertionError, match=message):
        check()


def test_the_layers_below():
    assert below("calibrate") == {"model", "measure", "base"}
    assert below("dem") == {"measure", "base"}
    assert "dem" not in below("calibrate") | below("model") | below("measure")
    assert below("commands") == set(LAYERS) - {"commands"}


def test_the_cycle_check_sees_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
