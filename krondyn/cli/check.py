"""``krondyn check ROBOT``: M SPD, Ṁ − 2C skew, C q̇ agreement (symbolic and numeric)."""
from __future__ import annotations

from . import robot_arguments
from .bounds import SEED, int_in


def add_parser(sub, name):
    p = sub.add_parser(name, help="check M SPD, Mdot - 2C skew and C qd agreement")
    robot_arguments(p)
    p.add_argument("--states", type=int_in(1, 100_000), default=20,
                   help="random states to sample (default 20, at most 100000)")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--no-symbolic", action="store_true", help="skip the symbolic identities")
    return p


def run(args):
    from ..symbolic.checks import check_model
    from ..errors import KrondynError
    from ..symbolic.model import derive
    from . import load_robot

    if args.states < 1:
        raise KrondynError("--states: must be at least 1")
    robot = load_robot(args)
    report = check_model(derive(robot), states=args.states, seed=args.seed, symbolic=not args.no_symbolic)
    for line in report.lines():
        print(line)
    return 0 if report.ok else 1
