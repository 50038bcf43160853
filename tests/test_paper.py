"""The paper's Section 5, eqs (56)–(70), entry by entry against krondyn's derivation.

``paper_printed.PRINTED`` holds every entry as printed (misprints included);
each is compared with krondyn's result by reducing the difference to its
canonical Fourier form (``krondyn.symbolic.simplify``) — zero means equal. The entries
that differ must be exactly the misprints listed in docs/errata.md. A second,
independent plain-SymPy derivation (``paper_reference``) must agree with
krondyn everywhere.
"""
import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import krondyn
from krondyn.symbolic.simplify import simplify_entry
from paper_printed import EQUATION, MISPRINTS, PRINTED, Q
from paper_reference import reference

ERRATA = Path(__file__).parents[1] / "docs" / "errata.md"


@pytest.fixture(scope="module")
def derived():
    model = krondyn.derive(krondyn.load("paper-3link"))
    robot = model.robot
    out = {}
    S = model.Mdot - 2 * model.C
    for i in range(3):
        k = i + 1
        out[f"T_0_{k}"] = model.T_0_i[i].as_sympy()
        out[f"R_0_{k}"] = model.R_0_i[i].as_sympy()
        out[f"omega_{k}"] = model.omega_i[i].as_sympy()
        out[f"J_R_{k}"] = model.J_R_i[i].as_sympy()
        out[f"r_C_{k}"] = sp.ImmutableMatrix([e._sympy_() for e in robot.links[i].inertial.com])
        out[f"p_C0_{k}"] = model.p_C0_i[i].as_sympy()
        out[f"J_T0_{k}"] = model.J_T0_i[i].as_sympy()
        for j in range(3):
            out[f"M{k}{j + 1}"] = model.M[i, j]
            out[f"C{k}{j + 1}"] = model.C[i, j]
            out[f"Mdot_minus_2C_{k}{j + 1}"] = S[i, j]
    out["P"] = model.P
    out["g"] = model.g.as_sympy()
    return out


def _equal(a, b) -> bool:
    if isinstance(a, sp.MatrixBase) or isinstance(b, sp.MatrixBase):
        a, b = sp.ImmutableMatrix(a), sp.ImmutableMatrix(b)
        return a.shape == b.shape and all(_equal(x, y) for x, y in zip(a, b))
    return simplify_entry(sp.expand(a - b), Q) == 0


def test_every_printed_entry_is_compared(derived):
    assert set(PRINTED) <= set(derived)


def test_printed_entries_equal_derivation_except_the_listed_misprints(derived):
    wrong = {key for key, printed in PRINTED.items() if not _equal(printed, derived[key])}
    assert wrong == set(MISPRINTS)
    right = set(PRINTED) - wrong
    assert {"M11", "M22", "M23", "C11", "C12", "C31", "g", "P"} <= right


def test_errata_page_lists_every_misprint():
    text = ERRATA.read_text()
    for key in MISPRINTS:
        eq = EQUATION[key]
        assert eq in text, f"{key} {eq} missing from docs/errata.md"
        label = key.replace("Mdot_minus_2C_", "(Mdot - 2C)_")
        assert label in text, f"{label} missing from docs/errata.md"


def test_independent_sympy_derivation_agrees_with_krondyn(derived):
    ref = reference()
    rng = np.random.default_rng(7)
    for key in PRINTED:
        a, b = sp.ImmutableMatrix([derived[key]]), sp.ImmutableMatrix([ref[key]])
        symbols = sorted((a.free_symbols | b.free_symbols), key=str)
        fa, fb = sp.lambdify(symbols, a, "numpy"), sp.lambdify(symbols, b, "numpy")
        for _ in range(3):
            vals = rng.uniform(-2, 2, len(symbols))
            x, y = np.asarray(fa(*vals), dtype=float), np.asarray(fb(*vals), dtype=float)
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12, err_msg=key)


def test_simplified_cli_output_matches_paper_form(capsys):
    from krondyn.cli import main
    assert main(["derive", "paper-3link", "--simplify"]) == 0
    out = capsys.readouterr().out
    m22 = re.search(r"^M\[2,2\] = (.*)$", out, re.M).group(1)
    assert m22 == "I2zz + I3zz + l1**2*m3 + 2*l1*m3*r2*cos(q3) + m2*r1**2 + m3*r2**2"   # eq. (64)
    g2 = re.search(r"^g\[2\] = (.*)$", out, re.M).group(1)
    assert _equal(sp.sympify(g2), PRINTED["g"][1])                                  # eq. (69)
