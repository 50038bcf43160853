r"""Rotations and rigid motions as numbers: SO(3) and SE(3) exponentials, logarithms and
Jacobians, and unit quaternions (x, y, z, w) — NumPy, vectorised over leading axes.

Every function takes arrays whose *last* axis (or last two, for matrices) is the object
and any number of leading batch axes: ``so3_exp(w)`` with ``w`` of shape (3,) or (N, 3)
returns (3, 3) or (N, 3, 3).

Conventions (Pinocchio's, ``docs/conventions.md``, "Floating bases"):

* a quaternion is stored **x, y, z, w** (scalar last); :func:`quat_to_matrix` of
  :math:`(\sin\tfrac\theta2\,u,\ \cos\tfrac\theta2)` is the rotation by θ about the unit axis u;
* a twist (an element of se(3)) is ``[v, ω]``, linear part first, as Pinocchio's ``Motion``;
  :func:`se3_exp` of it is the rigid motion :math:`(R, p)` with :math:`R = \exp(\hat\omega)`,
  :math:`p = V(\omega)\,v` (Pinocchio's ``exp6``);
* the Jacobians are *right* Jacobians: :math:`\exp(\xi + \delta) \approx \exp(\xi)\exp(J_r(\xi)\,\delta)`
  (Pinocchio's ``Jexp3`` and ``Jexp6``).

Numerics: every coefficient that is 0/0 at the identity is evaluated without cancellation —
:math:`\sin\theta/\theta` and :math:`(1-\cos\theta)/\theta^2 = \tfrac12(\sin(\theta/2)/(\theta/2))^2` through
``numpy.sinc``, the others by their Taylor series below :data:`SERIES_BELOW` (0.5) rad — so small angles
give no NaN and no loss of digits. Logarithms go through the quaternion (:func:`matrix_to_quat`
is Shepperd's method, stable at every angle) and ``atan2``, so rotations near π keep their
digits too; the logarithm's angle is in [0, π].

>>> import numpy as np
>>> w = np.array([0.0, 0.0, np.pi / 2])
>>> np.round(so3_exp(w), 12) + 0.0
array([[ 0., -1.,  0.],
       [ 1.,  0.,  0.],
       [ 0.,  0.,  1.]])
>>> np.allclose(so3_log(so3_exp(w)), w)
True
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["skew", "quat_multiply", "quat_conjugate", "quat_to_matrix", "matrix_to_quat", "quat_exp", "quat_log",
           "so3_exp", "so3_log", "so3_right_jacobian", "se3_exp", "se3_log", "se3_right_jacobian",
           "se3_adjoint", "SERIES_BELOW"]

#: below this angle (rad) the coefficients (θ − sin θ)/θ³, (1 − (θ/2)cot(θ/2))/θ², … are their
#: Taylor series (8 terms: truncation below 1e-19 there); above it the closed forms lose < 1e-15
SERIES_BELOW = 0.5
_TERMS = 8
#: |B_2n| for n = 1..8 (Bernoulli numbers), for the series of (1 − (θ/2)cot(θ/2))/θ²
_BERNOULLI = (1 / 6, 1 / 30, 1 / 42, 1 / 30, 5 / 66, 691 / 2730, 7 / 6, 3617 / 510)


def _arr(x, last: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] != last:
        raise ValueError(f"{name}: expected shape ({last},) or (..., {last}), got {a.shape}")
    return a


def skew(w) -> np.ndarray:
    r"""The cross-product matrix :math:`\hat w`, :math:`\hat w\,x = w \times x`.

    Parameters
    ----------
    w : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    w = _arr(w, 3, "w")
    x, y, z = w[..., 0], w[..., 1], w[..., 2]
    o = np.zeros_like(x)
    return np.stack([np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2)


def _theta(w) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", w, w))


def _series(theta, closed, coefficients):
    """``closed(θ)`` where θ ≥ SERIES_BELOW, else Σ_k c_k θ^(2k) (both evaluated safely)."""
    t2 = theta * theta
    small = theta < SERIES_BELOW
    series = np.zeros_like(theta)
    for c in reversed(coefficients):
        series = series * t2 + c
    safe = np.where(small, 1.0, theta)
    with np.errstate(all="ignore"):
        big = closed(safe)
    return np.where(small, series, big)


def _a(theta):        # sin θ / θ
    return np.sinc(theta / np.pi)


def _b(theta):        # (1 − cos θ) / θ² = ½ (sin(θ/2) / (θ/2))²
    return 0.5 * np.sinc(theta / (2 * np.pi)) ** 2


_F = math.factorial
#: Σ_k c_k θ^(2k) of each coefficient: (θ − sin θ)/θ³ = Σ (−1)^k/(2k+3)!;
#: (1 − (θ/2)cot(θ/2))/θ² = Σ |B_(2k+2)|/(2k+2)!; (θ² + 2cos θ − 2)/(2θ⁴) = Σ (−1)^k/(2k+4)!;
#: (2θ − 3 sin θ + θ cos θ)/(2θ⁵) = Σ (−1)^k (k+1)/(2k+5)!
_C_SERIES = tuple((-1) ** k / _F(2 * k + 3) for k in range(_TERMS))
_D_SERIES = tuple(_BERNOULLI[k] / _F(2 * k + 2) for k in range(_TERMS))
_E_SERIES = tuple((-1) ** k / _F(2 * k + 4) for k in range(_TERMS))
_F_SERIES = tuple((-1) ** k * (k + 1) / _F(2 * k + 5) for k in range(_TERMS))


def _c(theta):        # (θ − sin θ) / θ³
    return _series(theta, lambda t: (t - np.sin(t)) / t ** 3, _C_SERIES)


def _d(theta):        # (1 − (θ/2) cot(θ/2)) / θ², the ω̂² coefficient of V⁻¹ and J_r⁻¹
    return _series(theta, lambda t: (1 - (t / 2) * np.cos(t / 2) / np.sin(t / 2)) / t ** 2, _D_SERIES)


def _e(theta):        # (θ² + 2 cos θ − 2) / (2 θ⁴)
    return _series(theta, lambda t: (t * t + 2 * np.cos(t) - 2) / (2 * t ** 4), _E_SERIES)


def _f(theta):        # (2θ − 3 sin θ + θ cos θ) / (2 θ⁵)
    return _series(theta, lambda t: (2 * t - 3 * np.sin(t) + t * np.cos(t)) / (2 * t ** 5), _F_SERIES)


# --- quaternions (x, y, z, w) ------------------------------------------------------------------

def quat_multiply(a, b) -> np.ndarray:
    r"""The Hamilton product :math:`a \otimes b` (x, y, z, w): the rotation of *a* then, in its
    frame, of *b* (``quat_to_matrix(quat_multiply(a, b)) == quat_to_matrix(a) @ quat_to_matrix(b)``).

    Parameters
    ----------
    a, b : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 4)
    """
    a, b = _arr(a, 4, "a"), _arr(b, 4, "b")
    av, aw = a[..., :3], a[..., 3:]
    bv, bw = b[..., :3], b[..., 3:]
    v = aw * bv + bw * av + np.cross(av, bv)
    w = aw * bw - np.einsum("...i,...i->...", av, bv)[..., None]
    return np.concatenate([v, w], -1)


def quat_conjugate(q) -> np.ndarray:
    """(−x, −y, −z, w): the inverse rotation of a unit quaternion."""
    q = _arr(q, 4, "q")
    return np.concatenate([-q[..., :3], q[..., 3:]], -1)


def quat_to_matrix(q) -> np.ndarray:
    """The rotation matrix of a unit quaternion (x, y, z, w).

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    q = _arr(q, 4, "q")
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return np.stack([np.stack(r, -1) for r in rows], -2)


def matrix_to_quat(R) -> np.ndarray:
    """The unit quaternion (x, y, z, w), w ≥ 0, of a rotation matrix (Shepperd's method: the
    largest of 1 + tr R and 1 + 2 R_kk − tr R is the one square root taken, so every angle,
    π included, keeps its digits).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)

    Returns
    -------
    ndarray, shape (..., 4)
    """
    R = np.asarray(R, dtype=float)
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        raise ValueError(f"R: expected shape (3, 3) or (..., 3, 3), got {R.shape}")
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    cand = np.stack([1 + 2 * R[..., 0, 0] - tr, 1 + 2 * R[..., 1, 1] - tr, 1 + 2 * R[..., 2, 2] - tr, 1 + tr], -1)
    k = np.argmax(cand, axis=-1)
    r = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 0.0))
    s = 0.5 / np.where(r > 0, r, 1.0)
    d = {(i, j): R[..., i, j] for i in range(3) for j in range(3)}
    # for each pivot: the four components (x, y, z, w), 4 q_k^2 = r^2 on the pivot
    options = [
        np.stack([0.5 * r, (d[0, 1] + d[1, 0]) * s, (d[0, 2] + d[2, 0]) * s, (d[2, 1] - d[1, 2]) * s], -1),
        np.stack([(d[0, 1] + d[1, 0]) * s, 0.5 * r, (d[1, 2] + d[2, 1]) * s, (d[0, 2] - d[2, 0]) * s], -1),
        np.stack([(d[0, 2] + d[2, 0]) * s, (d[1, 2] + d[2, 1]) * s, 0.5 * r, (d[1, 0] - d[0, 1]) * s], -1),
        np.stack([(d[2, 1] - d[1, 2]) * s, (d[0, 2] - d[2, 0]) * s, (d[1, 0] - d[0, 1]) * s, 0.5 * r], -1)]
    q = np.choose(k[..., None], options)
    q = np.where(q[..., 3:] < 0, -q, q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_exp(w) -> np.ndarray:
    r"""The unit quaternion of the rotation vector *w*: :math:`(\sin\tfrac\theta2\,\tfrac{w}{\theta},\
    \cos\tfrac\theta2)`, θ = |w| (exact at w = 0, no division).

    Parameters
    ----------
    w : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 4)
    """
    w = _arr(w, 3, "w")
    theta = _theta(w)
    half = 0.5 * np.sinc(theta / (2 * np.pi))       # sin(θ/2)/θ
    return np.concatenate([half[..., None] * w, np.cos(theta / 2)[..., None]], -1)


def quat_log(q) -> np.ndarray:
    r"""The rotation vector w (|w| ∈ [0, π]) of a unit quaternion: the inverse of :func:`quat_exp`
    up to the sign of q (q and −q are one rotation).

    :math:`\theta = 2\,\mathrm{atan2}(|q_v|, |q_w|)`, :math:`w = \theta\,q_v/|q_v|` with the sign of
    :math:`q_w`; below |q_v|/|q_w| = 1e-3 the factor θ/|q_v| is its series
    :math:`\tfrac{2}{q_w}(1 - x^2/3 + x^4/5)`, x = |q_v|/q_w.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 3)
    """
    q = _arr(q, 4, "q")
    q = np.where(q[..., 3:] < 0, -q, q)
    v, w = q[..., :3], q[..., 3]
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    with np.errstate(all="ignore"):
        x = s / w
        small = (w > 0) & (x < 1e-3)
        x2 = np.where(small, x * x, 0.0)
        series = 2 / np.where(small, w, 1.0) * (1 - x2 / 3 + x2 * x2 / 5)
        closed = 2 * np.arctan2(s, w) / np.where(s > 0, s, 1.0)
    factor = np.where(small, series, closed)
    return factor[..., None] * v


# --- SO(3) -------------------------------------------------------------------------------------

def so3_exp(w) -> np.ndarray:
    r"""Rodrigues' formula :math:`R = I + \tfrac{\sin\theta}{\theta}\hat w + \tfrac{1-\cos\theta}{\theta^2}\hat w^2`.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector (axis × angle, rad).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    w = _arr(w, 3, "w")
    theta = _theta(w)
    W = skew(w)
    return np.eye(3) + _a(theta)[..., None, None] * W + _b(theta)[..., None, None] * (W @ W)


