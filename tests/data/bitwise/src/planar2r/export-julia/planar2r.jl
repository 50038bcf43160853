"""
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

Indices are 1-based; M(i, j) = M_ij.
Functions:
  planar2r_M(q), planar2r_C(q, qd), planar2r_g(q), planar2r_tau(q, qd, qdd)
"""
module Planar2rDynamics

export planar2r_M, planar2r_C, planar2r_g, planar2r_tau

function _kd_kin(q, p)
    t0 = sin(q[1])
    t1 = -9.81*t0
    t2 = cos(q[1])
    t3 = -9.81*t2
    t4 = cos(q[2])
    t5 = 0.4*t4 + 1.0
    t6 = 0.8*t5
    t7 = sin(q[2])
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
    return Float64[t6, t9, t16, t20, t21, t23, t24, t25, t26, t27, -t9, t28, t29, t1, t3]
end

function _kd_g(q, p)
    t0 = sin(q[1])
    t1 = -9.81*t0
    t2 = sin(q[2])
    t3 = 0.4*t2
    t4 = 0.8*t3
    t5 = -t4*t1
    t6 = cos(q[1])
    t7 = -9.81*t6
    t8 = cos(q[2])
    t9 = 0.4*t8 + 1.0
    t10 = 0.8*t9
    t11 = 0.5 + t10
    t12 = -(t11*t7 + t5)
    t13 = -(t10*t7 + t5 - 0.8*t7)
    return Float64[t12, t13]
end

function _kd_M(k, p)
    t0 = k[12] - k[13]
    return Float64[k[10], k[12], t0]
end

function _kd_C(k, qd, p)
    t0 = -qd[2]
    t1 = k[2]*t0
    t2 = qd[1] + qd[2]
    t3 = t2 + t0
    t4 = t1 - k[2]*t3
    t5 = -k[2]*t2
    t6 = -t5
    t7 = t1 + t6
    t8 = t4 + t6
    return Float64[t1, t4, t7, t8]
end

function _kd_tau(k, qd, qdd, p)
    t0 = -qd[2]
    t1 = qdd[1] + qdd[2]
    t2 = qd[1] + qd[2]
    t3 = t2 + t0
    t4 = qd[2]*t3 - k[14]
    t5 = -qdd[2] - k[15]
    t6 = -k[2]*t2
    t7 = (k[1]*t5 + k[5]*t1) - (k[2]*t4 + t6*t0)
    t8 = 0.8*t5 + k[1]*t1 + t2*t6
    t9 = t7 - t8
    t10 = 0.3335416666666666*qdd[1] - 0.5*k[15]
    t11 = t10 + t7
    return Float64[t11, t9]
end

function _kd_friction(p)
    return Float64[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
end

"""planar2r_M(q): 2×2 inertia matrix (eq. 28)."""
function planar2r_M(q)
    mu = _kd_M(_kd_kin(q, Float64[]), Float64[])
    M = zeros(2, 2)
    M[1, 1] = mu[1]
    M[1, 2] = mu[2]; M[2, 1] = mu[2]
    M[2, 2] = mu[3]
    return M
end

"""planar2r_C(q, qd): 2×2 Coriolis matrix (eq. 52)."""
function planar2r_C(q, qd)
    c = _kd_C(_kd_kin(q, Float64[]), qd, Float64[])
    return permutedims(reshape(c, 2, 2))
end

"""planar2r_g(q): gravity vector (eq. 45)."""
function planar2r_g(q)
    return _kd_g(q, Float64[])
end

"""planar2r_tau(q, qd, qdd): inverse dynamics."""
function planar2r_tau(q, qd, qdd)
    t = _kd_tau(_kd_kin(q, Float64[]), qd, qdd, Float64[])
    return t
end

end # module
