"""Kernels as Python functions of arrays, for the modules that run them as Python: the JAX
and CasADi backends and their standalone exports (one emitter for both; the spelling of
functions — ``_jnp.sin`` or ``_ca.sin`` — comes with the :class:`~krondyn.codegen.printers.Language`)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import symengine as se

from ..errors import KrondynError
from ..robot import JointType
from .escape import python_text
from .printers import Language, to_source
from .program import Program, kernel_args, used_symbols

__all__ = ["JAX", "CASADI", "ModuleKind", "module_source", "export_module", "require", "kernel_source", "hoisted_functions", "names_literal", "floats_literal", "kernel_table",
           "revolute_flags", "support_flags", "support_literal", "doc_programs", "class_source",
           "bound_methods"]


def require(module: str, extra: str):
    """Import *module* or raise a one-line KrondynError naming the extra to install."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise KrondynError(f"backend={extra!r} needs the {module} package: pip install 'krondyn[{extra}]'") from None


def kernel_source(prog: Program, lang: Language, fname: str, stack: str, *, zero_out: str | None = None,
                  fence: str | None = None) -> str:
    """One kernel as a Python function of arrays indexed per entry.

    Parameters
    ----------
    prog : Program
    lang : Language
        How functions are spelled (``_jnp.sin``, ``_ca.sin``).
    fname : str
        The function's name.
    stack : str
        The function that turns the list of outputs into one vector.
    zero_out : str, optional
        What to return for a program without outputs.
    fence : str, optional
        The name of a function ``x -> x`` that XLA cannot fuse into its
        consumers (JAX: ``_fence``). With it, the sines and cosines of the
        inputs are evaluated first as two vector operations whose result
        goes through *fence*, so that each is computed once (see
        :func:`hoisted_functions`).
    """
    syms = dict(prog.symbols)
    temps, outputs = list(prog.temps), list(prog.outputs)
    hoisted = hoisted_functions(prog) if fence else {}
    if hoisted:
        table = {}
        for j, call in enumerate(c for calls in hoisted.values() for c in calls):
            marker = se.Symbol(f"_hoisted_{j}")
            table[call] = marker
            syms[marker] = ("_f", j)
        temps = [(s, e.xreplace(table)) for s, e in temps]
        outputs = [e.xreplace(table) for e in outputs]

    def sym(s):
        arr, i = syms[s]
        return f"t{i}" if arr == "t" else f"_f[{i}]" if arr == "_f" else f"{arr}{i}"
    args = kernel_args(prog)
    used = used_symbols(prog)
    lines = [f"def {fname}({', '.join(args)}):"]
    for a in args:
        for i in sorted({i for s, (arr, i) in syms.items() if arr == a and s in used}):
            lines.append(f"    {a}{i} = {a}[{i}]")
    if hoisted:
        parts = [f"{lang.functions[name]}({stack}([{', '.join(to_source(c.args[0], lang, sym) for c in calls)}]))"
                 for name, calls in hoisted.items()]
        lines.append(f"    _f = {fence}(_jnp.concatenate([{', '.join(parts)}]))")
    for s, e in temps:
        lines.append(f"    {sym(s)} = {to_source(e, lang, sym)}")
    if outputs:
        outs = ", ".join(to_source(e, lang, sym) for e in outputs)
        lines.append(f"    return {stack}([{outs}])")
    else:
        lines.append(f"    return {zero_out}")
    return "\n".join(lines)


def hoisted_functions(prog: Program) -> dict:
    """The sines and cosines of *prog* whose arguments read only its inputs
    (``sin(q1)``, ``cos(q2 + 0.5)``), per function name, in order of first use.

    XLA's CPU compiler fuses a scalar program into one loop per output and
    copies every cheap shared producer into each (the Panda's jitted M + bias
    evaluated each of its six sines and cosines 29 times): evaluated up front
    as vectors behind a fence, they are computed once, which matters most in
    batches (``vmap``: 2.3x the states per second).

    >>> [str(c) for c in hoisted_functions(doc_programs()["kin"])["cos"]]
    ['cos(_q_0)', 'cos(_q_1)']
    """
    temps = {s for s, _ in prog.temps}
    found = {"sin": {}, "cos": {}}
    seen = set()
    for e in [e for _, e in prog.temps] + list(prog.outputs):
        stack = [e]
        while stack:
            x = stack.pop()
            if x in seen or not x.free_symbols or isinstance(x, se.Symbol):
                continue
            seen.add(x)
            name = type(x).__name__
            if name in found and len(x.args) == 1 and not (x.free_symbols & temps):
                found[name][x] = None
                continue
            stack.extend(reversed(x.args))
    return {name: list(calls) for name, calls in found.items() if calls}


def names_literal(names) -> str:
    """A tuple literal of parameter names (identifiers only, checked)."""
    for name in names:
        if not str(name).isidentifier():
            raise KrondynError(f"free: \"{python_text(name)}\" is not an identifier")
    return "(" + "".join(f"'{name}', " for name in names) + ")"


