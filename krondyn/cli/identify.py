"""``krondyn identify ROBOT --data run.csv [--validate run2.csv] [--output DIR]``: base parameters from measured torques.

``--output DIR`` writes DIR/report.md (with the torque plots DIR/torque_fit.png and
DIR/torque_validation.png) and DIR/report.json.
"""
from __future__ import annotations

from ..errors import printable

from . import robot_arguments


def add_parser(sub, name):
    from .regressor import base_arguments
    p = sub.add_parser(name, help="estimate the base parameters (and friction) from a run file (t, q, tau and, "
                                  "if measured, qd, qdd) by least squares and a physically consistent fit")
    robot_arguments(p)
    p.add_argument("--data", required=True, metavar="RUN.csv",
                   help="the identification run: a run file with columns t,q1..qn,tau1..taun and optionally "
                        "qd1..qdn,qdd1..qddn (as krondyn simulate writes it); without qd or qdd they are "
                        "estimated by zero-phase filtering")
    p.add_argument("--validate", metavar="RUN2.csv", help="a second run to report the torque prediction error on")
    p.add_argument("--columns", metavar="COL=NAME,...",
                   help="map the file's other column names to t, q<i>, qd<i>, qdd<i>, tau<i>, or '-' to ignore "
                        "a column (e.g. time=t,pos1=q1,current1=-)")
    p.add_argument("--cutoff", type=float, metavar="HZ",
                   help="cut-off of the zero-phase Butterworth low-pass (default: 5 x the trajectory's bandwidth; "
                        "runs with qd and qdd are filtered only when this is given)")
    p.add_argument("--decimate", type=int, metavar="K",
                   help="keep every K-th filtered sample (default: down to 20 x the cut-off)")
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("--output", "-o", metavar="DIR",
                   help="write DIR/report.md (estimates, standard deviations, torque plots, residuals, the base "
                        "parameters' expressions) and DIR/report.json")
    p.add_argument("--no-plots", action="store_true",
                   help="with --output: no torque plots (report.md and report.json only; without matplotlib "
                        "they are skipped with a warning)")
    p.add_argument("--unweighted", action="store_true",
                   help="ordinary least squares (default: weighted by each joint's estimated noise level)")
    p.add_argument("--no-consistent", action="store_true", help="skip the physically consistent estimate")
    p.add_argument("--constraint", choices=["pd", "density"], default="pd",
                   help="consistency: mass > 0 and inertia positive definite (pd, default), or a positive "
                        "pseudo-inertia (density: adds the triangle inequalities)")
    p.add_argument("--prior", choices=["generic", "robot"], default="generic",
                   help="what the consistent fit is pulled to in directions the data cannot see "
                        "(default generic values; robot: the robot file's values)")
    base_arguments(p)
    return p


def _num(x):
    import math
    x = float(x)
    return None if not math.isfinite(x) else x


def _list(a):
    return [_num(x) for x in a]


