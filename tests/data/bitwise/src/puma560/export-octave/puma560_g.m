function g = puma560_g(q)
  % krondyn 0.1.0: closed-form dynamics of "puma560" (n = 6), generated; do not edit.
  % Robot description sha256: 3edf481b0623013df2a7e71c583171d4d98aefbde0e7f7d3168bd111f6df8c53
  % Source: puma560
  %
  % tau = M(q) qdd + C(q, qd) qd + g(q) + friction(qd)
  %   M: inertia matrix (Le, Nguyen & Nguyen 2020, eq. 28), symmetric, incl. rotor inertia G^2 Jm
  %   C: Coriolis/centrifugal matrix by the Kronecker formula (eq. 52), Mdot - 2C skew-symmetric
  %   g: gravity vector (eq. 45)
  %   friction: G^2 B qd + |G| Tc+ (qd > 0) or |G| Tc- (qd < 0), 0 at rest,
  %     + phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2)), the sigmoid friction
  %     phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)) in a form that cannot overflow
  %
  % Joint order and units (SI):
  %   q1: revolute (rad, rad/s, rad/s^2; torque N m)
  %   q2: revolute (rad, rad/s, rad/s^2; torque N m)
  %   q3: revolute (rad, rad/s, rad/s^2; torque N m)
  %   q4: revolute (rad, rad/s, rad/s^2; torque N m)
  %   q5: revolute (rad, rad/s, rad/s^2; torque N m)
  %   q6: revolute (rad, rad/s, rad/s^2; torque N m)
  %
  % Indices are 1-based; M(i, j) = M_ij.
  % Functions:
  % g = puma560_g(q): gravity vector (eq. 45), 6x1
  g = kd_g(q, []);
end

function out = kd_g(q, p)
  t0 = cos(q(2));
  t1 = sin(q(2));
  t2 = 0.068*t0 - 0.006*t1;
  t3 = 17.4*t2;
  t4 = 0.4318*t0;
  t5 = cos(q(3));
  t6 = sin(q(3));
  t7 = -t0*t6 - t5*t1;
  t8 = 0.07*t7 + t4;
  t9 = 4.8*t8;
  t10 = t0*t5 - t6*t1;
  t11 = 0.0203*t10 + t4;
  t12 = 0.45080000000000003*t7 + t11;
  t13 = 0.82*t12;
  t14 = 0.4318*t7 + t11;
  t15 = 0.34*t14;
  t16 = cos(q(4));
  t17 = t10*t16;
  t18 = cos(q(5));
  t19 = sin(q(5));
  t20 = t7*t18 - t17*t19;
  t21 = 0.032*t20 + t14;
  t22 = 0.09*t21;
  t23 = t15 + t22;
  t24 = t23 + t13;
  t25 = t24 + t9;
  t26 = t3 + t25;
  t27 = 9.81*t26;
  t28 = -(59.350500000000004*t4 - 9.81*t25);
  t29 = 0.15005*t7;
  t30 = sin(q(4));
  t31 = -t30*t19;
  t32 = 0.032*t31 - 0.15005;
  t33 = 0.09*t32;
  t34 = t33 - 0.051017;
  t35 = t34 - 0.12304099999999998;
  t36 = -(-12.262500000000001*t29 - 9.81*t35*t7);
  t37 = -t10*t30;
  t38 = -0.15005*t37 - t16*t14;
  t39 = -(9.81*t34*t37 - 4.218300000000001*t38 - 9.81*t23*t16);
  t40 = 0.15005*t20 + t14*t31;
  t41 = -(9.81*t22*t31 - 0.8829*t40 - 9.81*t33*t20);
  out = zeros(6, 1);
  out(1) = 0.0;
  out(2) = t27;
  out(3) = t28;
  out(4) = t36;
  out(5) = t39;
  out(6) = t41;
end
