r"""The compiled model of a robot on a floating base (Pinocchio's free-flyer convention).

The configuration is q = [p_WB, quaternion (x, y, z, w), joints] (nq = n + 7), the velocity
v = [v_B, ω_B, q̇] with both base velocities in the base frame (nv = n + 6), and τ's first six
entries are the wrench on the base in the base frame (``docs/conventions.md``, "Floating bases").

Written in the base frame, M depends on the joint angles only and g on the base orientation only,
through gravity in the base frame g_B = R_WBᵀ g_W. So the kernels (the floating recursion of
:mod:`krondyn.codegen.spatial`) take one array of nv entries in q's place,
z = [g_B, 0, 0, 0, q_1 … q_n] (:func:`krondyn.codegen.spatial.base_gravity`), and every backend's
kernels, batches and checks serve a floating robot unchanged. :class:`FloatingModel` is the front
that turns q into z, and composes with the base's pose:

* the frames (fk, jacobian, J̇ v) from the kernels' own fk program, in the base frame (its first
  six frames are the base's columns: a Jacobian in the base frame is [1, −[r]×, J_T; 0, 1, J_R]),
  with T_WB and R_WB;
* the centre of mass, the centroidal map A_G and Ȧ_G v from the first six rows of M, which are
  the whole robot's momentum in the base frame about the base origin, [linear; angular].
"""
from __future__ import annotations

import math

import numpy as np

from ..configuration import QUATERNION_TOLERANCE
from ..errors import FloatingBaseError, StateError
from ..robot import Robot
from . import floating_casadi
from .algebra import quaternion_rows, rotate_back
from .front import CompiledModel, _cross, check_states
from .spatial import BASE_DOF

__all__ = ["FloatingModel", "base_gravity_numbers"]


def base_gravity_numbers(robot: Robot, free) -> np.ndarray:
    """g_W, the robot's gravity in the world frame, as numbers (a floating base's gravity is
    turned into the base frame by the front, so it cannot be a runtime parameter)."""
    from ..robot import substitute
    names = {str(s) for e in robot.gravity for s in getattr(e, "free_symbols", ())}
    if names & set(free):
        raise FloatingBaseError(f"{robot.source}: gravity: on a floating base gravity cannot be a runtime "
                                f"parameter ({sorted(names & set(free))[0]} is in free)")
    return np.array([float(e) for e in substitute(robot).gravity], dtype=float)


def _kind(x) -> str:
    module = type(x).__module__
    return "casadi" if module.startswith("casadi") else "jax" if module.startswith("jax") else "numpy"


def _quat_matrix(quat, xp):
    """R(quat) (..., 3, 3) of quaternions (..., 4) in (x, y, z, w) order."""
    rows = quaternion_rows([quat[..., k] for k in range(4)])
    return xp.stack([xp.stack(r, axis=-1) for r in rows], axis=-2)


def _skew(p, xp):
    """[p]× (..., 3, 3)."""
    if xp is np and p.ndim == 1:
        x, y, w = p.tolist()
        return np.array([[0.0, -w, y], [w, 0.0, -x], [-y, x, 0.0]])
    z = xp.zeros_like(p[..., 0])
    x, y, w = p[..., 0], p[..., 1], p[..., 2]
    return xp.stack([xp.stack([z, -w, y], -1), xp.stack([w, z, -x], -1), xp.stack([-y, x, z], -1)], axis=-2)


def _put(block, base, xp):
    """*block* (..., nv, nv) with its top-left 6 × 6 replaced by *base*."""
    if xp is np:
        block[..., :6, :6] = base
        return block
    return block.at[..., :6, :6].set(base)


def _to_world(R, J, xp):
    """[R J_lin; R J_ang]: a Jacobian (..., 6, nv) in the base frame, rows [linear; angular], in the
    world frame (R = R_WB, broadcast over the leading axes)."""
    shape = J.shape
    W = R[..., None, :, :] @ J.reshape(shape[:-2] + (2, 3, shape[-1]))
    return W.reshape(shape)


def _mv(A, x, xp):
    return xp.einsum("...ij,...j->...i", A, x)


