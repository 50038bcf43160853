"""``krondyn simulate ROBOT --controller C --reference sin|FILE.csv --duration T --output DIR``.

Simulates the robot (krondyn's forward dynamics, or an independent Pinocchio
or MuJoCo plant) under one of the controllers of :mod:`krondyn.sim.control`
built on krondyn's model, and writes DIR/q.png, error.png, torque.png,
run.csv and summary.json (and with ``--animate`` DIR/animation.gif or .html). Without
matplotlib the plots are skipped with a warning (``--no-plots``: skipped without one);
``--animate`` then fails before the simulation.
"""
from __future__ import annotations

from ..errors import OptionError, printable
from ..text import plot_text

from . import robot_arguments
from .bounds import ATOL_RANGE, MAX_GAIN, MAX_SAMPLES, RTOL_RANGE, SIMULATE_SECONDS, float_in, initial_state

PLANTS = ("krondyn", "pinocchio", "mujoco")


def add_parser(sub, name):
    from ..sim.control import CONTROLLERS
    p = sub.add_parser(name, help="simulate a controller tracking a reference; plots, CSV and a JSON summary")
    robot_arguments(p)
    p.add_argument("--controller", required=True, choices=sorted([*CONTROLLERS, "task-space"]),
                   help="the control law (task-space: the tool tracks a Cartesian circle, --radius, --period)")
    p.add_argument("--reference", default="sin", metavar="sin|FILE.csv",
                   help="'sin': a_i (1 - cos 2 pi t) as the paper's eq. (73) (a = 1, 0.75, 0.5, 0.5, ... rad); "
                        "or a run file with columns t,q1..qn[,qd1..qdn[,qdd1..qddn]] (e.g. from krondyn excite)")
    p.add_argument("--duration", type=float_in(0, 1e6, open_lo=True), default=2.0, metavar="T",
                   help="simulated time in s (default 2)")
    p.add_argument("--output", "-o", required=True, metavar="DIR", help="directory for the plots, CSV and JSON")
    p.add_argument("--plant", choices=PLANTS, default="krondyn",
                   help="what the controller drives: krondyn's forward dynamics (default), Pinocchio ABA, "
                        "or MuJoCo's forward dynamics (each integrated by solve_ivp)")
    p.add_argument("--kp", default="100", metavar="K[,K...]", help="computed-torque / PD gain Kp (default 100)")
    p.add_argument("--kd", default="20", metavar="K[,K...]", help="computed-torque / PD gain Kd (default 20)")
    p.add_argument("--lambda", dest="lam", default="10", metavar="L[,L...]", help="Slotine-Li Lambda (default 10)")
    p.add_argument("--k", default="20", metavar="K[,K...]", help="Slotine-Li gain K (default 20)")
    p.add_argument("--q0", metavar="Q1,...,QN", help="initial q (default: the reference at t = 0)")
    p.add_argument("--qd0", metavar="QD1,...", help="initial qd (default: the reference's at t = 0)")
    p.add_argument("--method", default="DOP853", help="solve_ivp method (default DOP853)")
    p.add_argument("--rtol", type=float_in(*RTOL_RANGE), default=1e-10,
                   help=f"solve_ivp rtol (default 1e-10; from {RTOL_RANGE[0]:g} to {RTOL_RANGE[1]:g})")
    p.add_argument("--atol", type=float_in(*ATOL_RANGE), default=1e-10,
                   help=f"solve_ivp atol (default 1e-10; from {ATOL_RANGE[0]:g} to {ATOL_RANGE[1]:g})")
    p.add_argument("--max-seconds", type=float_in(0, 86_400, open_lo=True), default=SIMULATE_SECONDS, metavar="S",
                   help=f"seconds of computing the integrator may take (default {SIMULATE_SECONDS:g}); the run then "
                        "stops with what was done and exit status 1")
    p.add_argument("--sample", type=float_in(1e-6, 1e6), default=1e-3, metavar="DT",
                   help=f"sample interval in s (default 1e-3; at most {MAX_SAMPLES} samples in all)")
    p.add_argument("--friction", choices=["auto", "on", "off"], default="auto",
                   help="whether the controller adds the model's joint friction (robots with actuators). "
                        "auto (default): when the plant has friction, i.e. krondyn's plant of a robot with "
                        "actuators; Pinocchio and MuJoCo have none")
    p.add_argument("--regularize", action="store_true",
                   help="MuJoCo plant: raise inertial numbers MuJoCo rejects minimally (reported), instead of failing")
    p.add_argument("--radius", type=float, default=0.1, help="task-space: the circle's radius in m (default 0.1)")
    p.add_argument("--period", type=float, default=2.0, help="task-space: the circle's period in s (default 2)")
    p.add_argument("--null-kd", default="10", metavar="D[,D...]",
                   help="task-space: joint damping in the task's null space (default 10)")
    p.add_argument("--no-plots", action="store_true",
                   help="write run.csv and summary.json only (without matplotlib the plots are skipped "
                        "with a warning)")
    p.add_argument("--animate", nargs="?", const="gif", default=None, choices=["gif", "html"],
                   help="also write DIR/animation.gif (default) or DIR/animation.html (a self-contained page): "
                        "the arm drawn along the run, at most 120 frames")
    return p


