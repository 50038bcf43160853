"""The ``krondyn`` command line: one module per sub-command.

Every error a user can cause is reported as one line on stderr
(``krondyn: error: FILE: FIELD: message``) with exit status 2; physical
warnings as ``krondyn: warning: ...`` lines.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from ..errors import KrondynError

__all__ = ["main"]

#: sub-command name → module in this package (each has ``add_parser`` and ``run``)
COMMANDS = {
    "derive": "derive",
    "eval": "evaluate",
    "robots": "robots",
    "convert": "convert",
    "check": "check",
    "simulate": "simulate",
    "paper": "paper",
    "cache": "cache",
    "export": "export",
    "regressor": "regressor",
    "identify": "identify",
    "show": "show",
}


def robot_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of every command that loads a robot."""
    parser.add_argument("robot", metavar="ROBOT", help="a robot file (YAML or URDF) or a built-in's name")
    parser.add_argument("--strict", action="store_true",
                        help="make physical warnings (zero mass, semi-definite inertia, triangle inequality) errors")
    parser.add_argument("--base", metavar="LINK", help="URDF: the chain's base link")
    parser.add_argument("--tip", metavar="LINK", help="URDF: the chain's tip link")
    parser.add_argument("--massless-ok", action="store_true", help="URDF: allow moving links without <inertial>")


def load_robot(args):
    """Load the robot named on the command line."""
    from ..io.loader import load
    robot = load(args.robot, strict=args.strict, base=args.base, tip=args.tip, massless_ok=args.massless_ok)
    print_notes(robot)
    return robot


def print_notes(robot) -> None:
    """Say on stderr what loading did that the user should know (e.g. URDF joints held at zero)."""
    for note in robot.notes:
        print(f"krondyn: note: {note}", file=sys.stderr)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(2, f"krondyn: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__
    parser = _Parser(prog="krondyn", description="Closed-form robot dynamics: M, C (Kronecker, skew), g.")
    parser.add_argument("--version", action="version", version=f"krondyn {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in COMMANDS.items():
        mod = importlib.import_module(f".{module}", __name__)
        p = mod.add_parser(sub, name)
        p.set_defaults(_run=mod.run)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    text = str(message).splitlines()[0] if str(message) else category.__name__
    print(f"krondyn: warning: {text}", file=sys.stderr)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    warnings.showwarning = _show_warning
    try:
        return int(args._run(args) or 0)
    except KrondynError as exc:
        print(f"krondyn: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("krondyn: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