def so3_log(R) -> np.ndarray:
    """The rotation vector (angle in [0, π]) of a rotation matrix, through :func:`matrix_to_quat`
    and :func:`quat_log` (stable near 0 and near π).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)

    Returns
    -------
    ndarray, shape (..., 3)
    """
    return quat_log(matrix_to_quat(R))


def so3_right_jacobian(w) -> np.ndarray:
    r"""The right Jacobian of SO(3), :math:`J_r(w) = I - \tfrac{1-\cos\theta}{\theta^2}\hat w
    + \tfrac{\theta-\sin\theta}{\theta^3}\hat w^2` (Pinocchio's ``Jexp3``):
    :math:`\exp(w + \delta) \approx \exp(w)\exp(J_r(w)\,\delta)`.

    Parameters
    ----------
    w : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    w = _arr(w, 3, "w")
    theta = _theta(w)
    W = skew(w)
    return np.eye(3) - _b(theta)[..., None, None] * W + _c(theta)[..., None, None] * (W @ W)


# --- SE(3) -------------------------------------------------------------------------------------

def se3_exp(xi) -> tuple[np.ndarray, np.ndarray]:
    r"""The rigid motion of a twist ``xi = [v, ω]`` (Pinocchio's ``exp6``):
    :math:`R = \exp(\hat\omega)`, :math:`p = V v`,
    :math:`V = I + \tfrac{1-\cos\theta}{\theta^2}\hat\omega + \tfrac{\theta-\sin\theta}{\theta^3}\hat\omega^2`.

    Parameters
    ----------
    xi : array_like, shape (..., 6)

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
    p : ndarray, shape (..., 3)
    """
    xi = _arr(xi, 6, "xi")
    v, w = xi[..., :3], xi[..., 3:]
    theta = _theta(w)
    W = skew(w)
    W2 = W @ W
    R = np.eye(3) + _a(theta)[..., None, None] * W + _b(theta)[..., None, None] * W2
    V = np.eye(3) + _b(theta)[..., None, None] * W + _c(theta)[..., None, None] * W2
    return R, np.einsum("...ij,...j->...i", V, v)


def se3_log(R, p) -> np.ndarray:
    r"""The twist ``[v, ω]`` of a rigid motion (Pinocchio's ``log6``), |ω| ∈ [0, π]:
    ω = :func:`so3_log` (R), :math:`v = V^{-1} p`,
    :math:`V^{-1} = I - \tfrac12\hat\omega + \frac{1 - (\theta/2)\cot(\theta/2)}{\theta^2}\hat\omega^2`.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    p : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 6)
    """
    w = so3_log(R)
    return _se3_log_w(w, _arr(p, 3, "p"))


def _se3_log_w(w, p):
    theta = _theta(w)
    W = skew(w)
    Vinv = np.eye(3) - 0.5 * W + _d(theta)[..., None, None] * (W @ W)
    return np.concatenate([np.einsum("...ij,...j->...i", Vinv, p), w], -1)


def se3_right_jacobian(xi) -> np.ndarray:
    r"""The right Jacobian of SE(3) for twists ``[v, ω]`` (Pinocchio's ``Jexp6``):
    :math:`\exp(\xi + \delta) \approx \exp(\xi)\exp(J_r(\xi)\,\delta)`,

    .. math::
       J_r(\xi) = \begin{bmatrix} J_r(\omega) & Q(-v, -\omega) \\ 0 & J_r(\omega) \end{bmatrix},

    with Q of Barfoot (2017, eq. 7.86) and :math:`J_r(\omega)` of :func:`so3_right_jacobian`.

    Parameters
    ----------
    xi : array_like, shape (..., 6)

    Returns
    -------
    ndarray, shape (..., 6, 6)
    """
    xi = _arr(xi, 6, "xi")
    v, w = -xi[..., :3], -xi[..., 3:]           # J_r(ξ) = J_l(−ξ)
    theta = _theta(w)
    P, W = skew(v), skew(w)
    WP, PW, WW = W @ P, P @ W, W @ W
    WPW = WP @ W
    s = lambda c: c(theta)[..., None, None]      # noqa: E731
    Q = (0.5 * P + s(_c) * (WP + PW + WPW) + s(_e) * (WW @ P + P @ WW - 3 * WPW)
         + s(_f) * (WPW @ W + W @ WPW))
    J3 = np.eye(3) + s(_b) * W + s(_c) * WW      # J_l(−ω) = J_r(ω)
    out = np.zeros(xi.shape[:-1] + (6, 6))
    out[..., :3, :3] = J3
    out[..., 3:, 3:] = J3
    out[..., :3, 3:] = Q
    return out


def se3_adjoint(R, p) -> np.ndarray:
    r"""The adjoint of (R, p) acting on twists ``[v, ω]``:
    :math:`\begin{bmatrix} R & \hat p R \\ 0 & R \end{bmatrix}` (Pinocchio's ``toActionMatrix``).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    p : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 6, 6)
    """
    R = np.asarray(R, dtype=float)
    p = _arr(p, 3, "p")
    out = np.zeros(R.shape[:-2] + (6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    out[..., :3, 3:] = skew(p) @ R
    return out