def _gain(text: str, n: int, option: str):
    from ..errors import KrondynError
    from ..io.state import parse_state
    import numpy as np
    items = [t for t in text.split(",")]
    if len(items) not in (1, n):
        raise KrondynError(f"{option}: expected one value or {n} comma-separated values, got {len(items)}")
    values = parse_state(text, len(items), option)
    if np.abs(values).max() > MAX_GAIN:
        raise KrondynError(f"{option}: a gain of magnitude above {MAX_GAIN:g} makes the closed loop too stiff to "
                           f"integrate (got {np.abs(values).max():g})")
    return float(values[0]) if len(items) == 1 else values


def run(args):
    import json
    import math
    import os
    import sys
    from pathlib import Path

    import numpy as np

    from ..sim.control import CONTROLLERS, SineReference, read_reference_csv
    from ..errors import KrondynError
    from ..io.files import json_text, output_directory, write_atomic
    from ..experiments.paper import numeric_model
    from ..progress import Progress
    from ..sim.integrate import METHODS
    from . import load_robot

    for option, value in (("--duration", args.duration), ("--rtol", args.rtol), ("--atol", args.atol),
                          ("--sample", args.sample)):
        if not (math.isfinite(value) and value > 0):
            raise KrondynError(f"{option}: must be positive, got {value}")
    if args.method not in METHODS:
        raise OptionError(f"--method: {args.method!r} is not one of {', '.join(METHODS)}")
    if args.duration / args.sample > MAX_SAMPLES:
        raise KrondynError(f"--sample: {args.duration:g} s / {args.sample:g} s is more than {MAX_SAMPLES} samples "
                           "(take a larger --sample)")
    from ..viz.optional import have_matplotlib, require_matplotlib
    if args.animate:
        require_matplotlib("--animate")
    plots = not args.no_plots and have_matplotlib()
    robot = load_robot(args)
    from ..robot import require_fixed_base
    require_fixed_base(robot, "krondyn simulate (its controllers)")
    if robot.free_symbols:
        raise KrondynError(f"{robot.source}: parameters: {robot.describe_missing()}")
    n = robot.n
    if args.reference == "sin":
        reference = SineReference.default(robot)
    else:
        reference = read_reference_csv(args.reference, robot=robot)
        if args.duration > reference.t_end - reference.t[0] + 1e-9 or reference.t[0] > 0:
            raise KrondynError(f"--duration: the reference {args.reference} covers t = {reference.t[0]:g} … "
                               f"{reference.t_end:g} s, not 0 … {args.duration:g} s")
    out = Path(args.output)
    output_directory(out)
    if not os.access(out, os.W_OK):
        raise KrondynError(f"--output: cannot write into {out} (permission denied)")
    from ..io.files import check_output
    for name in ("run.csv", "summary.json", "q.png", "error.png", "torque.png", "tool.png",
                 f"animation.{args.animate or 'gif'}"):
        check_output(out / name, "--output")       # before the run: nothing half-written

    with Progress(quiet=args.quiet) as progress:
        progress.stage("compiling the model")
        model = numeric_model(robot)
        if args.plant == "krondyn":
            plant = model
        elif args.plant == "pinocchio":
            from ..validate import pinocchio_plant
            plant = pinocchio_plant(robot)
        else:
            from ..validate import mujoco_plant
            from ..validate.mujoco import route_mujoco_warnings
            route_mujoco_warnings(lambda text: print(f"krondyn: warning: MuJoCo: {printable(text)}", file=sys.stderr))
            plant = mujoco_plant(robot, regularize=args.regularize)
            for change in plant.regularization:
                print(f"krondyn: warning: MuJoCo plant regularised: {printable(change, limit=2000)}", file=sys.stderr)
        plant_friction = bool(args.plant == "krondyn" and getattr(model, "has_friction", False))
        friction = plant_friction if args.friction == "auto" else args.friction == "on"
        if args.controller == "task-space":
            return _task_space(args, robot, model, plant, friction, out, progress, plots)
        cls = CONTROLLERS[args.controller]
        if args.controller in ("computed-torque", "pd-gravity"):
            controller = cls(model, reference, kp=_gain(args.kp, n, "--kp"), kd=_gain(args.kd, n, "--kd"),
                             friction=friction)
        elif args.controller == "slotine-li":
            controller = cls(model, reference, lam=_gain(args.lam, n, "--lambda"), k=_gain(args.k, n, "--k"),
                             friction=friction)
        else:
            controller = cls(model, reference, friction=friction)
        q_r0, qd_r0, _ = reference(0.0)
        q0 = q_r0 if args.q0 is None else initial_state(args.q0, n, "--q0")
        qd0 = qd_r0 if args.qd0 is None else initial_state(args.qd0, n, "--qd0")
        res = _run(plant, controller, q0, qd0, args, progress)
        q_r, qd_r, _ = reference.sample(res.t) if len(res.t) else (np.empty((0, n)),) * 3
        e = q_r - res.q
        _write_run(out / "run.csv", robot, res, q_r, e)
        summary = {
            "robot": robot.name, "controller": args.controller, "plant": args.plant,
            "plant_description": getattr(plant, "description", "krondyn's forward dynamics, integrated by solve_ivp"),
            "reference": args.reference, "duration": args.duration, "method": res.method,
            "success": res.success, "status": res.status, "message": res.message,
            "samples": int(len(res.t)), "nfev": res.nfev, "wall_time_s": round(res.wall_time, 3),
            "max_abs_error": [float(x) for x in np.abs(e).max(axis=0)] if len(e) else None,
            "rms_error": [float(x) for x in np.sqrt((e ** 2).mean(axis=0))] if len(e) else None,
            "final_abs_error": [float(x) for x in np.abs(e[-1])] if len(e) else None,
            "max_abs_torque": [float(x) for x in np.abs(res.tau).max(axis=0)] if len(e) else None,
            "units": "rad or m; N m or N",
            "plant_friction": plant_friction,
            "controller_friction_compensation": friction,
            "regularization": list(getattr(plant, "regularization", ())),
        }
        if getattr(plant, "regularization", ()):
            summary["regularization_effect"] = plant.regularization_effect()
        write_atomic(out / "summary.json", json_text(summary, str(out / "summary.json")))
        if len(res.t) and plots:
            _plots(res, q_r, e, robot, args, out)
        _animate(args, res, robot, model, out, progress)
    _say_skipped(args, plots, ["q.png", "error.png", "torque.png"])
    if _failed(res, out):
        return 1
    if len(e):
        print(f"{args.controller} on {args.plant}: max |e| = {float(np.abs(e).max()):.3e}, "
              f"final |e| = {float(np.abs(e[-1]).max()):.3e}; wrote {out}/"
              + ("q.png, error.png, torque.png, " if plots else "")
              + "run.csv, summary.json" + (f", animation.{args.animate}" if args.animate else ""))
    return 0


