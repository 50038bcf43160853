"""``krondyn eval ROBOT --q ...``: numeric M, C, g, τ at one state, through the
compiled model of :func:`krondyn.compile` (cached, so repeated calls are fast)."""
from __future__ import annotations

from . import robot_arguments

EXTRAS = ("fk", "jacobian", "derivatives")


def add_parser(sub, name):
    p = sub.add_parser(name, help="evaluate M, C, g and tau = M qdd + C qd + g (+ friction with actuators) "
                                  "at one state")
    robot_arguments(p)
    p.add_argument("--q", required=True, metavar="Q1,...,QN", help="joint positions (rad or m)")
    p.add_argument("--qd", metavar="QD1,...", help="joint rates (default zeros)")
    p.add_argument("--qdd", metavar="QDD1,...", help="joint accelerations (default zeros)")
    p.add_argument("--tau", metavar="TAU1,...",
                   help="joint torques: also print qdd_from_tau = M^-1 (tau - C qd - g), the forward dynamics "
                        "at (q, qd, tau); with --include derivatives also dqdd_dq, dqdd_dqd there")
    p.add_argument("--include", default="", metavar="LIST",
                   help=f"comma-separated extras: {', '.join(EXTRAS)} (fk: n x 4 x 4 link frames; "
                        "jacobian: 6 x n of the tool frame, [linear; angular] in the base frame; "
                        "derivatives: dtau_dq, dtau_dqd; a floating base: 6 x nv in the world frame, "
                        "derivatives in the tangent space)")
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("--backend", choices=["c", "numpy"], default=None,
                   help="numeric backend (default: compiled C where a compiler is found)")
    return p


def run(args):
    import json

    import numpy as np

    from ..errors import KrondynError, OptionError
    from ..io.state import parse_state
    from . import gravity_line, load_robot
    from ..codegen.evaluate import evaluate_once

    include = {x.strip() for x in args.include.split(",") if x.strip()}
    unknown = include - set(EXTRAS)
    if unknown:
        raise OptionError(f"--include: unknown item {sorted(unknown)[0]!r} (allowed: {', '.join(EXTRAS)})")
    robot = load_robot(args)
    missing = robot.free_symbols
    if missing:
        raise KrondynError(f"{robot.source}: parameters: {robot.describe_missing(missing)}")
    # a floating base: q = [p, quaternion (x, y, z, w), joints] (nq), the rates v, v̇ and τ of nv
    q = parse_state(args.q, robot.nq, "--q")
    qd = parse_state(args.qd, robot.nv, "--qd")
    qdd = parse_state(args.qdd, robot.nv, "--qdd")
    tau = parse_state(args.tau, robot.nv, "--tau") if args.tau is not None else None
    res = evaluate_once(robot, q, qd, qdd, backend=args.backend, quiet=args.quiet, include=include, tau=tau)
    if args.format == "json":
        print(json.dumps({k: np.asarray(v).tolist() for k, v in res.items()}, indent=1))
    else:
        print(gravity_line(robot))
        np.set_printoptions(precision=10, suppress=False, linewidth=120)
        labels = {"qdd_from_tau": "qdd_from_tau = M^-1 (tau - C qd - g"
                                  + (" - friction" if "friction" in res else "") + "), tau from --tau"}
        for k, v in res.items():
            print(f"{labels.get(k, k)} =\n{np.asarray(v)}")
    return 0
