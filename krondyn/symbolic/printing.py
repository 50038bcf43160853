r"""The compact closed form of a big model, and its text, LaTeX and JSON printers.

The expanded closed form of a 7-joint arm is megabytes long (the Panda's C alone
prints as 15 MB): every entry repeats the same products of sines and cosines.
:func:`compact_form` writes it once:

* the common subexpressions of M (28), g (45) and ∂M/∂q (Definition 2, eq. 31),
  found by SymEngine's ``cse``, named once: ``x1 = …, x2 = …``;
* the entries of ∂M/∂q that C needs, named ``dM_i_j_k`` = ∂M_ij/∂q_k (1-based,
  i ≤ j: M is symmetric, so ∂M_ji/∂q_k is the same name), over the x's;
* M and g entries over the x's, and C through its definition (52),
  :math:`\mathbf C = \tfrac12\big[\tfrac{\partial\mathbf M}{\partial\mathbf q}(\mathbf 1_n\otimes\dot{\mathbf q})
  + \tfrac{\partial\mathbf M}{\partial\mathbf q}(\dot{\mathbf q}\otimes\mathbf 1_n)
  - (\tfrac{\partial\mathbf M}{\partial\mathbf q}(\dot{\mathbf q}\otimes\mathbf 1_n))^T\big]`,
  i.e. entry by entry, as :func:`krondyn.symbolic.dynamics.dynamics` computes it
  (U of (53): :math:`U_{ij} = \sum_k \partial_k M_{ij}\dot q_k`, V: :math:`V_{ij} = \sum_k \partial_j M_{ik}\dot q_k`),

  .. math:: C_{ij} = \tfrac12\sum_k\big(\partial_k M_{ij} + \partial_j M_{ik} - \partial_i M_{jk}\big)\dot q_k,

  with the zero derivatives left out.

Everything is built from SymEngine expressions (nothing is parsed back from
text); :meth:`CompactForm.substituted` puts the definitions back, and the tests
check that this gives the model's entries exactly. The printers write numbers
exactly as the model holds them: integers and rationals as such, floating-point
numbers with Python's shortest round-trip ``repr`` (SymEngine's own ``str`` rounds
doubles to 15 digits).
"""
from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import symengine as se

__all__ = ["CompactForm", "Entry", "compact_form", "estimate_chars", "text_expr", "latex_expr", "prefixes",
           "compact_text", "compact_json", "compact_latex", "latex_document", "latex_comment",
           "latex_lines", "C_FORMULA_TEXT", "C_FORMULA_LATEX"]

#: how C is printed in the compact form, in words (text and JSON) ...
C_FORMULA_TEXT = ("C = 1/2 [dM/dq (1_n (x) qd) + dM/dq (qd (x) 1_n) - (dM/dq (qd (x) 1_n))^T] by eq. (52): "
                  "C[i,j] = 1/2 sum_k (dM_i_j_k + dM_i_k_j - dM_j_k_i) qd_k, where dM_i_j_k = dM[i,j]/dq_k "
                  "= dM_j_i_k (1-based; zero terms left out)")
#: ... and in LaTeX
C_FORMULA_LATEX = (r"\mathbf{C} = \tfrac{1}{2}\Big[\frac{\partial \mathbf{M}}{\partial \mathbf{q}}"
                   r"(\mathbf{1}_n \otimes \dot{\mathbf{q}}) + \frac{\partial \mathbf{M}}{\partial \mathbf{q}}"
                   r"(\dot{\mathbf{q}} \otimes \mathbf{1}_n) - \Big(\frac{\partial \mathbf{M}}{\partial \mathbf{q}}"
                   r"(\dot{\mathbf{q}} \otimes \mathbf{1}_n)\Big)^{T}\Big], \quad "
                   r"C_{i,j} = \tfrac{1}{2} \sum_{k} \big(\partial_{k} M_{i,j} + \partial_{j} M_{i,k}"
                   r" - \partial_{i} M_{j,k}\big) \dot{q}_{k}")

#: what a floating base adds to C's formula (text and JSON) ...
C_FLOATING_TEXT = ("; on a floating base qd = v = [vx, vy, vz, wx, wy, wz, qd1, ...] (the base's velocity in the "
                   "base frame first; dq_k for k > 6 is d/dq_(k-6), M does not depend on the base pose) and C[i,j] "
                   "adds H[i,j] = [1/2 (M A - A^T M) - 1/2 Hbar][i,j], the base's Boltzmann-Hamel term "
                   "(A = diag(ad_nu, 0), Hbar = diag([[0, S(p)], [S(p), S(l)]], 0), [p; l] = M[1:6,:] v), "
                   "printed with C's entries")
