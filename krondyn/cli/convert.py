"""``krondyn convert ROBOT --to urdf|yaml``: write a robot as URDF or as a robot file.

A DH robot becomes a URDF (to load in other tools, or to set beside a vendor's
URDF); a URDF chain becomes a robot file with each joint's transform as a
fixed origin. Both are exact: loading the output gives the same M, C, g (see
``docs/urdf.md``). The text goes to stdout, or with ``--output FILE`` to a
file written atomically (a temporary file in the same folder, then renamed).
"""
from __future__ import annotations

from . import robot_arguments


def add_parser(sub, name):
    p = sub.add_parser(name, help="write a robot as URDF or as a robot file (YAML), exactly")
    robot_arguments(p)
    p.add_argument("--to", required=True, choices=["urdf", "yaml"], help="the output format")
    p.add_argument("--output", "-o", metavar="FILE", help="write to FILE (atomically) instead of stdout")
    p.add_argument("--drop-actuators", action="store_true",
                   help="URDF: leave out actuator data (rotor inertia, friction), which URDF cannot hold")
    return p


def run(args):
    import sys

    from ..io.convert import robot_to_urdf, robot_to_yaml
    from . import load_robot

    if args.output:
        from ..io.files import check_output
        check_output(args.output, "--output")
    robot = load_robot(args)
    if args.to == "urdf":
        if args.drop_actuators and any(link.actuator is not None for link in robot.links):
            print("krondyn: note: actuator data (rotor inertia, friction) left out of the URDF", file=sys.stderr)
        text = robot_to_urdf(robot, drop_actuators=args.drop_actuators)
    else:
        text = robot_to_yaml(robot)
    if args.output:
        write_atomically(args.output, text)
    else:
        sys.stdout.write(text)
    return 0


def write_atomically(path: str, text: str) -> None:
    """Write *text* to *path* atomically; an OS error becomes a one-line KrondynError."""
    from ..errors import KrondynError
    from ..io.files import write_atomic

    try:
        write_atomic(path, text)
    except OSError as exc:
        raise KrondynError(f"--output: cannot write {path}: {exc.strerror}") from None