def _say_skipped(args, plots, names) -> None:
    """The warning of a run whose plots were skipped for want of matplotlib (not with --no-plots)."""
    import sys

    from ..viz.optional import skipped_plots_message
    if not plots and not args.no_plots:
        print(f"krondyn: warning: {skipped_plots_message(names)}", file=sys.stderr)


def _write_run(path, robot, res, q_r, e) -> None:
    """run.csv in the run format (krondyn.io.runs): t, q, qd, qdd, tau, then q_r, e and energy."""
    from ..io.runs import run_for, write_run
    n = robot.n
    extra = {f"q_r{j + 1}": q_r[:, j] for j in range(n)}
    extra.update({f"e{j + 1}": e[:, j] for j in range(n)})
    extra["energy"] = res.energy
    write_run(path, run_for(robot, res.t, res.q, res.qd, res.qdd, res.tau), extra=extra)


def _bar(fraction: float, width: int = 24) -> str:
    """'simulating [#########...............]' for the progress line."""
    done = int(round(max(0.0, min(1.0, fraction)) * width))
    return f"simulating [{'#' * done}{'.' * (width - done)}]"


def units(robot) -> tuple[list[str], str]:
    """Per-joint position units ("rad" or "m") and the unit of a torque axis
    ("N m", "N", or "N m or N" for a robot with both joint types)."""
    q_units = ["rad" if link.joint.value == "revolute" else "m" for link in robot.coordinate_links]
    kinds = set(q_units)
    tau_unit = "N m" if kinds == {"rad"} else "N" if kinds == {"m"} else "N m or N"
    return q_units, tau_unit


