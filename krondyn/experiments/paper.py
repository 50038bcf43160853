r"""The paper's Section 5 experiment, with real independent engines.

Le, Nguyen & Nguyen (2020) validate their model by driving a Simscape
Multibody model of the arm of eq. (71) with the feedforward torques (72) of
their closed-form model along the reference (73), open loop from
q(0) = q̇(0) = 0, and report tracking errors below 1e-12 rad (Figures 4–6).
:func:`run` does the same over 0..2 s with

* **Pinocchio**: ABA forward dynamics, integrated by ``solve_ivp`` (DOP853);
* **MuJoCo**: ``mj_forward``'s q̈ (the MJCF generated from the robot
  description), integrated by ``solve_ivp`` (DOP853) — the row named
  ``mujoco``;
* **MuJoCo RK4**: MuJoCo's own stepping (``mj_step``, RK4, fixed timestep) with
  the torque set at every RK4 stage; and, for contrast, with the torque held
  over each step (1st order in the step: what per-step torques give);
* **krondyn**: krondyn's own forward dynamics (a consistency check only).

The torques always come from krondyn's closed-form model: the kernels are
written from the expanded M, ∂M/∂q and the Kronecker formula (52)
(``method="closed-form"``; the default spatial kernels give the same matrices
entry by entry); each plant is built from the robot description only. :func:`run` writes ``report.md`` (the closed-form
model, the errata table, the error table), ``torques.png`` (Figure 5),
``tracking.png`` (Figure 6a and 6b) and ``results.json``.
"""
from __future__ import annotations

import json
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..io.files import write_atomic
from ..errors import KrondynError

__all__ = ["run", "PaperRun", "numeric_model", "save_figure", "TARGET", "PAPER_BOUND",
           "DURATION", "RTOL", "ATOL", "RK4_TIMESTEP"]

#: the issue's target for the max tracking error, rad
TARGET = 1e-10
#: the bound the paper reports for Simscape Multibody, rad
PAPER_BOUND = 1e-12
DURATION = 2.0
#: solve_ivp tolerances of the paper run (rtol just above scipy's floor 100 eps)
RTOL, ATOL = 3e-14, 1e-15
#: MuJoCo's own RK4 timestep in the paper run, s
RK4_TIMESTEP = 2.5e-4
SAMPLE = 1e-3


def numeric_model(robot, *, method: str = "spatial"):
    """krondyn's NumericModel of *robot*: ``krondyn.compile`` (C where a compiler is found,
    else NumPy), the kernels written by *method* (see :func:`krondyn.codegen.compile`)."""
    from ..codegen import compile as compile_model
    return compile_model(robot, method=method, quiet=True)




def save_figure(fig, path) -> None:
    """Save a matplotlib figure as PNG atomically."""
    import io
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    write_atomic(path, buf.getvalue())


def pyplot():
    """matplotlib's pyplot with the Agg backend (imported on first use)."""
    try:
        import matplotlib
    except ImportError:
        raise KrondynError("matplotlib is needed for the figures; install with pip install 'krondyn[plot]'") from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


@dataclass(frozen=True, eq=False)
class PaperRun:
    """The runs of the experiment and their errors."""
    robot: object
    reference: object
    results: dict          # key → SimulationResult
    descriptions: dict     # key → how q̈ is computed and integrated
    errors: dict           # key → max |q − q_r| (rad)
    joint_errors: dict     # key → per-joint max |q − q_r|
    agreement: dict        # plant → {"M": .., "Cqd": .., "g": ..} relative max differences
    wall: dict


def _agreement(model, plant, n, count=20, seed=0) -> dict:
    rng = np.random.default_rng(seed)
    out = {"M": 0.0, "Cqd": 0.0, "g": 0.0}
    for _ in range(count):
        q, qd = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n)
        M, C, g = np.asarray(model.M(q)), np.asarray(model.C(q, qd)), np.asarray(model.g(q))
        for key, ours, theirs in (("M", M, plant.M(q)), ("Cqd", C @ qd, plant.Cqd(q, qd)), ("g", g, plant.g(q))):
            scale = max(float(np.abs(ours).max()), 1e-12)
            out[key] = max(out[key], float(np.abs(ours - theirs).max()) / scale)
    return out