#: ... and in LaTeX
C_FLOATING_LATEX = (r"\quad + H_{i,j}, \quad \mathbf{H} = 	frac{1}{2}(\mathbf{M}\hat{\mathbf{A}} - "
                    r"\hat{\mathbf{A}}^{T}\mathbf{M}) - 	frac{1}{2}ar{\mathbf{H}}")


def _c_formula(form) -> str:
    """C's formula in words, with the floating base's term where there is one."""
    return C_FORMULA_TEXT + (C_FLOATING_TEXT if form.floating else "")


@dataclass(frozen=True)
class Entry:
    """One printed entry: ``quantity[index]`` (0-based *index*: ``(i, j)`` or ``(i,)``) = *expr*.

    ``expr`` is a SymEngine expression over the robot's symbols and the
    :attr:`CompactForm.definitions`' names."""
    quantity: str
    index: tuple[int, ...]
    expr: se.Basic


@dataclass(frozen=True)
class CompactForm:
    """A closed form with its common subexpressions named once.

    Attributes
    ----------
    n : int
        The number of joints (on a floating base: of velocities, nv).
    definitions : tuple of (Symbol, expr)
        In evaluation order: the common subexpressions ``x1 … xK`` (each over the
        robot's symbols and earlier x's), then the ∂M/∂q entries ``dM_i_j_k``.
    derivatives : tuple of (Symbol, (i, j, k))
        Which definitions are ∂M_ij/∂q_k (0-based i ≤ j, k).
    entries : tuple of Entry
        The printed entries, over the definitions.
    shapes : tuple of (str, (rows, cols))
        Each printed quantity's shape (cols = 0 for a scalar such as P).
    """
    n: int
    definitions: tuple[tuple[se.Symbol, se.Basic], ...]
    derivatives: tuple[tuple[se.Symbol, tuple[int, int, int]], ...]
    entries: tuple[Entry, ...]
    shapes: tuple[tuple[str, tuple[int, int]], ...]
    #: a floating base: n counts v's entries (the base's six first) and C adds the base's
    #: Boltzmann–Hamel term H (:mod:`krondyn.symbolic.floating`), printed over the x's
    floating: bool = False

    @property
    def subexpressions(self) -> int:
        """The number of common subexpressions (x's)."""
        return len(self.definitions) - len(self.derivatives)

    def substituted(self) -> dict[tuple[str, tuple[int, ...]], se.Basic]:
        """Every entry with the definitions put back: ``{(quantity, index): expr}``
        over the robot's symbols only (the expanded closed form; large for big arms)."""
        defs = dict(self.definitions)
        every = se.Function("_all")(*[e.expr for e in self.entries]) if self.entries else None
        for _ in range(len(defs) + 1):      # each pass replaces one level of names (one map per pass)
            if every is None or not (every.free_symbols & defs.keys()):
                break
            every = every.xreplace(defs)
        exprs = every.args if every is not None else ()
        return {(e.quantity, e.index): x for e, x in zip(self.entries, exprs)}


def _fresh_prefix(taken: set[str], wanted: str) -> str:
    """*wanted*, or *wanted* with underscores appended, such that no name in *taken*
    is the prefix followed by digits or ``_``-separated digits."""
    prefix = wanted
    while any(re.fullmatch(re.escape(prefix) + r"[0-9_]+", t) for t in taken):
        prefix += "_"
    return prefix


