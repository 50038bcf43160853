"""The one scalar kernel emitter: a :class:`~krondyn.codegen.program.Program` as a
function of one state in C or Python, for the C extension and NumPy backend
(:mod:`krondyn.codegen.c_backend`, :mod:`krondyn.codegen.numpy_backend`) and for
``krondyn export`` (:mod:`krondyn.codegen.export`).

C: ``<head>void name(const double *restrict a, …, double *restrict out)`` writing
``out[j]``; temporaries are ``const double t<k>``. Python: ``def name(a, …)``
unpacking the entries it reads (``q0, q1 = q``) and returning the list of outputs.
Every expression is printed by :func:`krondyn.codegen.printers.to_source`; no text
from a robot file reaches a kernel (names are the program's own).
"""
from __future__ import annotations

from typing import Literal

from .printers import C, PYTHON_SCALAR, to_source
from .program import Program, used_symbols

__all__ = ["scalar_kernel"]


def scalar_kernel(prog: Program, name: str, args: tuple[str, ...], lang: Literal["c", "python"], *,
                  head: str = "", sizes: dict | None = None) -> str:
    """The source of one kernel for one state.

    Parameters
    ----------
    prog : Program
    name : str
        The function's name.
    args : tuple of str
        The input arrays, in order (``q``, ``qd``, ``qdd``, ``k``, ``p``).
    lang : {"c", "python"}
    head : str, keyword-only
        C: what precedes ``void`` (``"static "``, ``"KD_HIDDEN "``).
    sizes : dict, optional, keyword-only
        Python: array → length, so that a fully read array is unpacked in one statement.

    Examples
    --------
    >>> import symengine as se
    >>> from krondyn.codegen.program import build_program, input_symbols
    >>> syms = input_symbols(1, 0)
    >>> prog = build_program("g", [("g", [se.sin(se.Symbol("_q_0")) * 2])], syms)
    >>> print(scalar_kernel(prog, "kd_g", ("q", "p"), "c", head="static "))
    static void kd_g(const double *restrict q, const double *restrict p, double *restrict out)
    {
        (void)p;
        out[0] = 2.0*sin(q[0]);
    }
    """
    syms = prog.symbols
    used = used_symbols(prog)
    if lang == "c":
        def sym(s):
            arr, i = syms[s]
            return f"t{i}" if arr == "t" else f"{arr}[{i}]"
        params = [f"const double *restrict {a}" for a in args] + ["double *restrict out"]
        lines = [f"{head}void {name}({', '.join(params)})", "{"]
        for a in args:
            if not any(syms.get(s, ("", 0))[0] == a for s in used):
                lines.append(f"    (void){a};")
        if not prog.outputs:                 # e.g. no kinematic quantities for one prismatic joint
            lines.append("    (void)out;")
        for s, e in prog.temps:
            lines.append(f"    const double {sym(s)} = {to_source(e, C, sym)};")
        for j, e in enumerate(prog.outputs):
            lines.append(f"    out[{j}] = {to_source(e, C, sym)};")
        lines.append("}")
        return "\n".join(lines)

    def sym(s):
        arr, i = syms[s]
        return f"t{i}" if arr == "t" else f"{arr}{i}"
    lines = [f"def {name}({', '.join(args)}):"]
    for a in args:
        idx = sorted({i for s, (arr, i) in syms.items() if arr == a and s in used})
        if not idx:
            continue
        size = (sizes or {}).get(a)
        if size is not None and len(idx) == size:
            targets = ", ".join(f"{a}{i}" for i in range(size))
            lines.append(f"    {targets}, = {a}" if size == 1 else f"    {targets} = {a}")
        else:
            lines += [f"    {a}{i} = {a}[{i}]" for i in idx]
    for s, e in prog.temps:
        lines.append(f"    {sym(s)} = {to_source(e, PYTHON_SCALAR, sym)}")
    outs = ", ".join(to_source(e, PYTHON_SCALAR, sym) for e in prog.outputs)
    lines.append(f"    return [{outs}]")
    return "\n".join(lines)