def experiment(*, model=None, duration: float = DURATION, rtol: float = RTOL, atol: float = ATOL,
               rk4_timestep: float = RK4_TIMESTEP, plants=("krondyn", "pinocchio", "mujoco", "mujoco_rk4",
                                                           "mujoco_rk4_hold"), progress=None) -> PaperRun:
    """Run the Section 5 experiment (module docstring) and return the runs.

    Parameters
    ----------
    model : NumericModel, optional
        krondyn's model of ``paper-3link`` (default: ``numeric_model(robot,
        method="closed-form")``, the kernels written from the closed-form M, ∂M/∂q
        and the Kronecker formula (52) — the paper's model itself).
    duration : float
        Length of the run, s (the paper: 2 s).
    rtol, atol : float
        ``solve_ivp`` tolerances (DOP853) for the Pinocchio, MuJoCo and krondyn runs.
    rk4_timestep : float
        MuJoCo's own RK4 timestep.
    plants : sequence of str
        Which runs (default all).
    """
    from ..sim.control import Feedforward, SineReference
    from ..io.loader import load
    from ..sim.integrate import simulate
    from ..validate import mujoco_plant, pinocchio_plant

    stage = progress or (lambda name: None)
    robot = load("paper-3link")
    stage("compiling the model")
    model = numeric_model(robot, method="closed-form") if model is None else model
    reference = SineReference.paper()
    torque = Feedforward(model, reference)
    q0 = qd0 = np.zeros(3)
    t_eval = np.linspace(0.0, duration, int(round(duration / SAMPLE)) + 1)
    results, descriptions, agreement, wall = {}, {}, {}, {}
    plant_objects = {}
    for key in plants:
        start = time.monotonic()
        stage(f"simulating: {key}")
        if key == "krondyn":
            res = simulate(model, torque, (0.0, duration), q0, qd0, rtol=rtol, atol=atol, t_eval=t_eval)
            descriptions[key] = f"krondyn's own forward dynamics M⁻¹(τ − C q̇ − g), DOP853 (rtol {rtol:g}, atol {atol:g})"
        elif key == "pinocchio":
            plant = plant_objects.setdefault("pinocchio", pinocchio_plant(robot))
            res = simulate(plant, torque, (0.0, duration), q0, qd0, rtol=rtol, atol=atol, t_eval=t_eval)
            descriptions[key] = f"Pinocchio ABA, integrated by DOP853 (rtol {rtol:g}, atol {atol:g})"
        elif key == "mujoco":
            plant = plant_objects.setdefault("mujoco", mujoco_plant(robot, timestep=rk4_timestep))
            res = simulate(plant, torque, (0.0, duration), q0, qd0, rtol=rtol, atol=atol, t_eval=t_eval)
            descriptions[key] = f"MuJoCo forward dynamics (mj_forward qacc), integrated by DOP853 (rtol {rtol:g}, atol {atol:g})"
        elif key in ("mujoco_rk4", "mujoco_rk4_hold"):
            plant = plant_objects.setdefault("mujoco", mujoco_plant(robot, timestep=rk4_timestep))
            res = plant.rollout(torque, (0.0, duration), q0, qd0, sample_every=SAMPLE,
                                stage_torque=key == "mujoco_rk4")
            descriptions[key] = ("MuJoCo's own stepping: mj_step, RK4, timestep "
                                 f"{rk4_timestep:g} s, " + ("torque set at every RK4 stage (mjcb_control)"
                                                           if key == "mujoco_rk4" else
                                                           "torque set once per step and held (1st order in the step)"))
        else:
            raise KrondynError(f"plants: unknown run {key!r}")
        if not res.success:
            raise KrondynError(f"the {key} run failed: {res.message}")
        results[key] = res
        wall[key] = time.monotonic() - start
    for name, plant in plant_objects.items():
        agreement[name] = _agreement(model, plant, robot.n)
    errors, joint_errors = {}, {}
    for key, res in results.items():
        q_r = reference.sample(res.t)[0]
        e = np.abs(res.q - q_r)
        errors[key] = float(e.max())
        joint_errors[key] = [float(x) for x in e.max(axis=0)]
    return PaperRun(robot, reference, results, descriptions, errors, joint_errors, agreement, wall)


