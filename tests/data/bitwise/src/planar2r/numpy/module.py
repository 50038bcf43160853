"""krondyn 0.1.0: NumPy kernels for "planar2r" (n = 2); generated, do not edit."""
import numpy as _np
from math import sin as _sin, cos as _cos, tan as _tan, sqrt as _sqrt, exp as _exp, log as _log

N = 2
NP = 0
NK = 15
PARAM_NAMES = ()
REVOLUTE = ()
SUPPORT = ()


def g_1(q, p):
    q0, q1 = q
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


def g_N(q, p):
    q0, q1 = q
    _out = _np.empty((2, q.shape[1]))
    t0 = _np.sin(q0)
    t1 = -9.81*t0
    t2 = _np.sin(q1)
    t3 = 0.4*t2
    t4 = 0.8*t3
    t5 = -t4*t1
    t6 = _np.cos(q0)
    t7 = -9.81*t6
    t8 = _np.cos(q1)
    t9 = 0.4*t8 + 1.0
    t10 = 0.8*t9
    t11 = 0.5 + t10
    t12 = -(t11*t7 + t5)
    t13 = -(t10*t7 + t5 - 0.8*t7)
    _out[0] = t12
    _out[1] = t13
    return _out


def kin_1(q, p):
    q0, q1 = q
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


def kin_N(q, p):
    q0, q1 = q
    _out = _np.empty((15, q.shape[1]))
    t0 = _np.sin(q0)
    t1 = -9.81*t0
    t2 = _np.cos(q0)
    t3 = -9.81*t2
    t4 = _np.cos(q1)
    t5 = 0.4*t4 + 1.0
    t6 = 0.8*t5
    t7 = _np.sin(q1)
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
    _out[0] = t6
    _out[1] = t9
    _out[2] = t16
    _out[3] = t20
    _out[4] = t21
    _out[5] = t23
    _out[6] = t24
    _out[7] = t25
    _out[8] = t26
    _out[9] = t27
    _out[10] = -t9
    _out[11] = t28
    _out[12] = t29
    _out[13] = t1
    _out[14] = t3
    return _out


def M_1(k, p):
    k9 = k[9]
    k11 = k[11]
    k12 = k[12]
    t0 = k11 - k12
    return [k9, k11, t0]


def M_N(k, p):
    k9 = k[9]
    k11 = k[11]
    k12 = k[12]
    _out = _np.empty((3, k.shape[1]))
    t0 = k11 - k12
    _out[0] = k9
    _out[1] = k11
    _out[2] = t0
    return _out


def gk_1(k, p):
    k0 = k[0]
    k1 = k[1]
    k6 = k[6]
    k13 = k[13]
    k14 = k[14]
    t0 = -k1*k13
    t1 = -(k14*k6 + t0)
    t2 = -(k0*k14 + t0 - 0.8*k14)
    return [t1, t2]


def gk_N(k, p):
    k0 = k[0]
    k1 = k[1]
    k6 = k[6]
    k13 = k[13]
    k14 = k[14]
    _out = _np.empty((2, k.shape[1]))
    t0 = -k1*k13
    t1 = -(k14*k6 + t0)
    t2 = -(k0*k14 + t0 - 0.8*k14)
    _out[0] = t1
    _out[1] = t2
    return _out


def C_1(k, qd, p):
    k1 = k[1]
    qd0, qd1 = qd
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


def C_N(k, qd, p):
    k1 = k[1]
    qd0, qd1 = qd
    _out = _np.empty((4, k.shape[1]))
    t0 = -qd1
    t1 = k1*t0
    t2 = qd0 + qd1
    t3 = t2 + t0
    t4 = t1 - k1*t3
    t5 = -k1*t2
    t6 = -t5
    t7 = t1 + t6
    t8 = t4 + t6
    _out[0] = t1
    _out[1] = t4
    _out[2] = t7
    _out[3] = t8
    return _out


def tau_1(k, qd, qdd, p):
    k0 = k[0]
    k1 = k[1]
    k4 = k[4]
    k13 = k[13]
    k14 = k[14]
    qd0, qd1 = qd
    qdd0, qdd1 = qdd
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


def tau_N(k, qd, qdd, p):
    k0 = k[0]
    k1 = k[1]
    k4 = k[4]
    k13 = k[13]
    k14 = k[14]
    qd0, qd1 = qd
    qdd0, qdd1 = qdd
    _out = _np.empty((2, k.shape[1]))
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
    _out[0] = t11
    _out[1] = t9
    return _out


def friction_1(p):
    return [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