def floats_literal(values) -> str:
    out = []
    for v in values:
        v = float(v)
        out.append("float('nan')" if math.isnan(v) else repr(v))
    return "(" + "".join(f"{v}, " for v in out) + ")"


#: how the JAX and the CasADi kernels spell functions
JAX = Language("jax", {"sin": "_jnp.sin", "cos": "_jnp.cos", "tan": "_jnp.tan", "exp": "_jnp.exp",
                       "log": "_jnp.log", "Abs": "_jnp.abs", "sqrt": "_jnp.sqrt"}, power="**")
CASADI = Language("casadi", {"sin": "_ca.sin", "cos": "_ca.cos", "tan": "_ca.tan", "exp": "_ca.exp",
                             "log": "_ca.log", "Abs": "_ca.fabs", "sqrt": "_ca.sqrt"}, power="**")


@dataclass(frozen=True)
class ModuleKind:
    """What a Python kernel module of one backend (JAX, CasADi) writes besides its kernels:
    ``lang``, how the kernels spell functions; ``title``, the framework's name in the first
    line; ``doc``, the docstring's lines after the title and the header; ``imports``;
    ``tables``, n → the module-level tables the methods read (lines); ``prelude``, the lines
    between the constants and the kernels (``_stack``, ``_fence``); ``zero_out``, a kernel's
    value without outputs; ``fence`` (:func:`kernel_source`); ``tail``, the names of the
    extra kernels → the lines that end the module (the methods); ``suffix``: the export is
    ``<ident>_<suffix>.py``."""

    lang: Language
    title: str
    doc: tuple
    imports: tuple
    tables: Callable
    prelude: tuple
    zero_out: str
    fence: str | None
    tail: Callable
    suffix: str


def module_source(kind: ModuleKind, programs: dict[str, Program], *, n: int, m: int, robot_name: str,
                  version: str, param_names: tuple[str, ...] = (), params=None, has_friction: bool = False,
                  header: list[str] | None = None, extra: dict | None = None, revolute=(), support=(),
                  nq: int | None = None) -> str:
    """The source of the Python kernel module *kind* of a model.

    Parameters
    ----------
    kind : ModuleKind
    programs : dict of str → Program
        From :func:`krondyn.codegen.spatial.spatial_programs` (every program
        of the dict becomes a kernel ``_<name>``, listed in ``KERNELS``).
    n, m : int
        Joints and runtime parameters.
    params : sequence of float, optional
        Default values of the runtime parameters written into the module as
        ``PARAMS`` (standalone export); None leaves ``PARAMS = None`` and
        every call passes ``p``.
    header : list of str, optional
        Extra docstring lines, already escaped (:func:`krondyn.codegen.escape.python_text`).
    extra : dict of str → Program, optional
        The task-space and derivative programs
        (:func:`krondyn.codegen.extras.extra_programs`), written as kernels
        ``_x_<name>``; with them the module has the task-space methods.
    revolute : sequence of bool
        Per joint, whether it is revolute (the Jacobian's columns).
    support : sequence of sequence of bool
        Per frame, per joint, whether the joint moves the frame (the Jacobian's non-zero
        columns; :func:`krondyn.codegen.taskspace.support_table`); empty: a chain's.
    nq : int, optional
        The size of q where it is not n (a floating base's export: ``NQ``).
    """
    nk = dict(programs["kin"].groups)["k"]
    title = (f"krondyn {python_text(version)}: {kind.title} dynamics of \"{python_text(robot_name)}\" (n = {n}); "
             "generated, do not edit.")
    doc = [title, ""] + list(header or []) + list(kind.doc)
    lines = ['"""' + "\n".join(doc) + '\n"""', *kind.imports, "",
             f"N = {n}",
             *([f"NQ = {nq}"] if nq is not None else []),
             f"NP = {m}",
             f"NK = {nk}",
             f"PARAM_NAMES = {names_literal(param_names)}",
             f"PARAMS = {floats_literal(params) if params is not None else None}",
             f"HAS_FRICTION = {bool(has_friction)}",
             *kind.tables(n), *kind.prelude]
    xnames = kernel_table(lines, programs, extra, revolute, kind.lang, support=support, zero_out=kind.zero_out,
                          fence=kind.fence)
    lines += kind.tail(xnames)
    return "\n".join(lines) + "\n"


def export_module(kind: ModuleKind, programs, n, m, ident, header, has_friction, *, prepared, version) -> dict:
    """``krondyn export --lang jax`` / ``casadi``: ``<ident>_<suffix>.py``, the module with the
    robot's parameter values as the default ``p`` (``PARAMS``)."""
    from .extras import extra_programs
    # a floating base's module: its kernels take q = [p, quaternion, joints] (export.py); the
    # frames and derivatives, which the compiled model composes with the base's pose, are left out
    fixed = not prepared.robot.floating
    text = module_source(kind, programs, n=n, m=m, robot_name=ident, version=version, param_names=prepared.free,
                         params=prepared.defaults, has_friction=has_friction, header=header,
                         extra=extra_programs(prepared) if fixed else None,
                         revolute=revolute_flags(prepared.robot) if fixed else (),
                         support=support_flags(prepared.robot) if fixed else (),
                         nq=None if fixed else prepared.robot.nq)
    return {f"{ident}_{kind.suffix}.py": text}


