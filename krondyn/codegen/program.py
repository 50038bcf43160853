r"""Straight-line programs: the language-neutral form of the generated kernels.

A :class:`Program` is what every backend prints: temporaries ``t_k = expr``
in evaluation order, then output slots ``out[j] = expr``. Its inputs are the
arrays ``q``, ``qd``, ``qdd`` (n numbers each) and ``p`` (the runtime
parameters named in ``free``, in order).

Programs are built in one of two ways:

* :func:`build_program` — SymEngine's ``cse`` over a list of (large)
  expressions, e.g. the entries of the symbolic M and ∂M/∂q;
* :class:`Tape` — an algorithm written out step by step over SymEngine
  expressions (each step a small expression over earlier steps), with the
  robot's numbers folded in so that zeros and ones vanish; ``cse`` then
  removes the repeats left between steps.

Every program is finally put in dependency order with dead code removed, and
integer powers of compound expressions get their base as a temporary (so
printers write ``x*x`` without evaluating ``x`` twice).
"""
from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from .printers import count_ops

__all__ = ["Program", "Tape", "build_program", "upper_index", "input_symbols", "is_atom", "KERNEL_ARGS",
           "kernel_args", "used_symbols", "vector_symbols", "PART_KERNELS", "PART_VECTOR", "needed_steps"]

INPUTS = ("q", "qd", "qdd", "p")

#: The kernel-signature table: the input arrays of each kernel the model programs define,
#: in order (every backend's kernels take them so, their output after them). ``k`` is the
#: output of the ``kin`` program (the kinematic stage that M, C, g and τ read).
KERNEL_ARGS = {
    "fk": ("q", "p"),
    "fkd": ("q", "qd", "p"),
    "dtau": ("k", "qd", "qdd", "p"),
    "g": ("q", "p"),
    "kin": ("q", "p"),
    "M": ("k", "p"),
    "gk": ("k", "p"),
    "C": ("k", "qd", "p"),
    "tau": ("k", "qd", "qdd", "p"),
    "friction": ("p",),
}

#: the kernels of the main module (M, C, g, tau, qdd, …) and of the task-space and
#: derivative module built on first use
PART_KERNELS = {
    "main": ("g", "kin", "M", "gk", "C", "tau", "friction"),
    "extra": ("kin", "M", "tau", "friction", "fk", "fkd", "dtau"),
}
#: kernels that also get a vector version (batches), per part
PART_VECTOR = {
    "main": ("g", "kin", "M", "gk", "C", "tau"),
    "extra": ("kin", "dtau"),
}

#: the order of the input arrays of a kernel outside :data:`KERNEL_ARGS`
_ORDER = ("k", "q", "qd", "qdd", "p")


@dataclass(frozen=True)
class Program:
    """A straight-line program.

    Attributes
    ----------
    name : str
    temps : tuple of (Symbol, Expr)
        ``t_k = expr`` in evaluation order; each expr uses inputs and earlier temps.
    outputs : tuple of Expr
        The output slots, in the order of *groups*.
    groups : tuple of (str, int)
        Names and sizes of the output blocks (e.g. ``("M", 28), ("C", 49)``).
    symbols : dict
        Symbol → (array, index), array one of ``q, qd, qdd, p, t``.
    """
    name: str
    temps: tuple
    outputs: tuple
    groups: tuple
    symbols: dict

    def ops(self) -> dict:
        """Operation counts of the whole program: ``add`` (incl. subtraction),
        ``mul``, ``div``, ``fun`` (sin, cos, sqrt, …) and their ``total``."""
        # counted once per program (the manifest and the thread costs of the C backend both ask:
        # 0.25 s each for a 50-joint chain); a copy is returned
        cached = self.__dict__.get("_ops")
        if cached is None:
            cached = {"add": 0, "mul": 0, "div": 0, "fun": 0}
            for e in [e for _, e in self.temps] + list(self.outputs):
                for k, v in count_ops(e).items():
                    cached[k] += v
            cached["total"] = sum(cached.values())
            object.__setattr__(self, "_ops", cached)
        return dict(cached)

    def uses(self, array: str) -> bool:
        """Whether the program reads input *array* (``q``, ``qd``, ``qdd`` or ``p``)."""
        names = {s for s, (a, _) in self.symbols.items() if a == array}
        return any(names & e.free_symbols for e in [e for _, e in self.temps] + list(self.outputs))