def _plots(res, q_r, e, robot, args, out):
    from ..experiments.paper import pyplot, save_figure
    plt = pyplot()
    n = robot.n
    q_units, tau_unit = units(robot)
    e_unit = "rad" if set(q_units) == {"rad"} else "m" if set(q_units) == {"m"} else "rad or m"
    title = plot_text(f"{robot.name}: {args.controller} on {args.plant}")
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.6 * n + 1), sharex=True, squeeze=False)
    for j in range(n):
        ax = axes[j, 0]
        ax.plot(res.t, q_r[:, j], color="k", lw=2.5, alpha=0.3, label="reference")
        ax.plot(res.t, res.q[:, j], color=f"C{j % 10}", lw=1.2, label=f"q{j + 1}")
        ax.set_ylabel(f"q{j + 1} ({q_units[j]})")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0, 0].set_title(title + ": q and reference")
    axes[-1, 0].set_xlabel("t (s)")
    fig.tight_layout()
    save_figure(fig, out / "q.png")
    plt.close(fig)
    for name, data, ylabel, label in (("error.png", e, f"$e = q_r - q$ ({e_unit})", "e"),
                                      ("torque.png", res.tau, f"τ ({tau_unit})", "τ")):
        fig, ax = plt.subplots(figsize=(7, 4))
        for j in range(n):
            ax.plot(res.t, data[:, j], lw=1.2, label=f"{label}{j + 1}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title}: {'tracking error' if name == 'error.png' else 'torque'}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=min(n, 6))
        fig.tight_layout()
        save_figure(fig, out / name)
        plt.close(fig)


def _task_space(args, robot, model, plant, friction, out, progress, plots=True):
    """``--controller task-space``: the tool tracks a horizontal circle through its start position
    (:mod:`krondyn.sim.taskspace`); writes tool.png, error.png, torque.png, run.csv, summary.json."""
    import json
    import math
    import sys

    import numpy as np

    from ..errors import KrondynError
    from ..io.files import json_text, write_atomic
    from ..sim.control import SineReference
    from ..sim.taskspace import CartesianCircle, TaskSpaceInverseDynamics, tool_positions

    n = robot.n
    if args.reference != "sin":
        raise KrondynError("--reference: the task-space controller follows a Cartesian circle "
                           "(--radius, --period); a joint reference does not apply")
    for option, value, (lo, hi) in (("--radius", args.radius, (1e-6, 1e3)), ("--period", args.period, (1e-3, 1e6))):
        if not (math.isfinite(value) and value > 0):
            raise KrondynError(f"{option}: must be positive, got {value}")
        if not lo <= value <= hi:
            raise KrondynError(f"{option}: must be from {lo:g} to {hi:g}, got {value:g}")
    if args.q0 is None:     # the middle of each joint's range where the robot file gives one, else a_i of --reference sin
        amp = SineReference.default(robot).amplitude
        q0 = np.array([sum(link.limits.position) / 2 if link.limits is not None and link.limits.position
                       else a for link, a in zip(robot.coordinate_links, amp)])
    else:
        q0 = initial_state(args.q0, n, "--q0")
    qd0 = np.zeros(n) if args.qd0 is None else initial_state(args.qd0, n, "--qd0")
    x0 = tool_positions(model, q0)[0]
    ramp = min(0.5, args.period / 4)
    reference = CartesianCircle.through(x0, radius=args.radius, period=args.period, ramp=ramp)
    controller = TaskSpaceInverseDynamics(model, reference, kp=_gain(args.kp, 3, "--kp"),
                                          kd=_gain(args.kd, 3, "--kd"), null_kd=_gain(args.null_kd, n, "--null-kd"),
                                          friction=friction)
    res = _run(plant, controller, q0, qd0, args, progress)
    x_d = reference.sample(res.t)[0] if len(res.t) else np.empty((0, 3))
    x = tool_positions(model, res.q) if len(res.t) else np.empty((0, 3))
    e = x_d - x
    norm = np.linalg.norm(e, axis=1)
    from ..io.runs import run_for, write_run
    extra = {f"tool_ref_{j}": x_d[:, k] for k, j in enumerate("xyz")}
    extra.update({f"tool_{j}": x[:, k] for k, j in enumerate("xyz")})
    extra.update({f"tool_e_{j}": e[:, k] for k, j in enumerate("xyz")})
    extra["energy"] = res.energy
    write_run(out / "run.csv", run_for(robot, res.t, res.q, res.qd, res.qdd, res.tau), extra=extra,
              comments=["task-space run: tool_ref, tool, tool_e = tool_ref - tool: the tool position's "
                        "reference, value and error in the base frame (m)"])
    settled = res.t >= 2 * ramp
    summary = {
        "robot": robot.name, "controller": "task-space", "plant": args.plant,
        "plant_description": getattr(plant, "description", "krondyn's forward dynamics, integrated by solve_ivp"),
        "reference": {"circle": {"centre": list(reference.centre), "radius": reference.radius,
                                 "u": list(reference.u), "v": list(reference.v), "period": reference.period,
                                 "ramp": reference.ramp}},
        "q0": [float(v) for v in q0], "duration": args.duration, "method": res.method,
        "success": res.success, "status": res.status, "message": res.message,
        "samples": int(len(res.t)), "nfev": res.nfev, "wall_time_s": round(res.wall_time, 3),
        "max_error_m": float(norm.max()) if len(norm) else None,
        "max_error_after_ramp_m": float(norm[settled].max()) if settled.any() else None,
        "rms_error_m": float(np.sqrt((norm ** 2).mean())) if len(norm) else None,
        "final_error_m": float(norm[-1]) if len(norm) else None,
        "max_abs_torque": [float(v) for v in np.abs(res.tau).max(axis=0)] if len(norm) else None,
        "units": "m; N m or N",
        "controller_friction_compensation": friction,
    }
    write_atomic(out / "summary.json", json_text(summary, str(out / "summary.json")))
    if len(res.t) and plots:
        _task_plots(res, x_d, x, norm, robot, args, out)
    _animate(args, res, robot, model, out, progress)
    _say_skipped(args, plots, ["tool.png", "error.png", "torque.png"])
    if _failed(res, out):
        return 1
    if len(norm):
        print(f"task-space on {args.plant}: max |e| = {norm.max():.3e} m, final |e| = {norm[-1]:.3e} m; "
              f"wrote {out}/" + ("tool.png, error.png, torque.png, " if plots else "") + "run.csv, summary.json"
              + (f", animation.{args.animate}" if args.animate else ""))
    return 0


def panel_range(*values, min_span: float) -> tuple[float, float]:
    """The y range of a plot panel: the data's, widened about its middle to at least *min_span*
    (a coordinate the reference holds still would otherwise be scaled up to its 1e-12 m noise)."""
    import numpy as np
    data = np.concatenate([np.ravel(v) for v in values])
    lo, hi = float(data.min()), float(data.max())
    pad = 0.05 * (hi - lo)
    lo, hi = lo - pad, hi + pad
    if hi - lo < min_span:
        mid = (lo + hi) / 2
        lo, hi = mid - min_span / 2, mid + min_span / 2
    return lo, hi


def _task_plots(res, x_d, x, norm, robot, args, out):
    import numpy as np

    from ..experiments.paper import pyplot, save_figure
    plt = pyplot()
    title = plot_text(f"{robot.name}: task-space on {args.plant}")
    fig, axes = plt.subplots(3, 1, figsize=(7, 5.8), sharex=True)
    for j, (ax, letter) in enumerate(zip(axes, "xyz")):
        ax.plot(res.t, x_d[:, j], color="k", lw=2.5, alpha=0.3, label="reference")
        ax.plot(res.t, x[:, j], color=f"C{j}", lw=1.2, label=letter)
        ax.set_ylim(*panel_range(x_d[:, j], x[:, j], min_span=2 * args.radius))
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.set_ylabel(f"{letter} (m)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title(title + ": tool position and reference")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    save_figure(fig, out / "tool.png")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(res.t, np.maximum(norm, 1e-16), lw=1.2)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|x_d − x| (m)")
    ax.set_title(f"{title}: tool-position error")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "error.png")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    for j in range(robot.n):
        ax.plot(res.t, res.tau[:, j], lw=1.2, label=f"τ{j + 1}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("τ")
    ax.set_title(f"{title}: torque")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=min(robot.n, 6))
    fig.tight_layout()
    save_figure(fig, out / "torque.png")
    plt.close(fig)


