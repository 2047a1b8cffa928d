"""The command line as one interface: the same flags everywhere, defaults in every help line,
no abbreviations, the wall check of `ngf dem`."""
import argparse

import numpy as np
import pytest
import xarray as xr

from ngf.cli import build_parser, main


def _leaves(parser, path=()):
    """(path, parser) of every command that runs something."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for name, p in subs[0].choices.items():
        yield from _leaves(p, path + (name,))


LEAVES = dict(_leaves(build_parser()))


def test_every_command_is_there():
    assert {("dem", "planar"), ("dem", "annular"), ("bench",), ("predict",), ("reproduce",), ("report",),
            ("campaign", "show"), ("campaign", "status"), ("fit", "local"), ("fit", "A")} <= set(LEAVES)


@pytest.mark.parametrize("path", sorted(LEAVES), ids=" ".join)
def test_json_and_quiet_and_defaults_everywhere(path):
    p = LEAVES[path]
    flags = {s for a in p._actions for s in a.option_strings}
    assert "--json" in flags, path
    if path[0] != "campaign":            # show and status print what they are asked for
        assert "--quiet" in flags, path
    fmt = p._get_formatter()
    for a in p._actions:
        if not a.option_strings or a.help in (None, argparse.SUPPRESS) or a.dest == "help":
            continue
        text = fmt._get_help_string(a)
        assert "SPEC" not in text, (path, a.dest, text)
        if a.default not in (None, False) and not isinstance(a.default, bool) and a.default is not argparse.SUPPRESS:
            assert "default" in text, (path, a.dest, text)


def test_lower_case_names_with_the_old_spellings_as_aliases():
    for argv in (["dem", "annular", "--R", "30", "--out", "x.nc"], ["dem", "annular", "--radius", "30", "--out", "x.nc"]):
        assert build_parser().parse_args(argv).R == 30.0
    a = build_parser().parse_args(["predict", "--mu-surf", "0.4", "--amplitude", "0.5", "--wall-speed", "2", "--out", "o"])
    b = build_parser().parse_args(["predict", "--mu-surf", "0.4", "--A", "0.5", "--V", "2", "--out", "o"])
    assert (a.A, a.V) == (b.A, b.V) == (0.5, 2.0)


def test_no_abbreviated_options(capsys, tmp_path):
    """`--mu 0.2` is not taken for `--mu-surf 0.2`: one line, exit 2, nothing written."""
    out = tmp_path / "x.nc"
    with pytest.raises(SystemExit) as exc:
        main(["dem", "planar", "--mu", "0.2", "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--mu" in err and not out.exists()


def test_top_help_is_plain_text(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "``" not in capsys.readouterr().out


def _walls(kind, P, n=8, noise=0.01, seed=0):
    rng = np.random.default_rng(seed)
    loads = P * (1 + noise * rng.standard_normal(n))
    if kind == "planar":
        return xr.Dataset({"block_wall_normal_force": ("block", loads * 20.0)},
                          attrs={"cell_kind": "planar", "cell_width": 20.0})
    Ro, theta = 75.0, 2 * np.pi / 4
    return xr.Dataset({"block_radial_load": ("block", loads * Ro * theta), "block_Ro": ("block", np.full(n, Ro))},
                      attrs={"cell_kind": "annular", "cell_theta": theta})


@pytest.mark.parametrize("kind", ["planar", "annular"])
def test_wall_pressure_judges_whether_the_wall_carries_P_w(kind):
    from ngf.measure.stationarity import wall_pressure

    w = wall_pressure(_walls(kind, 1.0))
    assert w["settled"] and w["P_wall"] == pytest.approx(1.0, abs=0.02) and w["P_wall_err"] > 0
    assert not wall_pressure(_walls(kind, 0.32))["settled"]                 # the case users met
    assert wall_pressure(_walls(kind, 0.96))["settled"]                     # within 5 %
    assert not wall_pressure(_walls(kind, 0.90, noise=0.001))["settled"]    # 10 % off, precisely known
    noisy = wall_pressure(_walls(kind, 0.85, noise=0.3, seed=1))
    assert noisy["settled"] == (abs(noisy["P_wall"] - 1) <= 3 * noisy["P_wall_err"])


def test_dem_says_when_the_walls_have_not_settled():
    from ngf.commands.dem import _steady_line

    rec = {"window_start_travel": 100.0, "transient_extensions": 0, "steady": True, "drifting": [],
           "P_wall": 0.32, "P_wall_err": 0.01, "walls_settled": False}
    text = _steady_line(rec)
    assert "warning: the walls have not settled" in text and "0.32 ± 0.01 against the imposed 1" in text
    assert "--travel-steady" in text and "5 %" in text
    rec["walls_settled"] = True
    assert "warning" not in _steady_line(rec)
