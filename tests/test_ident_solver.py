"""The interior point's Newton step keeps its precision on the ill-conditioned systems that
noise-free logs give (t ≥ 1e7, normal matrix condition number ~1e18), checked against the same
system solved in 60-digit arithmetic (mpmath)."""
import mpmath
import numpy as np
import pytest

from krondyn.ident.identify import _newton_step


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_newton_step_matches_a_60_digit_solve_on_an_ill_conditioned_system(seed):
    rng = np.random.default_rng(seed)
    m, p = 12, 9
    U, _ = np.linalg.qr(rng.standard_normal((m, p)))
    V, _ = np.linalg.qr(rng.standard_normal((p, p)))
    A = 1e4 * (U * np.logspace(0, -9, p)) @ V.T               # singular values 1e4 … 1e-5
    r = rng.standard_normal(m)
    D = 1e-10 * rng.uniform(0.5, 2.0, p)
    G = rng.standard_normal((p, 3))
    Hb = 1e-8 * G @ G.T                                         # a rank-3 barrier Hessian
    gd = 1e-6 * rng.standard_normal(p)
    step = _newton_step(A, r, D, gd, Hb)
    mpmath.mp.dps = 60
    Am, rm = mpmath.matrix(A.tolist()), mpmath.matrix(r.tolist())
    H = Am.T * Am + mpmath.matrix(Hb.tolist()) + mpmath.diag(D.tolist())
    exact = -mpmath.lu_solve(H, Am.T * rm + mpmath.matrix(gd.tolist()))
    exact = np.array([float(v) for v in exact])
    cond = np.linalg.cond(A.T @ A + Hb + np.diag(D))
    assert cond > 1e15                                          # beyond what the normal matrix holds
    assert np.abs(step - exact).max() <= 1e-6 * np.abs(exact).max()


def test_newton_step_refuses_a_factor_that_is_not_positive_definite():
    A, r = np.eye(2), np.ones(2)
    assert _newton_step(A, r, np.array([1.0, -2.0]), np.zeros(2), np.zeros((2, 2))) is None
