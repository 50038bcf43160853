"""``krondyn derive ROBOT``: print M, C, g (and on request ∂M/∂q, Jacobians, ω_i)."""
from __future__ import annotations

from ..errors import OptionError, printable

from . import robot_arguments

EXTRAS = ("dM_dq", "J_T", "J_R", "omega", "Christoffel", "P", "fk", "jacobian")


def add_parser(sub, name):
    p = sub.add_parser(name, help="derive M, C (eq. 52), g in closed form")
    robot_arguments(p)
    p.add_argument("--format", choices=["text", "latex", "json"], default="text")
    p.add_argument("--simplify", action="store_true",
                   help="targeted simplification (Fourier form); slow for n >= 6 (PUMA 560: about 2 min), "
                        "progress shows on a terminal")
    p.add_argument("--numeric", action="store_true", help="substitute the file's parameter values")
    p.add_argument("--include", default="", metavar="LIST",
                   help=f"comma-separated extras: {', '.join(EXTRAS)}")
    return p


def collect(model, include, simplify, progress=None):
    """The quantities to print, as an ordered dict of SymPy objects."""
    import sympy as sp

    from ..symbolic.simplify import simplify_entry, simplify_matrix
    q = model.q
    out = {"M": model.M, "C": model.C, "g": model.g}
    n = model.n
    if "dM_dq" in include:
        out["dM_dq"] = model.dM_dq
    if "J_T" in include:
        for i in range(n):
            out[f"J_T0_{i + 1}"] = model.J_T0_i[i]
    if "J_R" in include:
        for i in range(n):
            out[f"J_R_{i + 1}"] = model.J_R_i[i]
    if "omega" in include:
        for i in range(n):
            out[f"omega_{i + 1}"] = model.omega_i[i]
    if "Christoffel" in include:
        out["C_christoffel"] = model.C_christoffel
    if "P" in include:
        out["P"] = model.P
    if "fk" in include:
        for i in range(n):
            out[f"T_0_{i + 1}"] = model.fk[i]
        out["T_0_tool"] = model.T_0_tool
    if "jacobian" in include:
        out["J_tool"] = model.jacobian("tool")
    out = {k: _full(v) for k, v in out.items()}
    if simplify:
        def step(name):
            if progress is None:
                return None
            return lambda done, total: progress.stage(f"simplifying {name} ({done}/{total} entries)",
                                                      done / total)
        out = {k: (simplify_matrix(v, q, progress=step(k)) if isinstance(v, sp.MatrixBase)
                   else simplify_entry(v, q))
               for k, v in out.items()}
    return out


def _full(v):
    from ..symbolic.model import SymbolicMatrix
    return v.as_sympy() if isinstance(v, SymbolicMatrix) else v


def run(args):
    import json

    import sympy as sp

    from ..symbolic.model import derive
    from ..progress import Progress
    from . import gravity_line, load_robot

    include = {s.strip() for s in args.include.split(",") if s.strip()}
    unknown = include - set(EXTRAS)
    if unknown:
        raise OptionError(f"--include: unknown item {sorted(unknown)[0]!r} (allowed: {', '.join(EXTRAS)})")
    robot = load_robot(args)
    with Progress(quiet=args.quiet) as progress:
        progress.stage("deriving")
        model = derive(robot, numeric=args.numeric)
        progress.stage("simplifying" if args.simplify else "printing")
        items = collect(model, include, args.simplify, progress)
    if args.format == "json":
        def js(v):
            if isinstance(v, sp.MatrixBase):
                if v.shape[1] == 1 and v.shape[0] > 1 or v.shape == (1, 1) and False:
                    return [str(e) for e in v]
                return [[str(e) for e in row] for row in v.tolist()]
            return str(v)
        data = {k: js(v) for k, v in items.items()}
        data["g"] = [str(e) for e in items["g"]]
        print(json.dumps(data, indent=1))
    elif args.format == "latex":
        for k, v in items.items():
            print(f"{_latex_name(k)} = {sp.latex(v)}")
            print()
    else:
        print(f"# {printable(robot.name)}: tau = M(q) qdd + C(q, qd) qd + g(q), C by eq. (52)")
        print(gravity_line(robot))
        for k, v in items.items():
            if isinstance(v, sp.MatrixBase):
                rows, cols = v.shape
                for i in range(rows):
                    for j in range(cols):
                        e = v[i, j]
                        if k in ("M",) and j < i:
                            continue
                        idx = f"{i + 1}" if cols == 1 else f"{i + 1},{j + 1}"
                        print(f"{k}[{idx}] = {e}")
            else:
                print(f"{k} = {v}")
    return 0


def _latex_name(key: str) -> str:
    names = {"M": r"\mathbf{M}", "C": r"\mathbf{C}", "g": r"\mathbf{g}", "P": "P",
             "dM_dq": r"\frac{\partial \mathbf{M}}{\partial \mathbf{q}}",
             "C_christoffel": r"\mathbf{C}_{\mathrm{Christoffel}}"}
    if key in names:
        return names[key]
    base, _, idx = key.rpartition("_")
    sym = {"J_T0": r"\mathbf{J}_{T_{%s}}^{0}", "J_R": r"\mathbf{J}_{R_{%s}}", "omega": r"\boldsymbol{\omega}_{%s}",
           "T_0": r"\mathbf{T}^{0}_{%s}", "J": r"\mathbf{J}_{\mathrm{%s}}"}
    return sym.get(base, key + "%s") % idx
