"""``krondyn check ROBOT``: the model's structural properties, the checks that could fail
first (M positive definite, M symmetric before mirroring, U = Ṁ by finite differences,
agreement with Pinocchio when it is installed), then the identities that hold by
construction (labelled so), symbolically where affordable (n ≤ 4, exact coefficients)."""
from __future__ import annotations

from . import robot_arguments
from .bounds import SEED, int_in

#: relative tolerance of the agreement with Pinocchio
PIN_TOL = 1e-9


def add_parser(sub, name):
    p = sub.add_parser(name, help="check M positive definite and symmetric, U = Mdot by finite differences, "
                                  "agreement with Pinocchio; then the identities true by construction "
                                  "(Mdot - 2C skew, (52) = Christoffel), symbolically for n <= 4 with exact "
                                  "coefficients")
    robot_arguments(p)
    p.add_argument("--states", type=int_in(1, 100_000), default=20,
                   help="random states to sample (default 20, at most 100000)")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--no-symbolic", action="store_true", help="skip the symbolic identities")
    return p


def pinocchio_agreement(robot, *, states: int, seed: int) -> tuple[str, bool]:
    """One report line: krondyn's M, C q̇, g against Pinocchio's (built from the same
    description) at seeded random states; and whether it failed."""
    import numpy as np
    import symengine as se

    from ..errors import KrondynError
    from ..symbolic.model import derive
    label = "agreement with Pinocchio (M, C qd, g)"
    if robot.free_symbols:
        return f"{label}: not checked: no value for {', '.join(robot.free_symbols)}", False
    try:
        from ..validate import pinocchio_plant
        plant = pinocchio_plant(robot)
    except KrondynError as exc:
        return f"{label}: not checked: {exc}", False
    dyn = derive(robot, numeric=True).dynamics
    n = robot.n
    f = se.Lambdify(list(dyn.robot.q) + list(dyn.robot.qd), [e for m in (dyn.M, dyn.C, dyn.g) for e in m],
                    cse=True, backend="lambda")
    rng = np.random.default_rng(seed + 1)
    worst = 0.0
    for _ in range(states):
        q, qd = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n)
        out = np.asarray(f(np.concatenate([q, qd]))).ravel()
        M, C, g = out[:n * n].reshape(n, n), out[n * n:2 * n * n].reshape(n, n), out[2 * n * n:]
        scale = max(float(np.abs(M).max()), 1e-300)
        worst = max(worst, float(np.abs(M - plant.M(q)).max()) / scale,
                    float(np.abs(C @ qd - plant.Cqd(q, qd)).max()) / (scale * max(1.0, float((qd**2).max()))),
                    float(np.abs(g - plant.g(q)).max()) / max(float(np.abs(g).max()), scale))
    ok = worst <= PIN_TOL
    return f"{label}: {worst:.2e} ({'ok' if ok else 'FAILED'})", not ok


def run(args):
    from ..errors import KrondynError
    from ..symbolic.checks import check_model, check_size
    from ..symbolic.model import derive
    from . import load_robot

    if args.states < 1:
        raise KrondynError("--states: must be at least 1")
    robot = load_robot(args)
    check_size(robot)
    report = check_model(derive(robot), states=args.states, seed=args.seed, symbolic=not args.no_symbolic)
    line, failed = pinocchio_agreement(robot, states=args.states, seed=args.seed)
    for out in report.lines(extra=[line]):
        print(out)
    return 0 if report.ok and not failed else 1
