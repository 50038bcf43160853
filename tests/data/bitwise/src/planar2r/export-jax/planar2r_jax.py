"""krondyn 0.1.0: JAX dynamics of "planar2r" (n = 2); generated, do not edit.

krondyn 0.1.0: closed-form dynamics of "planar2r" (n = 2), generated; do not edit.
Robot description sha256: 2a1b0e854bab39a08218c37dc7a0a4de0f639c6c1f6078e2ada5567deff39626
Source: planar2r

tau = M(q) qdd + C(q, qd) qd + g(q)
  M: inertia matrix (Le, Nguyen & Nguyen 2020, eq. 28), symmetric, incl. rotor inertia G^2 Jm
  C: Coriolis/centrifugal matrix by the Kronecker formula (eq. 52), Mdot - 2C skew-symmetric
  g: gravity vector (eq. 45)

Joint order and units (SI):
  q1: revolute (rad, rad/s, rad/s^2; torque N m)
  q2: revolute (rad, rad/s, rad/s^2; torque N m)

0-based indices; M[i, j] = M_ij.
Functions:
Pure jax.numpy: jit, vmap, grad, jacfwd and lax.scan work on every function.
Enable float64 with jax.config.update('jax_enable_x64', True) (float32 otherwise).
Functions take one state (arrays of shape (n,)) and p, the runtime parameters:
  M(q, p) (n, n); C(q, qd, p) (n, n); g(q, p) (n,); MCg(q, qd, p); tau(q, qd, qdd, p) (n,);
  qdd(q, qd, tau, p) (n,) by Cholesky; Mdot(q, qd, p) (n, n); dM_dq(q, p) (n, n*n); friction(qd, p) (n,).
Batches: jax.vmap(M, in_axes=(0, None)).
"""
import jax as _jax
import jax.numpy as _jnp
import jax.scipy.linalg as _jsl

N = 2
NP = 0
NK = 15
PARAM_NAMES = ()
PARAMS = ()
HAS_FRICTION = False
_SYM = (0, 1, 1, 2)


def _stack(xs):
    return _jnp.stack([_jnp.asarray(x) for x in xs])


def _fence(x):
    """x, computed once: XLA cannot fuse a scatter's operand into its consumers."""
    return x.at[0].set(x[0])


def _kin(q, p):
    q0 = q[0]
    q1 = q[1]
    _f = _fence(_jnp.concatenate([_jnp.sin(_stack([q0, q1])), _jnp.cos(_stack([q0, q1]))]))
    t0 = _f[0]
    t1 = -9.81*t0
    t2 = _f[2]
    t3 = -9.81*t2
    t4 = _f[3]
    t5 = 0.4*t4 + 1.0
    t6 = 0.8*t5
    t7 = _f[1]
    t8 = 0.4*t7
    t9 = 0.8*t8
    t10 = t6*t5
    t11 = 0.0003333333333333334*t4
    t12 = -0.04283333333333334*t7
    t13 = t4*t11 - t7*t12
    t14 = t9*t8
    t15 = t14 + t10
    t16 = t13 + t15 - t10
    t17 = 0.0003333333333333334*t7
    t18 = 0.04283333333333334*t4
    t19 = t18*t4 + t17*t7
    t20 = t19 + t15 - t14
    t21 = 0.04283333333333334 + t15
    t22 = t7*t11 + t4*t12
    t23 = t22 - t6*t8
    t24 = 0.5 + t6
    t25 = 0.0004166666666666763 + t16
    t26 = 0.3335416666666666 + t20
    t27 = 0.3335416666666666 + t21
    t28 = t21 - t6
    t29 = t6 - 0.8
    return _stack([t6, t9, t16, t20, t21, t23, t24, t25, t26, t27, -t9, t28, t29, t1, t3])


