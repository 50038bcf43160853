"""The identification report: DIR/report.md with torque plots, from an :class:`~krondyn.ident.identify.Identification`.

The report gives what a user needs to judge the estimate: every base parameter with its
symbolic expression (which standard parameters it combines), the least-squares estimate,
its standard deviation from the residual covariance and its relative standard deviation;
the condition number; the noise level and residual RMS per joint; the friction terms that
were identified; what filtering was done; measured against predicted torque per joint on
the identification run (torque_fit.png) and on the validation run (torque_validation.png).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io.files import write_atomic

__all__ = ["write_report", "report_markdown"]


def _g(x, digits=5) -> str:
    return "–" if x is None or not math.isfinite(float(x)) else f"{float(x):.{digits}g}"


def report_markdown(ident, *, robot=None, figures=("torque_fit.png", "torque_validation.png")) -> str:
    """The text of report.md (*figures*: the torque plots' file names, or None when there are none)."""
    base = ident.base
    reg = base.regressor
    name = (robot or reg.robot).name
    run = ident.run
    lines = [f"# Identification of {name}", "",
             f"Data: `{run.source}`, {run.samples} samples used; "
             f"{'weighted' if ident.weighted else 'ordinary'} least squares. "
             f"**{base.count} base parameters** of {reg.p} standard ones; condition number of the "
             f"(weighted, column-scaled) base regressor **{ident.condition:.4g}**.", ""]
    if ident.filtering is not None:
        lines += [f"Filtering: {ident.filtering.describe()}.", ""]
    else:
        lines += ["Filtering: none (q̇, q̈ and τ used as given).", ""]
    lines += ["## Torque residuals", "", "| joint | noise σ_j | residual RMS | RMS τ | residual / RMS τ |",
              "|---|---|---|---|---|"]
    rms_tau = np.sqrt(np.mean(run.tau ** 2, axis=0))
    for j in range(reg.n):
        rel = ident.residual_rms[j] / rms_tau[j] if rms_tau[j] > 0 else math.nan
        lines.append(f"| {j + 1} | {_g(ident.noise_std[j], 4)} | {_g(ident.residual_rms[j], 4)} | {_g(rms_tau[j], 4)} "
                     f"| {_g(100 * rel, 3)} % |")
    lines += ["", f"![measured and predicted torque, identification run]({figures[0]})" if figures
              else "(torque plots not drawn)", ""]
    if ident.validation is not None:
        v = ident.validation
        lines += ["## Validation", "", f"Run `{v.source}`, {v.run.samples} samples: RMS of τ̂ − τ per joint, relative "
                  "to the joint's RMS torque.", "", "| estimate | " + " | ".join(f"joint {j + 1}" for j in range(reg.n))
                  + " | overall |", "|---|" + "---|" * (reg.n + 1)]
        for est, pe in v.errors.items():
            lines.append(f"| {est} | " + " | ".join(f"{_g(pe['rms'][j], 3)} ({_g(100 * pe['relative'][j], 3)} %)"
                                                      for j in range(reg.n)) + f" | {_g(100 * pe['overall'], 3)} % |")
        lines += ["", f"![measured and predicted torque, validation run]({figures[1]})" if figures
                  else "(torque plots not drawn)", ""]
    lines += ["## Friction", ""]
    if not ident.friction:
        lines += ["The robot has no actuators: no friction terms were identified.", ""]
    else:
        lines += ["Joint side, τ_f = viscous · q̇ + Coulomb · sign(q̇) + offset (q̇ ≠ 0), from the base parameters "
                  "B_i, Tc⁺_i, Tc⁻_i (viscous = G² B, Coulomb = |G| (Tc⁺ − Tc⁻)/2, offset = |G| (Tc⁺ + Tc⁻)/2), "
                  "identified jointly with the inertial parameters.", "",
                  "| joint | identified | viscous (N m s/rad) | Coulomb (N m) | offset (N m) |", "|---|---|---|---|---|"]
        for f in ident.friction:
            cell = [f"{_g(v, 4)} ± {_g(s, 2)}" if math.isfinite(v) else "not identified"
                    for v, s in ((f.viscous, f.viscous_std), (f.coulomb, f.coulomb_std), (f.offset, f.offset_std))]
            lines.append(f"| {f.joint} | {', '.join(f.identified) or 'none'} | " + " | ".join(cell) + " |")
        lines.append("")
    lines += ["## Base parameters", "",
              ("Standard deviations from the residual covariance (W_bᵀ Σ⁻¹ W_b)⁻¹" if ident.filtering is None else
               "Standard deviations from the residual covariance with the filtered noise's correlation between "
               "samples (the sandwich of docs/identification.md)")
              + "; relative std = std / |estimate| (above ~10 % a parameter is poorly excited).", ""]
    head = "| # | base parameter (combination of standard parameters) | LS | std | rel. std |"
    sep = "|---|---|---|---|---|"
    if ident.consistent is not None:
        head += " consistent |"
        sep += "---|"
    known = not np.isnan(ident.truth).all()
    if known:
        head += " robot file |"
        sep += "---|"
    lines += [head, sep]
    for k, expr in enumerate(base.expressions):
        row = (f"| b{k + 1} | `{expr}` | {_g(ident.ls[k])} | {_g(ident.ls_std[k], 3)} | "
               f"{_g(100 * ident.relative_std[k], 3)} % |")
        if ident.consistent is not None:
            row += f" {_g(ident.consistent[k])} |"
        if known:
            row += f" {_g(ident.truth[k])} |"
        lines.append(row)
    if base.unidentifiable:
        lines += ["", "No effect on τ (not identifiable): " + ", ".join(reg.names[k] for k in base.unidentifiable) + "."]
    if ident.consistent is not None:
        fit = ident.fit
        lines += ["", f"Physically consistent estimate ({ident.constraint}): {fit.get('message', '')}; χ² increase "
                  f"{_g(fit.get('misfit'), 3)}{'' if fit.get('success', True) else ' — the fit did NOT converge'}."]
    return "\n".join(lines) + "\n"


def _pyplot():
    from ..errors import KrondynError
    try:
        import matplotlib
    except ImportError:
        raise KrondynError("matplotlib is needed for the report's plots; install with pip install 'krondyn[plot]'") from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


def _torque_plot(path, t, measured, predicted: dict, title: str) -> None:
    import io
    plt = _pyplot()
    n = measured.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 1.5 * n + 1), sharex=True, squeeze=False)
    for j in range(n):
        ax = axes[j, 0]
        ax.plot(t, measured[:, j], color="k", lw=2.0, alpha=0.35, label="measured")
        for k, (est, tau) in enumerate(predicted.items()):
            ax.plot(t, tau[:, j], color=f"C{k}", lw=1.0, ls="-" if k == 0 else "--", label=f"predicted ({est})")
        ax.set_ylabel(f"τ{j + 1} (N m)")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right", ncol=3)
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("t (s)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_atomic(path, buf.getvalue())


def write_report(ident, directory, *, robot=None, plots: bool = True) -> list[Path]:
    """Write DIR/report.md and, with *plots*, its plots (torque_fit.png, torque_validation.png, with
    matplotlib); returns the paths written, report.md first."""
    out = Path(directory)
    name = (robot or ident.base.regressor.robot).name
    run = ident.run
    path = out / "report.md"
    written = [path]
    if plots:
        preds = {"ls": ident.fitted}
        if ident.consistent is not None:
            from .identify import observation
            preds["consistent"] = observation(ident.base, run) @ ident.consistent
        _torque_plot(out / "torque_fit.png", run.t, run.tau, preds,
                     f"{name}: identification run {Path(run.source).name}")
        written.append(out / "torque_fit.png")
        if ident.validation is not None:
            v = ident.validation
            _torque_plot(out / "torque_validation.png", v.run.t, v.run.tau, v.predicted,
                         f"{name}: validation run {Path(v.source).name}")
            written.append(out / "torque_validation.png")
    write_atomic(path, report_markdown(ident, robot=robot, figures=None if not plots else
                                       ("torque_fit.png", "torque_validation.png")))
    return written
