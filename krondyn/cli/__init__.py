"""The ``krondyn`` command line: one module per sub-command.

Every error a user can cause is reported as one line on stderr
(``krondyn: error: FILE: FIELD: message``) with exit status 2; physical
warnings as ``krondyn: warning: ...`` lines. The boundary (:func:`main`)
catches :class:`~krondyn.errors.KrondynError` and :class:`OSError` (with the
path in the message); any other exception is a bug and keeps its traceback.
Text from input files (names, notes) is printed through
:func:`krondyn.errors.printable`: no control characters reach the terminal.
"""
from __future__ import annotations

import argparse
import importlib
import re
import os
import sys
import warnings

from ..errors import KrondynError, OptionError, printable
from ..version import __version__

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
    "excite": "excite",
    "show": "show",
    "info": "info",
    "view": "view",
}


def robot_arguments(parser: argparse.ArgumentParser) -> None:
    """The common options of every command that loads a robot.

    ROBOT, ``--quiet`` (no progress display, no physical warnings), ``--set NAME=VALUE``
    (repeatable), ``--gravity X,Y,Z``, ``--strict``, and for URDF ``--base``, ``--tip``,
    ``--massless-ok``, ``--tree``, ``--no-mimic``, ``--floating``. :func:`load_robot` applies them.
    """
    parser.add_argument("robot", metavar="ROBOT", help="a robot file (YAML or URDF) or a built-in's name")
    group = parser.add_argument_group("robot options (every command that loads a robot)")
    group.add_argument("--quiet", action="store_true",
                       help="no progress display and no physical warnings (notes on what loading did still print)")
    group.add_argument("--no-warnings", action="store_true",
                       help="no physical warnings (the progress display still shows)")
    group.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="set_values",
                       help="give parameter NAME the value VALUE (a number or a constant expression "
                            "such as pi/2); repeatable. A URDF robot has the parameter g")
    group.add_argument("--gravity", metavar="X,Y,Z",
                       help="the gravity vector in the base frame, m/s^2 (entries may use the robot's "
                            "parameters, e.g. 0,0,-g); default: the robot file's, or (0, 0, -g) with "
                            "g = 9.80665 for a URDF")
    group.add_argument("--strict", action="store_true",
                       help="make physical warnings (zero mass, semi-definite inertia, triangle inequality) errors")
    group.add_argument("--base", metavar="LINK", help="URDF: the chain's base link")
    group.add_argument("--tip", metavar="LINK", help="URDF: the chain's tip link")
    group.add_argument("--massless-ok", action="store_true", help="URDF: allow moving links without <inertial>")
    group.add_argument("--tree", action="store_const", const=True, default=None,
                       help="URDF: read the whole kinematic tree, joints in Pinocchio's order (the default "
                            "without --tip; --tip cuts out one chain)")
    group.add_argument("--no-mimic", action="store_true",
                       help="keep mimic joints (URDF <mimic>, a robot file's mimic:) as independent joints")
    group.add_argument("--floating", action="store_true",
                       help="URDF: a floating base at the root link (Pinocchio's free-flyer: q = [position, "
                            "quaternion x,y,z,w, joints], v = [linear, angular in the base frame, joint rates]); "
                            "a robot file says base: floating itself")
    group.add_argument("--xacro", action="store_true", help="a .xacro file: expand it with xacro first (xacro "
                       "evaluates the file's expressions as Python: only for files you trust)")


def parse_set(items) -> dict[str, str]:
    """``["m1=2", "l1=0.5"]`` → ``{"m1": "2", "l1": "0.5"}`` (values are read later by the
    whitelist parser); a malformed item is a one-line error naming ``--set``."""
    from ..io.expr import valid_name
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not value:
            raise OptionError(f"--set: expected NAME=VALUE, got {item!r}")
        if not valid_name(name):
            raise OptionError(f"--set: {name!r} is not a valid parameter name")
        out[name] = value
    return out


def parse_gravity(text: str | None):
    """``"0,0,-9.81"`` → three strings for :func:`krondyn.io.loader.with_overrides`."""
    if text is None:
        return None
    items = [t.strip() for t in text.split(",")]
    if len(items) != 3 or not all(items):
        raise OptionError(f"--gravity: expected three comma-separated values X,Y,Z, got {text!r}")
    return items