def _g(q, p):
    q0 = q[0]
    q1 = q[1]
    _f = _fence(_jnp.concatenate([_jnp.sin(_stack([q0, q1])), _jnp.cos(_stack([q0, q1]))]))
    t0 = _f[0]
    t1 = -9.81*t0
    t2 = _f[1]
    t3 = 0.4*t2
    t4 = 0.8*t3
    t5 = -t4*t1
    t6 = _f[2]
    t7 = -9.81*t6
    t8 = _f[3]
    t9 = 0.4*t8 + 1.0
    t10 = 0.8*t9
    t11 = 0.5 + t10
    t12 = -(t11*t7 + t5)
    t13 = -(t10*t7 + t5 - 0.8*t7)
    return _stack([t12, t13])


def _M(k, p):
    k9 = k[9]
    k11 = k[11]
    k12 = k[12]
    t0 = k11 - k12
    return _stack([k9, k11, t0])


def _gk(k, p):
    k0 = k[0]
    k1 = k[1]
    k6 = k[6]
    k13 = k[13]
    k14 = k[14]
    t0 = -k1*k13
    t1 = -(k14*k6 + t0)
    t2 = -(k0*k14 + t0 - 0.8*k14)
    return _stack([t1, t2])


def _C(k, qd, p):
    k1 = k[1]
    qd0 = qd[0]
    qd1 = qd[1]
    t0 = -qd1
    t1 = k1*t0
    t2 = qd0 + qd1
    t3 = t2 + t0
    t4 = t1 - k1*t3
    t5 = -k1*t2
    t6 = -t5
    t7 = t1 + t6
    t8 = t4 + t6
    return _stack([t1, t4, t7, t8])


def _tau(k, qd, qdd, p):
    k0 = k[0]
    k1 = k[1]
    k4 = k[4]
    k13 = k[13]
    k14 = k[14]
    qd0 = qd[0]
    qd1 = qd[1]
    qdd0 = qdd[0]
    qdd1 = qdd[1]
    t0 = -qd1
    t1 = qdd0 + qdd1
    t2 = qd0 + qd1
    t3 = t2 + t0
    t4 = qd1*t3 - k13
    t5 = -qdd1 - k14
    t6 = -k1*t2
    t7 = (k0*t5 + k4*t1) - (k1*t4 + t6*t0)
    t8 = 0.8*t5 + k0*t1 + t2*t6
    t9 = t7 - t8
    t10 = 0.3335416666666666*qdd0 - 0.5*k14
    t11 = t10 + t7
    return _stack([t11, t9])


