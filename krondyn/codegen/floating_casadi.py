r"""A floating base's frames, centroidal quantities and derivatives on CasADi symbols.

The formulas of :class:`krondyn.codegen.floating.FloatingModel` written with CasADi's matrix
operations (one state: q a column of nq entries, v of nv, SX or MX), so that a trajectory
optimisation of a legged robot (``casadi.Opti``) gets contact Jacobians, J̇ v, the centroidal
momentum matrix and the tangent-space derivatives as expressions. The floating kernels (the
frames' too: the base's columns are the first six frames of their fk program) are CasADi
functions already; what is composed here is the base's pose.
"""
from __future__ import annotations

from ..errors import StateError
from .algebra import quaternion_rows

__all__ = ["pose", "fk", "jacobian", "jacobians", "jacobian_dot_qd", "com", "com_jacobian", "centroidal_map",
           "centroidal_map_dot_v", "tangent", "linearize"]


def _ca():
    import casadi
    return casadi


def _column(fn: str, name: str, x, size: int):
    if x.shape != (size, 1):
        raise StateError(f"{fn}: {name}: expected a column of {size} entries, got shape {x.shape}")
    return x


def pose(model, fn: str, q):
    """(joints, R_WB, p_WB) of a configuration column q = [p, quaternion (x, y, z, w), joints]
    (the quaternion rule cannot be checked on symbols)."""
    ca = _ca()
    q = _column(fn, "q", q, model.nq)
    R = ca.vertcat(*[ca.horzcat(*row) for row in quaternion_rows([q[3], q[4], q[5], q[6]])])
    return q[7:], R, q[0:3]


def _frame_kernels(model, fn, q, link, default):
    """(the floating kernels' input z, the frame number) of a frame: the floating model's own fk
    kernels (the base's six pseudo-frames first, FloatingModel._frame) on CasADi symbols."""
    return model._z(fn, q), model._frame(fn, link, default)


def fk(model, q, link, params):
    """T_WB · T_B_i (4 × 4) of one frame."""
    ca = _ca()
    if link is None:
        raise StateError("fk: on CasADi symbols a floating base's fk takes one frame (link=...)")
    qJ, R, p = pose(model, "fk", q)
    TW = ca.vertcat(ca.horzcat(R, p), ca.DM([[0.0, 0.0, 0.0, 1.0]]))
    z, f = _frame_kernels(model, "fk", q, link, None)
    return ca.mtimes(TW, model._inner._fk(z, f, params=params))


def jacobian(model, q, link, params):
    """The frame's 6 × nv Jacobian, world-aligned ([linear; angular])."""
    ca = _ca()
    qJ, R, _ = pose(model, "jacobian", q)
    z, f = _frame_kernels(model, "jacobian", q, link, "tool")
    J = model._inner._jacobian(z, f, params=params)          # [1, −[r]×, J_T; 0, 1, J_R], base frame
    return ca.vertcat(ca.mtimes(R, J[0:3, :]), ca.mtimes(R, J[3:6, :]))


def jacobians(model, q, links, params):
    """The frames' Jacobians stacked: a (6k × nv) matrix, as the fixed-base CasADi model's."""
    ca = _ca()
    return ca.vertcat(*[jacobian(model, q, link, params) for link in links])