def compact_form(dyn, selection, *, extras=(), derivatives_all: bool = False, christoffel: bool = False,
                 progress=None) -> CompactForm:
    """The compact form of the chosen entries of *dyn* (a :class:`~krondyn.symbolic.dynamics.Dynamics`).

    Parameters
    ----------
    dyn : Dynamics
    selection : sequence of (str, tuple)
        ``("M", (i, j))``, ``("C", (i, j))``, ``("g", (i,))``, 0-based, in print order.
    extras : sequence of (str, SymEngine matrix or expr)
        Further named quantities (Jacobians, frames, P), printed whole over the x's.
    derivatives_all : bool
        Name every nonzero ∂M_ij/∂q_k (``--include dM_dq``), not only those C needs.
    christoffel : bool
        Also print the Christoffel C (entry by entry the same formula over ∂M/∂q).
    progress : callable(str, float) or None
        Told the stage and its fraction done.

    Returns
    -------
    CompactForm
    """
    from .floating import velocities
    n = dyn.M.rows                     # n, or nv on a floating base
    rates = velocities(dyn.robot)      # qd1..qdn, on a floating base after vx..wz
    hamel = dyn.hamel
    dM = dyn.dM_dq
    say = progress or (lambda stage, fraction=None: None)

    def dkey(i, j, k):
        return (min(i, j), max(i, j), k)

    c_entries = [idx for q, idx in selection if q == "C"]
    if christoffel:
        c_entries = c_entries + [(i, j) for i in range(n) for j in range(n)]
    needed: set = set()
    if derivatives_all:
        needed = {(i, j, k) for i in range(n) for j in range(i, n) for k in range(n)}
    for i, j in c_entries:
        for k in range(n):
            needed |= {dkey(i, j, k), dkey(i, k, j), dkey(j, k, i)}
    needed_sorted = sorted(t for t in needed if dM[t[0], t[1] * n + t[2]] != 0)

    taken = {str(s) for row in (dyn.M, dyn.g) for e in row for s in e.free_symbols}
    taken |= {str(s) for _, m in extras for e in _flat(m) for s in e.free_symbols}
    taken |= {str(w) for w in rates}
    xp = _fresh_prefix(taken, "x")
    dp = _fresh_prefix(taken | {xp}, "dM")
    dsym = {t: se.Symbol(f"{dp}_{t[0] + 1}_{t[1] + 1}_{t[2] + 1}") for t in needed_sorted}

    # the expressions to share subexpressions between (numbers pass through)
    direct: list = []
    slots: dict = {}

    def slot(key, expr):
        if key not in slots:
            slots[key] = len(direct)
            direct.append(expr)

    for q, idx in selection:
        if q == "M":
            i, j = sorted(idx)
            slot(("M", (i, j)), dyn.M[i, j])
        elif q == "g":
            slot(("g", idx), dyn.g[idx[0], 0])
    for t in needed_sorted:
        slot(("dM", t), dM[t[0], t[1] * n + t[2]])
    if hamel is not None:
        for i, j in c_entries:
            if hamel[i, j] != 0:
                slot(("H", (i, j)), hamel[i, j])
    for name, m in extras:
        for pos, e in enumerate(_flat(m)):
            slot((name, pos), e)

    say("common subexpressions", 0.0)
    exprs = [e for e in direct if not e.is_Number]
    reps, reduced = se.cse(exprs) if exprs else ([], [])
    rename = {old: se.Symbol(f"{xp}{k + 1}") for k, (old, _) in enumerate(reps)}
    say("naming common subexpressions", 0.5)
    everything = [e for _, e in reps] + list(reduced)
    if rename and everything:     # one xreplace of one expression holding them all: one map built, not one per entry
        everything = list(se.Function("_all")(*everything).xreplace(rename).args)
    definitions = [(rename[old], e) for (old, _), e in zip(reps, everything)]
    it = iter(everything[len(reps):])
    shared = [e if e.is_Number else next(it) for e in direct]

    derivatives = []
    for t in needed_sorted:
        definitions.append((dsym[t], shared[slots[("dM", t)]]))
        derivatives.append((dsym[t], t))

    def D(i, j, k):
        return dsym.get(dkey(i, j, k), se.Integer(0))

    def c_entry(i, j):
        total = se.Integer(0)
        for k in range(n):
            coefficient = D(i, j, k) + D(i, k, j) - D(j, k, i)
            if coefficient != 0:
                total = total + coefficient * rates[k]
        total = se.Rational(1, 2) * total
        if ("H", (i, j)) in slots:
            total = total + shared[slots[("H", (i, j))]]
        return total

    entries = []
    shapes = {}
    for q, idx in selection:
        if q == "M":
            expr = shared[slots[("M", tuple(sorted(idx)))]]
            shapes["M"] = (n, n)
        elif q == "g":
            expr = shared[slots[("g", idx)]]
            shapes["g"] = (n, 1)
        else:
            expr = c_entry(*idx)
            shapes["C"] = (n, n)
        entries.append(Entry(q, tuple(idx), expr))
    if christoffel:
        shapes["C_christoffel"] = (n, n)
        entries += [Entry("C_christoffel", (i, j), c_entry(i, j)) for i in range(n) for j in range(n)]
    for name, m in extras:
        rows, cols = (m.rows, m.cols) if hasattr(m, "rows") else (1, 0)
        shapes[name] = (rows, cols)
        for pos, _ in enumerate(_flat(m)):
            index = (pos,) if cols in (0, 1) else divmod(pos, cols)
            entries.append(Entry(name, tuple(index), shared[slots[(name, pos)]]))
    return CompactForm(n, tuple(definitions), tuple(derivatives), tuple(entries), tuple(shapes.items()),
                       floating=hamel is not None)


def _flat(m):
    return list(m) if hasattr(m, "rows") else [m]


def estimate_chars(exprs, limit: int) -> tuple[int, bool]:
    """The length of *exprs* printed in full (SymEngine's ``str``), counted entry by entry
    and stopped once above *limit*: ``(chars counted, True if above limit)``."""
    total = 0
    for e in exprs:
        total += len(str(e))
        if total > limit:
            return total, True
    return total, False


