/*
 * krondyn 0.1.0: closed-form dynamics of "random" (n = 5), generated; do not edit.
 * Robot description sha256: 9f15df10d01be36ece4b997bd2614de83f47da4a7e66bd2f837a54eddaa8bc55
 * Source: <robot>
 *
 * tau = M(q) qdd + C(q, qd) qd + g(q) + friction(qd)
 *   M: inertia matrix (Le, Nguyen & Nguyen 2020, eq. 28), symmetric, incl. rotor inertia G^2 Jm
 *   C: Coriolis/centrifugal matrix by the Kronecker formula (eq. 52), Mdot - 2C skew-symmetric
 *   g: gravity vector (eq. 45)
 *   friction: G^2 B qd + |G| Tc+ (qd > 0) or |G| Tc- (qd < 0), 0 at rest,
 *     + phi1/2 (tanh(phi2 (qd + phi3)/2) - tanh(phi2 phi3/2)), the sigmoid friction
 *     phi1/(1 + exp(-phi2 (qd + phi3))) - phi1/(1 + exp(-phi2 phi3)) in a form that cannot overflow
 *
 * Joint order and units (SI):
 *   q1: revolute (rad, rad/s, rad/s^2; torque N m)
 *   q2: revolute (rad, rad/s, rad/s^2; torque N m)
 *   q3: prismatic (m, m/s, m/s^2; force N)
 *   q4: revolute (rad, rad/s, rad/s^2; torque N m)
 *   q5: revolute (rad, rad/s, rad/s^2; torque N m)
 *
 * Arrays are row-major: M[i*5 + j] = M_ij (0-based).
 * Functions:
 *   void random_M(const double *q, double *M);  -- M: 5x5, row-major
 *   void random_C(const double *q, const double *qd, double *C);  -- C: 5x5, row-major
 *   void random_g(const double *q, double *g);  -- g: 5
 *   void random_tau(const double *q, const double *qd, const double *qdd, double *tau);  -- tau: 5 (includes friction)
 *
 * Build: cc -std=c99 -O2 -c random.c; link the program with -lm (the kernels call sin, cos
 * and sqrt from the C math library), e.g. cc main.c random.o -lm.
 */
#ifndef KRONDYN_RANDOM_H
#define KRONDYN_RANDOM_H

#define RANDOM_N 5
#define RANDOM_NP 0

void random_M(const double *q, double *M);
void random_C(const double *q, const double *qd, double *C);
void random_g(const double *q, double *g);
void random_tau(const double *q, const double *qd, const double *qdd, double *tau);

#endif /* KRONDYN_RANDOM_H */