#: the extra kernels with which a module has the task-space and derivative methods
TASK_KERNELS = frozenset({"fk", "fkd", "dtau", "kin", "M", "tau"})


def kernel_table(lines: list, programs: dict, extra: dict | None, revolute, lang: Language, *,
                 zero_out: str, fence: str | None = None, support=()) -> list[str]:
    """Append to *lines* every kernel of *programs* (``_name``) and of the task-space and
    derivative programs *extra* (``_x_name``), the tables ``KERNELS`` and ``KERNEL_ARGS``
    and ``REVOLUTE`` and ``SUPPORT`` (:func:`support_literal`), for the JAX and CasADi modules
    alike; return the names of *extra*."""
    names = _programs_used(programs)
    for name in names:
        lines.append(kernel_source(programs[name], lang, f"_{name}", "_stack", zero_out=zero_out, fence=fence))
        lines += ["", ""]
    extra = extra or {}
    xnames = _programs_used(extra)
    for name in xnames:
        lines.append(kernel_source(extra[name], lang, f"_x_{name}", "_stack", zero_out=zero_out, fence=fence))
        lines += ["", ""]
    lines.append("KERNELS = {" + ", ".join([f"'{k}': _{k}" for k in names] + [f"'x_{k}': _x_{k}" for k in xnames]) + "}")
    lines.append("KERNEL_ARGS = {" + ", ".join([f"'{k}': {kernel_args(programs[k])!r}" for k in names]
                                               + [f"'x_{k}': {kernel_args(extra[k])!r}" for k in xnames]) + "}")
    lines.append(f"REVOLUTE = ({''.join(('True' if r else 'False') + ', ' for r in revolute)})")
    lines.append(f"SUPPORT = {support_literal(support, len(revolute))}")
    return xnames


def support_literal(support, n: int) -> str:
    """``SUPPORT[f - 1][j]`` as Python source: whether joint j moves frame f (1 … n the links,
    n + 1 the tool; :func:`krondyn.codegen.taskspace.support_table`); empty *support*: a chain's
    (j < f)."""
    if not support:
        support = [[j < min(f, n) for j in range(n)] for f in range(1, n + 2)] if n else []
    return "(" + "".join("(" + "".join(("True" if x else "False") + ", " for x in row) + "), " for row in support) + ")"


def _programs_used(programs: dict) -> list[str]:
    """Kernel names in a stable order: the known ones first."""
    known = [k for k in ("kin", "g", "M", "gk", "C", "tau", "friction") if k in programs]
    return known + sorted(k for k in programs if k not in known)


def class_source(module: str, name: str) -> str:
    """The source text of class *name* of ``krondyn/codegen/<module>.py``, read from the file
    (the module is not imported: exporting needs no JAX or CasADi)."""
    import ast
    from pathlib import Path
    text = (Path(__file__).parent / f"{module}.py").read_text(encoding="utf-8")
    for node in ast.parse(text).body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return ast.get_source_segment(text, node)
    raise KrondynError(f"{module}.py has no class {name}")     # pragma: no cover (a broken install)


def bound_methods(module: str, cls: str, names) -> list[str]:
    """The lines that end a standalone module: the methods' class *cls* (its source, from
    ``krondyn/codegen/<module>.py``), an instance over the module's kernels, and the functions
    *names* bound to it — so that the exported module and the compiled model run the same code."""
    lines = [f"# The methods: krondyn's {cls} (codegen/{module}.py), over this module's kernels.",
             "import types as _types", "", "",
             class_source(module, cls), "", "",
             f"_methods = {cls}(_types.SimpleNamespace(**globals()))"]
    lines += [f"{name} = _methods.{name}" for name in names]
    return lines


def support_flags(robot) -> tuple[tuple[bool, ...], ...]:
    """The Jacobian's non-zero columns per frame (:func:`krondyn.codegen.taskspace.support_table`)."""
    from .taskspace import support_table
    return support_table(robot)


def revolute_flags(robot) -> tuple[bool, ...]:
    """Per coordinate, whether its joint is revolute (a mimic joint has no coordinate: the
    flags of a robot with mimic joints are its independent joints')."""
    base = (False,) * 3 + (True,) * 3 if robot.floating else ()      # the free-flyer's v_B, ω_B columns
    return base + tuple(link.joint is JointType.REVOLUTE for link in robot.links if link.mimic is None)


def doc_programs():
    """Programs of the planar 2R arm (for the doctests)."""
    from ..io.loader import load
    from .prepare import prepare
    from .spatial import spatial_programs
    prepared = prepare(load("planar2r"), None, options="doc")
    return spatial_programs(prepared.robot, prepared.free)