def report(robot, ident, data=None, validation=None) -> dict:
    """The JSON-ready report."""
    import numpy as np

    from ..ident.regressor import inertial_from_standard

    reg, base = ident.base.regressor, ident.base
    data = ident.run if data is None else data
    out = {"robot": robot.name, "data": {"file": data.source, "samples": data.samples},
           "base_count": base.count, "base_names": list(base.expressions),
           "weighted": ident.weighted, "noise_std": _list(ident.noise_std), "condition": _num(ident.condition),
           "ls": _list(ident.ls), "ls_std": _list(ident.ls_std), "relative_std": _list(ident.relative_std),
           "residual_rms": _list(ident.residual_rms),
           "regressor_noise": None if ident.regressor_noise is None else _list(ident.regressor_noise),
           "filtering": None if ident.filtering is None else {
               "cutoff_hz": ident.filtering.cutoff, "cutoff_from": ident.filtering.cutoff_from,
               "bandwidth_hz": ident.filtering.bandwidth, "rate_hz": ident.filtering.rate,
               "order": ident.filtering.order, "decimation": ident.filtering.decimation,
               "trimmed": ident.filtering.trimmed, "estimated": list(ident.filtering.estimated),
               "samples_in": ident.filtering.samples_in, "stages": ident.filtering.stages,
               "doubts": list(ident.filtering.doubts)},
           "friction": [{"joint": f.joint, "identified": list(f.identified), "viscous": _num(f.viscous),
                         "viscous_std": _num(f.viscous_std), "coulomb": _num(f.coulomb),
                         "coulomb_std": _num(f.coulomb_std), "offset": _num(f.offset),
                         "offset_std": _num(f.offset_std)} for f in ident.friction],
           "truth": None if np.isnan(ident.truth).all() else _list(ident.truth)}
    estimates = ["ls"]
    if ident.consistent is not None:
        estimates.append("consistent")
        th = ident.consistent_standard
        links = []
        for i in range(reg.n):
            idx = [k for k in range(reg.p) if reg.link_of[k] == i]
            m, c, IC = inertial_from_standard(th[idx[:10]])
            entry = {"mass": float(m), "com": c.tolist(),
                     "inertia": [IC[0, 0], IC[1, 1], IC[2, 2], IC[0, 1], IC[0, 2], IC[1, 2]],
                     "inertia_eigenvalues": np.linalg.eigvalsh(IC).tolist()}
            for k in idx[10:]:
                entry[reg.names[k].rstrip("0123456789")] = float(th[k])
            links.append(entry)
        out["consistent"] = {"constraint": ident.constraint, "base": _list(ident.consistent),
                             "standard": dict(zip(reg.names, map(float, th))), "links": links,
                             "fit": ident.fit}
    if not np.isnan(ident.truth).all():
        out["errors"] = {}
        for est in estimates:
            e = ident.errors(est)
            out["errors"][est] = {"error": _list(e["error"]), "relative": _list(e["relative"]),
                                  "normalized": _list(e["normalized"]),
                                  "max_abs_normalized": _num(np.nanmax(np.abs(e["normalized"])))}
    val = ident.validation
    if val is not None:
        out["validation"] = {"file": val.source, "samples": val.run.samples}
        for est, pe in val.errors.items():
            out["validation"][est] = {"rms": _list(pe["rms"]), "relative_rms": _list(pe["relative"]),
                                      "overall": pe["overall"]}
    return out


