"""``krondyn derive ROBOT``: print M, C, g (and on request ∂M/∂q, Jacobians, ω_i).

Small models print in full, as SymPy prints them. A model whose full closed form
would be longer than :data:`COMPACT_ABOVE_CHARS` characters (the Panda's: 16 MB)
prints in the compact form of :mod:`krondyn.symbolic.printing` (common
subexpressions named once, C through (52)); ``--cse`` / ``--no-cse`` choose, and
``--no-cse`` is refused above :data:`FULL_MAX_CHARS`. The size is estimated
before any printing, the output is composed in memory with progress on a
terminal, then written.
"""
from __future__ import annotations

import re

from ..errors import KrondynError, LimitError, OptionError, printable

from . import robot_arguments

EXTRAS = ("dM_dq", "J_T", "J_R", "omega", "Christoffel", "P", "fk", "jacobian")

#: the full form's estimated length (characters, SymEngine's str of the printed entries)
#: above which ``derive`` prints the compact form unless ``--no-cse`` is given ...
COMPACT_ABOVE_CHARS = 200_000
#: ... and above which the full form is refused (``--no-cse``, ``--simplify``)
FULL_MAX_CHARS = 4_000_000
#: at most this many items in ``--entries``
MAX_ENTRY_ITEMS = 1000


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
    p.add_argument("--entries", metavar="LIST",
                   help="print only these, 1-based as in the paper: M, C, g, M[i,j], C[i,j], g[i] "
                        "(e.g. M[2,3],g)")
    form = p.add_mutually_exclusive_group()
    form.add_argument("--cse", dest="cse", action="store_const", const=True, default=None,
                      help="the compact form: common subexpressions x1, x2, ... named once, C through "
                           f"eq. (52) from dM/dq (the default above {COMPACT_ABOVE_CHARS // 1000} k characters)")
    form.add_argument("--no-cse", dest="cse", action="store_const", const=False,
                      help=f"the full expanded form (refused above {FULL_MAX_CHARS // 10**6} M characters)")
    p.add_argument("--standalone", action="store_true",
                   help="with --format latex: a complete document for pdflatex")
    return p


_ENTRY = re.compile(r"\s*(M|C|g)\s*(?:\[\s*([0-9]{1,4})\s*(?:,\s*([0-9]{1,4})\s*)?\])?\s*")


def parse_entries(text: str, n: int) -> list[tuple[str, tuple | None]]:
    """``--entries`` → ``[("M", (1, 2)), ("g", None), ...]`` (0-based; ``None``: the whole
    quantity). A bad item is a one-line error naming it.

    >>> parse_entries("M[2,3], g", 3)
    [('M', (1, 2)), ('g', None)]
    """
    items, depth, start = [], 0, 0
    for k, ch in enumerate(text):
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(text[start:k])
            start = k + 1
        if len(items) > MAX_ENTRY_ITEMS:
            raise KrondynError(f"--entries: more than {MAX_ENTRY_ITEMS} items")
    items.append(text[start:])                  # the last item (or an unclosed bracket's rest)
    out = []
    for item in items:
        shown = printable(item.strip(), limit=60)
        m = _ENTRY.fullmatch(item)
        if not m:
            raise KrondynError(f"--entries: bad item {shown!r} (expected M, C, g, M[i,j], C[i,j] or g[i], 1-based)")
        name, i, j = m.groups()
        if i is None:
            out.append((name, None))
            continue
        if (name == "g") != (j is None):
            raise KrondynError(f"--entries: bad item {shown!r} ({name} takes "
                               f"{'one index, g[i]' if name == 'g' else 'two indices, ' + name + '[i,j]'})")
        index = (int(i) - 1,) if j is None else (int(i) - 1, int(j) - 1)
        if not all(0 <= x < n for x in index):
            shape = f"{n}" if name == "g" else f"{n}x{n}"
            raise KrondynError(f"--entries: {shown!r} is out of range ({name} is {shape}, indices 1..{n})")
        if (name, index) not in out:
            out.append((name, index))
    if not out:
        raise KrondynError("--entries: empty list (expected e.g. M[2,3],g)")
    return out


def _extras(model, include):
    """The ``--include`` extras as an ordered dict name → SymbolicMatrix (or, for P, a SymPy expression)."""
    out = {}
    n = len(model.robot.links)         # per link (with mimic joints more links than coordinates)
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
        out["P"] = None
    if "fk" in include:
        for i in range(n):
            out[f"T_0_{i + 1}"] = model.fk[i]
        out["T_0_tool"] = model.T_0_tool
    if "jacobian" in include:
        out["J_tool"] = model.jacobian("tool")
    return out


def _label(quantity, index) -> str:
    """``M[2,3]``, ``g[2]`` (1-based)."""
    return f"{quantity}[{','.join(str(i + 1) for i in index)}]"