def kernel_args(prog: "Program") -> tuple[str, ...]:
    """The input arrays of kernel *prog*, in order: :data:`KERNEL_ARGS` where it names the
    kernel, else the arrays its symbols name (k, q, q̇, q̈, p; ``p`` always)."""
    if prog.name in KERNEL_ARGS:
        return tuple(KERNEL_ARGS[prog.name])
    arrays = {a for a, _ in prog.symbols.values()}
    return tuple(a for a in _ORDER if a in arrays and (a == "p" or prog.uses(a)))


def used_symbols(prog: "Program") -> set:
    """The symbols the program's steps and outputs read."""
    used = set()
    for _, e in prog.temps:
        used |= e.free_symbols
    for e in prog.outputs:
        used |= e.free_symbols
    return used


def vector_symbols(prog: "Program") -> set:
    """Symbols that hold one value per state in a batch kernel: the inputs other than ``p``
    and the temporaries that depend on them (the rest is the same for every state)."""
    vec = {s for s, (arr, _) in prog.symbols.items() if arr in ("q", "qd", "qdd", "k")}
    for s, e in prog.temps:
        if e.free_symbols & vec:
            vec.add(s)
    return vec


def needed_steps(defined: dict, outputs) -> set:
    """The temporaries of *defined* (symbol → expression) that *outputs* read, directly or
    through other temporaries."""
    needed, stack = set(), [s for e in outputs for s in se.sympify(e).free_symbols if s in defined]
    while stack:
        s = stack.pop()
        if s in needed:
            continue
        needed.add(s)
        stack.extend(x for x in defined[s].free_symbols if x in defined and x not in needed)
    return needed


def upper_index(n: int) -> list[tuple[int, int]]:
    """The (i, j), i ≤ j, of an n×n symmetric matrix, row by row."""
    return [(i, j) for i in range(n) for j in range(i, n)]


def input_symbols(n: int, m: int, nq: int | None = None) -> dict:
    """Internal input symbols: ``_q_k``, ``_qd_k``, ``_qdd_k``, ``_p_k`` → (array, index).

    The leading underscore keeps them apart from cse's temporaries ``x0, x1, …``
    and from any parameter name a robot file may use. ``q`` has *nq* entries (default *n*).
    """
    out = {}
    for arr, size in (("q", n if nq is None else nq), ("qd", n), ("qdd", n), ("p", m)):
        for k in range(size):
            out[se.Symbol(f"_{arr}_{k}")] = (arr, k)
    return out


def is_atom(e) -> bool:
    """A symbol or a constant (what a tape never names a temporary for)."""
    return isinstance(e, se.Symbol) or not e.free_symbols



class Tape:
    """Record an algorithm as a sequence of small assignments.

    ``tape.let(expr)`` returns *expr* itself when it is a number or a symbol,
    else a new temporary symbol standing for it. Because the robot's numbers
    are folded into the expressions, SymEngine drops products with 0 and
    factors of 1 as the tape is written.
    """

    def __init__(self, prefix: str = "s"):
        self.temps: list[tuple[se.Symbol, se.Basic]] = []
        self.prefix = prefix

    def let(self, expr) -> se.Basic:
        expr = se.sympify(expr)
        if is_atom(expr) or (isinstance(expr, se.Mul) and len(expr.args) == 2
                              and expr.args[0] == -1 and is_atom(expr.args[1])):
            return expr         # a number, a symbol, or minus a symbol: no temporary
        s = se.Symbol(f"_{self.prefix}_{len(self.temps)}")
        self.temps.append((s, expr))
        return s

    def vec(self, exprs) -> list:
        return [self.let(e) for e in exprs]

    def program(self, name: str, groups, symbols: dict, *, cse: bool = True) -> Program:
        """The program computing *groups* (name → list of expressions)."""
        outputs = [e for _, exprs in groups for e in exprs]
        sizes = tuple((g, len(exprs)) for g, exprs in groups)
        return _finish(name, self.temps, outputs, sizes, symbols, cse=cse)


def build_program(name: str, groups, symbols: dict, *, cse: bool = True) -> Program:
    """CSE lists of expressions into a :class:`Program`.

    Parameters
    ----------
    name : str
    groups : sequence of (str, list of Expr)
        Output blocks; the expressions use the symbols of *symbols*.
    symbols : dict
        Input symbol → (array, index), from :func:`input_symbols`.
    """
    outputs = [se.sympify(e) for _, exprs in groups for e in exprs]
    sizes = tuple((g, len(exprs)) for g, exprs in groups)
    return _finish(name, [], outputs, sizes, symbols, cse=cse)


