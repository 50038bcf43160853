"""``krondyn regressor ROBOT --q .. --qd .. --qdd ..``: Y(q, q̇, q̈), θ and the base parameters."""
from __future__ import annotations

from ..errors import OptionError, printable

from . import robot_arguments


def add_parser(sub, name):
    p = sub.add_parser(name, help="the regressor Y (tau = Y theta) at one state, theta and the base parameters")
    robot_arguments(p)
    p.add_argument("--q", required=True, metavar="Q1,...,QN", help="joint positions (rad or m)")
    p.add_argument("--qd", metavar="QD1,...", help="joint rates (default zeros)")
    p.add_argument("--qdd", metavar="QDD1,...", help="joint accelerations (default zeros)")
    p.add_argument("--format", choices=["text", "json"], default="text")
    base_arguments(p)
    return p


#: most random states for the base parameters (samples x n rows of the stacked regressor)
MAX_BASE_SAMPLES = 20_000


def base_arguments(p) -> None:
    """The options of the base-parameter computation (shared with ``identify``)."""
    p.add_argument("--samples", type=int, default=300,
                   help="random states the regressor is stacked over to find the base parameters "
                        f"(default 300, at most {MAX_BASE_SAMPLES})")
    p.add_argument("--seed", type=int, default=0, help="seed of those states (default 0)")
    p.add_argument("--rank-tol", type=float, default=1e-8, metavar="RTOL",
                   help="relative rank tolerance on unit-norm columns (default 1e-8)")


def base_of(reg, args):
    import math

    if not 1 <= args.samples <= MAX_BASE_SAMPLES:
        raise OptionError(f"--samples: must be from 1 to {MAX_BASE_SAMPLES}, got {args.samples}")
    if not 0 <= args.seed < 2**32:
        raise OptionError(f"--seed: must be from 0 to {2**32 - 1}, got {args.seed}")
    if not (math.isfinite(args.rank_tol) and 0 < args.rank_tol < 1):
        raise OptionError(f"--rank-tol: must be in (0, 1), got {args.rank_tol}")
    return reg.base_parameters(samples=args.samples, seed=args.seed, rtol=args.rank_tol)


def _check_finite(what, values) -> None:
    """A NaN (where no value is unknown) or an infinity in what is printed is an overflow: an error."""
    import numpy as np

    from ..errors import NonFiniteError
    a = np.asarray(values, dtype=float)
    bad = np.isinf(a).any() or (np.isnan(a).any() and what == "Y") or (np.isnan(a).any() and what.startswith("tau"))
    if bad:
        raise NonFiniteError(f"{what}: not finite at this state (an overflow: the state or the parameter "
                             "values are too large)")


def _num(x):
    import math
    return None if math.isnan(x) else float(x)


def run(args):
    import json

    import numpy as np

    from ..ident.regressor import regressor
    from ..io.state import parse_state
    from . import load_robot

    robot = load_robot(args)
    from ..robot import require_fixed_base
    require_fixed_base(robot, "krondyn regressor")
    n = robot.n
    q = parse_state(args.q, n, "--q")
    qd = parse_state(args.qd, n, "--qd")
    qdd = parse_state(args.qdd, n, "--qdd")
    reg = regressor(robot)
    base = base_of(reg, args)
    with np.errstate(all="ignore"):     # an overflow is reported below, not warned
        Y = reg.Y(q, qd, qdd)
        theta = reg.theta_array
        base_theta = base.theta()
        tau = Y @ theta
    _check_finite("Y", Y)
    _check_finite("base parameter values", base_theta)
    if not np.isnan(theta).any():
        _check_finite("tau = Y theta", tau)
    if args.format == "json":
        out = {"Y": Y.tolist(), "theta": [_num(x) for x in theta], "names": list(reg.names),
               "base_count": base.count, "base_names": list(base.expressions),
               "Y_base": Y[:, list(base.independent)].tolist(),
               "base_theta": [_num(x) for x in base_theta],
               "unidentifiable": [reg.names[k] for k in base.unidentifiable],
               "tau": None if np.isnan(theta).any() else tau.tolist()}
        print(json.dumps(out, indent=1))
        return 0
    width = max(len(s) for s in reg.names)
    print(f"{printable(robot.name)}: {reg.p} standard parameters, {base.count} base parameters "
          f"(rank of Y stacked over {base.samples} random states, rank tolerance {base.rtol:g}; "
          f"unit-norm QR diagonal {base.gap[0]:.2e} kept / {base.gap[1]:.2e} dropped)")
    print(f"tau = Y theta at q = {q.tolist()}, qd = {qd.tolist()}, qdd = {qdd.tolist()}")
    print(f"{'parameter':<{width}}  {'theta':>13}  Y column (joints 1..{n})")
    for k, name in enumerate(reg.names):
        col = " ".join(f"{v: .6e}" for v in Y[:, k])
        th = "" if np.isnan(theta[k]) else f"{theta[k]:.6g}"
        print(f"{name:<{width}}  {th:>13}  {col}")
    if not np.isnan(theta).any():
        print("tau =", np.array2string(tau, precision=10, max_line_width=120))
    print("base parameters:")
    for k, expr in enumerate(base.expressions):
        val = "" if np.isnan(base_theta[k]) else f" = {base_theta[k]:.6g}"
        print(f"  b{k + 1} = {expr}{val}")
    if base.unidentifiable:
        print("no effect on tau:", ", ".join(reg.names[k] for k in base.unidentifiable))
    return 0
