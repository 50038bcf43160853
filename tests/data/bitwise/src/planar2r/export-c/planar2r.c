/*
 * krondyn 0.1.0: closed-form dynamics of "planar2r" (n = 2), generated; do not edit.
 * Robot description sha256: 2a1b0e854bab39a08218c37dc7a0a4de0f639c6c1f6078e2ada5567deff39626
 * Source: planar2r
 * Build: cc -std=c99 -O2 -c planar2r.c; link the program with -lm (the kernels call sin, cos
 * and sqrt from the C math library), e.g. cc main.c planar2r.o -lm.
 */
#include "planar2r.h"
#include <math.h>

static void kd_kin(const double *restrict q, const double *restrict p, double *restrict out)
{
    (void)p;
    const double t0 = sin(q[0]);
    const double t1 = -9.81*t0;
    const double t2 = cos(q[0]);
    const double t3 = -9.81*t2;
    const double t4 = cos(q[1]);
    const double t5 = 0.4*t4 + 1.0;
    const double t6 = 0.8*t5;
    const double t7 = sin(q[1]);
    const double t8 = 0.4*t7;
    const double t9 = 0.8*t8;
    const double t10 = t6*t5;
    const double t11 = 0.0003333333333333334*t4;
    const double t12 = -0.04283333333333334*t7;
    const double t13 = t4*t11 - t7*t12;
    const double t14 = t9*t8;
    const double t15 = t14 + t10;
    const double t16 = t13 + t15 - t10;
    const double t17 = 0.0003333333333333334*t7;
    const double t18 = 0.04283333333333334*t4;
    const double t19 = t18*t4 + t17*t7;
    const double t20 = t19 + t15 - t14;
    const double t21 = 0.04283333333333334 + t15;
    const double t22 = t7*t11 + t4*t12;
    const double t23 = t22 - t6*t8;
    const double t24 = 0.5 + t6;
    const double t25 = 0.0004166666666666763 + t16;
    const double t26 = 0.3335416666666666 + t20;
    const double t27 = 0.3335416666666666 + t21;
    const double t28 = t21 - t6;
    const double t29 = t6 - 0.8;
    out[0] = t6;
    out[1] = t9;
    out[2] = t16;
    out[3] = t20;
    out[4] = t21;
    out[5] = t23;
    out[6] = t24;
    out[7] = t25;
    out[8] = t26;
    out[9] = t27;
    out[10] = -t9;
    out[11] = t28;
    out[12] = t29;
    out[13] = t1;
    out[14] = t3;
}

static void kd_g(const double *restrict q, const double *restrict p, double *restrict out)
{
    (void)p;
    const double t0 = sin(q[0]);
    const double t1 = -9.81*t0;
    const double t2 = sin(q[1]);
    const double t3 = 0.4*t2;
    const double t4 = 0.8*t3;
    const double t5 = -t4*t1;
    const double t6 = cos(q[0]);
    const double t7 = -9.81*t6;
    const double t8 = cos(q[1]);
    const double t9 = 0.4*t8 + 1.0;
    const double t10 = 0.8*t9;
    const double t11 = 0.5 + t10;
    const double t12 = -(t11*t7 + t5);
    const double t13 = -(t10*t7 + t5 - 0.8*t7);
    out[0] = t12;
    out[1] = t13;
}

static void kd_M(const double *restrict k, const double *restrict p, double *restrict out)
{
    (void)p;
    const double t0 = k[11] - k[12];
    out[0] = k[9];
    out[1] = k[11];
    out[2] = t0;
}

static void kd_C(const double *restrict k, const double *restrict qd, const double *restrict p, double *restrict out)
{
    (void)p;
    const double t0 = -qd[1];
    const double t1 = k[1]*t0;
    const double t2 = qd[0] + qd[1];
    const double t3 = t2 + t0;
    const double t4 = t1 - k[1]*t3;
    const double t5 = -k[1]*t2;
    const double t6 = -t5;
    const double t7 = t1 + t6;
    const double t8 = t4 + t6;
    out[0] = t1;
    out[1] = t4;
    out[2] = t7;
    out[3] = t8;
}

static void kd_tau(const double *restrict k, const double *restrict qd, const double *restrict qdd, const double *restrict p, double *restrict out)
{
    (void)p;
    const double t0 = -qd[1];
    const double t1 = qdd[0] + qdd[1];
    const double t2 = qd[0] + qd[1];
    const double t3 = t2 + t0;
    const double t4 = qd[1]*t3 - k[13];
    const double t5 = -qdd[1] - k[14];
    const double t6 = -k[1]*t2;
    const double t7 = (k[0]*t5 + k[4]*t1) - (k[1]*t4 + t6*t0);
    const double t8 = 0.8*t5 + k[0]*t1 + t2*t6;
    const double t9 = t7 - t8;
    const double t10 = 0.3335416666666666*qdd[0] - 0.5*k[14];
    const double t11 = t10 + t7;
    out[0] = t11;
    out[1] = t9;
}

void planar2r_M(const double *q, double *M)
{
    double k[15], mu[3];
    int u = 0;
    kd_kin(q, 0, k);
    kd_M(k, 0, mu);
    for (int i = 0; i < 2; i++)
        for (int j = i; j < 2; j++, u++) { M[i * 2 + j] = mu[u]; M[j * 2 + i] = mu[u]; }
}

void planar2r_C(const double *q, const double *qd, double *C)
{
    double k[15];
    kd_kin(q, 0, k);
    kd_C(k, qd, 0, C);
}

void planar2r_g(const double *q, double *g)
{
    kd_g(q, 0, g);
}

void planar2r_tau(const double *q, const double *qd, const double *qdd, double *tau)
{
    double k[15];
    kd_kin(q, 0, k);
    kd_tau(k, qd, qdd, 0, tau);
}