class FloatingModel(CompiledModel):
    """A compiled model of a floating robot: the methods of :class:`CompiledModel` with q of nq
    entries and v (the ``qd`` arguments), v̇ (``qdd``), τ of nv. Keywords other than ``params``
    (the C backend's ``threads``) go to the kernels.

    Attributes
    ----------
    n : int
        Number of joints.
    nq, nv : int
        n + 7 and n + 6.
    """

    def __init__(self, inner: CompiledModel, *, g_world=None):
        self._inner = inner
        robot = inner.robot
        self._setup(robot=robot, free=inner.free, has_friction=inner.has_friction, info=inner.info, n=robot.n)
        self.nq, self.nv = robot.nq, robot.nv
        self.backend = inner.backend
        self._xp = inner._xp
        self._g = base_gravity_numbers(robot, inner.free) if g_world is None else g_world
        self._g_floats = tuple(float(x) for x in self._g)
        # the C extension of a floating base takes q (nq entries) itself
        self._native = inner.backend == "c"

    @property
    def gravity(self) -> np.ndarray:
        """g_W, gravity in the world frame (m/s²), shape (3,): the kernels take it in the base
        frame, R_WBᵀ g_W, computed from each q's quaternion."""
        return self._g.copy()

    # ---- parameters: the inner model's
    def _default_params(self):
        return self._inner.params

    def _with_defaults(self, values):
        return FloatingModel(self._inner.with_params(values), g_world=self._g)

    def _repr_backend(self) -> str:
        return f", floating, backend={self.backend!r}"

    # ---- q → z
    def _z(self, fn: str, q):
        """z = [g_B, 0, 0, 0, joints] of q (the quaternion rule checked on numbers)."""
        if type(q) is np.ndarray and q.shape == (self.nq,) and q.dtype == np.float64:
            z = self._z_one(q)
            if z is not None:
                return z
        kind = _kind(q)
        if kind == "casadi":
            import casadi as ca
            if q.shape != (self.nq, 1):
                raise StateError(f"{fn}: q: expected a column of {self.nq} entries, got shape {q.shape}")
            g = rotate_back([q[3], q[4], q[5], q[6]], self._g)
            return ca.vertcat(*g, 0, 0, 0, q[7:])
        if kind == "jax":
            import jax.numpy as jnp
            from .jax_backend import _jax_array
            q = check_states(fn, ("q",), (q,), self.nq, asarray=_jax_array, finite=False)[0]
            xp = jnp
        else:
            q = self._check_q(fn, q)
            xp = np
        g = rotate_back([q[..., 3 + k] for k in range(4)], self._g)
        zero = xp.zeros_like(q[..., 0])
        return xp.concatenate([xp.stack(g + [zero, zero, zero], axis=-1), q[..., 7:]], axis=-1)

    def _z_one(self, q):
        """:meth:`_z` of one valid state in Python floats (the same operations in the same order,
        so the same bits, at a tenth of the cost of array arithmetic); None for anything the
        checks of the general path must see (a non-finite entry, a quaternion off unit norm)."""
        values = q.tolist()
        if not math.isfinite(sum(values)):           # a NaN or an infinity (or an overflowing sum)
            return None
        x, y, z, w = values[3:7]
        if abs(math.sqrt(x * x + y * y + z * z + w * w) - 1) > QUATERNION_TOLERANCE:
            return None
        out = np.empty(self.nv)
        out[:3] = rotate_back((x, y, z, w), self._g_floats)
        out[3:6] = 0.0
        out[6:] = q[7:]
        return out

    def _check_q(self, fn, q):
        from ..configuration import _state
        q = check_states(fn, ("q",), (q,), self.nq)[0]
        return _state(q, self.nq, f"{fn}: q", quaternion=True)

    # ---- the dynamics: the kernels at z
    def _in(self, fn, q):
        """What the kernels are called with: q itself where the C extension turns it into z (with
        the same checks and bits, ``templates/common.c``), else :meth:`_z`."""
        if self._native and type(q) is np.ndarray and q.shape[-1:] == (self.nq,):
            return q                # (an array of nv entries is z to the kernels: it goes to _z's checks)
        return self._z(fn, q)

    def M(self, q, *, params=None, **options):
        return self._inner.M(self._in("M", q), params=params, **options)

    def C(self, q, qd, *, params=None, **options):
        return self._inner.C(self._in("C", q), qd, params=params, **options)

    def g(self, q, *, params=None, **options):
        return self._inner.g(self._in("g", q), params=params, **options)

    def MCg(self, q, qd, *, params=None, **options):
        return self._inner.MCg(self._in("MCg", q), qd, params=params, **options)

    def tau(self, q, qd, qdd, *, params=None, **options):
        return self._inner.tau(self._in("tau", q), qd, qdd, params=params, **options)

    def qdd(self, q, qd, tau, *, params=None, **options):
        return self._inner.qdd(self._in("qdd", q), qd, tau, params=params, **options)

    def Mdot(self, q, qd, *, params=None, **options):
        return self._inner.Mdot(self._in("Mdot", q), qd, params=params, **options)

    def dM_dq(self, q, *, params=None, **options):
        r"""∂M/∂q in the tangent space (nv columns per column of M, as Definition 2's layout):
        M does not depend on the base's pose, so the base's six columns are the exact 0 (the
        kernels' C(e_k) + C(e_k)ᵀ leaves rounding there)."""
        out = self._inner.dM_dq(self._in("dM_dq", q), params=params, **options)
        joints = (np.arange(self.nv * self.nv) % self.nv) >= self.nv - self.n
        if _kind(out) == "casadi":
            import casadi as ca
            return out * ca.repmat(ca.DM(joints.astype(float)).T, out.shape[0], 1)      # (no broadcasting)
        xp = np if isinstance(out, np.ndarray) else self._xp
        return xp.where(joints, out, 0.0)

    def friction(self, qd, *, params=None, **options):
        return self._inner.friction(qd, params=params, **options)

    def _tangent(self, z, dz):
        r"""∂/∂z (nv columns, 3..5 zero) → the tangent space of q ⊕ δ (Pinocchio's): no position
        columns (nothing depends on p_WB), the orientation's through g_B, whose perturbation is
        g_B(q ⊕ δ) = exp(−δθ̂) g_B ≈ g_B + g_B × δθ (∂g_B/∂δθ = [g_B]×), the joints' as they are."""
        xp = np if isinstance(dz, np.ndarray) else self._xp
        gB = z[..., :3]
        rot = dz[..., :, :3] @ _skew(gB, xp)
        return xp.concatenate([xp.zeros_like(dz[..., :, :3]), rot, dz[..., :, 6:]], axis=-1)

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        r"""∂τ/∂q in the tangent space of q (nv columns: q ⊕ δ, δ = [δp, δθ in the base frame,
        δq_J], as Pinocchio's ``computeRNEADerivatives``) and ∂τ/∂v; exact, by forward-mode
        differentiation of the floating recursion (friction as in the fixed base's)."""
        if _kind(q) == "casadi":
            z = self._z("tau_derivatives", q)
            dz, dv = self._inner.tau_derivatives(z, qd, qdd, params=params)
            return floating_casadi.tangent(z, dz), dv
        z = self._z("tau_derivatives", q)
        dz, dv = self._inner.tau_derivatives(z, qd, qdd, params=params)
        return self._tangent(z, dz), dv

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        r"""∂v̇/∂q (tangent space, as :meth:`tau_derivatives`), ∂v̇/∂v and ∂v̇/∂τ = M⁻¹ (Pinocchio's
        ``computeABADerivatives``)."""
        if _kind(q) == "casadi":
            z = self._z("qdd_derivatives", q)
            dz, dv, minv = self._inner.qdd_derivatives(z, qd, tau, params=params)
            return floating_casadi.tangent(z, dz), dv, minv
        z = self._z("qdd_derivatives", q)
        dz, dv, minv = self._inner.qdd_derivatives(z, qd, tau, params=params)
        return self._tangent(z, dz), dv, minv

    def linearize(self, q, qd, tau, *, params=None):
        r"""The continuous-time linearisation in the tangent space at q: the state is x = (δ, v)
        with q(t) = q ⊕ δ(t), so δ = 0 at the expansion point, and

        .. math:: A = \begin{bmatrix} -\tfrac12 \operatorname{ad}_{v_b} \oplus 0 & 1 \\
                  ∂\dot v/∂q & ∂\dot v/∂v \end{bmatrix},\quad
                  B = \begin{bmatrix} 0 \\ M^{-1} \end{bmatrix}

        (2nv × 2nv and 2nv × nv). The top rows are the kinematics δ̇ = J_r(δ_b)⁻¹ v_b (the SE(3)
        right Jacobian, :func:`krondyn.lie.se3_right_jacobian`; J_r⁻¹ = 1 + ½ ad_δ + O(δ²), and
        ad_δ v_b = −ad_{v_b} δ), δ̇_J = v_J; ad_{v_b} = [[ω̂, v̂], [0, ω̂]] for v_b = [v_B; ω_B];
        the bottom rows are :meth:`qdd_derivatives`. This is the chart
        :func:`krondyn.simulate` integrates a floating robot in (``docs/simulation.md``)."""
        if _kind(q) == "casadi":
            return floating_casadi.linearize(*self.qdd_derivatives(q, qd, tau, params=params), qd)
        dq, dv, minv = self.qdd_derivatives(q, qd, tau, params=params)
        xp = np if isinstance(dq, np.ndarray) else self._xp
        v = xp.asarray(qd, dtype=dq.dtype)
        nv, lead = self.nv, dq.shape[:-2]
        w, u = _skew(v[..., 3:6], xp), _skew(v[..., :3], xp)
        z3 = xp.zeros_like(w)
        ad = xp.concatenate([xp.concatenate([w, u], axis=-1), xp.concatenate([z3, w], axis=-1)], axis=-2)
        top_left = xp.zeros(lead + (nv, nv), dtype=dq.dtype)
        top_left = _put(top_left, -0.5 * ad, xp)
        eye = xp.broadcast_to(xp.eye(nv, dtype=dq.dtype), lead + (nv, nv))
        A = xp.concatenate([xp.concatenate([top_left, eye], axis=-1), xp.concatenate([dq, dv], axis=-1)], axis=-2)
        B = xp.concatenate([xp.zeros_like(minv), minv], axis=-2)
        return A, B

    # ---- the base's pose and the frames (the kernels' fk program, in the base frame)
    def _frame_params(self, params):
        """*params* of the frames' methods, numbers refused with the names when they have the
        wrong size."""
        if params is not None and _kind(params) == "numpy":
            values = np.asarray(params, dtype=float).reshape(-1)
            if values.shape != (len(self.free),):
                raise StateError(f"params: expected {len(self.free)} values ({', '.join(self.free)})")
        return params

    def _frame(self, fn, link, default):
        """The floating model's frame number of *link* (its fk program writes the base's six
        pseudo-frames first, then the frames of the fixed-base numbering: codegen/taskspace.py)."""
        f = self._resolve(fn, link, default)
        return None if f is None else f + BASE_DOF

    def _pose(self, fn, q):
        """(q, joints, R_WB, p_WB, xp) of a checked configuration (numbers or JAX arrays)."""
        if type(q) is np.ndarray and q.shape == (self.nq,) and q.dtype == np.float64 and (
                self._native or self._z_one(q) is not None):
            # (the C extension checks q itself, with the same messages, before any frame is read)
            R = np.array(quaternion_rows(q[3:7].tolist()))         # one valid state: R in Python floats
            return q, q[7:], R, q[:3], np
        if _kind(q) == "jax":
            import jax.numpy as jnp
            from .jax_backend import _jax_array
            q, xp = check_states(fn, ("q",), (q,), self.nq, asarray=_jax_array, finite=False)[0], jnp
        else:
            q, xp = self._check_q(fn, q), np
        return q, q[..., 7:], _quat_matrix(q[..., 3:7], xp), q[..., :3], xp

    def _velocity(self, fn, q, v, xp):
        if _kind(v) == "casadi":
            raise FloatingBaseError(f"{fn}: a floating base's frames take numbers or JAX arrays")
        if xp is np:
            v = check_states(fn, ("qd",), (v,), self.nv)[0]
        else:
            from .jax_backend import _jax_array
            v = check_states(fn, ("qd",), (v,), self.nv, asarray=_jax_array, finite=False)[0]
        if v.shape[:-1] != q.shape[:-1]:
            raise StateError(f"{fn}: qd: expected {'one state' if q.ndim == 1 else f'{q.shape[0]} states'} like q")
        return v

    def fk(self, q, link=None, *, params=None):
        r"""Forward kinematics in the world frame: T_WB · T_B_i, T_B_i the frame in the base frame
        (``link=None``: every link frame, shape (..., n, 4, 4))."""
        if _kind(q) == "casadi":
            return floating_casadi.fk(self, q, link, params)
        q, qJ, R, p, xp = self._pose("fk", q)
        f = self._frame("fk", link, None)
        T = self._inner._fk(self._in("fk", q), f, params=self._frame_params(params))      # in the base frame
        if f is None:
            T = T[..., BASE_DOF:, :, :]                              # the links (after the base's six)
        if xp is np and q.ndim == 1:
            TW = np.eye(4)
            TW[:3, :3], TW[:3, 3] = R, p
        else:
            top = xp.concatenate([R, p[..., :, None]], axis=-1)
            bottom = xp.broadcast_to(xp.asarray([0.0, 0.0, 0.0, 1.0], dtype=top.dtype), top.shape[:-2] + (1, 4))
            TW = xp.concatenate([top, bottom], axis=-2)
        if link is None:
            TW = TW[..., None, :, :]
        return TW @ T

    def jacobian(self, q, link="tool", *, params=None):
        r"""The frame origin's Jacobian (6 × nv), rows [linear velocity of the origin; angular
        velocity] in the world frame (Pinocchio's LOCAL_WORLD_ALIGNED): the base's columns
        R_WB [I, −[r]×; 0, I] (r the origin in the base frame), the joints' R_WB J_B."""
        if _kind(q) == "casadi":
            return floating_casadi.jacobian(self, q, link, params)
        q, qJ, R, p, xp = self._pose("jacobian", q)
        J = self._inner._jacobian(self._in("jacobian", q), self._frame("jacobian", link, "tool"),
                                  params=self._frame_params(params))
        return _to_world(R, J, xp)

    def jacobians(self, q, links, *, params=None):
        r"""The Jacobians of several frames (k × 6 × nv), each :meth:`jacobian`'s: for one state
        read from one pass of the kernels' fk program over every frame."""
        if not isinstance(links, (list, tuple)):
            raise StateError(f"jacobians: links: expected a list or tuple of frames, got {type(links).__name__}")
        if not 1 <= len(links) <= self.MAX_JACOBIANS:
            raise StateError(f"jacobians: links: {len(links)} frames: expected 1 to {self.MAX_JACOBIANS}")
        if _kind(q) == "casadi":
            return floating_casadi.jacobians(self, q, links, params)
        q, qJ, R, p, xp = self._pose("jacobians", q)
        rows = self._frame_numbers("jacobians", links) + (BASE_DOF - 1)      # of fk's frames
        z, inner, params = self._in("jacobians", q), self._inner, self._frame_params(params)
        every = getattr(inner, "_jacobian_all", None)
        if every is not None and q.ndim == 1:              # one pass over every frame of fk
            J = every(z, params=params)[rows]
        else:
            J = xp.stack([inner._jacobian(z, int(r) + 1, params=params) for r in rows], axis=-3)
        return _to_world(R[..., None, :, :], J, xp)

    def jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        r"""J̇ v, the frame origin's classical acceleration at v̇ = 0, in the world frame: with u the
        origin's velocity in the base frame, R_WB [ω_B × u + ω_B × J_T q̇ + a_T; ω_B × J_R q̇ + a_R]
        ([a_T; a_R] the fixed-base J̇ q̇: the kernels' J̇ v at the base at rest)."""
        if _kind(q) == "casadi":
            return floating_casadi.jacobian_dot_qd(self, q, qd, link, params)
        q, qJ, R, p, xp = self._pose("jacobian_dot_qd", q)
        v = self._velocity("jacobian_dot_qd", q, qd, xp)
        vB, wB, vJ = v[..., :3], v[..., 3:6], v[..., 6:]
        inner, z, params = self._inner, self._in("jacobian_dot_qd", q), self._frame_params(params)
        f = self._frame("jacobian_dot_qd", link, "tool")
        J = inner._jacobian(z, f, params=params)[..., BASE_DOF:]
        r = inner._fk(z, f, params=params)[..., :3, 3]
        at_rest = xp.concatenate([xp.zeros_like(v[..., :BASE_DOF]), vJ], axis=-1)
        a = inner._jacobian_dot_qd(z, at_rest, f, params=params)
        vrel, wrel = _mv(J[..., :3, :], vJ, xp), _mv(J[..., 3:, :], vJ, xp)
        u = vB + _cross(wB, r, xp) + vrel
        lin = _cross(wB, u, xp) + _cross(wB, vrel, xp) + a[..., :3]
        ang = _cross(wB, wrel, xp) + a[..., 3:]
        return xp.concatenate([_mv(R, lin, xp), _mv(R, ang, xp)], axis=-1)

    # ---- the centre of mass and the centroidal momentum, from M's first six rows
    def mass(self, *, params=None) -> float:
        """Total mass: the base body and every link (M's first entry)."""
        z = np.zeros(self.nv)
        z[2] = -1.0
        return float(np.asarray(self._inner.M(z, params=params))[0, 0])

    def _momentum_rows(self, fn, q, params):
        """(q, R, p, xp, M, m, c_B): M's first six rows hold the momentum in the base frame about
        its origin; m = M_00, the first moment h = m c_B read off M_vω = −[h]×."""
        q, qJ, R, p, xp = self._pose(fn, q)
        M = self._inner.M(self._in(fn, q), params=params)
        m = M[..., 0, 0]
        h = xp.stack([M[..., 1, 5], M[..., 2, 3], M[..., 0, 4]], axis=-1)
        return q, R, p, xp, M, m, h / m[..., None]

    def com(self, q, *, params=None):
        """The centre of mass in the world frame (base body included), shape (3,) or (N, 3)."""
        if _kind(q) == "casadi":
            return floating_casadi.com(self, q, params)
        q, R, p, xp, M, m, c = self._momentum_rows("com", q, params)
        return p + _mv(R, c, xp)

    def com_jacobian(self, q, *, params=None):
        """J_com (3 × nv), ċ = J_com v in the world frame: R_WB M[:3, :] / m."""
        if _kind(q) == "casadi":
            return floating_casadi.com_jacobian(self, q, params)
        q, R, p, xp, M, m, c = self._momentum_rows("com_jacobian", q, params)
        return R @ (M[..., :3, :] / m[..., None, None])

    def centroidal_map(self, q, *, params=None):
        r"""A_G (6 × nv): h_G = A_G v, [linear; angular momentum about the centre of mass] in the
        world frame (Pinocchio's ``computeCentroidalMap``): R_WB [M_v; M_ω − [c_B]× M_v]."""
        if _kind(q) == "casadi":
            return floating_casadi.centroidal_map(self, q, params)
        q, R, p, xp, M, m, c = self._momentum_rows("centroidal_map", q, params)
        lin, ang = M[..., :3, :], M[..., 3:6, :]
        return xp.concatenate([R @ lin, R @ (ang - _skew(c, xp) @ lin)], axis=-2)

    def centroidal_map_dot_v(self, q, qd, *, params=None):
        r"""Ȧ_G v = d h_G/dt at v̇ = 0 (Pinocchio's ``computeCentroidalMapTimeVariation`` times v):
        with P, L the momentum rows of M v, Ṗ', L̇' those of Ṁ v and ċ the centre of mass's
        velocity relative to the base, R_WB [ω × P + Ṗ'; ω × (L − c × P) − ċ × P + L̇' − c × Ṗ']."""
        if _kind(q) == "casadi":
            return floating_casadi.centroidal_map_dot_v(self, q, qd, params)
        q, _, R, p, xp = self._pose("centroidal_map_dot_v", q)
        v = self._velocity("centroidal_map_dot_v", q, qd, xp)
        M, C, _ = self._inner.MCg(self._z("centroidal_map_dot_v", q), v, params=params)
        m = M[..., 0, 0]
        c = xp.stack([M[..., 1, 5], M[..., 2, 3], M[..., 0, 4]], axis=-1) / m[..., None]
        Mv = _mv(M[..., :6, :], v, xp)
        Mdv = _mv(C[..., :6, :], v, xp) + _mv(xp.swapaxes(C, -1, -2)[..., :6, :], v, xp)
        P, L, Pd, Ld = Mv[..., :3], Mv[..., 3:], Mdv[..., :3], Mdv[..., 3:]
        w = v[..., 3:6]
        cdot = _mv(M[..., :3, 6:], v[..., 6:], xp) / m[..., None]
        lin = _cross(w, P, xp) + Pd
        ang = _cross(w, L - _cross(c, P, xp), xp) - _cross(cdot, P, xp) + Ld - _cross(c, Pd, xp)
        return xp.concatenate([_mv(R, lin, xp), _mv(R, ang, xp)], axis=-1)
