"""Functions of one purpose (issue 30, item 4): in the packages split so far, no function is
longer than 60 lines (its def line to its last line, docstring included) and none takes more
than 8 positional parameters (options beyond them keyword-only).  Numba-jitted kernels are
exempt.  The modules are read with :mod:`ast`; nothing is imported."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "ngf"
#: the packages (folders of src/ngf) and modules held to the rule; others join as they are split
PACKAGES = ("continuum", "calibrate.py", "rheology.py", "prediction.py", "published.py", "material.py",
            "campaign", "commands", "report", "measure", "benchmark.py", "dem")
MAX_LINES = 60
MAX_POSITIONAL = 8


#: the calls that compile a plain function as numba kernels (ngf._compile.specialise and the
#: engine's twins built on it)
COMPILERS = ("specialise", "_twice", "_twins")


def jitted(node, compiled=()):
    """Whether a function definition carries a numba decorator (jit, njit, vectorize...), or is
    compiled as a kernel by one of ``COMPILERS`` (its name in ``compiled``)."""
    names = ("jit", "vectorize", "stencil")
    return node.name in compiled or any(any(n in ast.unparse(d) for n in names)
                                        for d in node.decorator_list)


def compiled_names(tree):
    """The names of the functions passed to one of ``COMPILERS`` in a module."""
    return {c.args[0].id for c in ast.walk(tree)
            if isinstance(c, ast.Call) and isinstance(c.func, ast.Name) and c.func.id in COMPILERS
            and c.args and isinstance(c.args[0], ast.Name)}


def offenders(path):
    """``["path:line name (lines, positional)"]`` for each function in ``path`` over the limits."""
    tree = ast.parse(Path(path).read_text(), filename=str(path))
    compiled = compiled_names(tree)
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) or jitted(node, compiled):
            continue
        lines = node.end_lineno - node.lineno + 1
        positional = len(node.args.posonlyargs) + len(node.args.args)
        if lines > MAX_LINES or positional > MAX_POSITIONAL:
            out.append(f"{path}:{node.lineno} {node.name} ({lines} lines, {positional} positional)")
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_functions_of_one_purpose(package):
    where = SRC / package
    files = [where] if where.is_file() else sorted(where.rglob("*.py"))
    assert files
    bad = [o for f in files for o in offenders(f)]
    assert not bad, (f"functions over {MAX_LINES} lines or {MAX_POSITIONAL} positional parameters "
                     "(split them, or make the options keyword-only):\n" + "\n".join(bad))


def test_the_rule_catches_a_long_function_and_many_positionals(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(60))
    src = (f"def long():\n{body}\n\n\ndef wide(a, b, c, d, e, f, g, h, i):\n    return a\n\n\n"
           "def fine(a, b, c, d, e, f, g, h, *, i):\n    return a\n\n\n"
           f"@numba.njit(cache=True)\ndef kernel(a, b, c, d, e, f, g, h, i):\n{body}\n\n\n"
           "def twin(a, b, c, d, e, f, g, h, i):\n    return a\n\n\n"
           "serial, threaded = _twins(twin, 'twin')\n")
    p = tmp_path / "m.py"
    p.write_text(src)
    found = offenders(p)
    assert [o.split(" ")[1] for o in found] == ["long", "wide"], found
