"""``krondyn export ROBOT --lang c|python|octave|julia|jax|casadi --output DIR``: standalone source for M, C, g, tau."""
from __future__ import annotations

from . import robot_arguments


def add_parser(sub, name):
    p = sub.add_parser(name, help="write standalone source code for M, C, g and tau")
    robot_arguments(p)
    p.add_argument("--lang", required=True, choices=["c", "python", "octave", "julia", "jax", "casadi"], help="target language")
    p.add_argument("--output", required=True, metavar="DIR", help="directory to write to (created if needed)")
    p.add_argument("--free", metavar="NAMES",
                   help="comma-separated parameters kept as a runtime argument p, or 'inertial' "
                        "(the 10 inertial parameters of every link)")
    p.add_argument("--name", metavar="IDENT", help="prefix of the functions and files (default: the robot's name)")
    return p


def run(args):
    from ..codegen.export import export
    from . import load_robot

    robot = load_robot(args)
    free = None
    if args.free:
        free = [s.strip() for s in args.free.split(",") if s.strip()]
    files = export(robot, args.lang, args.output, free=free, name=args.name, quiet=args.quiet)
    for f in files:
        print(f"wrote {f}")
    return 0
