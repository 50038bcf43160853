"""Definitions 1–2, Theorems 1–2 and Lemma 1 (paper eqs 30–33, 47) against NumPy
and hand-derived values."""
import numpy as np
import symengine as se

from krondyn.symbolic.matcalc import column, identity, kron, matrix_derivative, product_derivative, time_derivative


def to_np(m):
    return np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)])


def test_kron_matches_numpy():
    rng = np.random.default_rng(0)
    A, B = rng.normal(size=(2, 3)), rng.normal(size=(3, 2))
    K = kron(se.DenseMatrix(A.tolist()), se.DenseMatrix(B.tolist()))
    np.testing.assert_allclose(to_np(K), np.kron(A, B), rtol=1e-15)


def test_definition_2_layout():
    x1, x2 = se.symbols("x1 x2")
    D = se.DenseMatrix([[x1 * x2, x1**2], [se.sin(x2), 3]])
    dD = matrix_derivative(D, [x1, x2])
    expected = [[x2, x1, 2 * x1, 0], [0, se.cos(x2), 0, 0]]
    assert all(se.expand(dD[i, j] - expected[i][j]) == 0 for i in range(2) for j in range(4))


def test_theorem_1_product_rule():
    x = se.symbols("x1 x2 x3")
    D = se.DenseMatrix([[x[0] * x[1], se.sin(x[2])], [x[2], x[0] ** 2]])
    H = se.DenseMatrix([[se.cos(x[0]), x[1]], [x[1] * x[2], 1]])
    lhs = matrix_derivative(D * H, x)
    rhs = product_derivative(D, H, x)
    assert all(se.expand(lhs[i, j] - rhs[i, j]) == 0 for i in range(lhs.rows) for j in range(lhs.cols))


def test_theorem_2_time_derivative():
    t = se.Symbol("t")
    x = [se.sin(t), t**2]
    xs = se.symbols("y1 y2")
    D = se.DenseMatrix([[xs[0] * xs[1], xs[0] ** 3]])
    xd = [se.cos(t), 2 * t]
    Ddot = time_derivative(D, xs, xd).subs(dict(zip(xs, x)))
    direct = D.subs(dict(zip(xs, x))).diff(t)
    assert all(se.expand(Ddot[0, j] - direct[0, j]) == 0 for j in range(2))


def test_lemma_1():
    x = se.symbols("x1:4")
    v = column(x)
    lhs = kron(identity(3), v) * v
    rhs = kron(v, identity(3)) * v
    assert all(se.expand(lhs[i, 0] - rhs[i, 0]) == 0 for i in range(9))