def text(rep: dict) -> str:
    lines = [f"{printable(rep['robot'])}: {rep['base_count']} base parameters from {rep['data']['samples']} samples of "
             f"{rep['data']['file']} ({'weighted' if rep['weighted'] else 'ordinary'} least squares; "
             f"condition number {rep['condition']:.3g})",
             "noise std per joint: " + ", ".join(f"{s:.3g}" for s in rep["noise_std"]),
             "residual RMS per joint: " + ", ".join(f"{s:.3g}" for s in rep["residual_rms"])]
    if rep["filtering"] is not None:
        f = rep["filtering"]
        lines.append(f"filtered: zero-phase Butterworth at {f['cutoff_hz']:.4g} Hz ({f['cutoff_from']}); estimated "
                     f"{', '.join(f['estimated']) or 'nothing'}; every {f['decimation']}. sample of "
                     f"{f['samples_in']} at {f['rate_hz']:.6g} Hz")
        lines += [f"warning: the cut-off is doubtful: {d}" for d in f["doubts"]]
    for j, share in enumerate(rep.get("regressor_noise") or [], start=1):
        if share is not None and share > 0.5:
            lines.append(f"warning: joint {j}: {100 * share:.0f} % of the residual noise looks like position noise "
                         "through q̈ (errors in variables): the standard deviations are conservative and the noise "
                         "std overstates the torque noise (a lower --cutoff or a finer encoder helps)")
    for fr in rep["friction"]:
        lines.append(f"friction joint {fr['joint']}: identified {', '.join(fr['identified']) or 'none'}"
                     + "".join(f"; {k} {fr[k]:.4g} ± {fr[k + '_std']:.2g}" for k in ("viscous", "coulomb", "offset")
                               if fr[k] is not None))
    cons = rep.get("consistent")
    head = f"{'base parameter':<44} {'LS':>12} {'std':>9}"
    if cons:
        head += f" {'consistent':>12}"
    if rep["truth"] is not None:
        head += f" {'truth':>12} {'LS err/std':>10}"
    lines.append(head)
    for k, name in enumerate(rep["base_names"]):
        label = name if len(name) <= 44 else name[:41] + "..."
        row = f"{label:<44} {rep['ls'][k]:>12.5g} {rep['ls_std'][k]:>9.2g}"
        if cons:
            row += f" {cons['base'][k]:>12.5g}"
        if rep["truth"] is not None:
            t = rep["truth"][k]
            nrm = rep["errors"]["ls"]["normalized"][k]
            row += f" {t:>12.5g} {nrm:>10.2f}" if t is not None and nrm is not None else f" {'?':>12} {'':>10}"
        lines.append(row)
    if "errors" in rep:
        for est, e in rep["errors"].items():
            lines.append(f"{est}: max |error| / std = {e['max_abs_normalized']:.3g}")
    if cons:
        lines.append(f"consistent fit ({cons['constraint']}): {cons['fit']['message']}, "
                     f"{cons['fit']['newton_steps']} Newton steps, chi2 increase {cons['fit']['misfit']:.3g}")
        for i, link in enumerate(cons["links"], start=1):
            lines.append(f"  link {i}: m = {link['mass']:.5g} kg, r_C = {[round(c, 5) for c in link['com']]}, "
                         f"eig(I_C) = {[float(f'{e:.4g}') for e in link['inertia_eigenvalues']]}")
    if "validation" in rep:
        v = rep["validation"]
        for est in [k for k in ("ls", "consistent") if k in v]:
            lines.append(f"prediction on {v['file']} ({est}): RMS error "
                         + ", ".join(f"{100 * r:.3g}%" if r is not None else "-" for r in v[est]["relative_rms"])
                         + f" of each joint's RMS torque; overall {100 * v[est]['overall']:.3g}%")
    return "\n".join(lines)


def run(args):
    import json

    from pathlib import Path

    from ..errors import KrondynError
    from ..ident.identify import identify
    from ..ident.regressor import regressor
    from ..ident.report import write_report
    from ..io.files import output_directory, write_atomic
    from ..io.runs import parse_column_map
    from . import load_robot
    from .regressor import base_of

    from ..viz.optional import have_matplotlib, skipped_plots_message
    columns = parse_column_map(args.columns)
    robot = load_robot(args)
    reg = regressor(robot)
    base = base_of(reg, args)
    ident = identify(reg, args.data, validate=args.validate, base=base, weighted=not args.unweighted,
                     consistent=not args.no_consistent, constraint=args.constraint, prior=args.prior,
                     cutoff=args.cutoff, decimate=args.decimate, columns=columns)
    rep = report(robot, ident)
    body = json.dumps(rep, indent=1) if args.format == "json" else text(rep)
    print(body)
    if args.output:
        out = Path(args.output)
        output_directory(out)
        plots = not args.no_plots and have_matplotlib()
        try:
            written = write_report(ident, out, robot=robot, plots=plots)
            write_atomic(out / "report.json", json.dumps(rep, indent=1) + "\n")
        except OSError as exc:
            raise KrondynError(f"--output: cannot write into {out}: {exc.strerror or exc}") from None
        import sys
        if not plots and not args.no_plots:
            names = ["torque_fit.png"] + (["torque_validation.png"] if ident.validation is not None else [])
            print(f"krondyn: warning: {skipped_plots_message(names)}", file=sys.stderr)
        print(f"wrote {out}/report.md, report.json" + "".join(f", {p.name}" for p in written[1:]), file=sys.stderr)
    if ident.consistent is not None and not ident.fit.get("success", False):
        import sys
        print(f"krondyn: error: the physically consistent fit failed: {ident.fit.get('message')}", file=sys.stderr)
        return 1
    return 0

