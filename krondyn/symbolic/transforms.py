"""Elementary homogeneous transforms (exact for exact angles).

>>> import symengine as se
>>> rot_x(-se.pi/2)[1]
(0, 0, 1, 0)
"""
from __future__ import annotations

import symengine as se

__all__ = ["rot_x", "rot_y", "rot_z", "trans", "matmul4", "dh_standard", "dh_modified",
           "rpy_transform", "axis_rotation", "to_matrix", "from_matrix"]

_0, _1 = se.Integer(0), se.Integer(1)


def _t(rows):
    return tuple(tuple(r) for r in rows)


def rot_x(a):
    c, s = se.cos(a), se.sin(a)
    return _t([[_1, _0, _0, _0], [_0, c, -s, _0], [_0, s, c, _0], [_0, _0, _0, _1]])


def rot_y(a):
    c, s = se.cos(a), se.sin(a)
    return _t([[c, _0, s, _0], [_0, _1, _0, _0], [-s, _0, c, _0], [_0, _0, _0, _1]])


def rot_z(a):
    c, s = se.cos(a), se.sin(a)
    return _t([[c, -s, _0, _0], [s, c, _0, _0], [_0, _0, _1, _0], [_0, _0, _0, _1]])


def trans(x, y, z):
    return _t([[_1, _0, _0, x], [_0, _1, _0, y], [_0, _0, _1, z], [_0, _0, _0, _1]])


def to_matrix(t) -> se.DenseMatrix:
    return se.DenseMatrix(4, 4, [e for row in t for e in row])


def from_matrix(m) -> tuple:
    return tuple(tuple(m[i, j] for j in range(m.cols)) for i in range(m.rows))


def matmul4(*ts):
    """Product of 4×4 transforms given as tuples."""
    out = to_matrix(ts[0])
    for t in ts[1:]:
        out = out * to_matrix(t)
    return from_matrix(out)


def dh_standard(theta, d, a, alpha):
    """Rz(θ) Tz(d) Tx(a) Rx(α) (Spong, Siciliano)."""
    return matmul4(rot_z(theta), trans(_0, _0, d), trans(a, _0, _0), rot_x(alpha))


def dh_modified(alpha, a, theta, d):
    """Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i) (Craig)."""
    return matmul4(rot_x(alpha), trans(a, _0, _0), rot_z(theta), trans(_0, _0, d))


def rpy_transform(xyz, rpy):
    """URDF origin: translation xyz, then R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    return matmul4(trans(*xyz), rot_z(y), rot_y(p), rot_x(r))


def axis_rotation(axis, q):
    """Rotation by angle *q* about the unit vector *axis* (Rodrigues), as a 4×4.

    Exact for the coordinate axes: ``axis_rotation((0, 0, 1), q) == rot_z(q)``.
    """
    x, y, z = axis
    if (x, y) == (0, 0) and z == 1:
        return rot_z(q)
    if (x, z) == (0, 0) and y == 1:
        return rot_y(q)
    if (y, z) == (0, 0) and x == 1:
        return rot_x(q)
    if (x, y) == (0, 0) and z == -1:
        return rot_z(-q)
    if (x, z) == (0, 0) and y == -1:
        return rot_y(-q)
    if (y, z) == (0, 0) and x == -1:
        return rot_x(-q)
    c, s = se.cos(q), se.sin(q)
    v = 1 - c
    return _t([[c + x * x * v, x * y * v - z * s, x * z * v + y * s, _0],
               [y * x * v + z * s, c + y * y * v, y * z * v - x * s, _0],
               [z * x * v - y * s, z * y * v + x * s, c + z * z * v, _0],
               [_0, _0, _0, _1]])