# ------------------------------------------------------------------ report

def closed_form(robot=None) -> dict:
    """M, C (eq. 52), g of paper-3link in closed form: krondyn.derive + simplify_matrix."""
    from ..io.loader import load
    from ..symbolic.model import derive
    from ..symbolic.simplify import simplify_matrix

    robot = load("paper-3link") if robot is None else robot
    model = derive(robot)
    return {"M": simplify_matrix(model.M, model.q), "C": simplify_matrix(model.C, model.q),
            "g": simplify_matrix(model.g, model.q)}


def _latex_entries(name, mat) -> list[str]:
    import re

    import sympy as sp
    names = {}
    for sym in mat.free_symbols:
        m = re.fullmatch(r"I(\d)(xx|yy|zz|xy|xz|yz)", str(sym))
        if m:
            names[sym] = f"I_{{{m.group(1)}{m.group(2)}}}"
        m = re.fullmatch(r"qd(\d+)", str(sym))
        if m:
            names[sym] = f"\\dot{{q}}_{{{m.group(1)}}}"
    rows, cols = mat.shape
    out = []
    for i in range(rows):
        for j in range(cols):
            if name == "M" and j < i:
                continue
            idx = f"{i + 1}" if cols == 1 else f"{i + 1}{j + 1}"
            if out:
                out.append("")          # a blank line between display blocks, or Markdown merges them
            out.append(f"$$ {name}_{{{idx}}} = {sp.latex(mat[i, j], symbol_names=names)} $$")
    return out


def errata_section(path=None) -> str:
    """The errata table of the printed paper verbatim (the packaged copy of
    ``docs/errata.md``, ``krondyn/experiments/errata.md``; or the file *path*), or a
    line saying it is missing. Read as package data, so it works from an installed wheel."""
    if path is None:
        from importlib.resources import files
        resource = files("krondyn.experiments") / "errata.md"
        text = resource.read_text(encoding="utf-8") if resource.is_file() else None
    else:
        path = Path(path)
        text = path.read_text(encoding="utf-8") if path.is_file() else None
    if text is not None:
        return text.rstrip() + "\n"
    return ("_The errata table (errata.md) is missing from this installation, "
            "so it is not reproduced here._\n")


def _fmt(x: float) -> str:
    return "0" if x == 0 else f"{x:.2e}"


