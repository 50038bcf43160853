"""Targeted simplification for readable closed forms of small arms.

Whole-model ``simplify`` is impractical past 3 DOF. Each entry of M, C, g is a
polynomial in the sines and cosines of the joint angles (revolute joints)
with coefficients in the parameters, q̇ and prismatic joint variables. This
module writes it in its *Fourier form*: a sum of parameter polynomials times
sin(k·q) or cos(k·q) for integer vectors k — e.g. cos(2 q2 + q3). The form is
canonical, so sin² + cos² = 1 and angle-sum identities are applied
completely, and it is fast: each distinct trigonometric monomial is converted
once (products to sums, SymPy's ``TR8``) and cached. The result equals the
input; ``tests/test_simplify.py`` checks that numerically.

Bounded work (``docs/security.md``): an entry whose expansion would have more
than :data:`MAX_TERMS` terms (:func:`expansion_terms`, computed before
expanding) and a matrix that takes longer than *budget* seconds
(default :data:`MAX_SECONDS`) raise :class:`~krondyn.errors.LimitError`.
"""
from __future__ import annotations

import math

import sympy as sp
from sympy.simplify.fu import TR8

from ..errors import LimitError

__all__ = ["simplify_entry", "simplify_matrix", "expansion_terms", "MAX_TERMS", "MAX_SECONDS"]

#: most terms the expansion of one entry may have (PUMA 560's largest has about 4000)
MAX_TERMS = 100_000
#: default time budget of :func:`simplify_matrix`, seconds (PUMA 560: about 100 s)
MAX_SECONDS = 1200.0

_CACHE: dict = {}


def _fourier(trig: sp.Expr) -> dict:
    """A trig monomial as {sin/cos atom (or 1): rational coefficient}."""
    if trig not in _CACHE:
        out: dict = {}
        for term in sp.Add.make_args(sp.expand(TR8(trig))):
            coeff, rest = term.as_coeff_Mul()
            out[rest] = out.get(rest, 0) + coeff
        _CACHE[trig] = out
    return _CACHE[trig]


def simplify_entry(expr: sp.Expr, q) -> sp.Expr:
    """Simplify one entry of M, C or g into its Fourier form (module docstring).

    Parameters
    ----------
    expr : sympy.Expr
    q : sequence of sympy.Symbol
        The joint variables whose sines and cosines are combined.

    Examples
    --------
    >>> import sympy as sp
    >>> q1, q2, m = sp.symbols("q1 q2 m")
    >>> simplify_entry(m*sp.sin(q1)**2 + m*sp.cos(q1)**2 + sp.sin(q1)*sp.cos(q2) + sp.cos(q1)*sp.sin(q2), [q1, q2])
    m + sin(q1 + q2)
    """
    if expr.is_Number:
        return expr
    _check_terms(expr)
    expr = sp.expand(expr)
    if any(not a.args[0].is_Symbol for a in expr.atoms(sp.sin, sp.cos)):
        expr = sp.expand(sp.expand_trig(expr))       # angle sums → products of sin q_k, cos q_k
    trig_atoms = sorted({a for a in expr.atoms(sp.sin, sp.cos) if a.args[0] in q}, key=sp.default_sort_key)
    if not trig_atoms:
        return sp.factor_terms(expr)
    gens = [sp.Dummy() for _ in trig_atoms]
    poly = sp.Poly(expr.xreplace(dict(zip(trig_atoms, gens))), *gens)
    atoms: dict = {}
    for monom, coeff in poly.terms():
        trig = sp.Mul(*[a**e for a, e in zip(trig_atoms, monom)])
        for atom, k in _fourier(trig).items():
            atoms[atom] = atoms.get(atom, 0) + k * coeff
    terms = []
    for atom in sorted(atoms, key=sp.default_sort_key):
        coeff = sp.expand(atoms[atom])
        if coeff != 0:
            terms.append(sp.factor_terms(coeff) * atom)
    return sp.Add(*terms)


def simplify_matrix(m: sp.MatrixBase, q, *, budget: float | None = MAX_SECONDS,
                    progress=None) -> sp.ImmutableMatrix:
    """:func:`simplify_entry` applied to every entry (symmetric M: each pair once).

    *progress*, if given, is called as ``progress(done, total)`` before each entry
    (the CLI shows it as ``simplifying M 40%`` on a terminal).

    Raises :class:`~krondyn.errors.LimitError` if an entry is too big to
    expand (:data:`MAX_TERMS`) or the entries take longer than *budget*
    seconds in all (None: no time limit).
    """
    import time

    rows, cols = m.shape
    for e in m:
        _check_terms(e)
    t0 = time.monotonic()
    out = [[None] * cols for _ in range(rows)]
    symmetric = rows == cols and rows > 1 and m.is_symmetric(simplify=False)
    total, done = (rows * (rows + 1) // 2 if symmetric else rows * cols), 0
    for i in range(rows):
        for j in range(cols):
            if progress is not None and not (symmetric and j < i):
                progress(done, total)
                done += 1
            if budget is not None and time.monotonic() - t0 > budget:
                raise LimitError(f"simplification: over its time budget of {budget:g} s at entry "
                                 f"[{i + 1},{j + 1}] of {rows}x{cols} (see docs/security.md)")
            out[i][j] = out[j][i] if symmetric and j < i else simplify_entry(m[i, j], q)
    return sp.ImmutableMatrix(out)


def _check_terms(expr, what: str = "simplification") -> None:
    terms = expansion_terms(expr, MAX_TERMS)
    if terms > MAX_TERMS:
        raise LimitError(f"{what}: an entry would expand to more than {MAX_TERMS} terms "
                         "(symbolic parameters of high degree?); see docs/security.md")


def expansion_terms(expr, limit: float = math.inf) -> float:
    """An upper bound on the number of terms of ``expand(expr)`` (SymPy or SymEngine).

    Sums add, products multiply, a power (sum)**k counts the monomials of
    degree k in the sum's terms, functions count as one term; shared
    subexpressions are visited once. The count stops growing past *limit*
    (it then returns a value > *limit*), so that the estimate itself stays cheap.

    >>> import sympy as sp
    >>> a, b, c = sp.symbols("a b c")
    >>> expansion_terms((a + b) * (a + c)), expansion_terms((a + b + c)**2)
    (4, 6)
    """
    memo: dict = {}

    def terms(e):
        key = e
        hit = memo.get(key)
        if hit is not None:
            return hit
        if e.is_Add:
            out = 0
            for a in e.args:
                out += terms(a)
                if out > limit:
                    break
        elif e.is_Mul:
            out = 1
            for a in e.args:
                out *= terms(a)
                if out > limit:
                    break
        elif e.is_Pow:
            base, exp = e.args
            t = terms(base)
            if exp.is_Integer and int(exp) > 0 and t > 1:
                k = int(exp)
                out = math.comb(int(min(t, limit + 1)) + k - 1, k) if k < 10_000 else math.inf
            else:
                out = t if t <= 1 else t   # negative / fractional powers are not expanded
        else:
            out = 1
        out = min(out, limit + 1) if limit != math.inf else out
        memo[key] = out
        return out

    import sys
    old = sys.getrecursionlimit()
    try:
        sys.setrecursionlimit(max(old, 20000))
        return terms(expr)
    finally:
        sys.setrecursionlimit(old)
