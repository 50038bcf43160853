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
"""
from __future__ import annotations

import sympy as sp
from sympy.simplify.fu import TR8

__all__ = ["simplify_entry", "simplify_matrix"]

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


def simplify_matrix(m: sp.MatrixBase, q) -> sp.ImmutableMatrix:
    """:func:`simplify_entry` applied to every entry (symmetric M: each pair once)."""
    rows, cols = m.shape
    out = [[None] * cols for _ in range(rows)]
    symmetric = rows == cols and rows > 1 and m.is_symmetric(simplify=False)
    for i in range(rows):
        for j in range(cols):
            out[i][j] = out[j][i] if symmetric and j < i else simplify_entry(m[i, j], q)
    return sp.ImmutableMatrix(out)