def jacobian_dot_qd(model, q, v, link, params):
    """J̇ v (6 × 1): R_WB [ω_B × u + ω_B × J_T q̇ + a_T; ω_B × J_R q̇ + a_R]."""
    ca = _ca()
    qJ, R, _ = pose(model, "jacobian_dot_qd", q)
    v = _column("jacobian_dot_qd", "qd", v, model.nv)
    vB, wB, vJ = v[0:3], v[3:6], v[6:]
    z, f = _frame_kernels(model, "jacobian_dot_qd", q, link, "tool")
    inner = model._inner
    J = inner._jacobian(z, f, params=params)[:, 6:]
    r = inner._fk(z, f, params=params)[0:3, 3]
    a = inner._jacobian_dot_qd(z, ca.vertcat(ca.DM.zeros(6, 1), vJ), f, params=params)    # the base at rest
    vrel, wrel = ca.mtimes(J[0:3, :], vJ), ca.mtimes(J[3:6, :], vJ)
    u = vB + ca.cross(wB, r) + vrel
    lin = ca.cross(wB, u) + ca.cross(wB, vrel) + a[0:3]
    ang = ca.cross(wB, wrel) + a[3:6]
    return ca.vertcat(ca.mtimes(R, lin), ca.mtimes(R, ang))


def _momentum(model, fn, q, params):
    qJ, R, p = pose(model, fn, q)
    M = model._inner.M(model._z(fn, q), params=params)
    m = M[0, 0]
    c = _ca().vertcat(M[1, 5], M[2, 3], M[0, 4]) / m
    return R, p, M, m, c


def com(model, q, params):
    R, p, _, _, c = _momentum(model, "com", q, params)
    return p + _ca().mtimes(R, c)


def com_jacobian(model, q, params):
    R, _, M, m, _ = _momentum(model, "com_jacobian", q, params)
    return _ca().mtimes(R, M[0:3, :] / m)


def centroidal_map(model, q, params):
    ca = _ca()
    R, _, M, _, c = _momentum(model, "centroidal_map", q, params)
    lin, ang = M[0:3, :], M[3:6, :]
    return ca.vertcat(ca.mtimes(R, lin), ca.mtimes(R, ang - ca.mtimes(ca.skew(c), lin)))


def centroidal_map_dot_v(model, q, v, params):
    ca = _ca()
    _, R, _ = pose(model, "centroidal_map_dot_v", q)
    v = _column("centroidal_map_dot_v", "qd", v, model.nv)
    M, C, _ = model._inner.MCg(model._z("centroidal_map_dot_v", q), v, params=params)
    m = M[0, 0]
    c = ca.vertcat(M[1, 5], M[2, 3], M[0, 4]) / m
    Mv = ca.mtimes(M[0:6, :], v)
    Mdv = ca.mtimes((C + C.T)[0:6, :], v)
    P, L, Pd, Ld = Mv[0:3], Mv[3:6], Mdv[0:3], Mdv[3:6]
    w = v[3:6]
    cdot = ca.mtimes(M[0:3, 6:], v[6:]) / m
    lin = ca.cross(w, P) + Pd
    ang = ca.cross(w, L - ca.cross(c, P)) - ca.cross(cdot, P) + Ld - ca.cross(c, Pd)
    return ca.vertcat(ca.mtimes(R, lin), ca.mtimes(R, ang))


def tangent(z, dz):
    """∂/∂z → the tangent space: [0, ∂/∂g_B [g_B]×, the joints' columns]."""
    ca = _ca()
    rot = ca.mtimes(dz[:, 0:3], ca.skew(z[0:3]))
    return ca.horzcat(ca.DM.zeros(dz.shape[0], 3), rot, dz[:, 6:])


def linearize(dq, dv, minv, v):
    """(A, B) of :meth:`krondyn.codegen.floating.FloatingModel.linearize` from the blocks, on symbols."""
    ca = _ca()
    nv = dq.shape[0]
    w, u = ca.skew(v[3:6]), ca.skew(v[0:3])
    ad = ca.vertcat(ca.horzcat(w, u), ca.horzcat(ca.DM.zeros(3, 3), w))
    top_left = ca.vertcat(ca.horzcat(-0.5 * ad, ca.DM.zeros(6, nv - 6)), ca.DM.zeros(nv - 6, nv))
    A = ca.vertcat(ca.horzcat(top_left, ca.DM.eye(nv)), ca.horzcat(dq, dv))
    B = ca.vertcat(ca.DM.zeros(nv, nv), minv)
    return A, B