def _animate(args, res, robot, model, out, progress) -> None:
    """``--animate``: the run drawn into ``animation.<format>``."""
    if args.animate and len(res.t):
        progress.stage("animating")
        from ..viz.animate import animate_result
        animate_result(robot, res, out / f"animation.{args.animate}", model=model, option="--animate")


def _failed(res, out) -> bool:
    """Say on stderr that the run stopped early (what was done is written); True if it did."""
    import sys
    if not res.success:
        print(f"krondyn: error: {printable(res.message, limit=2000)} (wrote what was done to {printable(out)})",
              file=sys.stderr)
        return True
    return False


def _run(plant, controller, q0, qd0, args, progress):
    """The closed loop from (q0, q̇0) over ``--duration``, sampled every ``--sample`` (and at the end)."""
    import math

    import numpy as np

    from ..sim.integrate import simulate
    steps = int(math.floor(args.duration / args.sample + 1e-9))
    t_eval = np.append(args.sample * np.arange(steps + 1), [] if steps * args.sample >= args.duration - 1e-12
                       else [args.duration])
    progress.stage("simulating", 0.0)
    res = simulate(plant, controller, (0.0, args.duration), q0, qd0, method=args.method, rtol=args.rtol,
                   atol=args.atol, t_eval=t_eval, max_wall_time=args.max_seconds,
                   progress=lambda f: progress.stage(_bar(f), f))
    progress.stage("writing")
    return res
