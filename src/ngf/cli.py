"""ngf: granular flow from grains to the nonlocal fluidity model (DEM, coarse-graining, μ(I), NGF, A).

Each sub-command lives in a module of :mod:`ngf.commands` that defines
``register(subparsers)``; the module list below is the whole table of commands.
Errors in the input (:class:`ngf.errors.ParameterError`) and failures to read
or write files (``OSError``) print one line on stderr and exit with status 2;
a run stopped by a numerical health check (:mod:`ngf.dem.health`) exits with 3;
an interrupt exits with 130.  Argument-syntax errors exit 2 through argparse.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from ngf import __version__
from ngf.dem.health import NumericalError
from ngf.errors import ParameterError

COMMAND_MODULES = [
    "ngf.commands.dem",
    "ngf.commands.bench",
    "ngf.commands.predict",
    "ngf.commands.reproduce",
    "ngf.commands.fit",
    "ngf.commands.export",
]


class _HelpFormatter(argparse.HelpFormatter):
    """Every help line says its default (unless it already does, or there is none)."""

    def _get_help_string(self, action):
        h = action.help or ""
        if ("default" in h or action.default in (None, False, argparse.SUPPRESS)
                or not action.option_strings or isinstance(action.default, bool)):
            return h
        d = action.default
        d = " ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in d) if isinstance(d, (list, tuple)) else (
            f"{d:g}" if isinstance(d, float) else str(d))
        return f"{h} (default {d})"


class _Parser(argparse.ArgumentParser):
    """One line and exit 2 on a syntax error; no abbreviated options (``--mu`` is not taken
    for ``--mu-surf``); defaults in every help line."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # one line, exit 2 (argparse's default also prints usage)
        self.exit(2, f"ngf: error: {message}\n")


#: what to do after an interrupt, per command
RESUME = {"dem": "the same command with --resume continues the run from its checkpoint",
          "reproduce": "the same command resumes the campaign (finished runs are cached, the others "
                       "continue from their checkpoints)"}


def build_parser():
    parser = _Parser(prog="ngf", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"ngf {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # command not built yet
                continue
            raise
        mod.register(sub)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        rc = args.func(args)
    except ParameterError as exc:
        print(f"ngf: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        how = RESUME.get(args.command)
        print("ngf: interrupted" + (f"; {how}" if how else ""), file=sys.stderr)
        return 130
    except NumericalError as exc:   # the run became unphysical: say where, write nothing
        print(f"ngf: error: {exc}", file=sys.stderr)
        return 3
    except OSError as exc:      # a full disk, a read-only folder, a vanished file: one line, exit 2
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"ngf: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    return 0 if rc is None else int(rc)


if __name__ == "__main__":
    sys.exit(main())
