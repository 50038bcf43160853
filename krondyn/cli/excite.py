"""``krondyn excite ROBOT --duration T --harmonics K --output traj.csv``: an optimised excitation trajectory."""
from __future__ import annotations

from ..errors import printable

from . import robot_arguments


def add_parser(sub, name):
    from ..ident.excitation import BOUNDARIES
    p = sub.add_parser(name, help="design a Fourier-series excitation trajectory that minimises the condition "
                                  "number of the base regressor within the joint limits (a run file for "
                                  "simulate --reference and for the robot)")
    robot_arguments(p)
    p.add_argument("--duration", type=float, required=True, metavar="T", help="length of the trajectory in s")
    p.add_argument("--harmonics", type=int, default=5, metavar="K", help="harmonics per joint (default 5)")
    p.add_argument("--base-frequency", type=float, metavar="F", help="f in Hz (default 1/T: one period)")
    p.add_argument("--boundary", choices=BOUNDARIES, default="rest",
                   help="rest (default): zero qd and qdd at both ends; periodic: T a whole number of periods 1/f")
    p.add_argument("--output", "-o", required=True, metavar="TRAJ.csv", help="the run file to write (t, q, qd, qdd)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="samples per second written (default 100)")
    p.add_argument("--random", type=int, default=20, metavar="N",
                   help="random feasible trajectories to compare with and start from (default 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random trajectories (default 0)")
    p.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                   help="seconds the optimiser may take (default 60; it keeps the best feasible point)")
    p.add_argument("--plot", metavar="FILE.png", help="also plot q, qd, qdd to FILE.png")
    return p


def run(args):
    import math

    from ..errors import KrondynError
    from ..ident.excitation import excite
    from ..io.runs import write_run
    from . import load_robot

    for option, value in (("--duration", args.duration), ("--rate", args.rate), ("--time-limit", args.time_limit)):
        if not (math.isfinite(value) and value > 0):
            raise KrondynError(f"{option}: must be positive, got {value}")
    if args.harmonics < 1:
        raise KrondynError(f"--harmonics: must be at least 1, got {args.harmonics}")
    if args.random < 1:
        raise KrondynError(f"--random: must be at least 1, got {args.random}")
    if args.plot:
        from ..viz.optional import require_matplotlib
        require_matplotlib("--plot")
    from ..io.files import check_output
    check_output(args.output, "--output")
    if args.plot:
        check_output(args.plot, "--plot")
    robot = load_robot(args)
    ex = excite(robot, duration=args.duration, harmonics=args.harmonics, base_frequency=args.base_frequency,
                boundary=args.boundary, random=args.random, seed=args.seed, time_limit=args.time_limit)
    tr = ex.trajectory
    comments = [f"excitation: {tr.harmonics} harmonics, base frequency {tr.base_frequency:.6g} Hz, boundary "
                f"{ex.boundary}; condition number {ex.condition:.6g} (best of {len(ex.random_conditions)} random "
                f"feasible trajectories: {ex.random_condition:.6g})"]
    write_run(args.output, ex.run(args.rate), comments=comments)
    if args.plot:
        plot(ex, args.plot)
    if ex.limits.defaulted:
        print(f"krondyn: note: default limits used for {', '.join(ex.limits.defaulted)} (the robot gives none)",
              file=__import__("sys").stderr)
    print(f"{printable(robot.name)}: {ex.base_count} base parameters; condition number {ex.condition:.4g} "
          f"(best of {len(ex.random_conditions)} random feasible trajectories of {args.duration:g} s: "
          f"{ex.random_condition:.4g}); {ex.message}, {ex.iterations} iterations, {ex.seconds:.1f} s; "
          f"wrote {args.output}")
    return 0


def plot(ex, path) -> None:
    """q, q̇, q̈ of the excitation, one panel each, to a PNG."""
    import numpy as np

    from ..experiments.paper import pyplot, save_figure
    plt = pyplot()
    T = ex.trajectory.duration
    t = np.linspace(0, T, 1000)
    data = ex.trajectory.sample(t)
    fig, axes = plt.subplots(3, 1, figsize=(7, 6.5), sharex=True)
    units = ("q (rad)", "q̇ (rad/s)", "q̈ (rad/s²)")
    for ax, y, unit in zip(axes, data, units):
        for j in range(y.shape[1]):
            ax.plot(t, y[:, j], lw=1.1, label=f"joint {j + 1}")
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=min(y.shape[1], 7), loc="upper right")
    axes[0].set_title(f"{ex.robot.name}: excitation, {ex.trajectory.harmonics} harmonics, condition number "
                      f"{ex.condition:.3g} (best random {ex.random_condition:.3g})", fontsize=9)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