def collect(model, include, simplify, progress=None, entries=None):
    """The quantities to print, as an ordered dict of SymPy objects.

    *entries*: from :func:`parse_entries` (default M, C, g whole); a single entry is keyed
    by its label (``"M[2,3]"``)."""
    import sympy as sp

    from ..symbolic.simplify import simplify_entry, simplify_matrix
    q = model.q
    out = {}
    for name, index in entries or [("M", None), ("C", None), ("g", None)]:
        m = getattr(model, name)
        out[name if index is None else _label(name, index)] = \
            m if index is None else m[index[0], index[1] if len(index) == 2 else 0]
    for name, v in _extras(model, include).items():
        out[name] = model.P if name == "P" else v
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


def _selection(entries, n):
    """(quantity, 0-based index) of every entry printed, in order."""
    out = []
    for name, index in entries:
        if index is not None:
            out.append((name, index))
        elif name == "g":
            out += [("g", (i,)) for i in range(n)]
        else:
            out += [(name, (i, j)) for i in range(n) for j in range(n)]
    return out


def _estimate(model, entries, include, limit):
    """The full form's length (SymEngine's str), counted until above *limit*."""
    from ..symbolic.printing import estimate_chars
    d = model.dynamics

    def exprs():
        for name, (i, *j) in _selection(entries, model.nv):
            if name == "M" and j and j[0] < i and (name, None) in entries:
                continue                       # the text form prints M's upper triangle
            yield getattr(d, name)[i, j[0] if j else 0]
        for name, v in _extras(model, include).items():
            yield from ([d.P] if name == "P" else v.se)
    return estimate_chars(exprs(), limit)


def run(args):
    import sys

    from ..symbolic.model import derive
    from ..progress import Progress
    from . import gravity_line, load_robot

    include = {s.strip() for s in args.include.split(",") if s.strip()}
    unknown = include - set(EXTRAS)
    if unknown:
        raise OptionError(f"--include: unknown item {sorted(unknown)[0]!r} (allowed: {', '.join(EXTRAS)})")
    if args.standalone and args.format != "latex":
        raise OptionError("--standalone: only with --format latex")
    if args.simplify and args.cse:
        raise OptionError("--cse: cannot be combined with --simplify (which prints the full form)")
    robot = load_robot(args)
    entries = parse_entries(args.entries, robot.nv) if args.entries is not None else \
        [("M", None), ("C", None), ("g", None)]
    with Progress(quiet=args.quiet) as progress:
        progress.stage("deriving")
        model = derive(robot, numeric=args.numeric)
        progress.stage("estimating the size of the full form")
        if args.cse:
            size, over = 0, False
        else:              # counted only as far as the choice needs: bounded work
            limit = FULL_MAX_CHARS if args.simplify or args.cse is False else COMPACT_ABOVE_CHARS
            size, over = _estimate(model, entries, include, limit)
        compact = args.cse if args.cse is not None else (not args.simplify and over)
        if not compact and over:
            why = "--simplify prints" if args.simplify else "--no-cse asks for"
            raise LimitError(f"{printable(robot.name)}: {why} the full closed form, over "
                             f"{FULL_MAX_CHARS // 10**6} M characters (estimated); print the compact form "
                             "(--cse, the default for big models) or chosen entries (--entries M[1,1],g)")
        header = [_equation_line(robot), gravity_line(robot)[2:]]
        if compact:
            text = _compact(model, entries, include, args, header, progress)
        else:
            _convert(model, entries, progress)
            progress.stage("simplifying" if args.simplify else "printing")
            items = collect(model, include, args.simplify, progress, entries=entries)
            text = _full_form(robot, items, args, header, progress)
    if compact and args.cse is None and not args.quiet:
        print(f"krondyn: note: the full closed form is over {COMPACT_ABOVE_CHARS // 1000} k characters; printing "
              "the compact form (--no-cse for the full one)", file=sys.stderr)
    sys.stdout.write(text)
    return 0


def _equation_line(robot) -> str:
    """The header's first line: what is printed, and on a floating base over which symbols."""
    name = printable(robot.name)
    if not robot.floating:
        return f"{name}: tau = M(q) qdd + C(q, qd) qd + g(q), C by eq. (52)"
    return (f"{name}: floating base (Pinocchio's free-flyer): tau = M(q) vd + C(q, v) v + g(q), "
            "v = [vx, vy, vz, wx, wy, wz, qd1, ...] (the base's linear and angular velocity in the base "
            "frame, then the joint rates), tau's first six the base wrench [force; torque] in the base "
            "frame; M depends on the joints only, g on the base quaternion (qx, qy, qz, qw) through "
            "R^T gravity; C by eq. (52) over v plus the base's Boltzmann-Hamel term (docs/conventions.md)")


def _convert(model, entries, progress) -> None:
    """Convert the printed entries of M, C, g to SymPy one by one, telling *progress*
    (the model keeps them: :func:`collect` then finds them converted)."""
    chosen = [(name, index) for name, index in _selection(entries, model.nv)]
    for k, (name, index) in enumerate(chosen):
        if k % 4 == 0:
            progress.stage(f"converting to SymPy ({k}/{len(chosen)} entries)", k / len(chosen))
        getattr(model, name)[index[0], index[1] if len(index) == 2 else 0]


def _every(items, stage, progress, what):
    """Iterate *items*, telling *progress* every 64 items."""
    total = len(items)
    for k, item in enumerate(items):
        if progress is not None and k % 64 == 0:
            progress.stage(f"{stage} {what} ({k}/{total})", k / max(total, 1))
        yield item


