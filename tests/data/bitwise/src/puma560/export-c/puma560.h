/*
 * krondyn 0.1.0: closed-form dynamics of "puma560" (n = 6), generated; do not edit.
 * Robot description sha256: 3edf481b0623013df2a7e71c583171d4d98aefbde0e7f7d3168bd111f6df8c53
 * Source: puma560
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
 *   q3: revolute (rad, rad/s, rad/s^2; torque N m)
 *   q4: revolute (rad, rad/s, rad/s^2; torque N m)
 *   q5: revolute (rad, rad/s, rad/s^2; torque N m)
 *   q6: revolute (rad, rad/s, rad/s^2; torque N m)
 *
 * Arrays are row-major: M[i*6 + j] = M_ij (0-based).
 * Functions:
 *   void puma560_M(const double *q, double *M);  -- M: 6x6, row-major
 *   void puma560_C(const double *q, const double *qd, double *C);  -- C: 6x6, row-major
 *   void puma560_g(const double *q, double *g);  -- g: 6
 *   void puma560_tau(const double *q, const double *qd, const double *qdd, double *tau);  -- tau: 6 (includes friction)
 *
 * Build: cc -std=c99 -O2 -c puma560.c; link the program with -lm (the kernels call sin, cos
 * and sqrt from the C math library), e.g. cc main.c puma560.o -lm.
 */
#ifndef KRONDYN_PUMA560_H
#define KRONDYN_PUMA560_H

#define PUMA560_N 6
#define PUMA560_NP 0

void puma560_M(const double *q, double *M);
void puma560_C(const double *q, const double *qd, double *C);
void puma560_g(const double *q, double *g);
void puma560_tau(const double *q, const double *qd, const double *qdd, double *tau);

#endif /* KRONDYN_PUMA560_H */