def report_markdown(run: PaperRun, forms: dict, errata: str, *, figures: bool = True) -> str:
    """The text of report.md (*figures*: with the Figures section, torques.png and tracking.png)."""
    from .. import __version__
    lines = ["# The paper's experiment: feedforward (72) along (73) on independent plants", "",
             "Le, Nguyen & Nguyen (2020), Section 5: the three-link arm of eq. (71) "
             "(`krondyn/robots/paper-3link.yaml`), driven open loop by the feedforward torques (72) "
             "computed from krondyn's closed-form model (compiled with `method=\"closed-form\"`: "
             "M, ∂M/∂q and C by the Kronecker formula (52)) along the reference (73), from "
             "q(0) = q̇(0) = 0, over 0 … "
             f"{run.results[next(iter(run.results))].t[-1]:g} s. The paper drove a Simscape Multibody "
             f"model and reports tracking errors not greater than {PAPER_BOUND:g} rad. Here every plant is "
             "built from the robot description only (never from krondyn's derivation); the torques "
             "always come from krondyn.", "",
             "Reference (73): q1r = 1 − cos 2πt, q2r = 0.75 (1 − cos 2πt), q3r = 0.5 (1 − cos 2πt) (rad).", "",
             "## Tracking error per plant", "",
             f"Target: max |q − q_r| ≤ {TARGET:g} rad on Pinocchio and MuJoCo (the paper: ≤ {PAPER_BOUND:g}).", "",
             "| run | how q̈ is computed and integrated | max \\|q − q_r\\| (rad) | joint 1 | joint 2 | joint 3 | "
             "within 1e-10 | time (s) |",
             "|---|---|---|---|---|---|---|---|"]
    for key, res in run.results.items():
        je = run.joint_errors[key]
        ok = "yes" if run.errors[key] <= TARGET else "no"
        lines.append(f"| `{key}` | {run.descriptions[key]} | **{_fmt(run.errors[key])}** | "
                     f"{' | '.join(_fmt(x) for x in je)} | {ok} | {run.wall[key]:.1f} |")
    lines += ["",
              "`mujoco` is the MuJoCo plant used as a dynamics engine (its `mj_forward` accelerations, "
              "integrated by DOP853); `mujoco_rk4` is MuJoCo's own RK4 stepping with the time-varying "
              "torque evaluated at each RK4 stage; `mujoco_rk4_hold` holds the torque over each step, "
              "which is first order in the step (shown for contrast only). `krondyn` integrates "
              "krondyn's own forward dynamics and is a consistency check, not an independent one.", "",
              "### Model agreement at 20 random states", "",
              "Relative max difference between krondyn's M, C q̇, g and each plant's "
              "(q ∈ [−π, π], q̇ ∈ [−2, 2]):", "",
              "| plant | M | C q̇ | g |", "|---|---|---|---|"]
    for name, a in run.agreement.items():
        lines.append(f"| {name} | {_fmt(a['M'])} | {_fmt(a['Cqd'])} | {_fmt(a['g'])} |")
    if figures:
        lines += ["", "## Figures", "",
                  "![Figure 5: input torques](torques.png)", "",
                  "![Figure 6: (a) references and responses, (b) tracking errors](tracking.png)"]
    lines += ["", "## The closed-form model (krondyn.derive, targeted simplification)", "",
              "τ = M(q) q̈ + C(q, q̇) q̇ + g(q), C by the Kronecker formula (52); symbols as in "
              "`paper-3link.yaml` (values of eq. 71 substituted only for the simulation). "
              "M is symmetric; its upper triangle is shown.", ""]
    for name in ("M", "C", "g"):
        lines += _latex_entries(name, forms[name]) + [""]
    lines += ["## Errata", "", errata, "",
              "## Reproduce", "", "```bash", "krondyn paper --output DIR", "```", "",
              f"krondyn {__version__}, Python {platform.python_version()}, {_versions()}.", ""]
    return "\n".join(lines)


def _versions() -> str:
    out = []
    for mod, label in (("numpy", "NumPy"), ("scipy", "SciPy"), ("pinocchio", "Pinocchio"), ("mujoco", "MuJoCo")):
        try:
            m = __import__(mod)
            out.append(f"{label} {getattr(m, '__version__', '?')}")
        except ImportError:
            pass
    return ", ".join(out)


#: how the runs are named in the figures (the keys of ``PaperRun.results`` are identifiers)
RUN_LABELS = {"pinocchio": "Pinocchio (DOP853)", "mujoco": "MuJoCo (DOP853)", "krondyn": "krondyn (DOP853)",
              "mujoco_rk4": "MuJoCo RK4", "mujoco_rk4_hold": "MuJoCo RK4, torque held per step"}


def run_label(key: str) -> str:
    """A run's name for a figure: ``"mujoco_rk4_hold"`` → ``"MuJoCo RK4, torque held per step"``."""
    return RUN_LABELS.get(key, key.replace("_", " "))