# --------------------------------------------------------------------------------------------------
# Printers over SymEngine trees (never over text).

def _number_text(x) -> str:
    """An exact spelling of a SymEngine number."""
    if isinstance(x, se.RealDouble) or type(x).__name__ == "RealDouble":
        return repr(float(x))
    return str(x)


def _is_negative(e) -> bool:
    """True for a negative real number or a product whose numeric coefficient is one."""
    if isinstance(e, se.Mul):
        e = e.args[0]
    return bool(e.is_Number and e.is_real and e < 0)


def _minus_binding(t) -> int:
    """The binding for printing −t after a minus sign: a product's (2) when −t is itself a sum, so
    that it is parenthesised (a term −1·(a + b) that was not distributed, as substitutions of the
    common subexpressions can leave), else a sum's (1)."""
    return 2 if isinstance(-t, se.Add) else 1


def _function_name(e) -> str:
    name = e.get_name() if hasattr(e, "get_name") else type(e).__name__
    return "".join(ch for ch in name if ch.isascii() and ch.isalnum()) or "f"


def _split_mul(e):
    """A product as (sign, |numeric coefficient|, other factors)."""
    args = list(e.args)
    coeff = se.Integer(1)
    if args and args[0].is_Number:
        coeff, args = args[0], args[1:]
    sign = ""
    if coeff.is_real and coeff < 0:
        sign, coeff = "-", -coeff
    return sign, coeff, args


def _natural(text: str) -> tuple:
    """A sort key that orders ``x2`` before ``x10``."""
    return tuple((0, int(p), "") if p.isdigit() else (1, 0, p) for p in _DIGITS.split(text) if p)


_DIGITS = re.compile(r"(\d+)")


def _rank(e) -> int:
    """The order of a product's factors: joint rates, symbols, their powers, functions, other
    powers, sums."""
    if e.is_Symbol:
        return -1 if re.fullmatch(r"qd\d+", str(e)) else 0
    if isinstance(e, se.Pow):
        return 1 if e.args[0].is_Symbol else 3
    if isinstance(e, se.Function):
        return 2
    return 4


def _join_sum(terms, plus=" + ", minus=" - ", mark="") -> str:
    """*terms* ((negative, text of the absolute value)) in natural order, signs between them."""
    terms = sorted(terms, key=lambda t: _natural(t[1]))
    out = []
    for k, (negative, text) in enumerate(terms):
        if k == 0:
            out.append(("-" if negative else "") + text)
        else:
            out.append(mark + (minus if negative else plus) + text)
    return "".join(out)


def _text(e, outer: int = 0) -> str:
    """Python-like syntax (``*``, ``**``), exact numbers; *outer*: the binding of the context
    (0 none, 1 a sum, 2 a product, 3 a power)."""
    if e.is_Number:
        s = _number_text(e)
        if outer >= 2 and (s.startswith("-") or "/" in s) or outer >= 3 and not s.isdigit():
            return f"({s})"
        return s
    if e.is_Symbol:
        return str(e)
    if isinstance(e, se.Add):
        s = _join_sum([(True, _text(-t, _minus_binding(t))) if _is_negative(t) else (False, _text(t, 1))
                       for t in e.args])
        return f"({s})" if outer >= 2 else s
    if isinstance(e, se.Mul):
        sign, coeff, args = _split_mul(e)
        args = sorted(args, key=lambda a: (_rank(a), _natural(str(a))))
        factors = ([] if coeff == 1 else [_text(coeff, 2)]) + [_text(a, 2) for a in args]
        s = sign + "*".join(factors)
        return f"({s})" if outer >= 3 or (sign and outer >= 2) else s
    if isinstance(e, se.Pow):
        b, x = e.args
        s = f"{_text(b, 3)}**{_text(x, 3)}"
        return f"({s})" if outer >= 3 else s
    if isinstance(e, se.Function):
        return f"{_function_name(e)}({', '.join(_text(a) for a in e.args)})"
    return str(e)


def text_expr(e) -> str:
    """*e* in Python-like syntax (``*``, ``**``) with exact numbers.

    >>> import symengine as se
    >>> x, y = se.symbols("x y")
    >>> text_expr(se.RealDouble(0.1) + se.RealDouble(0.2) * x)
    '0.1 + 0.2*x'
    >>> text_expr(se.RealDouble(0.1 + 0.2) - se.Rational(2, 3) * se.sin(y)**2 / x)
    '0.30000000000000004 - (2/3)*x**(-1)*sin(y)**2'
    """
    return _text(e)


# LaTeX -----------------------------------------------------------------------------------------

_GREEK = {"alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa", "lambda",
          "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi", "omega"}
