"""The examples run as they are shown (so they cannot rot)."""
import os
import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    runpy.run_path(str(path), run_name="__main__")
    out = capsys.readouterr().out
    assert "A = " in out and "mu = " in out
    assert (tmp_path / "calibrate_A.png").stat().st_size > 10_000


def test_there_is_an_example():
    assert EXAMPLES
