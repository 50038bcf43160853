"""krondyn 0.1.0: closed-form dynamics of "planar2r" (n = 2), generated; do not edit.
Robot description sha256: 2a1b0e854bab39a08218c37dc7a0a4de0f639c6c1f6078e2ada5567deff39626
Source: planar2r

tau = M(q) qdd + C(q, qd) qd + g(q)
  M: inertia matrix (Le, Nguyen & Nguyen 2020, eq. 28), symmetric, incl. rotor inertia G^2 Jm
  C: Coriolis/centrifugal matrix by the Kronecker formula (eq. 52), Mdot - 2C skew-symmetric
  g: gravity vector (eq. 45)

Joint order and units (SI):
  q1: revolute (rad, rad/s, rad/s^2; torque N m)
  q2: revolute (rad, rad/s, rad/s^2; torque N m)

Functions take sequences of floats and return lists (M as a list of rows).
Functions:
  M(q) -> 2 lists of 2
  C(q, qd) -> 2 lists of 2
  g(q) -> list of 2
  tau(q, qd, qdd) -> list of 2
"""
from math import sin as _sin, cos as _cos, tan as _tan, sqrt as _sqrt, exp as _exp, log as _log, tanh as _tanh

N = 2
NP = 0


def _kin(q, p):
    q0 = q[0]
    q1 = q[1]
    t0 = _sin(q0)
    t1 = -9.81*t0
    t2 = _cos(q0)
    t3 = -9.81*t2
    t4 = _cos(q1)
    t5 = 0.4*t4 + 1.0
    t6 = 0.8*t5
    t7 = _sin(q1)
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
    return [t6, t9, t16, t20, t21, t23, t24, t25, t26, t27, -t9, t28, t29, t1, t3]


def _g(q, p):
    q0 = q[0]
    q1 = q[1]
    t0 = _sin(q0)
    t1 = -9.81*t0
    t2 = _sin(q1)
    t3 = 0.4*t2
    t4 = 0.8*t3
    t5 = -t4*t1
    t6 = _cos(q0)
    t7 = -9.81*t6
    t8 = _cos(q1)
    t9 = 0.4*t8 + 1.0
    t10 = 0.8*t9
    t11 = 0.5 + t10
    t12 = -(t11*t7 + t5)
    t13 = -(t10*t7 + t5 - 0.8*t7)
    return [t12, t13]


def _M(k, p):
    k9 = k[9]
    k11 = k[11]
    k12 = k[12]
    t0 = k11 - k12
    return [k9, k11, t0]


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
    return [t1, t4, t7, t8]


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
    return [t11, t9]


def _friction(p):
    return [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def M(q):
    """Inertia matrix (eq. 28) as 2 rows."""
    mu = _M(_kin(q, ()), ())
    out = [[0.0] * 2 for _ in range(2)]
    for u, (i, j) in enumerate([(0, 0), (0, 1), (1, 1)]):
        out[i][j] = out[j][i] = mu[u]
    return out


def C(q, qd):
    """Coriolis/centrifugal matrix (eq. 52) as 2 rows."""
    c = _C(_kin(q, ()), qd, ())
    return [c[i * 2:(i + 1) * 2] for i in range(2)]


def g(q):
    """Gravity vector (eq. 45)."""
    return _g(q, ())


def tau(q, qd, qdd):
    """Inverse dynamics M qdd + C qd + g."""
    t = _tau(_kin(q, ()), qd, qdd, ())
    return t
