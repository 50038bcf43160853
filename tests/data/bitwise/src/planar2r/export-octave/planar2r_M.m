function M = planar2r_M(q)
  % krondyn 0.1.0: closed-form dynamics of "planar2r" (n = 2), generated; do not edit.
  % Robot description sha256: 2a1b0e854bab39a08218c37dc7a0a4de0f639c6c1f6078e2ada5567deff39626
  % Source: planar2r
  %
  % tau = M(q) qdd + C(q, qd) qd + g(q)
  %   M: inertia matrix (Le, Nguyen & Nguyen 2020, eq. 28), symmetric, incl. rotor inertia G^2 Jm
  %   C: Coriolis/centrifugal matrix by the Kronecker formula (eq. 52), Mdot - 2C skew-symmetric
  %   g: gravity vector (eq. 45)
  %
  % Joint order and units (SI):
  %   q1: revolute (rad, rad/s, rad/s^2; torque N m)
  %   q2: revolute (rad, rad/s, rad/s^2; torque N m)
  %
  % Indices are 1-based; M(i, j) = M_ij.
  % Functions:
  % M = planar2r_M(q): 2x2 inertia matrix (eq. 28)
  mu = kd_M(kd_kin(q, []), []);
  M = zeros(2, 2);
  M(1, 1) = mu(1);
  M(1, 2) = mu(2); M(2, 1) = mu(2);
  M(2, 2) = mu(3);
end

function out = kd_kin(q, p)
  t0 = sin(q(1));
  t1 = -9.81*t0;
  t2 = cos(q(1));
  t3 = -9.81*t2;
  t4 = cos(q(2));
  t5 = 0.4*t4 + 1.0;
  t6 = 0.8*t5;
  t7 = sin(q(2));
  t8 = 0.4*t7;
  t9 = 0.8*t8;
  t10 = t6*t5;
  t11 = 0.0003333333333333334*t4;
  t12 = -0.04283333333333334*t7;
  t13 = t4*t11 - t7*t12;
  t14 = t9*t8;
  t15 = t14 + t10;
  t16 = t13 + t15 - t10;
  t17 = 0.0003333333333333334*t7;
  t18 = 0.04283333333333334*t4;
  t19 = t18*t4 + t17*t7;
  t20 = t19 + t15 - t14;
  t21 = 0.04283333333333334 + t15;
  t22 = t7*t11 + t4*t12;
  t23 = t22 - t6*t8;
  t24 = 0.5 + t6;
  t25 = 0.0004166666666666763 + t16;
  t26 = 0.3335416666666666 + t20;
  t27 = 0.3335416666666666 + t21;
  t28 = t21 - t6;
  t29 = t6 - 0.8;
  out = zeros(15, 1);
  out(1) = t6;
  out(2) = t9;
  out(3) = t16;
  out(4) = t20;
  out(5) = t21;
  out(6) = t23;
  out(7) = t24;
  out(8) = t25;
  out(9) = t26;
  out(10) = t27;
  out(11) = -t9;
  out(12) = t28;
  out(13) = t29;
  out(14) = t1;
  out(15) = t3;
end

function out = kd_M(k, p)
  t0 = k(12) - k(13);
  out = zeros(3, 1);
  out(1) = k(10);
  out(2) = k(12);
  out(3) = t0;
end
