function g = planar2r_g(q)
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
  % g = planar2r_g(q): gravity vector (eq. 45), 2x1
  g = kd_g(q, []);
end

function out = kd_g(q, p)
  t0 = sin(q(1));
  t1 = -9.81*t0;
  t2 = sin(q(2));
  t3 = 0.4*t2;
  t4 = 0.8*t3;
  t5 = -t4*t1;
  t6 = cos(q(1));
  t7 = -9.81*t6;
  t8 = cos(q(2));
  t9 = 0.4*t8 + 1.0;
  t10 = 0.8*t9;
  t11 = 0.5 + t10;
  t12 = -(t11*t7 + t5);
  t13 = -(t10*t7 + t5 - 0.8*t7);
  out = zeros(2, 1);
  out(1) = t12;
  out(2) = t13;
end