def _full_form(robot, items, args, header, progress) -> str:
    """Today's full form: SymPy's str / LaTeX / JSON of each item."""
    import json

    import sympy as sp
    out = []
    if args.format == "json":
        def js(v):
            if isinstance(v, sp.MatrixBase):
                if v.shape[1] == 1 and v.shape[0] > 1:
                    return [str(e) for e in v]
                return [[str(e) for e in row] for row in v.tolist()]
            return str(v)
        data = {}
        for k in _every(list(items), "printing", progress, "quantities"):
            data[k] = js(items[k])
        if "g" in data:
            data["g"] = [str(e) for e in items["g"]]
        return json.dumps(data, indent=1) + "\n"
    if args.format == "latex":
        if args.standalone:
            from ..symbolic.printing import latex_document
            equations = []
            for k, v in items.items():
                if isinstance(v, sp.MatrixBase):
                    rows, cols = v.shape
                    for i in range(rows):
                        for j in range(cols):
                            if k == "M" and j < i:
                                continue
                            equations.append((_latex_entry(k, (i,) if cols == 1 else (i, j)), _to_se(v[i, j])))
                else:
                    equations.append((_latex_name(k), _to_se(v)))
            return latex_document(robot.name, header, [], equations, progress=progress.stage)
        for k in _every(list(items), "printing", progress, "quantities"):
            out.append(f"{_latex_name(k)} = {sp.latex(items[k])}\n\n")
        return "".join(out)
    out.append(f"# {header[0]}\n# {header[1]}\n")
    for k in _every(list(items), "printing", progress, "quantities"):
        v = items[k]
        if isinstance(v, sp.MatrixBase):
            rows, cols = v.shape
            for i in range(rows):
                progress.stage(f"printing {k} (row {i + 1}/{rows})", i / rows)
                for j in range(cols):
                    if k in ("M",) and j < i:
                        continue
                    idx = f"{i + 1}" if cols == 1 else f"{i + 1},{j + 1}"
                    out.append(f"{k}[{idx}] = {v[i, j]}\n")
        else:
            out.append(f"{k} = {v}\n")
    return "".join(out)


def _to_se(e):
    """A SymPy expression (an object, never text) as SymEngine, for the LaTeX printer."""
    import symengine as se
    return se.sympify(e)


def _compact(model, entries, include, args, header, progress) -> str:
    """The compact form (:mod:`krondyn.symbolic.printing`) in the chosen format."""
    from ..symbolic import printing as pr

    def say(stage, fraction=None):
        progress.stage(stage, fraction)
    extras = [(k, model.dynamics.P if k == "P" else v.se) for k, v in _extras(model, include).items()
              if k not in ("dM_dq", "C_christoffel")]
    form = pr.compact_form(model.dynamics, _selection(entries, model.nv), extras=extras,
                           derivatives_all="dM_dq" in include, christoffel="Christoffel" in include,
                           progress=say)
    whole = {name for name, index in entries if index is None}
    if "dM_dq" in include:
        whole.add("dM_dq")
    if args.format == "json":
        return pr.compact_json(form, whole, progress=say)
    if args.format == "latex":
        if args.standalone:
            return pr.latex_document(model.robot.name, header, pr.compact_latex_intro(form),
                                     pr.compact_latex_equations(form, whole, _latex_name),
                                     prefixes=pr.prefixes(form), progress=say)
        return pr.compact_latex(model.robot.name, header, form, whole, _latex_name, progress=say)
    return pr.compact_text(header, form, whole, progress=say)


def _latex_entry(key: str, index) -> str:
    """The LaTeX of one entry's name: ``M_{2,3}``, ``g_{2}``, ``[\\mathbf{J}_{T_{1}}^{0}]_{1,2}``."""
    sub = ",".join(str(i + 1) for i in index)
    if key in ("M", "C", "g"):
        return f"{key}_{{{sub}}}"
    return f"[{_latex_name(key)}]_{{{sub}}}"


def _latex_name(key: str) -> str:
    if key.endswith("]") and "[" in key:                 # a single entry: M[2,3] -> M_{2,3}
        base, _, idx = key[:-1].partition("[")
        return f"{base}_{{{idx}}}"
    names = {"M": r"\mathbf{M}", "C": r"\mathbf{C}", "g": r"\mathbf{g}", "P": "P",
             "dM_dq": r"\frac{\partial \mathbf{M}}{\partial \mathbf{q}}",
             "C_christoffel": r"\mathbf{C}_{\mathrm{Christoffel}}"}
    if key in names:
        return names[key]
    base, _, idx = key.rpartition("_")
    sym = {"J_T0": r"\mathbf{J}_{T_{%s}}^{0}", "J_R": r"\mathbf{J}_{R_{%s}}", "omega": r"\boldsymbol{\omega}_{%s}",
           "T_0": r"\mathbf{T}^{0}_{%s}", "J": r"\mathbf{J}_{\mathrm{%s}}"}
    return sym.get(base, key + "%s") % idx
