"""A whitelist parser for the expressions in robot files.

Text from a file is never handed to ``eval``, ``exec``, ``sympify`` or
``parse_expr``: those execute code. This module parses the text with
:func:`ast.parse` and builds a SymEngine expression from an explicit whitelist
of node types: numbers, names, ``+ - * / **``, unary minus/plus, parentheses,
the constant ``pi`` and the functions ``sqrt``, ``sin``, ``cos``.

>>> parse_expression("l0 - r0")
l0 - r0
>>> parse_expression("-pi/2")
(-1/2)*pi
>>> parse_expression("__import__('os')")
Traceback (most recent call last):
...
krondyn.errors.ExpressionError: function '__import__' is not allowed (allowed: cos, sin, sqrt)
"""
from __future__ import annotations

import ast
import math
import re

import symengine as se

from ..errors import ExpressionError, KrondynError

__all__ = ["ExpressionError", "parse_expression", "to_expression", "NAME_RE", "RESERVED",
           "MAX_NODES", "MAX_DEGREE", "MAX_RATIONAL_BITS"]

#: A valid parameter name: a letter, then letters, digits or underscores.
NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
#: Names a robot file may not use for parameters: the joint variables and the
#: whitelisted constants and functions.
RESERVED_RE = re.compile(r"^(q|qd|qdd|tau)[0-9]+$")
RESERVED = frozenset({"pi", "sqrt", "sin", "cos", "t", "E", "I", "oo", "nan", "zoo"})

_FUNCTIONS = {"sqrt": se.sqrt, "sin": se.sin, "cos": se.cos}
_MAX_LENGTH = 2000
_MAX_DEPTH = 60
_MAX_EXPONENT = 64
_MAX_INT_DIGITS = 60
#: most bits of the numerator or denominator of an exact rational number built while parsing:
#: ``((1/3)**64)**64`` has 6493 and is refused before it is computed (one more power of 64
#: would take GMP seconds and gigabytes); every float is below 2**1024
MAX_RATIONAL_BITS = 4096
#: most nodes in the expression built from one field (after SymEngine's own simplification)
MAX_NODES = 400
#: highest polynomial degree of one field's expression, counting powers of
#: symbolic bases: ``((a+b)**64)**64`` has degree 4096 and is refused; ``m*l**2/12`` has 3
MAX_DEGREE = 64


def valid_name(name: str) -> bool:
    """True if *name* may name a robot parameter."""
    return bool(NAME_RE.match(name)) and name not in RESERVED and not RESERVED_RE.match(name)