#: the break mark the line packer may split a long equation at (never inside braces)
_BREAK = "\x00"
_TRIG = ("sin", "cos", "tan")
_NAMED = ("sin", "cos", "tan", "exp", "log", "sinh", "cosh", "tanh")


@functools.lru_cache(maxsize=65536)
def latex_symbol(name: str, *, x_prefix: str = "x", d_prefix: str = "dM") -> str:
    """A symbol's LaTeX: ``q3`` → ``q_{3}``, ``qd3`` → ``\\dot{q}_{3}``, ``x12`` → ``x_{12}``,
    ``dM_1_2_3`` → ``\\partial_{3} M_{1,2}``, ``m2`` → ``m_{2}``, ``I3zz`` → ``I_{3zz}``, a Greek
    letter's name → the letter; anything else upright, with only letters, digits and
    ``\\_`` (names are identifiers; nothing else from a file reaches the LaTeX)."""
    m = re.fullmatch(re.escape(d_prefix) + r"_(\d+)_(\d+)_(\d+)", name)
    if m:
        return rf"\partial_{{{m.group(3)}}} M_{{{m.group(1)},{m.group(2)}}}"
    m = re.fullmatch(r"(qdd|qd|q)(\d+)", name)
    if m:
        base = {"q": "q", "qd": r"\dot{q}", "qdd": r"\ddot{q}"}[m.group(1)]
        return f"{base}_{{{m.group(2)}}}"
    m = re.fullmatch(re.escape(x_prefix) + r"(\d+)", name)
    if m:                                   # a robot parameter may be called x1: then the x's are barred
        return f"x_{{{m.group(1)}}}" if x_prefix == "x" else rf"\bar{{x}}_{{{m.group(1)}}}"
    if name in _GREEK:
        return "\\" + name
    m = re.fullmatch(r"([A-Za-z])([0-9][A-Za-z0-9]*)", name)
    if m:
        return f"{m.group(1)}_{{{m.group(2)}}}"
    if re.fullmatch(r"[A-Za-z]", name):
        return name
    safe = "".join(ch if ch.isascii() and ch.isalnum() else (r"\_" if ch == "_" else "") for ch in name)
    return r"\mathrm{" + (safe or "?") + "}"


def _latex_number(x) -> str:
    s = _number_text(x)
    if "/" in s:
        p, q = s.split("/")
        sign = "-" if p.startswith("-") else ""
        return rf"{sign}\frac{{{p.lstrip('-')}}}{{{q}}}"
    if "e" in s and not s.lstrip("-").startswith(("inf", "nan")):
        mant, ex = s.split("e")
        return rf"{mant} \cdot 10^{{{int(ex)}}}"
    return s


class _Latex:
    """LaTeX over a SymEngine tree, with break marks at + and − outside braces."""

    def __init__(self, x_prefix: str, d_prefix: str):
        self.x_prefix, self.d_prefix = x_prefix, d_prefix

    def __call__(self, e, outer: int = 0, breakable: bool = True) -> str:
        if e.is_Number:
            s = _latex_number(e)
            if outer >= 2 and s.startswith("-") or outer >= 3 and not s.isdigit():
                return f"({s})"
            return s
        if e.is_Symbol:
            return latex_symbol(str(e), x_prefix=self.x_prefix, d_prefix=self.d_prefix)
        if isinstance(e, se.Add):
            s = _join_sum([(True, self(-t, _minus_binding(t), breakable)) if _is_negative(t)
                           else (False, self(t, 1, breakable)) for t in e.args], mark=_BREAK if breakable else "")
            return f"({s})" if outer >= 2 else s
        if isinstance(e, se.Mul):
            return self._mul(e, outer, breakable)
        if isinstance(e, se.Pow):
            b, x = e.args
            if x.is_Number and x.is_real and x < 0:
                return self._mul(e, outer, breakable)
            if x == se.Rational(1, 2):
                return r"\sqrt{" + self(b, 0, False) + "}"
            exponent = self(x, 0, False)
            if isinstance(b, se.Function) and _function_name(b) in _TRIG and x.is_Integer:
                return rf"\{_function_name(b)}^{{{exponent}}}({self(b.args[0], 0, breakable)})"
            return f"{self(b, 3, breakable)}^{{{exponent}}}"
        if isinstance(e, se.Function):
            name = _function_name(e)
            inner = ", ".join(self(a, 0, breakable) for a in e.args)
            if name == "Abs":
                return rf"\lvert {inner} \rvert"
            if name in _NAMED:
                return rf"\{name}({inner})"
            return r"\operatorname{" + name + "}(" + inner + ")"
        if str(e) == "pi":
            return r"\pi"
        if str(e) == "E":
            return "e"
        return r"\mathrm{" + ("".join(ch for ch in str(e) if ch.isascii() and ch.isalnum()) or "?") + "}"

    def _mul(self, e, outer, breakable):
        if isinstance(e, se.Mul):
            sign, coeff, args = _split_mul(e)
        else:
            sign, coeff, args = "", se.Integer(1), [e]
        num, den = [], []
        for a in sorted(args, key=lambda a: (_rank(a), _natural(str(a)))):
            if isinstance(a, se.Pow) and a.args[1].is_Number and a.args[1].is_real and a.args[1] < 0:
                den.append(a.args[0] if a.args[1] == -1 else se.Pow(a.args[0], -a.args[1]))
            else:
                num.append(a)
        den_c = None
        if isinstance(coeff, se.Rational) and not coeff.is_Integer:
            p, q = coeff.get_num_den()
            coeff, den_c = se.Integer(p), se.Integer(q)
        if den:
            top = ([] if coeff == 1 and num else [_latex_number(coeff)]) + [self(a, 2, False) for a in num]
            bottom = ([] if den_c is None else [_latex_number(den_c)]) + [self(a, 2, False) for a in den]
            s = rf"\frac{{{' '.join(top)}}}{{{' '.join(bottom)}}}"
        elif den_c is not None:            # a rational coefficient in front: the factors stay breakable
            front = rf"\frac{{{_latex_number(coeff)}}}{{{_latex_number(den_c)}}}"
            s = " ".join([front] + [self(a, 2, breakable) for a in num])
        else:
            top = ([] if coeff == 1 and num else [_latex_number(coeff)]) + [self(a, 2, breakable) for a in num]
            s = " ".join(top)
        s = sign + s
        return f"({s})" if sign and outer >= 2 else s


