/* krondyn 0.1.0: generated code for random (n = 5); do not edit. */
#ifndef KD_H
#define KD_H
#include <math.h>
#define KD_N 5
#define KD_NP 0
#define KD_NPA 1
#define KD_NK 109
#define KD_NKA 109
#define KD_NU 15
#define KD_COST_g 1044
#define KD_COST_kin 1407
#define KD_COST_M 58
#define KD_COST_gk 57
#define KD_COST_C 686
#define KD_COST_tau 566
#define KD_COST_friction 1
#if defined(__GNUC__)
#define KD_HIDDEN __attribute__((visibility("hidden")))
#define KD_NOINLINE __attribute__((noinline))
#else
#define KD_HIDDEN
#define KD_NOINLINE
#endif
#if defined(__GNUC__) && !defined(KD_NO_VECTOR)
#  if defined(__AVX512F__)
#    define KD_W 8
#  elif defined(__AVX__)
#    define KD_W 4
#  else
#    define KD_W 2
#  endif
typedef double kd_v __attribute__((vector_size(8 * KD_W)));
#else
#  define KD_W 1
#endif
KD_HIDDEN void kd_g(const double *restrict q, const double *restrict p, double *restrict out);
KD_HIDDEN void kd_kin(const double *restrict q, const double *restrict p, double *restrict out);
KD_HIDDEN void kd_M(const double *restrict k, const double *restrict p, double *restrict out);
KD_HIDDEN void kd_gk(const double *restrict k, const double *restrict p, double *restrict out);
KD_HIDDEN void kd_C(const double *restrict k, const double *restrict qd, const double *restrict p, double *restrict out);
KD_HIDDEN void kd_tau(const double *restrict k, const double *restrict qd, const double *restrict qdd, const double *restrict p, double *restrict out);
KD_HIDDEN void kd_friction(const double *restrict p, double *restrict out);
#if KD_W > 1
KD_HIDDEN void kv_g(const kd_v *restrict q, const double *restrict p, kd_v *restrict out);
KD_HIDDEN void kv_kin(const kd_v *restrict q, const double *restrict p, kd_v *restrict out);
KD_HIDDEN void kv_M(const kd_v *restrict k, const double *restrict p, kd_v *restrict out);
KD_HIDDEN void kv_gk(const kd_v *restrict k, const double *restrict p, kd_v *restrict out);
KD_HIDDEN void kv_C(const kd_v *restrict k, const kd_v *restrict qd, const double *restrict p, kd_v *restrict out);
KD_HIDDEN void kv_tau(const kd_v *restrict k, const kd_v *restrict qd, const kd_v *restrict qdd, const double *restrict p, kd_v *restrict out);
#endif
#endif
