"""The ``ngf`` command.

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
]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's default also prints usage)
        self.exit(2, f"ngf: error: {message}\n")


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
        print("ngf: interrupted", file=sys.stderr)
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
