"""Print SymEngine expressions as source text in C, Python, Octave and Julia.

A small printer that walks the SymEngine tree itself (rather than
``symengine.ccode``), so that every language gets the same treatment:

* numbers and constant subexpressions (``pi/2``, ``sqrt(2)``) become one
  floating-point literal that round-trips exactly (``repr(float)``);
* integer powers become products (``x*x``, ``1.0/(x*x*x)``), ``x**(1/2)``
  becomes ``sqrt(x)``;
* the functions are ``sin, cos, tan, sqrt, exp, log, abs`` (the robot file's
  whitelist gives only ``sin, cos, sqrt``; ``abs`` comes from |G| of the
  actuators); anything else is an error, never silently printed.

Symbols are printed through a mapping supplied by the caller, so that
``q3`` can become ``q[2]`` in C and ``q[:, 2]`` in vectorised NumPy code.
"""
from __future__ import annotations

from dataclasses import dataclass

import symengine as se

__all__ = ["Language", "C", "C_VECTOR", "PYTHON_SCALAR", "NUMPY", "OCTAVE", "JULIA", "to_source", "count_ops"]


@dataclass(frozen=True)
class Language:
    """How one target language spells the operations a kernel needs."""
    name: str
    functions: dict            # SymEngine class name -> function name in the language
    power: str | None = None   # general power: "pow" (call), "**", "^"
    mul: str = "*"
    div: str = "/"

    def call(self, fname: str, arg: str) -> str:
        return f"{fname}({arg})"


_C_FUNCS = {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "log": "log", "Abs": "fabs",
            "sqrt": "sqrt"}
C = Language("c", _C_FUNCS, power="pow")
#: C with GCC vector extensions (one lane per state of a batch)
C_VECTOR = Language("cvec", {k: "kv_" + v for k, v in _C_FUNCS.items()}, power="kv_pow")
PYTHON_SCALAR = Language("python", {"sin": "_sin", "cos": "_cos", "tan": "_tan", "exp": "_exp",
                                    "log": "_log", "Abs": "abs", "sqrt": "_sqrt"}, power="**")
NUMPY = Language("numpy", {"sin": "_np.sin", "cos": "_np.cos", "tan": "_np.tan", "exp": "_np.exp",
                           "log": "_np.log", "Abs": "_np.abs", "sqrt": "_np.sqrt"}, power="**")
OCTAVE = Language("octave", {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "log": "log",
                             "Abs": "abs", "sqrt": "sqrt"}, power="^")
JULIA = Language("julia", {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "log": "log",
                           "Abs": "abs", "sqrt": "sqrt"}, power="^")

# precedence levels
_ATOM, _POW, _UNARY, _MUL, _ADD = 0, 1, 2, 3, 4


def _literal(x: float) -> str:
    text = repr(float(x))
    if text in ("inf", "-inf", "nan"):
        from ..errors import NonFiniteError
        raise NonFiniteError(f"a constant of the model is {text} once the parameter values are folded in "
                             "(an overflow: are the values too large?)")
    if "e" not in text and "." not in text:
        text += ".0"
    return text


