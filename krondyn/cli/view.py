"""``krondyn view ROBOT [--run run.csv]``: an interactive 3-D view in the browser.

The URDF's visual meshes (or link geometry), link frames and centres of mass on request, and
playback of a run file, served by :func:`krondyn.viz.view.view` (viser:
``pip install 'krondyn[view]'``) until Ctrl-C or ``--timeout``.
"""
from __future__ import annotations

from . import robot_arguments


def add_parser(sub, name):
    p = sub.add_parser(name, help="an interactive 3-D view of the robot in the browser (URDF meshes or link "
                                  "geometry, frames, centres of mass, playback of a run)")
    robot_arguments(p)
    p.add_argument("--run", metavar="RUN.csv", help="a run file to play back (krondyn simulate --output DIR writes "
                                                    "DIR/run.csv; a log or an excitation)")
    p.add_argument("--columns", metavar="FILE=RUN,...", help="with --run: map the file's columns to t, q1, ... "
                                                             "(or '-' to ignore one)")
    p.add_argument("--q", metavar="Q1,...,QN", help="the pose shown first (default: the run's first sample, else "
                                                    "the middle of each joint's limits, 0 without limits)")
    p.add_argument("--frames", action="store_true", help="draw the link frames, the base and the tool frame")
    p.add_argument("--com", action="store_true", help="draw the centres of mass")
    p.add_argument("--geometry", choices=("auto", "visuals", "links"), default="auto",
                   help="the URDF's visual meshes or link geometry (default auto: visuals where the URDF has any)")
    p.add_argument("--package-dir", action="append", default=[], metavar="DIR", dest="package_dirs",
                   help="where package:// meshes are looked for (repeatable; a package directory or one that "
                        "holds packages); the directories above the URDF file are searched too")
    p.add_argument("--host", default="127.0.0.1",
                   help="the address to serve on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8080, help="the port (default 8080; 0: any free port; "
                                                          "a busy port: the next free one)")
    p.add_argument("--timeout", type=float, metavar="SECONDS",
                   help="stop serving after this many seconds (default: until Ctrl-C)")
    return p


def run(args):
    import math

    from ..errors import KrondynError, printable
    from ..io.state import parse_state
    from . import load_robot

    if args.timeout is not None and not (math.isfinite(args.timeout) and args.timeout > 0):
        raise KrondynError(f"--timeout: must be a positive number of seconds, got {args.timeout}")
    from ..viz.view import check_address, check_bindable
    check_address(args.host, args.port, prefix="--")
    for d in args.package_dirs:
        import os
        if not os.path.isdir(d):
            raise KrondynError(f"--package-dir: {d}: not a directory")
    robot = load_robot(args)
    if robot.free_symbols:
        raise KrondynError(f"{robot.source}: parameters: {robot.describe_missing()}")
    q = parse_state(args.q, robot.n, "--q") if args.q is not None else None
    from ..viz.scene import MAX_Q
    if q is not None and not all(abs(x) <= MAX_Q for x in q):
        raise KrondynError(f"--q: values must lie within ±{MAX_Q:g} (rad or m)")
    run_data = None
    if args.run is not None:
        from ..io.runs import parse_column_map, read_run
        run_data = read_run(args.run, robot, columns=parse_column_map(args.columns))
    elif args.columns is not None:
        raise KrondynError("--columns: only with --run")
    check_bindable(args.host, prefix="--")
    from ..viz.view import view
    from ..progress import Progress
    with Progress(quiet=args.quiet) as progress:
        progress.stage("building the scene")
        viewer = view(robot, run_data, q=q, frames=args.frames, com=args.com, host=args.host, port=args.port,
                      package_dirs=args.package_dirs, geometry=args.geometry, quiet=True)
    with viewer:
        try:        # the address is printed inside: a Ctrl-C right after it still closes the view
            print(f"krondyn: the view of {printable(viewer.scene.name, limit=80)} is at {viewer.url}"
                  + (f" (port {args.port} was busy)" if args.port not in (0, viewer.port) else "")
                  + (f" for {args.timeout:g} s" if args.timeout is not None else "; Ctrl-C stops it"), flush=True)
            viewer.wait(args.timeout)
        except KeyboardInterrupt:          # the usual way to stop a view
            print("krondyn: the view is closed", flush=True)
    return 0
