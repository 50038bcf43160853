#include "kd.h"

#if KD_W > 1


#define kv_splat(x) ((kd_v){0} + (x))
static inline void kv_sincos(kd_v x, kd_v *s, kd_v *c)
{
    kd_v a, b;
    for (int l = 0; l < KD_W; l++) { a[l] = sin(x[l]); b[l] = cos(x[l]); }
    *s = a; *c = b;
}
#define KV_MAP1(name, f) static inline kd_v name(kd_v x) { kd_v r; for (int l = 0; l < KD_W; l++) r[l] = f(x[l]); return r; }
KV_MAP1(kv_sin, sin)
KV_MAP1(kv_cos, cos)
KV_MAP1(kv_tan, tan)
KV_MAP1(kv_sqrt, sqrt)
KV_MAP1(kv_exp, exp)
KV_MAP1(kv_log, log)
KV_MAP1(kv_fabs, fabs)
static inline kd_v kv_pow(kd_v x, double y) { kd_v r; for (int l = 0; l < KD_W; l++) r[l] = pow(x[l], y); return r; }


#endif

KD_HIDDEN void kd_kin(const double *restrict q, const double *restrict p, double *restrict out)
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

#if KD_W > 1
KD_HIDDEN void kv_kin(const kd_v *restrict q, const double *restrict p, kd_v *restrict out)
{
    (void)p;
    kd_v t0, t2; kv_sincos(q[0], &t0, &t2);
    const kd_v t1 = -9.81*t0;
    const kd_v t3 = -9.81*t2;
    kd_v t7, t4; kv_sincos(q[1], &t7, &t4);
    const kd_v t5 = 0.4*t4 + 1.0;
    const kd_v t6 = 0.8*t5;
    const kd_v t8 = 0.4*t7;
    const kd_v t9 = 0.8*t8;
    const kd_v t10 = t6*t5;
    const kd_v t11 = 0.0003333333333333334*t4;
    const kd_v t12 = -0.04283333333333334*t7;
    const kd_v t13 = t4*t11 - t7*t12;
    const kd_v t14 = t9*t8;
    const kd_v t15 = t14 + t10;
    const kd_v t16 = t13 + t15 - t10;
    const kd_v t17 = 0.0003333333333333334*t7;
    const kd_v t18 = 0.04283333333333334*t4;
    const kd_v t19 = t18*t4 + t17*t7;
    const kd_v t20 = t19 + t15 - t14;
    const kd_v t21 = 0.04283333333333334 + t15;
    const kd_v t22 = t7*t11 + t4*t12;
    const kd_v t23 = t22 - t6*t8;
    const kd_v t24 = 0.5 + t6;
    const kd_v t25 = 0.0004166666666666763 + t16;
    const kd_v t26 = 0.3335416666666666 + t20;
    const kd_v t27 = 0.3335416666666666 + t21;
    const kd_v t28 = t21 - t6;
    const kd_v t29 = t6 - 0.8;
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
#endif

KD_HIDDEN void kd_tau(const double *restrict k, const double *restrict qd, const double *restrict qdd, const double *restrict p, double *restrict out)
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

#if KD_W > 1
KD_HIDDEN void kv_tau(const kd_v *restrict k, const kd_v *restrict qd, const kd_v *restrict qdd, const double *restrict p, kd_v *restrict out)
{
    (void)p;
    const kd_v t0 = -qd[1];
    const kd_v t1 = qdd[0] + qdd[1];
    const kd_v t2 = qd[0] + qd[1];
    const kd_v t3 = t2 + t0;
    const kd_v t4 = qd[1]*t3 - k[13];
    const kd_v t5 = -qdd[1] - k[14];
    const kd_v t6 = -k[1]*t2;
    const kd_v t7 = (k[0]*t5 + k[4]*t1) - (k[1]*t4 + t6*t0);
    const kd_v t8 = 0.8*t5 + k[0]*t1 + t2*t6;
    const kd_v t9 = t7 - t8;
    const kd_v t10 = 0.3335416666666666*qdd[0] - 0.5*k[14];
    const kd_v t11 = t10 + t7;
    out[0] = t11;
    out[1] = t9;
}
#endif

KD_HIDDEN void kd_g(const double *restrict q, const double *restrict p, double *restrict out)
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

#if KD_W > 1
KD_HIDDEN void kv_g(const kd_v *restrict q, const double *restrict p, kd_v *restrict out)
{
    (void)p;
    kd_v t0, t6; kv_sincos(q[0], &t0, &t6);
    const kd_v t1 = -9.81*t0;
    kd_v t2, t8; kv_sincos(q[1], &t2, &t8);
    const kd_v t3 = 0.4*t2;
    const kd_v t4 = 0.8*t3;
    const kd_v t5 = -t4*t1;
    const kd_v t7 = -9.81*t6;
    const kd_v t9 = 0.4*t8 + 1.0;
    const kd_v t10 = 0.8*t9;
    const kd_v t11 = 0.5 + t10;
    const kd_v t12 = -(t11*t7 + t5);
    const kd_v t13 = -(t10*t7 + t5 - 0.8*t7);
    out[0] = t12;
    out[1] = t13;
}
#endif

KD_HIDDEN void kd_C(const double *restrict k, const double *restrict qd, const double *restrict p, double *restrict out)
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

#if KD_W > 1
KD_HIDDEN void kv_C(const kd_v *restrict k, const kd_v *restrict qd, const double *restrict p, kd_v *restrict out)
{
    (void)p;
    const kd_v t0 = -qd[1];
    const kd_v t1 = k[1]*t0;
    const kd_v t2 = qd[0] + qd[1];
    const kd_v t3 = t2 + t0;
    const kd_v t4 = t1 - k[1]*t3;
    const kd_v t5 = -k[1]*t2;
    const kd_v t6 = -t5;
    const kd_v t7 = t1 + t6;
    const kd_v t8 = t4 + t6;
    out[0] = t1;
    out[1] = t4;
    out[2] = t7;
    out[3] = t8;
}
#endif

KD_HIDDEN void kd_friction(const double *restrict p, double *restrict out)
{
    (void)p;
    out[0] = 0.0;
    out[1] = 0.0;
    out[2] = 0.0;
    out[3] = 0.0;
    out[4] = 0.0;
    out[5] = 0.0;
    out[6] = 0.0;
    out[7] = 0.0;
    out[8] = 0.0;
    out[9] = 0.0;
    out[10] = 0.0;
    out[11] = 0.0;
}

#if KD_W > 1
KD_HIDDEN void kv_gk(const kd_v *restrict k, const double *restrict p, kd_v *restrict out)
{
    (void)p;
    const kd_v t0 = -k[1]*k[13];
    const kd_v t1 = -(k[14]*k[6] + t0);
    const kd_v t2 = -(k[0]*k[14] + t0 - 0.8*k[14]);
    out[0] = t1;
    out[1] = t2;
}
#endif

KD_HIDDEN void kd_gk(const double *restrict k, const double *restrict p, double *restrict out)
{
    (void)p;
    const double t0 = -k[1]*k[13];
    const double t1 = -(k[14]*k[6] + t0);
    const double t2 = -(k[0]*k[14] + t0 - 0.8*k[14]);
    out[0] = t1;
    out[1] = t2;
}

#if KD_W > 1
KD_HIDDEN void kv_M(const kd_v *restrict k, const double *restrict p, kd_v *restrict out)
{
    (void)p;
    const kd_v t0 = k[11] - k[12];
    out[0] = k[9];
    out[1] = k[11];
    out[2] = t0;
}
#endif

KD_HIDDEN void kd_M(const double *restrict k, const double *restrict p, double *restrict out)
{
    (void)p;
    const double t0 = k[11] - k[12];
    out[0] = k[9];
    out[1] = k[11];
    out[2] = t0;
}
