"""``krondyn show ROBOT --q ... --output arm.png``: a 3D drawing of the chain.

Link frames as triads, joint axes, centres of mass and the tool frame, drawn
by :func:`krondyn.viz.draw_robot` with matplotlib from the compiled model's
``fk`` (``krondyn.compile``, cached) (``pip install 'krondyn[plot]'``);
PNG, SVG or PDF by the output's suffix.
"""
from __future__ import annotations

from . import robot_arguments


def add_parser(sub, name):
    p = sub.add_parser(name, help="draw the chain in 3D at a joint state (link frames, joint axes, "
                                  "centres of mass, tool frame) to a PNG/SVG/PDF file")
    robot_arguments(p)
    p.add_argument("--q", metavar="Q1,...,QN",
                   help="joint positions (rad or m; default: the middle of each joint's position limits, "
                        "0 where the robot gives none); a floating robot's configuration: x,y,z,qx,qy,qz,qw "
                        "of the base in the world, then the joints (default: the base at the origin)")
    p.add_argument("--output", "-o", required=True, metavar="FILE",
                   help="the picture: .png, .svg or .pdf")
    p.add_argument("--elev", type=float, default=25.0, help="view elevation in degrees (default 25)")
    p.add_argument("--azim", type=float, default=-60.0, help="view azimuth in degrees (default -60)")
    p.add_argument("--title", help="title (default: the robot's name and q)")
    return p


def middle_pose(robot):
    """The middle of each joint's position range, 0 where the robot gives none: a pose inside the
    limits (q = 0 is outside some, e.g. the Panda's joint 4, -3.07 … -0.07 rad)."""
    import numpy as np
    return np.array([sum(link.limits.position) / 2 if link.limits is not None and link.limits.position else 0.0
                     for link in robot.coordinate_links])


def run(args):
    import math
    from pathlib import Path

    from ..errors import KrondynError
    from ..io.state import parse_state
    from ..viz.draw import FORMATS, draw_robot, save_figure_file
    from . import load_robot

    out = Path(args.output)
    if out.suffix.lower() not in FORMATS:
        raise KrondynError(f"--output: {out.name}: unknown picture format {out.suffix or '(none)'!r} "
                           f"(expected {', '.join(FORMATS)})")
    from ..io.files import check_output
    check_output(out, "--output")
    for option, value in (("--elev", args.elev), ("--azim", args.azim)):
        if not math.isfinite(value):
            raise KrondynError(f"{option}: must be finite, got {value}")
    from ..viz.optional import require_matplotlib
    require_matplotlib("show")
    robot = load_robot(args)
    if robot.free_symbols:
        raise KrondynError(f"{robot.source}: parameters: {robot.describe_missing()}")
    if robot.floating:          # q = [p_WB, quaternion (x, y, z, w), joints]; default: the base at the origin
        import numpy as np
        from ..configuration import ConfigurationSpace
        if args.q is None:
            q = np.concatenate([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], middle_pose(robot)])
        else:       # typed by hand, to a few digits: the quaternion is normalised (docs/conventions.md)
            q = ConfigurationSpace.of(robot).normalize(parse_state(args.q, robot.nq, "--q"))
    else:
        q = parse_state(args.q, robot.n, "--q") if args.q is not None else middle_pose(robot)
    from ..progress import Progress
    from .. import compile as compile_model
    with Progress(quiet=args.quiet) as progress:
        model = None            # a floating robot: the numeric kinematics (chain.py), at its base's pose
        if not robot.floating:
            progress.stage("compiling the model")
            model = compile_model(robot, quiet=True)      # cached: T_0_i and the tool frame from its fk
        progress.stage("drawing")
        fig = draw_robot(robot, q, model=model, title=args.title, elev=args.elev, azim=args.azim)
    try:
        save_figure_file(fig, out, option="--output")
    except OSError as exc:
        raise KrondynError(f"--output: cannot write {out}: {exc.strerror or exc}") from None
    print(f"wrote {out}")
    return 0