class _Printer:
    def __init__(self, lang: Language, symbols, scalar_lang: Language | None = None, is_vector=None):
        self.lang = lang
        self.symbols = symbols
        self.scalar_lang = scalar_lang
        self.is_vector = is_vector

    def _lang_for(self, e) -> Language:
        """The language of a function call: the vector one only where the
        argument depends on vector data (``scalar_lang`` for parameters)."""
        if self.scalar_lang is not None and not self.is_vector(e):
            return self.scalar_lang
        return self.lang

    def __call__(self, expr) -> str:
        return self.p(expr)[0]

    # Each method returns (text, precedence of its outermost operator).
    def p(self, e):
        if not e.free_symbols:
            value = float(e)
            return (f"-{_literal(-value)}", _UNARY) if value < 0 else (_literal(value), _ATOM)
        if isinstance(e, se.Symbol):
            return self.symbols(e), _ATOM
        if isinstance(e, se.Add):
            return self.add(e)
        if isinstance(e, se.Mul):
            return self.mul(e)
        if isinstance(e, se.Pow):
            return self.pow(e)
        if isinstance(e, se.Function):
            name = type(e).__name__
            lang = self._lang_for(e)
            fname = lang.functions.get(name)
            if fname is None or len(e.args) != 1:
                raise ValueError(f"cannot print function {name} in {lang.name}")
            return lang.call(fname, self.p(e.args[0])[0]), _ATOM
        raise ValueError(f"cannot print {type(e).__name__} ({e}) in {self.lang.name}")

    def wrap(self, item, level):
        text, prec = item
        return f"({text})" if prec > level else text

    def add(self, e):
        terms = sorted((_split_sign(t) for t in e.args), key=lambda nb: (nb[0], _sort_key(nb[1])))
        if len(terms) > 3:
            # pairwise (balanced) summation: a chain of k additions has depth
            # k; a balanced tree has depth log2(k), so the CPU can overlap them.
            return self._balanced(terms), _ADD
        return self._chain(terms), _ADD

    def _chain(self, terms):
        out = []
        for neg, body in terms:
            text = self.wrap(self.p(body), _ADD)
            if not out:
                out.append(f"-{self.wrap(self.p(body), _MUL)}" if neg else text)
            else:
                out.append(f" - {self.wrap(self.p(body), _MUL)}" if neg else f" + {text}")
        return "".join(out)

    def _balanced(self, terms):
        if len(terms) <= 2:
            return self._chain(terms)
        half = len(terms) // 2
        left, right = terms[:half], terms[half:]
        ltext = self._balanced(left)
        if all(neg for neg, _ in right):
            rtext = self._balanced([(False, b) for _, b in right])
            return f"({ltext}) - ({rtext})"
        rtext = self._balanced(right)
        return f"({ltext}) + ({rtext})"

    def mul(self, e):
        coeff = 1.0
        num, den = [], []
        for a in e.args:
            if not a.free_symbols:
                coeff *= float(a)
            elif isinstance(a, se.Pow) and a.args[1].is_Number and float(a.args[1]) < 0:
                den.append(se.Pow(a.args[0], -a.args[1]))
            else:
                num.append(a)
        num.sort(key=_sort_key)
        m = self.lang.mul
        parts = [self.wrap(self.p(a), _MUL) for a in num]
        sign = ""
        if coeff < 0:
            sign, coeff = "-", -coeff
        if coeff != 1.0 or not parts:
            parts.insert(0, _literal(coeff))
        text = m.join(parts)
        if den:
            dtext = m.join(self.wrap(self.p(a), _MUL) for a in den)
            dprec = _MUL if len(den) > 1 else self.p(den[0])[1]
            if dprec > _ATOM:
                dtext = f"({dtext})"
            text = f"{self.wrap((text, _MUL), _MUL)}{self.lang.div}{dtext}"
        if sign:
            return f"-{text}", _UNARY
        return text, _MUL

    def pow(self, e):
        base, ex = e.args
        if ex.is_Number:
            x = float(ex)
            if x == int(x) and abs(x) <= 8:
                k = int(abs(x))
                b = self.wrap(self.p(base), _ATOM)
                prod = self.lang.mul.join([b] * k)
                if x > 0:
                    return prod, (_MUL if k > 1 else _ATOM)
                return f"1.0{self.lang.div}{prod if k == 1 else '(' + prod + ')'}", _MUL
            lang = self._lang_for(e)
            if x == 0.5:
                return lang.call(lang.functions["sqrt"], self.p(base)[0]), _ATOM
            if x == -0.5:
                return f"1.0{self.lang.div}{lang.call(lang.functions['sqrt'], self.p(base)[0])}", _MUL
        b, x = self.p(base), self.p(ex)
        lang = self._lang_for(e)
        if lang.power in ("pow", "kv_pow"):
            return f"{lang.power}({b[0]}, {x[0]})", _ATOM
        return f"{self.wrap(b, _ATOM)}{self.lang.power}{self.wrap(x, _ATOM)}", _POW


def _split_sign(t):
    """(negative?, -t) for a term whose numeric coefficient is negative."""
    if not t.free_symbols:
        return (True, -t) if float(t) < 0 else (False, t)
    if isinstance(t, se.Mul):
        value = 1.0
        for a in t.args:
            if not a.free_symbols:
                value *= float(a)
        if value < 0:
            return True, -t
    return False, t


def _sort_key(e):
    return str(e)


def to_source(expr, lang: Language, symbols, *, scalar_lang: Language | None = None, is_vector=None) -> str:
    """*expr* as source text of *lang*; *symbols* maps a Symbol to its spelling.

    For vector code (GCC vector extensions), *is_vector* tells which
    subexpressions hold vector data; function calls on the others are
    printed in *scalar_lang*.
    """
    return _Printer(lang, symbols, scalar_lang, is_vector)(expr)


def count_ops(expr) -> dict:
    """Floating-point operations of one expression as the printers emit it:
    ``{"add": …, "mul": …, "div": …, "fun": …}`` (subtraction counts as add,
    negation is free, x**k counts k − 1 multiplications)."""
    ops = {"add": 0, "mul": 0, "div": 0, "fun": 0}
    stack = [expr]
    while stack:
        e = stack.pop()
        if not e.free_symbols or isinstance(e, se.Symbol):
            continue
        if isinstance(e, se.Add):
            ops["add"] += len(e.args) - 1
            stack.extend(e.args)
        elif isinstance(e, se.Mul):
            var = [a for a in e.args if a.free_symbols]
            const = [a for a in e.args if not a.free_symbols]
            c = 1.0
            for a in const:
                c *= float(a)
            factors = len(var) + (1 if abs(c) != 1.0 else 0)
            dens = sum(1 for a in var if isinstance(a, se.Pow) and a.args[1].is_Number and float(a.args[1]) < 0)
            ops["mul"] += max(factors - 1 - dens, 0)
            ops["div"] += 1 if dens else 0
            ops["mul"] += max(dens - 1, 0)
            for a in var:
                if isinstance(a, se.Pow) and a.args[1].is_Number and float(a.args[1]) < 0:
                    stack.append(se.Pow(a.args[0], -a.args[1]))
                else:
                    stack.append(a)
        elif isinstance(e, se.Pow):
            base, ex = e.args
            if ex.is_Number and float(ex) == int(float(ex)) and abs(float(ex)) <= 8:
                k = int(abs(float(ex)))
                ops["mul"] += k - 1
                if float(ex) < 0:
                    ops["div"] += 1
            else:
                ops["fun"] += 1
            stack.append(base)
        else:
            ops["fun"] += 1
            stack.extend(e.args)
    return ops