def latex_expr(e, *, x_prefix: str = "x", d_prefix: str = "dM") -> str:
    r"""*e* as LaTeX with exact numbers (one line; see :func:`latex_lines` for breaking).

    >>> import symengine as se
    >>> q2, qd1, x1 = se.symbols("q2 qd1 x1")
    >>> latex_expr(x1 * se.cos(q2)**2 - se.Rational(2, 3) * qd1)
    '-\\frac{2}{3} \\dot{q}_{1} + x_{1} \\cos^{2}(q_{2})'
    """
    return _Latex(x_prefix, d_prefix)(e).replace(_BREAK, "")


def _width(piece: str) -> int:
    """A rough printed width of a piece of LaTeX (a command counts two, braces nothing)."""
    return len(re.sub(r"[{}_^]", "", re.sub(r"\\[A-Za-z]+", "ab", piece)))


def latex_lines(e, *, width: int = 72, x_prefix: str = "x", d_prefix: str = "dM") -> list[str]:
    """*e* as LaTeX lines of about *width* printed characters, split only at a top-level or
    parenthesised + / − (never inside braces), for ``align*``'s ``\\\\ &\\quad`` continuation."""
    pieces = _Latex(x_prefix, d_prefix)(e).split(_BREAK)
    lines, current, used = [], "", 0
    for p in pieces:
        w = _width(p)
        if current and used + w > width:
            lines.append(current)
            current, used = p, w
        else:
            current, used = current + p, used + w
    lines.append(current)
    return lines


# --------------------------------------------------------------------------------------------------
# The compact form written out.

def prefixes(form: CompactForm) -> tuple[str, str]:
    """The x and dM name prefixes the form uses (fresh against the robot's names)."""
    xp = re.sub(r"\d+$", "", str(form.definitions[0][0])) if form.subexpressions else "x"
    dp = str(form.derivatives[0][0]).rsplit("_", 3)[0] if form.derivatives else "dM"
    return xp, dp


def _entry_label(form: CompactForm, e: Entry) -> str:
    rows, cols = dict(form.shapes)[e.quantity]
    if cols == 0:
        return e.quantity
    return f"{e.quantity}[{','.join(str(i + 1) for i in e.index)}]"


def _printed(form: CompactForm, whole: set):
    """The entries to print (M's lower triangle left out where M is printed whole)."""
    for e in form.entries:
        if e.quantity == "M" and "M" in whole and e.index[1] < e.index[0]:
            continue
        yield e


def _summary(form: CompactForm) -> str:
    xp, dp = prefixes(form)
    k, d = form.subexpressions, len(form.derivatives)
    if k == 0:
        parts = ["no common subexpressions"]
    elif k == 1:
        parts = [f"1 common subexpression {xp}1"]
    else:
        parts = [f"{k} common subexpressions {xp}1 ... {xp}{k}, each named once"]
    if d:
        parts.append(f"{d} nonzero derivative{'s' if d > 1 else ''} {dp}_i_j_k = dM[i,j]/dq_k (i <= j; "
                     "dM[j,i]/dq_k is the same; those not listed are zero)")
    if any(e.quantity == "M" for e in form.entries):
        parts.append("M[j,i] = M[i,j]")
    return "; ".join(parts)


