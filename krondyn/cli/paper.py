"""``krondyn paper --output DIR``: the paper's Section 5 experiment on Pinocchio and MuJoCo."""
from __future__ import annotations


def add_parser(sub, name):
    p = sub.add_parser(name, help="reproduce the paper's Section 5 experiment (feedforward (72) along (73)) "
                                  "on Pinocchio and MuJoCo; writes report.md, torques.png, tracking.png, results.json")
    p.add_argument("--output", "-o", required=True, metavar="DIR", help="directory for the report and figures")
    p.add_argument("--duration", type=float, default=2.0, metavar="T", help="length of the run in s (default 2, as the paper)")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--no-plots", action="store_true",
                   help="report.md and results.json only (without matplotlib the figures are skipped with a warning)")
    return p


def run(args):
    import math

    from ..errors import KrondynError
    from ..experiments.paper import TARGET, run as run_paper

    if not (math.isfinite(args.duration) and args.duration > 0):
        raise KrondynError(f"--duration: must be positive, got {args.duration}")
    import sys

    from ..viz.optional import have_matplotlib, skipped_plots_message
    plots = not args.no_plots and have_matplotlib()
    from ..errors import printable
    from ..validate.mujoco import route_mujoco_warnings
    try:
        route_mujoco_warnings(lambda text: print(f"krondyn: warning: MuJoCo: {printable(text)}", file=sys.stderr))
    except KrondynError:
        pass                      # MuJoCo missing: the experiment says so itself
    result = run_paper(args.output, quiet=args.quiet, duration=args.duration, plots=plots)
    for key, err in result.errors.items():
        mark = "ok" if err <= TARGET else "above 1e-10"
        if key == "mujoco_rk4_hold":
            mark = "torque held over each step: 1st order, for contrast only"
        print(f"{key:16s} max |q - q_r| = {err:.3e} rad  ({mark})")
    if not plots and not args.no_plots:
        print(f"krondyn: warning: {skipped_plots_message(['torques.png', 'tracking.png'])}", file=sys.stderr)
    print(f"wrote {args.output}/report.md, " + ("torques.png, tracking.png, " if plots else "") + "results.json")
    return 0
