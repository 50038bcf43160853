"""The symbolic model's SymPy view (krondyn.derive): entries converted on first read,
whole-matrix SymPy operations, and the values against the textbook closed form of the
planar 2R arm (Spong, Hutchinson & Vidyasagar 2006, §7.4.1: M11 = m1 lc1² + m2 (l1² + lc2²
+ 2 l1 lc2 cos q2) + I1 + I2, M12 = m2 (lc2² + l1 lc2 cos q2) + I2, M22 = m2 lc2² + I2,
g = ((m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2), m2 lc2 g cos(q1 + q2)))."""
import warnings

import numpy as np
import pytest
import sympy as sp

import krondyn
from krondyn.symbolic.model import SymbolicMatrix


def _is_zero(e):
    """e == 0 as a polynomial in sin q_i, cos q_i (angle sums expanded, sin² = 1 − cos²)."""
    e = sp.expand(sp.expand_trig(e))
    q = sorted((s for s in e.free_symbols if s.name.startswith("q")), key=str)
    e = sp.expand(e.subs({sp.sin(x)**2: 1 - sp.cos(x)**2 for x in q}))
    return e == 0


@pytest.fixture(scope="module")
def planar():
    return krondyn.derive(krondyn.load("planar2r"))


def _textbook(model):
    m1, m2, l1, l2, w, g = sp.symbols("m1 m2 l1 l2 w g")
    q1, q2 = sp.symbols("q1 q2")
    lc1, lc2 = l1 / 2, l2 / 2
    I1, I2 = m1 * (l1**2 + w**2) / 12, m2 * (l2**2 + w**2) / 12    # about z, from the file's comment
    M = sp.Matrix([[m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + I1 + I2,
                    m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2],
                   [0, m2 * lc2**2 + I2]])
    M[1, 0] = M[0, 1]
    gv = sp.Matrix([(m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2),
                    m2 * lc2 * g * sp.cos(q1 + q2)])
    return M, gv


def test_entries_are_converted_on_first_read_and_match_the_textbook(planar):
    M, g = planar.M, planar.g
    assert isinstance(M, SymbolicMatrix) and M.shape == (2, 2) and len(M) == 4
    assert M._entries == {}                                        # nothing converted yet
    ref_M, ref_g = _textbook(planar)
    assert _is_zero(M[0, 1] - ref_M[0, 1])
    assert set(M._entries) == {(0, 1)}                             # only the entry read
    assert M[0, 1] is M[0, 1] and M[1] is M[0, 1] and M[-2, -1] is M[0, 1]
    for i in range(2):
        assert _is_zero(g[i] - ref_g[i])
        for j in range(2):
            assert _is_zero(M[i, j] - ref_M[i, j])
    with pytest.raises(IndexError):
        M[2, 0]


def test_whole_matrix_operations_convert_once(planar):
    M, ref = planar.M, _textbook(planar)[0]
    full = M.as_sympy()
    assert isinstance(full, sp.ImmutableMatrix) and M.as_sympy() is full
    assert all(_is_zero(e) for e in M - ref)                     # SymbolicMatrix - Matrix
    assert all(_is_zero(e) for e in ref - M)                     # Matrix - SymbolicMatrix
    assert M.T == M and M == full and sp.Matrix(M).shape == (2, 2)
    assert (M * planar.g).shape == (2, 1) and M[:, 0].shape == (2, 1)
    assert sp.sympify(M) is M.as_sympy()
    assert sp.latex(M) == sp.latex(full)
    assert {str(s) for s in M.free_symbols} == {"m1", "m2", "l1", "l2", "w", "q1", "q2"}
    assert M.se.shape == (2, 2)                                    # the SymEngine matrix itself


def test_numeric_values_of_the_view_agree_with_the_compiled_model(planar):
    robot = krondyn.load("planar2r")
    model = krondyn.compile(robot, "numpy", cache=False)
    q = np.array([0.4, -1.1])
    values = {sp.Symbol(k): v for k, v in robot.values.items()}
    values.update({sp.Symbol("q1"): q[0], sp.Symbol("q2"): q[1]})
    M = np.array(planar.M.subs(values).evalf(), dtype=float)
    np.testing.assert_allclose(M, model.M(q), rtol=1e-13)


def test_derive_of_70_symbolic_parameters_does_not_convert():
    """The 7-DOF arm with all 70 inertial parameters symbolic: derive, then m.M, m.C,
    convert nothing (benchmarks/derive_api.py times it); one entry converts alone."""
    from krondyn.codegen.prepare import prepare
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = prepare(krondyn.load("panda"), "inertial").robot
    m = krondyn.derive(robot)
    M, C = m.M, m.C
    assert M._full is None and C._full is None and not M._entries and not C._entries
    e = M[6, 6]
    assert set(M._entries) == {(6, 6)} and M._full is None
    # M77 of the Panda: the last link's own I7zz term plus its rotor-free terms; I7zz enters linearly
    assert sp.diff(e, sp.Symbol("I7zz")) == 1