def compact_text(header, form: CompactForm, whole: set, *, progress=None) -> str:
    """The compact form as text: ``# …`` header lines, then ``name = expr`` lines."""
    say = progress or (lambda stage, fraction=None: None)
    out = [f"# {line}\n" for line in header]
    out.append(f"# compact form: {_summary(form)}\n")
    if any(e.quantity in ("C", "C_christoffel") for e in form.entries):
        out.append(f"# {_c_formula(form)}\n")
    total = len(form.definitions) + len(form.entries)
    for k, (sym, expr) in enumerate(form.definitions):
        if k % 256 == 0:
            say(f"printing definitions ({k}/{len(form.definitions)})", k / total)
        out.append(f"{sym} = {text_expr(expr)}\n")
    for k, e in enumerate(_printed(form, whole)):
        if k % 256 == 0:
            say("printing entries", (len(form.definitions) + k) / total)
        out.append(f"{_entry_label(form, e)} = {text_expr(e.expr)}\n")
    return "".join(out)


def compact_json(form: CompactForm, whole: set, *, progress=None) -> str:
    """The compact form as JSON: ``definitions`` ([name, expr] pairs in evaluation order),
    ``derivatives`` (name → [i, j, k], 1-based: ∂M_ij/∂q_k), ``C_formula``, then each
    quantity printed whole as a matrix (a list for a column, a string for a scalar) and each
    single entry under its label (``"M[2,3]"``), all over the definitions' names."""
    import json
    say = progress or (lambda stage, fraction=None: None)
    say("printing JSON", 0.0)
    data: dict = {"form": "compact", "n": form.n, "summary": _summary(form)}
    if any(e.quantity in ("C", "C_christoffel") for e in form.entries):
        data["C_formula"] = _c_formula(form)
    data["definitions"] = [[str(s), text_expr(e)] for s, e in form.definitions]
    data["derivatives"] = {str(s): [i + 1, j + 1, k + 1] for s, (i, j, k) in form.derivatives}
    say("printing JSON", 0.5)
    shapes = dict(form.shapes)
    grids: dict = {}
    for e in form.entries:
        rows, cols = shapes[e.quantity]
        if e.quantity in whole or e.quantity not in ("M", "C", "g"):
            if cols == 0:
                grids[e.quantity] = text_expr(e.expr)
                continue
            grid = grids.setdefault(e.quantity, [[None] * max(cols, 1) for _ in range(rows)])
            i, j = (e.index[0], 0) if len(e.index) == 1 else e.index
            grid[i][j] = text_expr(e.expr)
        else:
            grids[_entry_label(form, e)] = text_expr(e.expr)
    for name, v in grids.items():
        data[name] = [row[0] for row in v] if isinstance(v, list) and shapes.get(name, (0, 0))[1] == 1 else v
    parts = []                                   # one definition, one matrix row per line
    for key, value in data.items():
        if isinstance(value, list) and value:
            inner = ",\n  ".join(json.dumps(v) for v in value)
            parts.append(f" {json.dumps(key)}: [\n  {inner}\n ]")
        else:
            parts.append(f" {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(parts) + "\n}\n"


_LATEX_SAFE = re.compile(r"[^A-Za-z0-9 .,:;=()+\-*/<>!?|]")


def latex_comment(text: str) -> str:
    """*text* for a LaTeX ``%`` comment: only letters, digits, spaces and ``.,:;=()+-*/<>!?|``
    (``^^`` could otherwise end the comment; a backslash start a command)."""
    return _LATEX_SAFE.sub("", str(text).replace("^", "**"))[:300]


def _latex_title(name: str) -> str:
    kept = "".join(ch for ch in str(name) if ch.isascii() and (ch.isalnum() or ch in "-_. "))[:100]
    return kept.replace("_", r"\_") or "robot"


