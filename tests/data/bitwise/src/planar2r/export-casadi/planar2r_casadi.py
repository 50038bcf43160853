"""krondyn 0.1.0: CasADi dynamics of "planar2r" (n = 2); generated, do not edit.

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
functions() returns a dict of casadi.Function (SX), each with inputs named q, qd, qdd, tau, p:
  M(q, p); C(q, qd, p); g(q, p); MCg(q, qd, p); bias(q, qd, p) = C qd + g; M_bias(q, qd, p);
  tau(q, qd, qdd, p); qdd(q, qd, tau, p) (Cholesky); Mdot(q, qd, p); dM_dq(q, p) (n x n*n);
  friction(qd, p). p holds the runtime parameters (PARAM_NAMES), size NP.
"""
import casadi as _ca

N = 2
NP = 0
NK = 15
PARAM_NAMES = ()
PARAMS = ()
HAS_FRICTION = False
_UPPER = ((0, 0), (0, 1), (1, 1))


def _stack(xs):
    return _ca.vertcat(*xs)


def _kin(q, p):
    q0 = q[0]
    q1 = q[1]
    t0 = _ca.sin(q0)
    t1 = -9.81*t0
    t2 = _ca.cos(q0)
    t3 = -9.81*t2
    t4 = _ca.cos(q1)
    t5 = 0.4*t4 + 1.0
    t6 = 0.8*t5
    t7 = _ca.sin(q1)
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
    t0 = _ca.sin(q0)
    t1 = -9.81*t0
    t2 = _ca.sin(q1)
    t3 = 0.4*t2
    t4 = 0.8*t3
    t5 = -t4*t1
    t6 = _ca.cos(q0)
    t7 = -9.81*t6
    t8 = _ca.cos(q1)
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
    t0 = _ca.sin(q0)
    t1 = -9.81*t0
    t2 = _ca.cos(q0)
    t3 = -9.81*t2
    t4 = _ca.cos(q1)
    t5 = 0.4*t4 + 1.0
    t6 = 0.8*t5
    t7 = _ca.sin(q1)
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
    t0 = _ca.cos(q0)
    t1 = _ca.sin(q0)
    t2 = t0
    t3 = t2
    t4 = t1
    t5 = t4
    t6 = t2
    t7 = t4
    t8 = _ca.cos(q1)
    t9 = _ca.sin(q1)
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
    t0 = _ca.cos(q0)
    t1 = t0
    t2 = _ca.sin(q0)
    t3 = t2
    t4 = t1
    t5 = t4
    t6 = t3
    t7 = t6
    t8 = t4
    t9 = t6
    t10 = _ca.cos(q1)
    t11 = _ca.sin(q1)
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
HAS_TASK = True


# The methods: krondyn's CasadiMethods (codegen/casadi_methods.py), over this module's kernels.
import types as _types