def _friction(p):
    return _stack([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _x_kin(q, p):
    q0 = q[0]
    q1 = q[1]
    _f = _fence(_jnp.concatenate([_jnp.sin(_stack([q0, q1])), _jnp.cos(_stack([q0, q1]))]))
    t0 = _f[0]
    t1 = -9.81*t0
    t2 = _f[2]
    t3 = -9.81*t2
    t4 = _f[3]
    t5 = 0.4*t4 + 1.0
    t6 = 0.8*t5
    t7 = _f[1]
    t8 = 0.4*t7
    t9 = 0.8*t8
    t10 = t6*t5
    t11 = 0.0003333333333333334*t4
    t12 = -0.04283333333333334*t7
    t13 = t4*t11 - t7*t12
    t14 = t9*t8
    t15 = t14 + t10
    t16 = t13 + t15 - t10
    t17 = 0.0003333333333333334*t7
    t18 = 0.04283333333333334*t4
    t19 = t18*t4 + t17*t7
    t20 = t19 + t15 - t14
    t21 = 0.04283333333333334 + t15
    t22 = t7*t11 + t4*t12
    t23 = t22 - t6*t8
    t24 = 0.5 + t6
    t25 = 0.0004166666666666763 + t16
    t26 = 0.3335416666666666 + t20
    t27 = 0.3335416666666666 + t21
    t28 = t21 - t6
    t29 = t6 - 0.8
    return _stack([t6, t9, t16, t20, t21, t23, t24, t25, t26, t27, -t9, t28, t29, t1, t3])


def _x_M(k, p):
    k9 = k[9]
    k11 = k[11]
    k12 = k[12]
    t0 = k11 - k12
    return _stack([k9, k11, t0])


def _x_tau(k, qd, qdd, p):
    k0 = k[0]
    k1 = k[1]
    k4 = k[4]
    k13 = k[13]
    k14 = k[14]
    qd0 = qd[0]
    qd1 = qd[1]
    qdd0 = qdd[0]
    qdd1 = qdd[1]
    t0 = -qd1
    t1 = qdd0 + qdd1
    t2 = qd0 + qd1
    t3 = t2 + t0
    t4 = qd1*t3 - k13
    t5 = -qdd1 - k14
    t6 = -k1*t2
    t7 = (k0*t5 + k4*t1) - (k1*t4 + t6*t0)
    t8 = 0.8*t5 + k0*t1 + t2*t6
    t9 = t7 - t8
    t10 = 0.3335416666666666*qdd0 - 0.5*k14
    t11 = t10 + t7
    return _stack([t11, t9])


def _x_friction(p):
    return _stack([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _x_dtau(k, qd, qdd, p):
    k0 = k[0]
    k1 = k[1]
    k6 = k[6]
    k10 = k[10]
    k12 = k[12]
    k13 = k[13]
    k14 = k[14]
    qd0 = qd[0]
    qd1 = qd[1]
    qdd0 = qdd[0]
    qdd1 = qdd[1]
    t0 = qd0 + qd1
    t1 = -qd1
    t2 = 0.8*t1 + k0*t0
    t3 = t2
    t4 = qdd0 + qdd1
    t5 = t0 + t1
    t6 = qd1*t5 - k13
    t7 = 0.8*t6 - k1*t4 - t0*t3
    t8 = t2
    t9 = -qd0
    t10 = -(k14 - qdd0)
    t11 = k13 - qd0*t9
    t12 = (t7 + k0*t11) + ((t8*t9) - (k1*t10 + t3*t9))
    t13 = -k10*k14
    t14 = k13*k6 + t13
    t15 = k12*k13 + t13
    t16 = t8 - t3
    t17 = k10*t10 + k12*t11 + t9*t16
    t18 = k1*t1
    t19 = 2.0*t18
    t20 = t18 - k1*t5
    t21 = 2.0*t20
    t22 = -k1*t0
    t23 = -t22
    t24 = t18 + t23
    t25 = 2.0*t24
    t26 = t20 + t23
    t27 = 2.0*t26
    return _stack([t14, t12, t15, t17, t19, t21, t25, t27])


def _x_fk(q, p):
    q0 = q[0]
    q1 = q[1]
    _f = _fence(_jnp.concatenate([_jnp.sin(_stack([q0, q1])), _jnp.cos(_stack([q0, q1]))]))
    t0 = _f[2]
    t1 = _f[0]
    t2 = t0
    t3 = t2
    t4 = t1
    t5 = t4
    t6 = t2
    t7 = t4
    t8 = _f[3]
    t9 = _f[1]
    t10 = t0*t8 - t1*t9
    t11 = t10
    t12 = t1*t8
    t13 = t0*t9
    t14 = -t12 - t13
    t15 = t12 + t13
    t16 = t10
    t17 = 0.8*t11 + t6
    t18 = t17
    t19 = 0.8*t15 + t7
    t20 = t19
    t21 = t17
    t22 = t19
    return _stack([t0, -t1, 0.0, t1, t0, 0.0, 0.0, 0.0, 1.0, t3, t5, 0.0, t11, t14, 0.0, t15, t16, 0.0, 0.0, 0.0, 1.0, t18, t20, 0.0, t11, t14, 0.0, t15, t16, 0.0, 0.0, 0.0, 1.0, t21, t22, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, t6, t7, 0.0])


def _x_fkd(q, qd, p):
    q0 = q[0]
    q1 = q[1]
    qd0 = qd[0]
    _f = _fence(_jnp.concatenate([_jnp.sin(_stack([q0, q1])), _jnp.cos(_stack([q0, q1]))]))
    t0 = _f[2]
    t1 = t0
    t2 = _f[0]
    t3 = t2
    t4 = t1
    t5 = t4
    t6 = t3
    t7 = t6
    t8 = t4
    t9 = t6
    t10 = _f[3]
    t11 = _f[1]
    t12 = t1*t10 - t3*t11
    t13 = t12
    t14 = t3*t10
    t15 = t1*t11
    t16 = -t14 - t15
    t17 = t14 + t15
    t18 = t12
    t19 = 0.8*t13 + t8
    t20 = t19
    t21 = 0.8*t17 + t9
    t22 = t21
    t23 = t19
    t24 = t21
    t25 = -t2
    t26 = qd0*t25
    t27 = t26
    t28 = t0
    t29 = qd0*t28
    t30 = t29
    return _stack([t1, -t3, 0.0, t3, t1, 0.0, 0.0, 0.0, 1.0, t5, t7, 0.0, t13, t16, 0.0, t17, t18, 0.0, 0.0, 0.0, 1.0, t20, t22, 0.0, t13, t16, 0.0, t17, t18, 0.0, 0.0, 0.0, 1.0, t23, t24, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, t8, t9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, t27, t30, 0.0])


KERNELS = {'kin': _kin, 'g': _g, 'M': _M, 'gk': _gk, 'C': _C, 'tau': _tau, 'friction': _friction, 'x_kin': _x_kin, 'x_M': _x_M, 'x_tau': _x_tau, 'x_friction': _x_friction, 'x_dtau': _x_dtau, 'x_fk': _x_fk, 'x_fkd': _x_fkd}
KERNEL_ARGS = {'kin': ('q', 'p'), 'g': ('q', 'p'), 'M': ('k', 'p'), 'gk': ('k', 'p'), 'C': ('k', 'qd', 'p'), 'tau': ('k', 'qd', 'qdd', 'p'), 'friction': ('p',), 'x_kin': ('q', 'p'), 'x_M': ('k', 'p'), 'x_tau': ('k', 'qd', 'qdd', 'p'), 'x_friction': ('p',), 'x_dtau': ('k', 'qd', 'qdd', 'p'), 'x_fk': ('q', 'p'), 'x_fkd': ('q', 'qd', 'p')}
REVOLUTE = (True, True, )
SUPPORT = ((True, False, ), (True, True, ), (True, True, ), )


# The methods: krondyn's JaxMethods (codegen/jax_methods.py), over this module's kernels.
import types as _types


class JaxMethods:
    """The methods of one JAX kernel module *k* (see the module's documentation)."""

    def __init__(self, k):
        self.k = k
        self.n = k.N

    def _p(self, p):
        k = self.k
        if p is None:
            p = k.PARAMS
        if p is None:
            if k.NP:
                raise ValueError("p: this model has runtime parameters " + ", ".join(k.PARAM_NAMES) + ": pass p")
            return _jnp.zeros(0)
        return _jnp.asarray(p)

    def _sym(self, mu):
        n = self.n
        return mu[_jnp.asarray(self.k._SYM)].reshape(n, n)

    def M(self, q, p=None):
        """Inertia matrix M(q) (eq. 28), shape (N, N)."""
        p = self._p(p)
        return self._sym(self.k._M(self.k._kin(q, p), p))

    def C(self, q, qd, p=None):
        """Coriolis matrix C(q, qd) (eq. 52), shape (N, N)."""
        p = self._p(p)
        return self.k._C(self.k._kin(q, p), qd, p).reshape(self.n, self.n)

    def g(self, q, p=None):
        """Gravity vector g(q) (eq. 45), shape (N,)."""
        return self.k._g(q, self._p(p))

    def MCg(self, q, qd, p=None):
        """(M, C, g) sharing the kinematic stage."""
        k, p = self.k, self._p(p)
        kin = k._kin(q, p)
        return self._sym(k._M(kin, p)), k._C(kin, qd, p).reshape(self.n, self.n), k._gk(kin, p)

    def friction(self, qd, p=None):
        """Joint friction G^2 B qd + |G| Tc+- (0 at rest) + phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2))
        (the sigmoid phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)), without overflow), shape (N,)."""
        fr = self.k._friction(self._p(p)).reshape(6, self.n)
        a = 0.5 * fr[4]
        return (fr[0] * qd + _jnp.where(qd > 0, fr[1], _jnp.where(qd < 0, fr[2], 0.0))
                + 0.5 * fr[3] * (_jnp.tanh(a * (qd + fr[5])) - _jnp.tanh(a * fr[5])))

    @staticmethod
    def _friction_dqd(fr, qd):
        """d friction_i / d qd_i from the constants fr (6, N): G^2 B + phi1 phi2/4 (1 - tanh^2(phi2 (qd + phi3)/2))."""
        t = _jnp.tanh(0.5 * fr[4] * (qd + fr[5]))
        return fr[0] + 0.25 * fr[3] * (fr[4] * ((1.0 - t) * (1.0 + t)))

    def tau(self, q, qd, qdd, p=None):
        """Inverse dynamics M qdd + C qd + g (+ friction), shape (N,)."""
        p = self._p(p)
        t = self.k._tau(self.k._kin(q, p), qd, qdd, p)
        if self.k.HAS_FRICTION:
            t = t + self.friction(qd, p)
        return t

    def qdd(self, q, qd, tau_, p=None):
        """Forward dynamics: M qdd = tau - C qd - g - friction, by a Cholesky solve."""
        k, p = self.k, self._p(p)
        kin = k._kin(q, p)
        b = tau_ - k._tau(kin, qd, _jnp.zeros_like(qd), p)
        if k.HAS_FRICTION:
            b = b - self.friction(qd, p)
        return _jsl.cho_solve(_jsl.cho_factor(self._sym(k._M(kin, p)), lower=True), b)

    def Mdot(self, q, qd, p=None):
        """Mdot = C + C^T (eq. 55), shape (N, N)."""
        c = self.C(q, qd, p)
        return c + c.T

    def dM_dq(self, q, p=None):
        """dM/dq in the layout of Definition 2: column j N + k holds dM[:, j]/dq_k; shape (N, N*N)."""
        k, p, n = self.k, self._p(p), self.n
        kin = k._kin(q, p)
        cs = _jax.vmap(lambda e: k._C(kin, e, p).reshape(n, n))(_jnp.eye(n, dtype=_jnp.result_type(q, float)))
        d = cs + _jnp.swapaxes(cs, 1, 2)
        return _jnp.transpose(d, (1, 2, 0)).reshape(n, n * n)

    # ---- task space and derivatives (the kernels _x_*)
    def _frames(self, buf):
        """Rotations (F, 3, 3) and origins (F, 3) of the F frames: the links 1..N, the tool, the named frames."""
        nf = len(self.k.SUPPORT)
        t = buf[:12 * nf].reshape(nf, 12)
        return t[:, :9].reshape(nf, 3, 3), t[:, 9:]

    def fk(self, q, link=0, p=None):
        """T_0_i (eq. 15): link=0 every link frame (N, 4, 4); 1..N that link's; N + 1 the tool frame, N + 2 ... the named frames (4, 4)."""
        n, nf = self.n, len(self.k.SUPPORT)
        R, o = self._frames(self.k._x_fk(q, self._p(p)))
        T = _jnp.concatenate([_jnp.concatenate([R, o[:, :, None]], axis=2),
                              _jnp.broadcast_to(_jnp.asarray([0.0, 0.0, 0.0, 1.0], dtype=R.dtype), (nf, 1, 4))],
                             axis=1)
        return T[:n] if link == 0 else T[link - 1]

    def _jac(self, buf, link):
        n, rev = self.n, self.k.REVOLUTE
        base = 12 * len(self.k.SUPPORT)
        z = buf[base:base + 3 * n].reshape(n, 3)
        o = buf[base + 3 * n:base + 6 * n].reshape(n, 3)
        pos = buf[12 * (link - 1) + 9:12 * (link - 1) + 12]
        last = min(link, n)
        zero = _jnp.zeros(3, dtype=buf.dtype)
        cols = []
        for j in range(n):
            if not self.k.SUPPORT[link - 1][j]:
                cols.append(_jnp.zeros(6, dtype=buf.dtype))
            elif rev[j]:
                cols.append(_jnp.concatenate([_jnp.cross(z[j], pos - o[j]), z[j]]))
            else:
                cols.append(_jnp.concatenate([z[j], zero]))
        return _jnp.stack(cols, axis=1), pos, z, o, last

    def jacobian(self, q, link=None, p=None):
        """Geometric Jacobian (eq. 23-24) of frame *link* (1..N, N + 1 the tool, the default), rows [linear; angular], (6, N)."""
        link = self.n + 1 if link is None else link
        return self._jac(self.k._x_fk(q, self._p(p)), link)[0]

    def jacobian_dot_qd(self, q, qd, link=None, p=None):
        """Jdot qd of frame *link* (default the tool): its origin's classical acceleration at qdd = 0, (6,)."""
        n, rev = self.n, self.k.REVOLUTE
        link = n + 1 if link is None else link
        buf = self.k._x_fkd(q, qd, self._p(p))
        J, pos, z, o, last = self._jac(buf, link)
        base = 12 * len(self.k.SUPPORT) + 6 * n
        zd = buf[base:base + 3 * n].reshape(n, 3)
        od = buf[base + 3 * n:base + 6 * n].reshape(n, 3)
        pd = J[:3] @ qd
        out = _jnp.zeros(6, dtype=buf.dtype)
        for k in range(last):
            if not self.k.SUPPORT[link - 1][k]:
                continue
            if rev[k]:
                lin = _jnp.cross(zd[k], pos - o[k]) + _jnp.cross(z[k], pd - od[k])
                out = out + _jnp.concatenate([lin, zd[k]]) * qd[k]
            else:
                out = out + _jnp.concatenate([zd[k], _jnp.zeros(3, dtype=buf.dtype)]) * qd[k]
        return out

    def tau_derivatives(self, q, qd, qdd, p=None):
        """(dtau/dq, dtau/dqd), each (N, N), from the generated forward-mode program (the friction's derivative on the diagonal)."""
        k, p, n = self.k, self._p(p), self.n
        d = k._x_dtau(k._x_kin(q, p), qd, qdd, p)
        dq, dqd = d[:n * n].reshape(n, n), d[n * n:].reshape(n, n)
        if k.HAS_FRICTION:
            dqd = dqd + _jnp.diag(self._friction_dqd(k._x_friction(p).reshape(6, n), qd))
        return dq, dqd

    def qdd_derivatives(self, q, qd, tau_, p=None):
        """(dqdd/dq, dqdd/dqd, dqdd/dtau = M^-1), each (N, N), by solves with the Cholesky factor of M."""
        k, p = self.k, self._p(p)
        kin = k._x_kin(q, p)
        c = _jsl.cho_factor(self._sym(k._x_M(kin, p)), lower=True)
        b = k._x_tau(kin, qd, _jnp.zeros_like(qd), p)
        if k.HAS_FRICTION:
            b = b + self.friction(qd, p)
        a = _jsl.cho_solve(c, tau_ - b)
        dq, dqd = self.tau_derivatives(q, qd, a, p)
        return _jsl.cho_solve(c, -dq), _jsl.cho_solve(c, -dqd), _jsl.cho_solve(c, _jnp.eye(self.n, dtype=a.dtype))


_methods = JaxMethods(_types.SimpleNamespace(**globals()))
M = _methods.M
C = _methods.C
g = _methods.g
MCg = _methods.MCg
friction = _methods.friction
tau = _methods.tau
qdd = _methods.qdd
Mdot = _methods.Mdot
dM_dq = _methods.dM_dq
fk = _methods.fk
jacobian = _methods.jacobian
jacobian_dot_qd = _methods.jacobian_dot_qd
tau_derivatives = _methods.tau_derivatives
qdd_derivatives = _methods.qdd_derivatives