def load_robot(args):
    """Load the robot named on the command line, with the common options applied.

    Physical warnings are printed once each (``--quiet``, ``--no-warnings``: not at all)."""
    from ..errors import ParameterWarning, PhysicalWarning
    from ..io.loader import OverrideError, load
    parameters, gravity = parse_set(args.set_values), parse_gravity(args.gravity)
    hide = args.quiet or getattr(args, "no_warnings", False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore" if hide else "once", PhysicalWarning)
        warnings.simplefilter("ignore" if hide else "once", ParameterWarning)
        try:
            robot = load(args.robot, strict=args.strict, base=args.base, tip=args.tip, massless_ok=args.massless_ok,
                         parameters=parameters, gravity=gravity, xacro=getattr(args, "xacro", False),
                         tree=getattr(args, "tree", None), mimic=not getattr(args, "no_mimic", False),
                         floating=getattr(args, "floating", False))
        except OverrideError as exc:
            option = {"parameters": "--set", "gravity": "--gravity"}.get(exc.option, exc.option)
            raise OverrideError(option, exc.detail) from None
    print_notes(robot)
    return robot


def gravity_line(robot) -> str:
    """One line saying which gravity the model uses and how to change it."""
    values = robot.values
    parts = []
    for e in robot.gravity:
        parts.append(str(e))
    used = sorted({str(s) for e in robot.gravity for s in e.free_symbols})
    given = ", ".join(f"{k} = {values[k]:g}" for k in used if k in values)
    frame = "world frame (a floating base)" if robot.floating else "base frame"
    return (f"# gravity = ({', '.join(parts)}) m/s^2 in the {frame}" + (f", {given}" if given else "")
            + "; change it with --gravity X,Y,Z" + (f" or --set {used[0]}=VALUE" if used else ""))


def print_notes(robot) -> None:
    """Say on stderr what loading did that the user should know (e.g. URDF joints held at zero)."""
    for note in robot.notes:
        print(f"krondyn: note: {printable(note, limit=2000)}", file=sys.stderr)


#: a value that starts with a minus but is not an option: -0.3, -.5, -pi/2, -(1)
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|pi\b|\()")


class _Parser(argparse.ArgumentParser):
    """One-line errors; an option's value may start with a minus (``--q -0.3,0.2``)."""

    def error(self, message):  # one line, exit 2
        self.exit(2, f"krondyn: error: {message}\n")

    def _get_value(self, action, arg_string):
        # ``type=float`` / ``type=int`` read ASCII numerals only (float("١") would be 1.0)
        if action.type in (float, int):
            from ..io.numbers import ascii_float, ascii_int
            convert = ascii_float if action.type is float else ascii_int
            try:
                return convert(arg_string)
            except ValueError:
                kind = "a number" if action.type is float else "an integer"
                raise argparse.ArgumentError(action, f"expected {kind} in ASCII digits, got "
                                                     f"{printable(arg_string, 60)!r}") from None
        return super()._get_value(action, arg_string)

    def parse_known_args(self, args=None, namespace=None):
        args = list(sys.argv[1:] if args is None else args)
        out, k = [], 0
        while k < len(args):
            a = args[k]
            if a == "--":
                out.extend(args[k:])
                break
            action = self._option_string_actions.get(a)
            if (action is not None and action.nargs is None and k + 1 < len(args)
                    and _NEGATIVE_VALUE.match(args[k + 1])):
                out.append(f"{a}={args[k + 1]}")
                k += 2
                continue
            out.append(a)
            k += 1
        return super().parse_known_args(out, namespace)


def build_parser() -> argparse.ArgumentParser:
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
    print(f"krondyn: warning: {printable(text, limit=2000)}", file=sys.stderr)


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
        print(f"krondyn: error: {printable(exc, limit=2000)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("krondyn: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except OSError as exc:
        print(f"krondyn: error: {os_error_message(exc)}", file=sys.stderr)
        return 2


def os_error_message(exc: OSError) -> str:
    """One line for an OS error: the path(s) and what the system said.

    >>> os_error_message(FileNotFoundError(2, "No such file or directory", "/proc/nope/x.py"))
    '/proc/nope/x.py: No such file or directory'
    """
    what = exc.strerror or type(exc).__name__
    paths = [p for p in (exc.filename, exc.filename2) if p is not None]
    where = " -> ".join(printable(os.fsdecode(p) if isinstance(p, bytes) else str(p)) for p in paths)
    return printable(f"{where}: {what}" if where else f"{what} ({exc})")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