def _finish(name, temps, outputs, sizes, symbols, *, cse):
    inputs = set(symbols)
    defined = dict(temps)
    exprs = [e for _, e in temps] + list(outputs)
    stray = set().union(*(e.free_symbols for e in exprs)) - inputs - set(defined) if exprs else set()
    if stray:
        raise ValueError(f"{name}: expressions use symbols that are not inputs: "
                         f"{', '.join(sorted(map(str, stray)))}")
    # 1. dead code: keep what the outputs need
    needed = needed_steps(defined, outputs)
    temps = [(s, e) for s, e in temps if s in needed]
    # 2. common subexpressions across all steps
    if cse:
        reps, reduced = se.cse([e for _, e in temps] + list(outputs))
        k = len(temps)
        nodes = list(reps) + [(s, e) for (s, _), e in zip(temps, reduced[:k])]
        outputs = reduced[k:]
    else:
        nodes = list(temps)
    # 3. dependency order (cse's replacements may use tape steps defined later)
    nodes = _order(nodes, outputs)
    # 4. integer powers of compound bases
    nodes, outputs = _atomize_powers(nodes, outputs)
    # 5. number the temporaries in order (printers spell them t0, t1, ...)
    syms = dict(symbols)
    for k, (s, _) in enumerate(nodes):
        syms[s] = ("t", k)
    return Program(name, tuple(nodes), tuple(outputs), sizes, syms)


def _order(nodes, outputs):
    """Topological order of *nodes* (symbol, expr) needed by *outputs*, keeping
    the given order where dependencies allow (iterative depth-first search)."""
    defs = dict(nodes)
    position = {s: k for k, (s, _) in enumerate(nodes)}
    done, order = set(), []
    visiting: set = set()
    roots = sorted({s for e in outputs for s in e.free_symbols if s in defs}, key=position.get)
    for root in roots:
        if root in done:
            continue
        stack = [(root, False)]
        while stack:
            s, expanded = stack.pop()
            if s in done:
                continue
            if expanded:
                visiting.discard(s)
                done.add(s)
                order.append((s, defs[s]))
                continue
            if s in visiting:
                raise ValueError(f"cyclic definition of {s}")
            visiting.add(s)
            stack.append((s, True))
            deps = sorted((x for x in defs[s].free_symbols if x in defs and x not in done),
                          key=position.get, reverse=True)
            for d in deps:
                if d in visiting:
                    raise ValueError(f"cyclic definition of {d}")
            stack.extend((d, False) for d in deps)
    # keep the original relative order as far as possible: stable sort by
    # "latest dependency first" is what the DFS gives; good enough for C.
    return order


def _atomize_powers(nodes, outputs):
    """Give every integer power of a compound expression a temporary base."""
    counter = [0]
    out_nodes = []

    def visit(e, pending):
        if is_atom(e):
            return e
        args = e.args
        if isinstance(e, se.Pow):
            base, ex = args
            base = visit(base, pending)
            if ex.is_Number and float(ex) == int(float(ex)) and abs(float(ex)) >= 2 and not is_atom(base):
                s = se.Symbol(f"_b_{counter[0]}")
                counter[0] += 1
                pending.append((s, base))
                base = s
            return se.Pow(base, ex)
        if isinstance(e, se.Add):
            return se.Add(*[visit(a, pending) for a in args])
        if isinstance(e, se.Mul):
            return se.Mul(*[visit(a, pending) for a in args])
        return type(e)(*[visit(a, pending) for a in args])

    def has_compound_power(e):
        if is_atom(e):
            return False
        if isinstance(e, se.Pow) and not is_atom(e.args[0]) and e.args[1].is_Number:
            return True
        return any(has_compound_power(a) for a in e.args)

    for s, e in nodes:
        if has_compound_power(e):
            pending = []
            e = visit(e, pending)
            out_nodes.extend(pending)
        out_nodes.append((s, e))
    new_outputs = []
    for e in outputs:
        if has_compound_power(e):
            pending = []
            e = visit(e, pending)
            out_nodes.extend(pending)
        new_outputs.append(e)
    return out_nodes, new_outputs