def parse_expression(text: str) -> se.Basic:
    """Parse *text* into a SymEngine expression using only whitelisted syntax.

    Parameters
    ----------
    text : str
        For example ``"l0 - r0"``, ``"-pi/2"``, ``"m3*r2**2 + I3zz"``.

    Returns
    -------
    symengine.Basic

    Raises
    ------
    ExpressionError
        On any syntax outside the whitelist, an invalid name, a non-finite
        number, an exponent larger than 64 in magnitude or nesting deeper
        than 60 levels.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression string, got {type(text).__name__}")
    if len(text) > _MAX_LENGTH:
        raise ExpressionError(f"expression longer than {_MAX_LENGTH} characters")
    if not text.strip():
        raise ExpressionError("empty expression")
    if not text.isascii():
        bad = next(ch for ch in text if not ch.isascii())
        raise ExpressionError(f"non-ASCII character {bad!r} (U+{ord(bad):04X}): an expression is written in "
                              "ASCII (digits 0-9, names of letters A-Z, a-z, digits and _)")
    depth = _nesting(text)
    if depth > _MAX_DEPTH:
        raise ExpressionError(f"expression nested deeper than {_MAX_DEPTH} levels")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        msg = exc.msg if isinstance(exc, SyntaxError) else type(exc).__name__
        raise ExpressionError(f"not a valid expression ({msg}): {_short(text)!r}") from None
    try:
        expr = _build(tree.body, 0)
    except RecursionError:
        raise ExpressionError(f"expression nested deeper than {_MAX_DEPTH} levels") from None
    check_size(expr)
    return expr


def check_size(expr: se.Basic) -> None:
    """Refuse an expression with more than :data:`MAX_NODES` nodes or a polynomial
    degree above :data:`MAX_DEGREE` (the work of expanding it later grows with both).

    >>> check_size(parse_expression("(a + b)**3"))
    >>> check_size(se.Symbol("a")**60 * se.Symbol("b")**10)
    Traceback (most recent call last):
    ...
    krondyn.errors.ExpressionError: expression of polynomial degree 70, more than 64 (see docs/security.md)
    """
    nodes = 0
    stack = [expr]
    while stack:
        e = stack.pop()
        nodes += 1
        if nodes > MAX_NODES:
            raise ExpressionError(f"expression with more than {MAX_NODES} nodes (see docs/security.md)")
        stack.extend(e.args)
    deg = _degree(expr)
    if deg > MAX_DEGREE:
        shown = f"{deg:.0f}" if deg < 1e15 else "> 1e15"
        raise ExpressionError(f"expression of polynomial degree {shown}, more than {MAX_DEGREE} "
                              "(see docs/security.md)")


def _degree(e: se.Basic) -> float:
    """The total degree of *e* as a polynomial in its symbols (a function counts as its argument's
    degree, at least 1; a constant has degree 0)."""
    if not e.free_symbols:
        return 0.0
    if isinstance(e, se.Symbol):
        return 1.0
    if isinstance(e, se.Add):
        return max(_degree(a) for a in e.args)
    if isinstance(e, se.Mul):
        return sum(_degree(a) for a in e.args)
    if isinstance(e, se.Pow):
        base, exp = e.args
        if exp.free_symbols:  # pragma: no cover - the parser wants numeric exponents
            return math.inf
        return _degree(base) * abs(float(exp))
    return max([1.0] + [_degree(a) for a in e.args])


def to_expression(value) -> se.Basic:
    """Turn a YAML scalar (int, float or expression string) into an expression."""
    if isinstance(value, bool) or value is None:
        raise ExpressionError(f"expected a number or an expression, got {value!r}")
    if isinstance(value, int):
        if abs(value) >= 10**_MAX_INT_DIGITS:
            raise ExpressionError("integer too large")
        return se.Integer(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ExpressionError(f"non-finite number {value!r}")
        return se.RealDouble(value)
    if isinstance(value, str):
        return parse_expression(value)
    raise ExpressionError(f"expected a number or an expression, got a {type(value).__name__}")


def _nesting(text: str) -> int:
    depth = best = 0
    for ch in text:
        if ch in "([{":
            depth += 1
            best = max(best, depth)
        elif ch in ")]}":
            depth -= 1
    return best


def _short(text: str) -> str:
    return text if len(text) <= 60 else text[:57] + "..."


def _build(node: ast.AST, depth: int) -> se.Basic:
    if depth > _MAX_DEPTH:
        raise ExpressionError(f"expression nested deeper than {_MAX_DEPTH} levels")
    if isinstance(node, ast.Constant):
        return to_expression(node.value) if not isinstance(node.value, str) else _reject("a string literal")
    if isinstance(node, ast.Name):
        if node.id == "pi":
            return se.pi
        if node.id in _FUNCTIONS:
            raise ExpressionError(f"function '{node.id}' used without an argument")
        if not valid_name(node.id):
            raise ExpressionError(f"invalid or reserved name {node.id!r}")
        return se.Symbol(node.id)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        operand = _build(node.operand, depth + 1)
        return -operand if isinstance(node.op, ast.USub) else operand
    if isinstance(node, ast.BinOp):
        left = _build(node.left, depth + 1)
        right = _build(node.right, depth + 1)
        op = node.op
        if isinstance(op, ast.Add):
            return _finite(left + right)
        if isinstance(op, ast.Sub):
            return _finite(left - right)
        if isinstance(op, ast.Mult):
            return _finite(left * right)
        if isinstance(op, ast.Div):
            if right == 0:
                raise ExpressionError("division by zero")
            return _finite(left / right)
        if isinstance(op, ast.Pow):
            if not right.is_Number:
                raise ExpressionError("an exponent must be a number")
            if abs(float(right)) > _MAX_EXPONENT:
                raise ExpressionError(f"exponent {right} larger than {_MAX_EXPONENT} in magnitude")
            if left == 0 and float(right) < 0:
                raise ExpressionError("division by zero")
            _check_power_bits(left, right)
            return _finite(left**right)
        return _reject(f"the operator {type(op).__name__}")
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            return _reject("calling anything but cos, sin, sqrt")
        if node.func.id not in _FUNCTIONS:
            name = node.func.id
            raise ExpressionError(
                f"function '{name}' is not allowed (allowed: {', '.join(sorted(_FUNCTIONS))})")
        if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise ExpressionError(f"{node.func.id}() takes exactly one argument")
        arg = _build(node.args[0], depth + 1)
        if node.func.id == "sqrt" and arg.is_Number and float(arg) < 0:
            raise ExpressionError("square root of a negative number")
        return _finite(_FUNCTIONS[node.func.id](arg))
    names = {"Attribute": "attribute access", "Subscript": "indexing", "Lambda": "lambda",
             "Compare": "comparison", "BoolOp": "and/or", "IfExp": "if-else", "List": "a list",
             "Tuple": "a tuple", "Dict": "a dict", "Set": "a set", "Starred": "unpacking"}
    return _reject(names.get(type(node).__name__, f"the syntax {type(node).__name__}"))


def _bits(expr: se.Basic) -> int:
    """The larger bit length of the numerator and denominator of the exact rational
    coefficients in *expr* (0 for floats and symbols)."""
    best = 0
    stack = [expr]
    while stack:
        e = stack.pop()
        if isinstance(e, (se.Integer, se.Rational)):
            p, q = e.get_num_den() if isinstance(e, se.Rational) else (e, se.Integer(1))
            best = max(best, int(p).bit_length(), int(q).bit_length())
        else:
            stack.extend(e.args)
    return best


def _check_power_bits(base: se.Basic, exponent: se.Basic) -> None:
    """Refuse base**exponent when the exact rationals of the result would exceed
    :data:`MAX_RATIONAL_BITS` bits, before SymEngine computes them."""
    if not isinstance(exponent, (se.Integer, se.Rational)):
        return
    p, q = exponent.get_num_den() if isinstance(exponent, se.Rational) else (exponent, se.Integer(1))
    bits = _bits(base) * abs(int(p))
    if bits > MAX_RATIONAL_BITS:
        raise ExpressionError(f"exact number of about {bits} bits (more than {MAX_RATIONAL_BITS}; "
                              "see docs/security.md): write it as a decimal number")


def _finite(expr: se.Basic) -> se.Basic:
    bits = _bits(expr)
    if bits > MAX_RATIONAL_BITS:
        raise ExpressionError(f"exact number of {bits} bits (more than {MAX_RATIONAL_BITS}; "
                              "see docs/security.md): write it as a decimal number")
    if expr.is_Number:
        value = complex(expr)
        if not (math.isfinite(value.real) and value.imag == 0):
            raise ExpressionError(f"non-finite or complex value {_short(str(expr))}")
    return expr


def _reject(what: str):
    raise ExpressionError(f"{what} is not allowed in an expression")
