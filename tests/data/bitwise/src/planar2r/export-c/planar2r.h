/*
 * krondyn 0.1.0: closed-form dynamics of "planar2r" (n = 2), generated; do not edit.
 * Robot description sha256: 2a1b0e854bab39a08218c37dc7a0a4de0f639c6c1f6078e2ada5567deff39626
 * Source: planar2r
 *
 * tau = M(q) qdd + C(q, qd) qd + g(q)
 *   M: inertia matrix (Le, Nguyen & Nguyen 2020, eq. 28), symmetric, incl. rotor inertia G^2 Jm
 *   C: Coriolis/centrifugal matrix by the Kronecker formula (eq. 52), Mdot - 2C skew-symmetric
 *   g: gravity vector (eq. 45)
 *
 * Joint order and units (SI):
 *   q1: revolute (rad, rad/s, rad/s^2; torque N m)
 *   q2: revolute (rad, rad/s, rad/s^2; torque N m)
 *
 * Arrays are row-major: M[i*2 + j] = M_ij (0-based).
 * Functions:
 *   void planar2r_M(const double *q, double *M);  -- M: 2x2, row-major
 *   void planar2r_C(const double *q, const double *qd, double *C);  -- C: 2x2, row-major
 *   void planar2r_g(const double *q, double *g);  -- g: 2
 *   void planar2r_tau(const double *q, const double *qd, const double *qdd, double *tau);  -- tau: 2
 *
 * Build: cc -std=c99 -O2 -c planar2r.c; link the program with -lm (the kernels call sin, cos
 * and sqrt from the C math library), e.g. cc main.c planar2r.o -lm.
 */
#ifndef KRONDYN_PLANAR2R_H
#define KRONDYN_PLANAR2R_H

#define PLANAR2R_N 2
#define PLANAR2R_NP 0

void planar2r_M(const double *q, double *M);
void planar2r_C(const double *q, const double *qd, double *C);
void planar2r_g(const double *q, double *g);
void planar2r_tau(const double *q, const double *qd, const double *qdd, double *tau);

#endif /* KRONDYN_PLANAR2R_H */