class CasadiMethods:
    """The functions of one CasADi kernel module *k* (see the module's documentation)."""

    def __init__(self, k):
        self.k = k
        self.n = k.N

    def _sym(self, mu):
        n = self.n
        out = _ca.SX(n, n)
        for u, (i, j) in enumerate(self.k._UPPER):
            out[i, j] = mu[u]
            out[j, i] = mu[u]
        return out

    def _mat(self, c):
        """Row-major N*N entries as an N x N matrix."""
        return _ca.reshape(c, self.n, self.n).T

    def _friction_of(self, qd, p):
        n, fr = self.n, self.k._friction(p)
        if not self.k.HAS_FRICTION or fr.numel() == 0:
            return _ca.SX.zeros(n, 1)
        visc, cpos, cneg, p1, p2, p3 = (fr[r * n:(r + 1) * n] for r in range(6))
        # the sigmoid p1/(1 + exp(-p2 (qd + p3))) - p1/(1 + exp(-p2 p3)) as tanh: it cannot overflow
        return (visc * qd + cpos * (qd > 0) + cneg * (qd < 0)
                + 0.5 * p1 * (_ca.tanh(0.5 * p2 * (qd + p3)) - _ca.tanh(0.5 * p2 * p3)))

    def _friction_dqd(self, fr, qd):
        """d friction_i / d qd_i from the constants fr (6 N): G^2 B + p1 p2/4 (1 - tanh^2(p2 (qd + p3)/2))."""
        n = self.n
        visc, p1, p2, p3 = fr[0:n], fr[3 * n:4 * n], fr[4 * n:5 * n], fr[5 * n:6 * n]
        t = _ca.tanh(0.5 * p2 * (qd + p3))
        return visc + 0.25 * p1 * (p2 * ((1 - t) * (1 + t)))

    def _cho_solve(self, A, b):
        """Solve A x = b, A symmetric positive definite, by A = L L^T."""
        n = self.n
        L = [[None] * n for _ in range(n)]
        for j in range(n):
            s = A[j, j]
            for k in range(j):
                s = s - L[j][k] * L[j][k]
            L[j][j] = _ca.sqrt(s)
            for i in range(j + 1, n):
                s = A[i, j]
                for k in range(j):
                    s = s - L[i][k] * L[j][k]
                L[i][j] = s / L[j][j]
        y = [None] * n
        for i in range(n):
            s = b[i]
            for k in range(i):
                s = s - L[i][k] * y[k]
            y[i] = s / L[i][i]
        x = [None] * n
        for i in reversed(range(n)):
            s = y[i]
            for k in range(i + 1, n):
                s = s - L[k][i] * x[k]
            x[i] = s / L[i][i]
        return _ca.vertcat(*x)

    def expressions(self, q, qd, qdd, tau, p):
        """SX expressions of every output, from SX symbols (column vectors)."""
        K, n = self.k, self.n
        k = K._kin(q, p)
        M = self._sym(K._M(k, p))
        C = self._mat(K._C(k, qd, p))
        g = K._gk(k, p)
        fr = self._friction_of(qd, p)
        bias = K._tau(k, qd, _ca.SX.zeros(n, 1), p)
        cols = []
        for c in range(n):
            e = _ca.DM.zeros(n, 1)
            e[c] = 1.0
            Cc = self._mat(K._C(k, e, p))
            cols.append(Cc + Cc.T)
        dM = _ca.SX(n, n * n)
        for j in range(n):
            for c in range(n):
                dM[:, j * n + c] = cols[c][:, j]
        return {"M": M, "C": C, "g": g, "bias": bias, "tau": K._tau(k, qd, qdd, p) + fr,
                "qdd": self._cho_solve(M, tau - bias - fr), "Mdot": C + C.T, "dM_dq": dM, "friction": fr}

    def functions(self):
        """A dict of casadi.Function: M, C, g, MCg, bias, tau, qdd, Mdot, dM_dq, friction (q of NQ
        entries where the module says, a floating base's exported q = [p, quaternion, joints])."""
        n = self.n
        q, qd, qdd, tau = (_ca.SX.sym(s, size) for s, size in (("q", getattr(self.k, "NQ", n)), ("qd", n), ("qdd", n),
                                                                ("tau", n)))
        p = _ca.SX.sym("p", self.k.NP)
        e = self.expressions(q, qd, qdd, tau, p)
        F = _ca.Function
        out = {
            "M": F("M", [q, p], [e["M"]], ["q", "p"], ["M"]),
            "C": F("C", [q, qd, p], [e["C"]], ["q", "qd", "p"], ["C"]),
            "g": F("g", [q, p], [e["g"]], ["q", "p"], ["g"]),
            "MCg": F("MCg", [q, qd, p], [e["M"], e["C"], e["g"]], ["q", "qd", "p"], ["M", "C", "g"]),
            "bias": F("bias", [q, qd, p], [e["bias"]], ["q", "qd", "p"], ["bias"]),
            "M_bias": F("M_bias", [q, qd, p], [e["M"], e["bias"]], ["q", "qd", "p"], ["M", "bias"]),
            "tau": F("tau", [q, qd, qdd, p], [e["tau"]], ["q", "qd", "qdd", "p"], ["tau"]),
            "qdd": F("qdd", [q, qd, tau, p], [e["qdd"]], ["q", "qd", "tau", "p"], ["qdd"]),
            "Mdot": F("Mdot", [q, qd, p], [e["Mdot"]], ["q", "qd", "p"], ["Mdot"]),
            "dM_dq": F("dM_dq", [q, p], [e["dM_dq"]], ["q", "p"], ["dM_dq"]),
            "friction": F("friction", [qd, p], [e["friction"]], ["qd", "p"], ["friction"]),
        }
        if self.k.HAS_TASK:
            out.update(self.task_functions(n + 1))
            out.update(self.derivative_functions())
        return out

    def _jac(self, buf, link):
        n, rev = self.n, self.k.REVOLUTE
        base = 12 * len(self.k.SUPPORT)
        pos = buf[12 * (link - 1) + 9:12 * (link - 1) + 12]
        z = [buf[base + 3 * j:base + 3 * j + 3] for j in range(n)]
        o = [buf[base + 3 * n + 3 * j:base + 3 * n + 3 * j + 3] for j in range(n)]
        last = min(link, n)
        cols = []
        for j in range(n):
            if not self.k.SUPPORT[link - 1][j]:
                cols.append(_ca.SX.zeros(6, 1))
            elif rev[j]:
                cols.append(_ca.vertcat(_ca.cross(z[j], pos - o[j]), z[j]))
            else:
                cols.append(_ca.vertcat(z[j], _ca.SX.zeros(3, 1)))
        return _ca.horzcat(*cols), pos, z, o, last

    def task_functions(self, link):
        """fk (the 4 x 4 T_0_link), jacobian (6 x N) and jacobian_dot_qd (6) of frame *link* (1..N, N + 1 the tool, N + 2 ... the named frames)."""
        K, n, rev = self.k, self.n, self.k.REVOLUTE
        q, qd = _ca.SX.sym("q", n), _ca.SX.sym("qd", n)
        p = _ca.SX.sym("p", K.NP)
        buf = K._x_fk(q, p)
        a = 12 * (link - 1)
        T = _ca.vertcat(_ca.horzcat(_ca.reshape(buf[a:a + 9], 3, 3).T, buf[a + 9:a + 12]), _ca.DM([[0, 0, 0, 1]]))
        J = self._jac(buf, link)[0]
        bufd = K._x_fkd(q, qd, p)
        Jd, pos, z, o, last = self._jac(bufd, link)
        base = 12 * len(self.k.SUPPORT) + 6 * n
        zd = [bufd[base + 3 * j:base + 3 * j + 3] for j in range(n)]
        od = [bufd[base + 3 * n + 3 * j:base + 3 * n + 3 * j + 3] for j in range(n)]
        pd = _ca.mtimes(Jd[:3, :], qd)
        acc = _ca.SX.zeros(6, 1)
        for k in range(last):
            if not self.k.SUPPORT[link - 1][k]:
                continue
            if rev[k]:
                acc = acc + _ca.vertcat(_ca.cross(zd[k], pos - o[k]) + _ca.cross(z[k], pd - od[k]), zd[k]) * qd[k]
            else:
                acc = acc + _ca.vertcat(zd[k], _ca.SX.zeros(3, 1)) * qd[k]
        F = _ca.Function
        return {"fk": F("fk", [q, p], [T], ["q", "p"], ["T"]),
                "jacobian": F("jacobian", [q, p], [J], ["q", "p"], ["J"]),
                "jacobian_dot_qd": F("jacobian_dot_qd", [q, qd, p], [acc], ["q", "qd", "p"], ["Jdot_qd"])}

    def derivative_functions(self):
        """tau_derivatives (dtau/dq, dtau/dqd) and qdd_derivatives (dqdd/dq, dqdd/dqd, dqdd/dtau)."""
        K, n = self.k, self.n
        q, qd, qdd, tau = (_ca.SX.sym(s, n) for s in ("q", "qd", "qdd", "tau"))
        p = _ca.SX.sym("p", K.NP)

        def dtau(q, qd, qdd):
            d = K._x_dtau(K._x_kin(q, p), qd, qdd, p)
            dq, dqd = self._mat(d[:n * n]), self._mat(d[n * n:])
            if K.HAS_FRICTION:
                dqd = dqd + _ca.diag(self._friction_dqd(K._x_friction(p), qd))
            return dq, dqd
        F = _ca.Function
        k = K._x_kin(q, p)
        M = self._sym(K._x_M(k, p))
        b = K._x_tau(k, qd, _ca.SX.zeros(n, 1), p) + self._friction_of(qd, p)
        a = self._cho_solve(M, tau - b)
        dq, dqd = dtau(q, qd, a)

        def sol(B):
            return _ca.horzcat(*[self._cho_solve(M, B[:, c]) for c in range(n)])
        return {"tau_derivatives": F("tau_derivatives", [q, qd, qdd, p], list(dtau(q, qd, qdd)),
                                     ["q", "qd", "qdd", "p"], ["dtau_dq", "dtau_dqd"]),
                "qdd_derivatives": F("qdd_derivatives", [q, qd, tau, p], [sol(-dq), sol(-dqd), sol(_ca.SX.eye(n))],
                                     ["q", "qd", "tau", "p"], ["dqdd_dq", "dqdd_dqd", "dqdd_dtau"])}


_methods = CasadiMethods(_types.SimpleNamespace(**globals()))
expressions = _methods.expressions
functions = _methods.functions
task_functions = _methods.task_functions
derivative_functions = _methods.derivative_functions