def compact_latex_intro(form: CompactForm) -> list[str]:
    """The lines that say what the compact form's names mean (LaTeX, for a document body)."""
    k, d = form.subexpressions, len(form.derivatives)
    xp, dp = prefixes(form)
    first, last = (latex_symbol(f"{xp}{i}", x_prefix=xp, d_prefix=dp) for i in (1, k))
    text = [r"\noindent The compact closed form: "
            + (f"common subexpressions ${first}, \\dots, {last}$, each named once" if k > 1
               else f"one common subexpression ${first}$" if k else "no common subexpressions")]
    if d:
        text.append(r"; the nonzero derivatives $\partial_{k} M_{i,j} = \partial M_{i,j} / \partial q_{k}$ "
                    r"($i \le j$; $\partial_{k} M_{j,i} = \partial_{k} M_{i,j}$; those not listed are zero)")
    if any(e.quantity == "M" for e in form.entries):
        text.append(r"; $M_{j,i} = M_{i,j}$")
    text.append(".")
    out = ["".join(text)]
    if any(e.quantity in ("C", "C_christoffel") for e in form.entries):
        first, second = C_FORMULA_LATEX.split(r", \quad ")
        if form.floating:
            second += C_FLOATING_LATEX
            out.append(r"C by eq.~(52) over $\mathbf{v} = [\boldsymbol{\nu}; \dot{\mathbf{q}}]$ (the base's velocity "
                       r"in the base frame first) plus the base's Boltzmann--Hamel term $\mathbf{H}$ "
                       r"(docs/conventions.md), entry by entry as computed:")
        else:
            out.append(r"C by eq.~(52), entry by entry as computed:")
        out.append(r"\begin{gather*}" + "\n" + first + r",\\" + "\n" + second + "\n" + r"\end{gather*}")
    return out


def _latex_lhs(form: CompactForm, e: Entry, name_of) -> str:
    rows, cols = dict(form.shapes)[e.quantity]
    sub = ",".join(str(i + 1) for i in e.index)
    if cols == 0:
        return name_of(e.quantity)
    if e.quantity in ("M", "C", "g"):
        return f"{e.quantity}_{{{sub}}}"
    return f"[{name_of(e.quantity)}]_{{{sub}}}"


def compact_latex_equations(form: CompactForm, whole: set, name_of) -> list[tuple[str, se.Basic]]:
    """(left-hand side LaTeX, expression) for every definition and printed entry."""
    xp, dp = prefixes(form)
    eqs = [(latex_symbol(str(s), x_prefix=xp, d_prefix=dp), e) for s, e in form.definitions]
    eqs += [(_latex_lhs(form, e, name_of), e.expr) for e in _printed(form, whole)]
    return eqs


def align_blocks(equations, *, prefixes=("x", "dM"), per_block: int = 40, width: int = 64, progress=None):
    """``align*`` environments of at most *per_block* equations, long right-hand sides split
    over ``\\\\ &\\quad`` continuation lines (:func:`latex_lines`)."""
    say = progress or (lambda stage, fraction=None: None)
    out = []
    total = len(equations)
    for start in range(0, total, per_block):
        say(f"printing LaTeX ({start}/{total} equations)", start / max(total, 1))
        lines = []
        for lhs, expr in equations[start:start + per_block]:
            body = latex_lines(expr, width=width, x_prefix=prefixes[0], d_prefix=prefixes[1])
            lines.append(f"{lhs} &= {body[0]}" + "".join(f"\\\\\n  &\\quad {b}" for b in body[1:]))
        out.append("\\begin{align*}\n" + "\\\\\n".join(lines) + "\n\\end{align*}\n")
    return out


def compact_latex(name: str, header, form: CompactForm, whole: set, name_of, *, progress=None) -> str:
    """The compact form as a LaTeX fragment (needs amsmath and ``\\allowdisplaybreaks``)."""
    out = [f"% {latex_comment(line)}\n" for line in header]
    out.append("% compact form; needs \\usepackage{amsmath} and \\allowdisplaybreaks "
               "(derive --format latex --standalone writes a whole document)\n")
    out += [line + "\n" for line in compact_latex_intro(form)]
    out += align_blocks(compact_latex_equations(form, whole, name_of), prefixes=prefixes(form), progress=progress)
    return "".join(out)


def latex_document(name: str, header, intro, equations, *, prefixes=None, progress=None) -> str:
    """A complete LaTeX document (article, amsmath, geometry; pdflatex from Debian's
    ``texlive-latex-base`` compiles it): a title, *intro* lines, then *equations* as
    ``align*`` blocks."""
    out = [f"% {latex_comment(line)}\n" for line in header]
    out.append("\\documentclass[10pt]{article}\n\\usepackage[a4paper,margin=2cm]{geometry}\n"
               "\\usepackage{amsmath}\n\\allowdisplaybreaks\n\\begin{document}\n")
    out.append("\\section*{" + _latex_title(name) + r": $\boldsymbol{\tau} = \mathbf{M}(\mathbf{q})\ddot{\mathbf{q}}"
               r" + \mathbf{C}(\mathbf{q}, \dot{\mathbf{q}})\dot{\mathbf{q}} + \mathbf{g}(\mathbf{q})$}" + "\n")
    out += [line + "\n\n" for line in intro]
    xp = prefixes or ("x", "dM")
    out += align_blocks(equations, prefixes=xp, progress=progress)
    out.append("\\end{document}\n")
    return "".join(out)
