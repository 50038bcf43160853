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

#if KD_W > 1
KD_HIDDEN void kv_tau(const kd_v *restrict k, const kd_v *restrict qd, const kd_v *restrict qdd, const double *restrict p, kd_v *restrict out)
{
    (void)p;
    const kd_v t0 = -qd[1] - qd[2];
    const kd_v t1 = k[3]*qd[4] + t0;
    const kd_v t2 = k[6]*qd[5] + t1;
    const kd_v t3 = k[1]*qd[3] + qd[0];
    const kd_v t4 = k[4]*qd[4] + t3;
    const kd_v t5 = k[7]*qd[5] + t4;
    const kd_v t6 = k[11]*qd[3];
    const kd_v t7 = k[14]*qd[4] + t6;
    const kd_v t8 = k[17]*qd[5] + t7;
    const kd_v t9 = k[9]*qd[2];
    const kd_v t10 = k[12]*qd[3] + t9;
    const kd_v t11 = k[15]*qd[4] + t10;
    const kd_v t12 = k[18]*qd[5] + t11;
    const kd_v t13 = k[7]*t2 - k[6]*t5;
    const kd_v t14 = k[4]*t1 - k[3]*t4;
    const kd_v t15 = k[1]*t0;
    const kd_v t16 = qd[0]*qd[1];
    const kd_v t17 = qd[0]*qd[2] + t16;
    const kd_v t18 = k[0]*qdd[3] + qd[3]*t15 + t17;
    const kd_v t19 = k[2]*qdd[4] + qd[4]*t14 + t18;
    const kd_v t20 = k[5]*qdd[5] + qd[5]*t13 + t19;
    const kd_v t21 = k[0]*qd[3];
    const kd_v t22 = k[2]*qd[4] + t21;
    const kd_v t23 = k[5]*qd[5] + t22;
    const kd_v t24 = k[5]*t5 - k[7]*t23;
    const kd_v t25 = k[2]*t4 - k[4]*t22;
    const kd_v t26 = k[0]*t3 - k[1]*t21;
    const kd_v t27 = -qdd[1] - qdd[2];
    const kd_v t28 = qd[3]*t26 + t27;
    const kd_v t29 = k[3]*qdd[4] + qd[4]*t25 + t28;
    const kd_v t30 = k[6]*qdd[5] + qd[5]*t24 + t29;
    const kd_v t31 = k[6]*t23 - k[5]*t2;
    const kd_v t32 = k[3]*t22 - k[2]*t1;
    const kd_v t33 = -k[0]*t0;
    const kd_v t34 = k[1]*qdd[3] + qd[3]*t33 + qdd[0];
    const kd_v t35 = k[4]*qdd[4] + qd[4]*t32 + t34;
    const kd_v t36 = k[7]*qdd[5] + qd[5]*t31 + t35;
    const kd_v t37 = 0.6718299999999999*qd[1];
    const kd_v t38 = t37;
    const kd_v t39 = k[8]*qd[2] + t38;
    const kd_v t40 = k[10]*qd[3] + t39;
    const kd_v t41 = k[13]*qd[4] + t40;
    const kd_v t42 = k[16]*qd[5] + t41;
    const kd_v t43 = (k[16]*t5 + k[5]*t12) - (k[18]*t23 + k[7]*t42);
    const kd_v t44 = (k[13]*t4 + k[2]*t11) - (k[15]*t22 + k[4]*t41);
    const kd_v t45 = (k[0]*t10 + k[10]*t3) - (k[1]*t40 + k[12]*t21);
    const kd_v t46 = k[8]*qd[0];
    const kd_v t47 = 0.6718299999999999*qd[0];
    const kd_v t48 = qd[1]*t47;
    const kd_v t49 = qd[2]*t46 + t48;
    const kd_v t50 = k[11]*qdd[3] + qd[3]*t45 + t49;
    const kd_v t51 = k[14]*qdd[4] + qd[4]*t44 + t50;
    const kd_v t52 = k[17]*qdd[5] + qd[5]*t43 + t51;
    const kd_v t53 = (k[17]*t23 + k[6]*t42) - (k[16]*t2 + k[5]*t8);
    const kd_v t54 = (k[14]*t22 + k[3]*t41) - (k[13]*t1 + k[2]*t7);
    const kd_v t55 = k[11]*t21 - k[0]*t6 - k[10]*t0;
    const kd_v t56 = -k[8]*t0 - t39;
    const kd_v t57 = t37 - t38;
    const kd_v t58 = 9.81 + qd[1]*t57;
    const kd_v t59 = k[9]*qdd[2] + qd[2]*t56 + t58;
    const kd_v t60 = k[12]*qdd[3] + qd[3]*t55 + t59;
    const kd_v t61 = k[15]*qdd[4] + qd[4]*t54 + t60;
    const kd_v t62 = k[18]*qdd[5] + qd[5]*t53 + t61;
    const kd_v t63 = (k[53]*t42 + k[55]*t2) + ((k[57]*t23) + (k[59]*t5 - k[51]*t12));
    const kd_v t64 = (k[51]*t8 + k[56]*t5) + ((k[58]*t23) + (k[59]*t2 - k[52]*t42));
    const kd_v t65 = 0.09*t8 + k[51]*t5 - k[53]*t23;
    const kd_v t66 = 0.09*t12 + k[52]*t23 - k[51]*t2;
    const kd_v t67 = ((k[52]*t62 + k[54]*t20) + (k[57]*t30 + k[58]*t36)) + ((t64*t2 + t66*t8) - ((k[53]*t52) + (t63*t5 + t65*t12)));
    const kd_v t68 = (k[18]*t2 + k[7]*t8) - (k[17]*t5 + k[6]*t12);
    const kd_v t69 = (k[15]*t1 + k[4]*t7) - (k[14]*t4 + k[3]*t11);
    const kd_v t70 = k[1]*t6 + k[12]*t0 - k[11]*t3;
    const kd_v t71 = k[9]*t0 + t9;
    const kd_v t72 = 0.6718299999999999*qdd[1];
    const kd_v t73 = k[8]*qdd[2] + qd[2]*t71 + t72;
    const kd_v t74 = k[10]*qdd[3] + qd[3]*t70 + t73;
    const kd_v t75 = k[13]*qdd[4] + qd[4]*t69 + t74;
    const kd_v t76 = k[16]*qdd[5] + qd[5]*t68 + t75;
    const kd_v t77 = (k[52]*t12 + k[54]*t23) + ((k[57]*t2) + (k[58]*t5 - k[53]*t8));
    const kd_v t78 = 0.09*t42 + k[53]*t2 - k[52]*t5;
    const kd_v t79 = ((k[53]*t76 + k[55]*t30) + (k[57]*t20 + k[59]*t36)) + ((t77*t5 + t78*t12) - ((k[51]*t62) + (t64*t23 + t66*t42)));
    const kd_v t80 = ((k[51]*t52 + k[56]*t36) + (k[58]*t20 + k[59]*t30)) + ((t63*t23 + t65*t42) - ((k[52]*t76) + (t77*t2 + t78*t8)));
    const kd_v t81 = (0.09*t76 + k[53]*t30) + ((t66*t2) - (k[52]*t36 + t65*t5));
    const kd_v t82 = (0.09*t52 + k[51]*t36) + ((t78*t5) - (k[53]*t20 + t66*t23));
    const kd_v t83 = (0.09*t62 + k[52]*t20) + ((t65*t23) - (k[51]*t30 + t78*t2));
    const kd_v t84 = ((0.19406450566800004*qdd[5]) + (k[16]*t81 + k[17]*t82)) + ((k[18]*t83 + k[5]*t67) + (k[6]*t79 + k[7]*t80));
    const kd_v t85 = (k[44]*t41 + k[46]*t1) + ((k[48]*t22) + (k[50]*t4 - k[43]*t11));
    const kd_v t86 = (0.051017*t41 + k[43]*t7) + ((k[47]*t4) + (k[49]*t22 + k[50]*t1));
    const kd_v t87 = 0.34*t7 + k[43]*t4 - k[44]*t22;
    const kd_v t88 = 0.34*t11 - 0.051017*t22 - k[43]*t1;
    const kd_v t89 = ((k[45]*t19 + k[48]*t29) + (k[49]*t35 + t86*t1)) + ((t88*t7 - 0.051017*t61) - ((k[44]*t51) + (t85*t4 + t87*t11)));
    const kd_v t90 = t89 + t67;
    const kd_v t91 = (k[45]*t22 + k[48]*t1) + ((k[49]*t4) - (0.051017*t11 + k[44]*t7));
    const kd_v t92 = 0.051017*t4 + 0.34*t41 + k[44]*t1;
    const kd_v t93 = ((k[44]*t75 + k[46]*t29) + (k[48]*t19 + k[50]*t35)) + ((t91*t4 + t92*t11) - ((k[43]*t61) + (t86*t22 + t88*t41)));
    const kd_v t94 = t93 + t79;
    const kd_v t95 = ((0.051017*t75 + k[43]*t51) + (k[47]*t35 + k[49]*t19)) + ((k[50]*t29 + t85*t22) + ((t87*t41) - (t91*t1 + t92*t7)));
    const kd_v t96 = t95 + t80;
    const kd_v t97 = (0.051017*t35 + 0.34*t75) + ((k[44]*t29) + (t88*t1 - t87*t4));
    const kd_v t98 = t97 + t81;
    const kd_v t99 = (0.34*t51 + k[43]*t35) + ((t92*t4) - (k[44]*t19 + t88*t22));
    const kd_v t100 = t99 + t82;
    const kd_v t101 = (0.34*t61 + t87*t22) - ((0.051017*t19) + (k[43]*t29 + t92*t1));
    const kd_v t102 = t101 + t83;
    const kd_v t103 = ((0.17070629165700002*qdd[4]) + (k[13]*t98 + k[14]*t100)) + ((k[15]*t102 + k[2]*t90) + (k[3]*t94 + k[4]*t96));
    const kd_v t104 = (k[36]*t40 + k[38]*t0) + ((k[40]*t21) + (k[42]*t3 - k[35]*t10));
    const kd_v t105 = (0.12304099999999998*t40 + k[35]*t6) + ((k[39]*t3) + (k[41]*t21 + k[42]*t0));
    const kd_v t106 = 0.82*t6 + k[35]*t3 - k[36]*t21;
    const kd_v t107 = 0.82*t10 - 0.12304099999999998*t21 - k[35]*t0;
    const kd_v t108 = ((k[37]*t18 + k[40]*t28) + (k[41]*t34 + t0*t105)) + ((t107*t6 - 0.12304099999999998*t60) - ((k[36]*t50) + (t104*t3 + t106*t10)));
    const kd_v t109 = t108 + t90;
    const kd_v t110 = (k[37]*t21 + k[40]*t0) + ((k[41]*t3) - (0.12304099999999998*t10 + k[36]*t6));
    const kd_v t111 = 0.12304099999999998*t3 + 0.82*t40 + k[36]*t0;
    const kd_v t112 = ((0.12304099999999998*t74 + k[35]*t50) + (k[39]*t34 + k[41]*t18)) + ((k[42]*t28 + t21*t104) + ((t106*t40) - (t0*t110 + t111*t6)));
    const kd_v t113 = t112 + t96;
    const kd_v t114 = (0.12304099999999998*t34 + 0.82*t74) + ((k[36]*t28) + (t0*t107 - t3*t106));
    const kd_v t115 = t114 + t98;
    const kd_v t116 = (0.82*t50 + k[35]*t34) + ((t3*t111) - (k[36]*t18 + t21*t107));
    const kd_v t117 = t116 + t100;
    const kd_v t118 = (0.82*t60 + t21*t106) - ((0.12304099999999998*t18) + (k[35]*t28 + t0*t111));
    const kd_v t119 = t118 + t102;
    const kd_v t120 = ((0.19079062612368*qdd[3]) + (k[0]*t109 + k[1]*t113)) + ((k[10]*t115) + (k[11]*t117 + k[12]*t119));
    const kd_v t121 = k[32]*t0 + k[33]*qd[0] - 0.78792*t9;
    const kd_v t122 = 0.78792*qd[0] + 4.8*t39 + k[28]*t0;
    const kd_v t123 = 4.8*t9 - k[27]*t0;
    const kd_v t124 = ((k[28]*t73 + k[30]*t27) + (k[32]*t17 + k[34]*qdd[0])) + ((qd[0]*t121 + t9*t122) - (k[27]*t59 + t39*t123));
    const kd_v t125 = ((k[36]*t74 + k[38]*t28) + (k[40]*t18 + k[42]*t34)) + ((t110*t3 + t111*t10) - ((k[35]*t60) + (t21*t105 + t107*t40)));
    const kd_v t126 = t125 + t94;
    const kd_v t127 = t124 + t126;
    const kd_v t128 = k[27]*qd[0];
    const kd_v t129 = (0.78792*qdd[0] + 4.8*t73) + ((k[28]*t27) + (t0*t123 - qd[0]*t128));
    const kd_v t130 = t129 + t115;
    const kd_v t131 = (4.8*t59 - 0.78792*t17) - (k[27]*t27 + t0*t122);
    const kd_v t132 = t131 + t119;
    const kd_v t133 = (0.576873331938*qdd[2] + k[8]*t130) + (k[9]*t132 - t127);
    const kd_v t134 = k[25]*qd[0] - k[24]*qd[1];
    const kd_v t135 = k[19]*qd[1];
    const kd_v t136 = ((k[20]*t72) + (k[24]*t16 + k[26]*qdd[0])) + ((qd[0]*t134 - k[19]*t58) - (k[22]*qdd[1] + t38*t135));
    const kd_v t137 = t136 + t127;
    const kd_v t138 = k[19]*qd[0];
    const kd_v t139 = (17.4*t72 + 3.9585*qdd[0]) - ((k[20]*qdd[1]) + (qd[0]*t138 + qd[1]*t135));
    const kd_v t140 = t139 + t130;
    const kd_v t141 = 0.6718299999999999*t140 + 2.324814845*qdd[1] - t137;
    const kd_v t142 = 0.35*qdd[0];
    const kd_v t143 = ((3.9585*t72) + (k[19]*t48 + k[23]*qdd[0])) + ((k[25]*t16 + qd[1]*t134) + (t38*t138 - k[26]*qdd[1]));
    const kd_v t144 = ((0.78792*t73) + (k[27]*t49 + k[31]*qdd[0])) + ((k[33]*t17 + k[34]*t27) + (t39*t128 - t0*t121));
    const kd_v t145 = t144 + t113;
    const kd_v t146 = t143 + t145;
    const kd_v t147 = t142 + t146;
    const kd_v t148 = 0.784029968642*qdd[0] + t147;
    out[0] = t148;
    out[1] = t141;
    out[2] = t133;
    out[3] = t120;
    out[4] = t103;
    out[5] = t84;
}
#endif