def figure_torques(run: PaperRun, path) -> None:
    """Figure 5: the feedforward torques (72) along (73)."""
    plt = pyplot()
    res = run.results.get("pinocchio") or next(iter(run.results.values()))
    fig, ax = plt.subplots(figsize=(7, 4))
    for j in range(res.n):
        ax.plot(res.t, res.tau[:, j], label=f"τ{j + 1}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("τ (N m)")
    ax.set_title("Input torques: feedforward (72) along (73)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def figure_tracking(run: PaperRun, path) -> None:
    """Figure 6: (a) references and responses, (b) tracking errors per plant."""
    plt = pyplot()
    fig, (ax_a, ax_b) = plt.subplots(2, 1, figsize=(7, 7.5))
    first = run.results.get("pinocchio") or next(iter(run.results.values()))
    q_r = run.reference.sample(first.t)[0]
    colors = ["C0", "C1", "C2", "C3", "C4", "C5"]
    styles = {"pinocchio": "-", "mujoco": ":", "krondyn": "-.", "mujoco_rk4": "--", "mujoco_rk4_hold": (0, (1, 3))}
    for j in range(first.n):
        ax_a.plot(first.t, q_r[:, j], color="k", lw=3.5, alpha=0.25, label="reference (73)" if j == 0 else None)
        for key in ("pinocchio", "mujoco"):
            if key in run.results:
                r = run.results[key]
                ax_a.plot(r.t, r.q[:, j], color=colors[j], ls=styles[key], lw=1.2,
                          label=f"q{j + 1} {run_label(key)}")
    top = float(np.max(q_r)) if q_r.size else 1.0
    ax_a.set_ylim(top=top * 1.4 if top > 0 else None)
    ax_a.set_xlabel("t (s)")
    ax_a.set_ylabel("q (rad)")
    ax_a.set_title("(a) references and responses under feedforward (72)")
    ax_a.grid(True, alpha=0.3)
    ax_a.legend(fontsize=7, ncol=3)
    for k, (key, r) in enumerate(run.results.items()):
        e = np.abs(r.q - run.reference.sample(r.t)[0]).max(axis=1)
        ax_b.semilogy(r.t, np.maximum(e, 1e-17), color=colors[k % 6], ls=styles.get(key, "-"), lw=1.2,
                      label=f"{run_label(key)} (max {_fmt(run.errors[key])})")
    ax_b.axhline(TARGET, color="k", lw=0.8, ls="--")
    ax_b.text(0.01, TARGET * 1.5, "target 1e-10", fontsize=7, transform=ax_b.get_yaxis_transform())
    ax_b.axhline(PAPER_BOUND, color="grey", lw=0.8, ls=":")
    ax_b.text(0.01, PAPER_BOUND * 1.5, "paper 1e-12", fontsize=7, color="grey", transform=ax_b.get_yaxis_transform())
    ax_b.set_xlabel("t (s)")
    ax_b.set_ylabel(r"$\max_j\,|q_j - q_{j,r}|$ (rad)")
    ax_b.set_title("(b) tracking errors")
    ax_b.grid(True, which="both", alpha=0.3)
    ax_b.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def results_json(run: PaperRun) -> dict:
    return {
        "experiment": "Le, Nguyen & Nguyen (2020) Section 5: feedforward (72) along (73), open loop, "
                      "q(0) = qd(0) = 0",
        "robot": run.robot.name,
        "duration": float(next(iter(run.results.values())).t[-1]),
        "units": "rad",
        "max_tracking_error": dict(run.errors),
        "max_tracking_error_per_joint": dict(run.joint_errors),
        "target": TARGET,
        "paper_bound": PAPER_BOUND,
        "within_target": {k: bool(v <= TARGET) for k, v in run.errors.items()},
        "runs": dict(run.descriptions),
        "feedforward_model": "default: krondyn.compile(paper-3link, method='closed-form'), M, dM/dq and C by eq. (52)",
        "model_agreement_relative": run.agreement,
        "wall_time_s": {k: round(v, 3) for k, v in run.wall.items()},
        "settings": {"rtol": RTOL, "atol": ATOL, "rk4_timestep": RK4_TIMESTEP, "sample_interval": SAMPLE},
    }


def run(output, *, model=None, quiet: bool = False, plots: bool = True, **kwargs) -> PaperRun:
    """Run the experiment and write DIR/report.md, torques.png, tracking.png, results.json.

    Parameters
    ----------
    output : path
        The directory (created if missing).
    model : NumericModel, optional
        krondyn's model of paper-3link (default: ``krondyn.compile``).
    plots : bool, keyword-only
        Draw the figures (matplotlib); False: report.md (without the figures) and results.json only.
    kwargs
        Passed to :func:`experiment`.
    """
    from ..progress import Progress

    out = Path(output)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise KrondynError(f"--output: cannot create {out}: {exc.strerror or exc}") from None
    with Progress(quiet=quiet) as progress:
        result = experiment(model=model, progress=progress.stage, **kwargs)
        progress.stage("deriving the closed form")
        forms = closed_form(result.robot)
        progress.stage("writing the report")
        if plots:
            figure_torques(result, out / "torques.png")
            figure_tracking(result, out / "tracking.png")
        write_atomic(out / "results.json", json.dumps(results_json(result), indent=1) + "\n")
        write_atomic(out / "report.md", report_markdown(result, forms, errata_section(), figures=plots))
    return result

