"""Matrix calculus with the Kronecker product (paper §4, Definitions 1–2,
Theorems 1–2, Lemma 1).

All functions work on SymEngine matrices and return new ones.

>>> import symengine as se
>>> x1, x2 = se.symbols("x1 x2")
>>> D = se.DenseMatrix([[x1 * x2, x1**2]])
>>> matrix_derivative(D, [x1, x2])
[x2, x1, 2*x1, 0]
<BLANKLINE>
"""
from __future__ import annotations

from collections.abc import Sequence

import symengine as se

__all__ = ["kron", "identity", "matrix_derivative", "product_derivative", "time_derivative",
           "column"]


def identity(n: int) -> se.DenseMatrix:
    """The identity matrix 1_n."""
    return se.eye(n)


def column(xs: Sequence) -> se.DenseMatrix:
    """A column vector from a sequence of expressions."""
    return se.DenseMatrix(len(xs), 1, list(xs))


def kron(D: se.DenseMatrix, H: se.DenseMatrix) -> se.DenseMatrix:
    r"""Kronecker product D ⊗ H (paper eq. 30, Definition 1).

    .. math:: \mathbf D\otimes\mathbf H = [d_{ij}\mathbf H] \in \mathbb R^{pr\times qs}

    Parameters
    ----------
    D : matrix, shape (p, q)
    H : matrix, shape (r, s)

    Returns
    -------
    matrix, shape (p r, q s)
    """
    p, q, r, s = D.rows, D.cols, H.rows, H.cols
    out = se.zeros(p * r, q * s)
    for i in range(p):
        for j in range(q):
            d = D[i, j]
            if d == 0:
                continue
            for k in range(r):
                for l in range(s):
                    h = H[k, l]
                    if h != 0:
                        out[i * r + k, j * s + l] = d * h
    return out


def matrix_derivative(D: se.DenseMatrix, x: Sequence) -> se.DenseMatrix:
    r"""Partial derivative of a matrix with respect to a vector (paper eq. 31, Definition 2).

    .. math:: \frac{\partial\mathbf D}{\partial\mathbf x} =
       \Big[\frac{\partial d_{ij}}{\partial\mathbf x}\Big]\in\mathbb R^{p\times qr},
       \qquad \Big(\frac{\partial\mathbf D}{\partial\mathbf x}\Big)_{i,\,(j-1)r+k}
       = \frac{\partial d_{ij}}{\partial x_k}

    Parameters
    ----------
    D : matrix, shape (p, q)
    x : sequence of r symbols

    Returns
    -------
    matrix, shape (p, q r)
    """
    r = len(x)
    out = se.zeros(D.rows, D.cols * r)
    for i in range(D.rows):
        for j in range(D.cols):
            d = D[i, j]
            if d.is_Number:
                continue
            for k, xk in enumerate(x):
                out[i, j * r + k] = d.diff(xk)
    return out


def product_derivative(D: se.DenseMatrix, H: se.DenseMatrix, x: Sequence) -> se.DenseMatrix:
    r"""Derivative of a product by Theorem 1 (paper eq. 32).

    .. math:: \frac{\partial(\mathbf D\mathbf H)}{\partial\mathbf x} =
       \frac{\partial\mathbf D}{\partial\mathbf x}(\mathbf H\otimes\mathbf 1_r)
       + \mathbf D\frac{\partial\mathbf H}{\partial\mathbf x}
    """
    r = len(x)
    return matrix_derivative(D, x) * kron(H, identity(r)) + D * matrix_derivative(H, x)


def time_derivative(D: se.DenseMatrix, x: Sequence, xd: Sequence,
                    dD_dx: se.DenseMatrix | None = None) -> se.DenseMatrix:
    r"""Time derivative of a matrix by Theorem 2 (paper eq. 33).

    .. math:: \dot{\mathbf D} = \frac{\partial\mathbf D}{\partial\mathbf x}(\mathbf 1_r\otimes\dot{\mathbf x})

    *dD_dx* may be given when it is already known.
    """
    r = len(x)
    if dD_dx is None:
        dD_dx = matrix_derivative(D, x)
    return dD_dx * kron(identity(r), column(xd))
