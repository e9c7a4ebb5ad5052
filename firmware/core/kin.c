/*
 * kin.c - leg IK/FK (eq 2), body transforms (eqs 3-4) and the tick mapping,
 * in integer arithmetic. Constants come from robot_config.h through constant
 * expressions that the compiler folds: no float reaches the target.
 *
 * Internal scales: leg-frame positions Q6 mm (int16, +/-511 mm), squared
 * lengths Q12 mm^2 (int32), radial distance Q16 mm, rotations Q14, unit
 * vectors Q15. Products go through fix_mul16 & co (inline MULs on the AVR).
 * The AVR build runs the body transform as inline assembly (b2l_q6_avr); the
 * portable C (kin_b2l_q6_c) is the reference it must match bit for bit
 * (bench/avr_kin.c checks).
 */
/* Hot path: the tree builds with -Os, under which avr-gcc turns every
 * constant shift into a bit-by-bit loop; -O2 emits byte moves instead. */
#if defined(__AVR__)
#pragma GCC optimize("O2")
#endif
#include "kin.h"

/* Off the per-frame path (commands, setup, tests): size over speed. */
#if defined(__AVR__)
#define KIN_COLD __attribute__((optimize("Os")))
#else
#define KIN_COLD
#endif

#include <stddef.h>
#include <string.h>

#include "fixmath.h"
#include "kin_batch.h"

/* ---- constants from the robot description ------------------------------- */
#define L1_MM ROBOT_GEOMETRY_COXA_MM
#define L2_MM ROBOT_GEOMETRY_FEMUR_MM
#define L3_MM ROBOT_GEOMETRY_TIBIA_MM

#define ROUND_I32(v) ((int32_t)((v) + ((v) >= 0 ? 0.5 : -0.5)))
#define CEIL_I32(v) ((int32_t)(v) + (((v) > (double)(int32_t)(v)) ? 1 : 0))
#define FLOOR_I32(v) ((int32_t)(v) - (((v) < (double)(int32_t)(v)) ? 1 : 0))
#define DEG_BAM(d) ((d) * (65536.0 / 360.0))

#define REACH_Q6 ROUND_I32((L1_MM + L2_MM + L3_MM) * 64.0 + KIN_REACH_TOL_Q6MM)
#define L1_Q16 ROUND_I32(L1_MM * 65536.0)
#define L1SQ_Q12 ROUND_I32(L1_MM * L1_MM * 4096.0)
#define TWO_L1_Q4 ROUND_I32(2.0 * L1_MM * 16.0)
#define RMAX2_Q12 ROUND_I32((L2_MM + L3_MM) * (L2_MM + L3_MM) * 4096.0)
#define RMIN2_Q12 ROUND_I32((L2_MM - L3_MM) * (L2_MM - L3_MM) * 4096.0)
#define L23SQ_Q12 ROUND_I32((L2_MM * L2_MM + L3_MM * L3_MM) * 4096.0)
/* Slack on the outer boundary: 2 (L2 + L3) * tolerance, in Q12 mm^2. */
#define PTOL_Q12 ROUND_I32(2.0 * (L2_MM + L3_MM) * KIN_REACH_TOL_Q6MM * 64.0)
#define L2_Q7 ROUND_I32(L2_MM * 128.0)
#define L3_Q7 ROUND_I32(L3_MM * 128.0)
/* 1 / (2 L2 L3) in Q12 mm^2 as INVA / 2^INVA_SH, INVA a 16-bit mantissa. */
#define A_Q12 (2.0 * L2_MM * L3_MM * 4096.0)
#define INVA_SH 42
#define INVA ROUND_I32(4398046511104.0 / A_Q12)
_Static_assert(A_Q12 > 67108864.0 && A_Q12 < 134217728.0, "2 L2 L3 outside the range INVA_SH is made for");
_Static_assert((L2_MM + L3_MM) * 128.0 < 32000.0, "femur + tibia does not fit Q7 int16");
/* Below this |cos t3| (Q15, 1/sqrt(2)) t3 comes from cos t3 alone. */
#define C3_ACOS_MAX_Q15 23170
#define L1_Q4 ROUND_I32(L1_MM * 16.0)
#define L2_Q4 ROUND_I32(L2_MM * 16.0)
#define L3_Q4 ROUND_I32(L3_MM * 16.0)

/* The Q6 leg frame and the Q12 squares must fit their integers. */
_Static_assert((L1_MM + L2_MM + L3_MM) * 64.0 < 32000.0, "reach does not fit Q6 int16");
_Static_assert(2.0 * L1_MM * 16.0 * (L1_MM + L2_MM + L3_MM + 1.0) * 256.0 < 2147483647.0,
               "2 L1 rho overflows int32");
_Static_assert(2.0 * (L1_MM + L2_MM + L3_MM) * (L1_MM + L2_MM + L3_MM) * 4096.0 < 2147483647.0,
               "squared reach overflows int32");
/* d2 <= RMAX2 + PTOL below 2^28: the normaliser of 1/d is never negative,
 * and p <= RMAX2 suits to16(). */
_Static_assert((L2_MM + L3_MM + 1.0) * (L2_MM + L3_MM + 1.0) * 4096.0 < 268435456.0, "femur + tibia too long for Q7 / d");

#define COXA_MIN_BAM CEIL_I32(DEG_BAM(ROBOT_JOINTS_COXA_MIN_DEG))
#define COXA_MAX_BAM FLOOR_I32(DEG_BAM(ROBOT_JOINTS_COXA_MAX_DEG))
#define FEMUR_MIN_BAM CEIL_I32(DEG_BAM(ROBOT_JOINTS_FEMUR_MIN_DEG))
#define FEMUR_MAX_BAM FLOOR_I32(DEG_BAM(ROBOT_JOINTS_FEMUR_MAX_DEG))
#define TIBIA_MIN_BAM CEIL_I32(DEG_BAM(ROBOT_JOINTS_TIBIA_MIN_DEG))
#define TIBIA_MAX_BAM FLOOR_I32(DEG_BAM(ROBOT_JOINTS_TIBIA_MAX_DEG))
_Static_assert(ROBOT_JOINTS_COXA_MIN_DEG > -180.0 && ROBOT_JOINTS_COXA_MAX_DEG < 180.0 &&
               ROBOT_JOINTS_FEMUR_MIN_DEG > -180.0 && ROBOT_JOINTS_FEMUR_MAX_DEG < 180.0 &&
               ROBOT_JOINTS_TIBIA_MIN_DEG > -180.0 && ROBOT_JOINTS_TIBIA_MAX_DEG < 180.0,
               "joint limits must lie inside one bam turn");

/* ticks = centre + dir * (angle - angle_at_centre) * TICKS_PER_BAM + trim */
#define TICKS_PER_BAM (ROBOT_SERVO_TICKS_PER_REV_RANGE / ROBOT_SERVO_RANGE_DEG * (360.0 / 65536.0))
#define TICKS_PER_BAM_Q20 ROUND_I32(TICKS_PER_BAM * 1048576.0)
#define BAM_PER_TICK_Q8 ROUND_I32(256.0 / TICKS_PER_BAM)
_Static_assert(TICKS_PER_BAM * 1048576.0 < 32767.0, "tick scale does not fit a 16-bit multiplier");

const int16_t kin_reach_tol_q6mm = KIN_REACH_TOL_Q6MM;

/* ---- per-leg tables (X-macro rows of robot_config.h) -------------------- */
typedef struct {
  int32_t x_q18, y_q18;     /* coxa joint in {B}, at the scale of R^T v */
  int16_t x_q6, y_q6;       /* coxa joint in {B} */
  int16_t cos_q14, sin_q14; /* leg frame yaw */
  int16_t yaw_bam;
  int8_t dir[3];
  int16_t trim_ticks[3];
  /* ticks = (tick_k[j] * angle_bam + tick_b[j]) >> 20: direction, scale,
   * centre angle, centre tick, trim and rounding folded at compile time. */
  int16_t tick_k[3];
  int32_t tick_b[3];
} leg_desc_t;

#define CENTRE_COXA_BAM ((int16_t)ROUND_I32(DEG_BAM(ROBOT_JOINTS_COXA_ANGLE_AT_CENTRE_DEG)))
#define CENTRE_FEMUR_BAM ((int16_t)ROUND_I32(DEG_BAM(ROBOT_JOINTS_FEMUR_ANGLE_AT_CENTRE_DEG)))
#define CENTRE_TIBIA_BAM ((int16_t)ROUND_I32(DEG_BAM(ROBOT_JOINTS_TIBIA_ANGLE_AT_CENTRE_DEG)))
#define TICK_B(dir, trim, centre_bam)                                              \
  ((int32_t)(ROBOT_SERVO_CENTRE_TICKS + (trim)) * 1048576l -                       \
   (int32_t)(dir) * TICKS_PER_BAM_Q20 * (int32_t)(centre_bam) + 524288l)
_Static_assert((ROBOT_SERVO_MAX_TICKS + 64.0) * 1048576.0 < 2147483647.0, "tick offsets overflow int32");

#define LEG_ROW(idx, name, mx, my, yaw, c, s, id1, id2, id3, d1, d2, d3, tr1, tr2, tr3) \
  {ROUND_I32((mx) * 64.0) * 4096, ROUND_I32((my) * 64.0) * 4096,                        \
   (int16_t)ROUND_I32((mx) * 64.0), (int16_t)ROUND_I32((my) * 64.0),                    \
   (int16_t)ROUND_I32((c) * 16384.0), (int16_t)ROUND_I32((s) * 16384.0),                \
   (int16_t)(uint16_t)(uint32_t)ROUND_I32(DEG_BAM(yaw)), {d1, d2, d3}, {tr1, tr2, tr3},  \
   {(int16_t)((d1) * TICKS_PER_BAM_Q20), (int16_t)((d2) * TICKS_PER_BAM_Q20),            \
    (int16_t)((d3) * TICKS_PER_BAM_Q20)},                                                \
   {TICK_B(d1, tr1, CENTRE_COXA_BAM), TICK_B(d2, tr2, CENTRE_FEMUR_BAM),                 \
    TICK_B(d3, tr3, CENTRE_TIBIA_BAM)}},

static FIX_ROM leg_desc_t k_legs[KIN_NUM_LEGS] = {ROBOT_LEGS(LEG_ROW)};

static FIX_ROM int16_t k_centre_bam[3] = {CENTRE_COXA_BAM, CENTRE_FEMUR_BAM, CENTRE_TIBIA_BAM};

/* ---- helpers ------------------------------------------------------------ */
/* |v| <= lim on int16 values, in 16-bit compares (lim < 32767). */
static int within16(int16_t v, int16_t lim) { return v <= lim && v >= -lim; }

static kin_status_t check_limits(int16_t t1, int16_t t2, int16_t t3) {
  if (t1 < COXA_MIN_BAM || t1 > COXA_MAX_BAM) return KIN_JOINT_LIMIT;
  if (t2 < FEMUR_MIN_BAM || t2 > FEMUR_MAX_BAM) return KIN_JOINT_LIMIT;
  if (t3 < TIBIA_MIN_BAM || t3 > TIBIA_MAX_BAM) return KIN_JOINT_LIMIT;
  return KIN_OK;
}

kin_status_t kin_joints_check(const kin_joints_bam_t *q) { return check_limits(q->t1, q->t2, q->t3); }

/* Arithmetic shift right by n (left for n < 0). */
static int32_t shr32(int32_t v, int8_t n) {
  return n >= 0 ? fix_shr32(v, (uint8_t)n) : (int32_t)((uint32_t)v << (uint8_t)-n);
}

/* Saturate to +/-32767, testing the high word only (16-bit compares). */
static int16_t sat16(int32_t v) {
  int16_t hi = (int16_t)(v >> 16), lo = (int16_t)v;
  if (hi == (int16_t)(lo >> 15)) return lo == INT16_MIN ? (int16_t)-32767 : lo;
  return hi < 0 ? (int16_t)-32767 : (int16_t)32767;
}

/* v >> 15 (floor) from the high word and one bit of the low: no shift loop. */
static int32_t shr15(int32_t v) {
  return (int32_t)(int16_t)(v >> 16) * 2 + (int32_t)((uint16_t)v >> 15);
}

/* v >> s so that it fits 16 bits, for v < 2^28; *s gets the (smallest)
 * shift: a byte, then 4, 2, 1 and 1 bits, straight-line. */
static uint16_t to16(uint32_t v, int8_t *s) {
  int8_t n = 0;
  if (v > 0xFFFFFFul) { v >>= 8; n = 8; }
  if (v > 0xFFFFFul) { v = fix_shr32u(v, 4); n = (int8_t)(n + 4); }
  if (v > 0x3FFFFul) { v = fix_shr32u(v, 2); n = (int8_t)(n + 2); }
  if (v > 0x1FFFFul) { v = fix_lsr1(v); n++; }
  if (v > 0xFFFFul) { v = fix_lsr1(v); n++; }
  *s = n;
  return (uint16_t)v;
}

/* 2^n for a normaliser n in 0..15 (a table: the AVR shifts bit by bit). */
static FIX_ROM uint16_t k_pow2[16] = {1u, 2u, 4u, 8u, 16u, 32u, 64u, 128u,
                                      256u, 512u, 1024u, 2048u, 4096u, 8192u, 16384u, 32768u};
static uint16_t pow2_16(int8_t n) { return k_pow2[(uint8_t)n & 15u]; }

/* Angle of (y, x) whose length is 1 / (g_q14 * 2^-(14 + n)) with pw = 2^n,
 * i.e. (v * pw) * g_q14 >> 14 is v / |(x, y)| in Q15 and v * pw fits 15
 * bits: only the smaller component is scaled (fix_angle_oct_bam), with a
 * constant shift. */
static int16_t angle_yx(int16_t y, int16_t x, uint16_t pw, uint16_t g_q14) {
  uint16_t ay = (uint16_t)y, ax = (uint16_t)x;
  uint8_t oct = 0;
  if (y < 0) { ay = (uint16_t)-ay; oct |= FIX_OCT_YNEG; }
  if (x < 0) { ax = (uint16_t)-ax; oct |= FIX_OCT_XNEG; }
  if (ay > ax) { ay = ax; oct |= FIX_OCT_SWAP; }
  return fix_angle_oct_bam((uint16_t)(fix_umul16((uint16_t)(ay * pw), g_q14) >> 14), oct);
}

/* IK on a Q6 leg-frame target, without a single division. With
 * rho = |(x, y)| and d^2 = (rho - L1)^2 + z^2 (law of cosines):
 *   p = (L2 + L3)^2 - d^2, q = d^2 - (L2 - L3)^2, A = 2 L2 L3,
 *   sin t3 = sqrt(p q) / A, cos t3 = (d^2 - L2^2 - L3^2) / A   (knee up: t3 >= 0)
 *   t2 = angle(rho - L1, z) + angle(L2 + L3 cos t3, L3 sin t3)
 *   t1 = angle(x, y)
 * Angles come from the smaller component of each vector scaled by its norm
 * (angle_yx); the norms 1/rho and 1/d from fix_rsqrt; sqrt(p q) only when
 * sin t3 is the smaller component (t3 < 45 or > 135 deg). rho is refined to
 * Q16 from the exact rho^2, and d^2 is expanded as rho^2 - 2 L1 rho + L1^2 +
 * z^2, so p stays exact to about 0.001 mm^2 next to the reach boundary, where
 * t3 is ill-conditioned. */
static kin_status_t ik_q6(int16_t x, int16_t y, int16_t z, kin_joints_bam_t *out) {
  if (!within16(x, REACH_Q6) || !within16(y, REACH_Q6) || !within16(z, REACH_Q6)) return KIN_OUT_OF_REACH;
  uint32_t rho2 = (uint32_t)fix_mul16(x, x) + (uint32_t)fix_mul16(y, y); /* Q12 */
  if (rho2 > (uint32_t)REACH_Q6 * (uint32_t)REACH_Q6) return KIN_OUT_OF_REACH;
  fix_rsqrt_t rs;
  int16_t t1 = 0;
  int32_t rho_q16 = 0;
  if (rho2) {
    fix_rsqrt(rho2, &rs);
    int8_t sh = (int8_t)(14 - rs.k);
    int32_t rho0 = (int32_t)((fix_shr32u(fix_umul16(rs.u16, rs.g_q14), (uint8_t)(sh - 1)) + 1u) >> 1); /* Q6 */
    /* Newton from the exact square: rho = rho0 + (rho^2 - rho0^2) / (2 rho0),
     * to Q16 (1.5e-5 mm): next to the reach boundary t3 hangs on it. */
    int32_t e = (int32_t)rho2 - fix_mul16((int16_t)rho0, (int16_t)rho0); /* |e| < 2^17 */
    int32_t eg = fix_mul16((int16_t)(e >> 2), (int16_t)rs.g_q14);
    rho_q16 = (int32_t)fix_umul16((uint16_t)rho0, 1024u) + ((shr32(eg, (int8_t)(18 + rs.k)) + 1) >> 1); /* rounded */
    /* x / rho in Q15 = x * g >> (15 + k) = (x << (-k - 1)) * g >> 14; k <= -1
     * as rho2 < 2^30, and |x| << (-k - 1) < 2^15. */
    t1 = angle_yx(y, x, pow2_16((int8_t)(-rs.k - 1)), rs.g_q14);
  }
  /* 2 L1 rho in Q12 mm^2, the product split so that it fits 32 bits. */
  uint16_t rho_hi = (uint16_t)((uint32_t)rho_q16 >> 16), rho_lo = (uint16_t)rho_q16;
  int32_t two_l1_rho = (int32_t)((fix_umul16(TWO_L1_Q4, rho_hi) << 8) +
                                 ((fix_umul16(TWO_L1_Q4, rho_lo) + 128u) >> 8));
  int32_t d2 = (int32_t)rho2 + fix_mul16(z, z) - two_l1_rho + L1SQ_Q12;
  int32_t p = RMAX2_Q12 - d2;
  int32_t q = d2 - RMIN2_Q12;
  if (p < -PTOL_Q12 || q < 0) return KIN_OUT_OF_REACH;
  if (p < 0) p = 0; /* within the tolerance: treat as fully stretched */

  /* cos t3 and sin t3 in Q15 (A is a constant: multiply by its reciprocal).
   * |K / 4096 * INVA| reaches 2^30 at full stretch: no doubling trick here. */
  int16_t c3 = sat16(shr15(fix_mulsu16((int16_t)fix_shr32(d2 - L23SQ_Q12, 12), INVA) + (1l << 14)));
  int16_t s3 = 0, t3;
  if (within16(c3, C3_ACOS_MAX_Q15)) {
    /* 45..135 deg: cos t3 is the smaller component, so the angle needs no
     * sin; sin t3 (>= 0.70, for beta) then comes from the table, as exact as
     * the root. Saves the root of p q on most targets. */
    t3 = fix_angle_oct_bam((uint16_t)(c3 < 0 ? -c3 : c3), (uint8_t)(FIX_OCT_SWAP | (c3 < 0 ? FIX_OCT_XNEG : 0)));
    s3 = fix_sin_q15(t3);
  } else {
    if (p > 0 && q > 0) {
      /* p needs its full precision next to the boundary (it tends to 0); q is
       * then near 2A, and otherwise only its relative precision matters: a
       * fixed shift (2A < 2^28, so q >> 12 fits 16 bits). */
      int8_t sp, sq = 12;
      uint16_t p16 = to16((uint32_t)p, &sp);
      uint16_t q16 = (uint16_t)(((uint16_t)((uint32_t)q >> 16) << 4) | ((uint16_t)q >> 12));
      if ((sp + sq) & 1) {
        if (q16 < 0x8000u) { q16 <<= 1; sq--; }
        else { q16 >>= 1; sq++; }
      }
      fix_rsqrt(fix_umul16(p16, q16), &rs);
      uint16_t ug16 = (uint16_t)(fix_umul16(rs.u16, rs.g_q14) >> 16); /* sqrt(p16 q16) * 2^(-k-2) */
      s3 = sat16((int32_t)shr32((int32_t)fix_umul16(ug16, INVA), (int8_t)(INVA_SH - 17 - rs.k - (sp + sq) / 2)));
    }
    t3 = fix_angle_sc_bam(s3, c3);
  }

  /* t2 = angle(r, z) + angle(L2 + L3 c3, L3 s3), both vectors of length d. */
  fix_rsqrt((uint32_t)d2, &rs);
  /* Q7 mm * g >> (16 + k) = component / d in Q15; k <= -2 as d2 < 2^28. */
  uint16_t pw_d = pow2_16((int8_t)(-rs.k - 2));
  int32_t r_q7 = fix_shr32(rho_q16 - L1_Q16 + 256, 9);
  int16_t z_q7 = (int16_t)(z * 2);
  int16_t bc_q7 = (int16_t)(L2_Q7 + fix_rshr15(fix_mul16(L3_Q7, c3)));
  int16_t bs_q7 = (int16_t)fix_rshr15(fix_mul16(L3_Q7, s3));
  int16_t alpha = angle_yx(z_q7, (int16_t)r_q7, pw_d, rs.g_q14);
  int16_t beta = angle_yx(bs_q7, bc_q7, pw_d, rs.g_q14);
  int16_t t2 = (int16_t)(uint16_t)((uint16_t)alpha + (uint16_t)beta);
  if (check_limits(t1, t2, t3) != KIN_OK) return KIN_JOINT_LIMIT;
  out->t1 = t1;
  out->t2 = t2;
  out->t3 = t3;
  return KIN_OK;
}

kin_status_t kin_leg_ik(const kin_vec_q4mm_t *foot_leg, kin_joints_bam_t *out) {
  /* Q4 -> Q6 is exact and always fits int16 once the reach test passes. */
  if (!within16(foot_leg->x, REACH_Q6 / 4 + 1) || !within16(foot_leg->y, REACH_Q6 / 4 + 1) ||
      !within16(foot_leg->z, REACH_Q6 / 4 + 1))
    return KIN_OUT_OF_REACH;
  return ik_q6((int16_t)(foot_leg->x * 4), (int16_t)(foot_leg->y * 4), (int16_t)(foot_leg->z * 4), out);
}

KIN_COLD void kin_leg_fk(const kin_joints_bam_t *q, kin_vec_q4mm_t *foot_leg) {
  int16_t s1, c1, s2, c2, s23, c23;
  fix_sincos_q15(q->t1, &s1, &c1);
  fix_sincos_q15(q->t2, &s2, &c2);
  fix_sincos_q15((int16_t)(uint16_t)((uint16_t)q->t2 - (uint16_t)q->t3), &s23, &c23);
  /* Q4 lengths times Q15 trig: Q19 */
  int32_t rho_q19 = ((int32_t)L1_Q4 << 15) + fix_mul16(L2_Q4, c2) + fix_mul16(L3_Q4, c23);
  int32_t z_q19 = fix_mul16(L2_Q4, s2) + fix_mul16(L3_Q4, s23);
  int16_t rho_q6 = (int16_t)fix_shr32(rho_q19 + (1l << 12), 13);
  foot_leg->x = (int16_t)fix_shr32(fix_mul16(c1, rho_q6) + (1l << 16), 17);
  foot_leg->y = (int16_t)fix_shr32(fix_mul16(s1, rho_q6) + (1l << 16), 17);
  foot_leg->z = (int16_t)fix_rshr15(z_q19);
}

/* ---- body transforms ---------------------------------------------------- */
/* Sums of products below can exceed 1.0 by rounding: kept in int32. */
static inline int16_t q15_to_q14(int32_t v_q15) { return (int16_t)((v_q15 + 1) >> 1); }
static inline int32_t mulq15(int16_t a, int16_t b) { return fix_rshr15(fix_mul16(a, b)); }
static inline int16_t q30_to_q14(int32_t v_q30) { return (int16_t)((v_q30 + 32768l) >> 16); }

void kin_pose_prepare(kin_pose_t *p, const kin_vec_q4mm_t *translation_q4mm, int16_t roll_bam,
                      int16_t pitch_bam, int16_t yaw_bam) {
  int16_t sr, cr, sp, cp, sy, cy;
  fix_sincos_q15(roll_bam, &sr, &cr);
  fix_sincos_q15(pitch_bam, &sp, &cp);
  fix_sincos_q15(yaw_bam, &sy, &cy);
  int16_t spsr = (int16_t)mulq15(sp, sr), spcr = (int16_t)mulq15(sp, cr);
  /* R = Rz(yaw) Ry(pitch) Rx(roll); store its transpose, rt[i][j] = R[j][i].
   * Q15 x Q15 sums are Q30: Q14 is their rounded high word. */
  p->rt_q14[0][0] = q30_to_q14(fix_mul16(cy, cp));
  p->rt_q14[1][0] = q30_to_q14(fix_mul16(cy, spsr) - fix_mul16(sy, cr));
  p->rt_q14[2][0] = q30_to_q14(fix_mul16(cy, spcr) + fix_mul16(sy, sr));
  p->rt_q14[0][1] = q30_to_q14(fix_mul16(sy, cp));
  p->rt_q14[1][1] = q30_to_q14(fix_mul16(sy, spsr) + fix_mul16(cy, cr));
  p->rt_q14[2][1] = q30_to_q14(fix_mul16(sy, spcr) - fix_mul16(cy, sr));
  p->rt_q14[0][2] = q15_to_q14(-(int32_t)sp);
  p->rt_q14[1][2] = q30_to_q14(fix_mul16(cp, sr));
  p->rt_q14[2][2] = q30_to_q14(fix_mul16(cp, cr));
  p->t_q4mm = *translation_q4mm;
}

KIN_COLD void kin_pose_identity(kin_pose_t *p) {
  static const kin_vec_q4mm_t zero = {0, 0, 0};
  memset(p->rt_q14, 0, sizeof p->rt_q14);
  p->rt_q14[0][0] = p->rt_q14[1][1] = p->rt_q14[2][2] = 16384;
  p->t_q4mm = zero;
}

static int fits16(int32_t v) { return v >= -32767 && v <= 32767; }

/* acc / 2^shift rounded, into int16 when it fits: from the high word and the
 * top bits of the low word (16-bit shifts only; shift in 9..16). */
static int fit_round_shr(int32_t acc, uint8_t shift, int16_t *out) {
  acc += 1l << (shift - 1);
  int16_t hi = (int16_t)(acc >> 16);
  uint16_t lim = (uint16_t)(1u << (shift - 1)); /* hi * 2^(16 - shift) must fit */
  if ((uint16_t)((uint16_t)hi + lim) >= (uint16_t)(2u * lim)) return 0; /* hi outside [-lim, lim) */
  *out = (int16_t)(((uint16_t)hi << (16 - shift)) | ((uint16_t)acc >> shift));
  return 1;
}

/* {G} (Q4) -> leg frame (Q6), eqs 3-4: p_leg = Rm^T (R^T (p - t) - m). The
 * portable reference; the AVR build runs b2l_q6_avr below (same bits). */
kin_status_t kin_b2l_q6_c(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot,
                                   int16_t out_q6[3]) {
  /* p - t; an int16 overflow is more than 2 m away. Wrapped 16-bit
   * differences, overflow flagged by the sign rule (operands of opposite
   * signs and a result whose sign differs from the minuend): avr-gcc 5.4
   * expands __builtin_sub_overflow into compares instead of the V flag. */
  const int16_t fx = foot->x, fy = foot->y, fz = foot->z;
  const int16_t tx = p->t_q4mm.x, ty = p->t_q4mm.y, tz = p->t_q4mm.z;
  int16_t v0 = (int16_t)(uint16_t)((uint16_t)fx - (uint16_t)tx);
  int16_t v1 = (int16_t)(uint16_t)((uint16_t)fy - (uint16_t)ty);
  int16_t v2 = (int16_t)(uint16_t)((uint16_t)fz - (uint16_t)tz);
  if ((int16_t)(((fx ^ tx) & (fx ^ v0)) | ((fy ^ ty) & (fy ^ v1)) | ((fz ^ tz) & (fz ^ v2))) < 0)
    return KIN_OUT_OF_REACH;
  /* R^T (p - t) in Q18, minus the coxa position, to Q6; one row at a time
   * so that only one 32-bit sum is live (avr-gcc spills the rest). */
  const int16_t(*rt)[3] = p->rt_q14;
  FIX_ROM leg_desc_t *leg = &k_legs[leg_idx];
  int16_t dx, dy, dz;
  if (!fit_round_shr(fix_mac16(fix_mac16(fix_mul16(rt[0][0], v0), rt[0][1], v1), rt[0][2], v2) - leg->x_q18, 12, &dx))
    return KIN_OUT_OF_REACH;
  if (!fit_round_shr(fix_mac16(fix_mac16(fix_mul16(rt[1][0], v0), rt[1][1], v1), rt[1][2], v2) - leg->y_q18, 12, &dy))
    return KIN_OUT_OF_REACH;
  if (!fit_round_shr(fix_mac16(fix_mac16(fix_mul16(rt[2][0], v0), rt[2][1], v1), rt[2][2], v2), 12, &dz))
    return KIN_OUT_OF_REACH;
  int16_t c = leg->cos_q14, s = leg->sin_q14;
  int16_t lx, ly;
  if (!fit_round_shr(fix_mac16(fix_mul16(c, dx), s, dy), 14, &lx) ||
      !fit_round_shr(fix_mac16(fix_mul16(c, dy), (int16_t)-s, dx), 14, &ly))
    return KIN_OUT_OF_REACH;
  out_q6[0] = lx;
  out_q6[1] = ly;
  out_q6[2] = dz;
  return KIN_OK;
}


#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
/* The asm reads the structures at fixed offsets. */
_Static_assert(offsetof(kin_pose_t, rt_q14) == 0 && offsetof(kin_pose_t, t_q4mm) == 18, "kin_pose_t layout");
_Static_assert(offsetof(leg_desc_t, x_q18) == 0 && offsetof(leg_desc_t, y_q18) == 4 &&
               offsetof(leg_desc_t, cos_q14) == 12 && offsetof(leg_desc_t, sin_q14) == 14, "leg_desc_t layout");

/* ACC (r24..r27) = a * b, ACC += a * b: signed 16 x 16 products, operands
 * in r16..r23 (MULS/MULSU); the cross terms are sign-extended into byte 3
 * through the carry MULSU leaves. %[z] holds 0. */
#define B2L_MUL(aL, aH, bL, bH)                                                 \
  "muls " aH ", " bH "\n\tmovw r26, r0\n\t"                                     \
  "mul " aL ", " bL "\n\tmovw r24, r0\n\t"                                      \
  "mulsu " aH ", " bL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t" \
  "mulsu " bH ", " aL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t"
#define B2L_MAC(aL, aH, bL, bH)                                                 \
  "muls " aH ", " bH "\n\tadd r26, r0\n\tadc r27, r1\n\t"                       \
  "mul " aL ", " bL "\n\tadd r24, r0\n\tadc r25, r1\n\tadc r26, %[z]\n\tadc r27, %[z]\n\t" \
  "mulsu " aH ", " bL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t" \
  "mulsu " bH ", " aL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t"
/* One left shift of ACC bytes 1..3; a sign change (V) means the value does
 * not fit: out of reach (jump to fail label L). */
#define B2L_SHL_CHECK(L) "lsl r25\n\trol r26\n\trol r27\n\tbrvc 1f\n\trjmp " L "\n1:\n\t"
/* ACC rounded and shifted right by 12 (14) into r27:r26, failing when it
 * does not fit int16: fit_round_shr() of the C version, bit for bit. */
#define B2L_ROUND12(L) "subi r25, 0xF8\n\tsbci r26, 0xFF\n\tsbci r27, 0xFF\n\t" \
  B2L_SHL_CHECK(L) B2L_SHL_CHECK(L) B2L_SHL_CHECK(L) B2L_SHL_CHECK(L)
#define B2L_ROUND14(L) "subi r25, 0xE0\n\tsbci r26, 0xFF\n\tsbci r27, 0xFF\n\t" B2L_SHL_CHECK(L) B2L_SHL_CHECK(L)
#define B2L_COEF(off) "ldd r22, %a[p]+" #off "\n\tldd r23, %a[p]+" #off "+1\n\t"

/* The same transform with every product accumulated in registers (avr-gcc
 * 5.4 spills the C version's sums); dz and dx wait on the stack, and the
 * results leave in Z (lx), X (ly) and r25:r24 (dz), so that almost nothing
 * needs saving. No frame of its own: Y is free for the pose pointer. */
static __attribute__((noinline)) kin_status_t b2l_q6_avr(const kin_pose_t *p, uint8_t leg_idx,
                                                        const kin_vec_q4mm_t *foot, int16_t out_q6[3]) {
  uint16_t zv = (uint16_t)(uintptr_t)&k_legs[leg_idx]; /* in: leg row (flash); out: lx */
  uint16_t xv = (uint16_t)(uintptr_t)foot;             /* in: foot; out: ly */
  register int16_t dz __asm__("r24");
  register uint8_t st __asm__("r23");
  uint8_t z;
  __asm__ volatile(
      "clr %[z]\n\t"
      /* v = foot - t, 16-bit, overflow (V) is out of reach */
      "ld r16, X+\n\tld r17, X+\n\tld r18, X+\n\tld r19, X+\n\tld r20, X+\n\tld r21, X+\n\t"
      B2L_COEF(18) "sub r16, r22\n\tsbc r17, r23\n\tbrvc 1f\n\trjmp 9f\n1:\n\t"
      B2L_COEF(20) "sub r18, r22\n\tsbc r19, r23\n\tbrvc 1f\n\trjmp 9f\n1:\n\t"
      B2L_COEF(22) "sub r20, r22\n\tsbc r21, r23\n\tbrvc 1f\n\trjmp 9f\n1:\n\t"
      /* row 2: dz, onto the stack */
      B2L_COEF(12) B2L_MUL("r22", "r23", "r16", "r17")
      B2L_COEF(14) B2L_MAC("r22", "r23", "r18", "r19")
      B2L_COEF(16) B2L_MAC("r22", "r23", "r20", "r21")
      B2L_ROUND12("9f") "push r26\n\tpush r27\n\t"
      /* row 0 minus the coxa x: dx, onto the stack */
      B2L_COEF(0) B2L_MUL("r22", "r23", "r16", "r17")
      B2L_COEF(2) B2L_MAC("r22", "r23", "r18", "r19")
      B2L_COEF(4) B2L_MAC("r22", "r23", "r20", "r21")
      "lpm r22, Z+\n\tlpm r23, Z+\n\tsub r24, r22\n\tsbc r25, r23\n\t"
      "lpm r22, Z+\n\tlpm r23, Z+\n\tsbc r26, r22\n\tsbc r27, r23\n\t"
      B2L_ROUND12("7f") "push r26\n\tpush r27\n\t"
      /* row 1 minus the coxa y: dy */
      B2L_COEF(6) B2L_MUL("r22", "r23", "r16", "r17")
      B2L_COEF(8) B2L_MAC("r22", "r23", "r18", "r19")
      B2L_COEF(10) B2L_MAC("r22", "r23", "r20", "r21")
      "lpm r22, Z+\n\tlpm r23, Z+\n\tsub r24, r22\n\tsbc r25, r23\n\t"
      "lpm r22, Z+\n\tlpm r23, Z+\n\tsbc r26, r22\n\tsbc r27, r23\n\t"
      B2L_ROUND12("6f")
      /* leg-mount yaw: dx r17:16, dy r19:18, c r21:20, s r23:22 */
      "movw r18, r26\n\tpop r17\n\tpop r16\n\t"
      "adiw r30, 4\n\tlpm r20, Z+\n\tlpm r21, Z+\n\tlpm r22, Z+\n\tlpm r23, Z+\n\t"
      B2L_MUL("r20", "r21", "r16", "r17") B2L_MAC("r22", "r23", "r18", "r19")
      B2L_ROUND14("7f") "movw r30, r26\n\t" /* lx */
      "com r23\n\tneg r22\n\tsbci r23, 0xFF\n\t" /* -s */
      B2L_MUL("r20", "r21", "r18", "r19") B2L_MAC("r22", "r23", "r16", "r17")
      B2L_ROUND14("7f") /* ly in X */
      "pop r25\n\tpop r24\n\t" /* dz */
      "ldi r23, 0\n\trjmp 8f\n"
      "6:\n\tpop r0\n\tpop r0\n"
      "7:\n\tpop r0\n\tpop r0\n"
      "9:\n\tldi r23, 1\n"
      "8:\n\tclr __zero_reg__"
      : [st] "=&r"(st), [dz] "=&r"(dz), [z] "=&r"(z), "+x"(xv), "+z"(zv)
      : [p] "y"(p)
      : "r0", "r16", "r17", "r18", "r19", "r20", "r21", "r22", "memory");
  if (st) return KIN_OUT_OF_REACH;
  out_q6[0] = (int16_t)zv;
  out_q6[1] = (int16_t)xv;
  out_q6[2] = dz;
  return KIN_OK;
}

kin_status_t kin_b2l_q6_fast(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot, int16_t out_q6[3]) {
  return b2l_q6_avr(p, leg_idx, foot, out_q6);
}
#define body_to_leg_q6 b2l_q6_avr
#else
#define body_to_leg_q6 kin_b2l_q6_c
#endif

static int16_t q6_to_q4(int16_t v) { return (int16_t)(((int32_t)v + 2) >> 2); }

kin_status_t kin_body_to_leg(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot,
                             kin_vec_q4mm_t *foot_leg) {
  if (leg_idx >= KIN_NUM_LEGS) return KIN_BAD_ARG;
  int16_t l[3];
  kin_status_t st = body_to_leg_q6(p, leg_idx, foot, l);
  if (st != KIN_OK) return st;
  foot_leg->x = q6_to_q4(l[0]);
  foot_leg->y = q6_to_q4(l[1]);
  foot_leg->z = q6_to_q4(l[2]);
  return KIN_OK;
}

KIN_COLD kin_status_t kin_leg_to_body(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot_leg,
                             kin_vec_q4mm_t *foot) {
  if (leg_idx >= KIN_NUM_LEGS) return KIN_BAD_ARG;
  int32_t c = k_legs[leg_idx].cos_q14, s = k_legs[leg_idx].sin_q14;
  /* body frame, Q6 */
  int32_t b[3] = {((c * foot_leg->x - s * foot_leg->y + (1l << 11)) >> 12) + k_legs[leg_idx].x_q6,
                  ((s * foot_leg->x + c * foot_leg->y + (1l << 11)) >> 12) + k_legs[leg_idx].y_q6,
                  (int32_t)foot_leg->z * 4};
  if (!fits16(b[0]) || !fits16(b[1]) || !fits16(b[2])) return KIN_OUT_OF_REACH;
  int32_t w[3];
  for (uint8_t i = 0; i < 3; i++) {
    /* R = (R^T)^T: column i of rt is row i of R. Q14 x Q6 = Q20 -> Q4 */
    int32_t acc = (int32_t)p->rt_q14[0][i] * b[0] + (int32_t)p->rt_q14[1][i] * b[1] +
                  (int32_t)p->rt_q14[2][i] * b[2];
    w[i] = ((acc + (1l << 15)) >> 16) + (i == 0 ? p->t_q4mm.x : i == 1 ? p->t_q4mm.y : p->t_q4mm.z);
    if (!fits16(w[i])) return KIN_OUT_OF_REACH;
  }
  foot->x = (int16_t)w[0];
  foot->y = (int16_t)w[1];
  foot->z = (int16_t)w[2];
  return KIN_OK;
}

/* ---- servo ticks -------------------------------------------------------- */
/* One servo: Q20 ticks from the folded line; the high word then 4 more
 * bits give the rounded tick. */
static inline int16_t tick_of(int16_t k, int32_t b, int16_t angle_bam) {
  int32_t t_q20 = fix_mul16(k, angle_bam) + b;
  return (int16_t)((int16_t)(t_q20 >> 16) >> 4);
}

static int tick_ok(int16_t t) { return t >= ROBOT_SERVO_MIN_TICKS && t <= ROBOT_SERVO_MAX_TICKS; }

/* Joints already inside their limits -> ticks, KIN_JOINT_LIMIT if one falls
 * outside the servo range after direction and trim (out untouched then). */
static kin_status_t leg_ticks(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]) {
  FIX_ROM leg_desc_t *leg = &k_legs[leg_idx];
  int16_t a = tick_of(leg->tick_k[0], leg->tick_b[0], q->t1);
  int16_t b = tick_of(leg->tick_k[1], leg->tick_b[1], q->t2);
  int16_t c = tick_of(leg->tick_k[2], leg->tick_b[2], q->t3);
  if (!tick_ok(a) || !tick_ok(b) || !tick_ok(c)) return KIN_JOINT_LIMIT;
  ticks[0] = (uint16_t)a;
  ticks[1] = (uint16_t)b;
  ticks[2] = (uint16_t)c;
  return KIN_OK;
}

kin_status_t kin_joints_to_ticks(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]) {
  if (leg_idx >= KIN_NUM_LEGS) return KIN_BAD_ARG;
  if (kin_joints_check(q) != KIN_OK) return KIN_JOINT_LIMIT;
  return leg_ticks(leg_idx, q, ticks);
}

KIN_COLD void kin_ticks_to_joints(uint8_t leg_idx, const uint16_t ticks[3], kin_joints_bam_t *q) {
  if (leg_idx >= KIN_NUM_LEGS) return;
  int16_t ang[3];
  for (uint8_t j = 0; j < 3; j++) {
    int32_t d = (int32_t)ticks[j] - ROBOT_SERVO_CENTRE_TICKS - k_legs[leg_idx].trim_ticks[j];
    if (k_legs[leg_idx].dir[j] < 0) d = -d;
    int32_t a = k_centre_bam[j] + ((d * BAM_PER_TICK_Q8 + 128) >> 8);
    ang[j] = (int16_t)(uint16_t)(uint32_t)a;
  }
  q->t1 = ang[0];
  q->t2 = ang[1];
  q->t3 = ang[2];
}

/* ---- whole frame -------------------------------------------------------- */
kin_status_t kin_frame_joints(const kin_pose_t *p, const kin_vec_q4mm_t feet[KIN_NUM_LEGS],
                              kin_joints_bam_t q[KIN_NUM_LEGS], uint8_t *bad_leg) {
  kin_joints_bam_t tmp[KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    int16_t l[3];
    kin_status_t st = body_to_leg_q6(p, i, &feet[i], l);
    if (st == KIN_OK) st = ik_q6(l[0], l[1], l[2], &tmp[i]);
    if (st != KIN_OK) {
      if (bad_leg) *bad_leg = i;
      return st;
    }
  }
  memcpy(q, tmp, sizeof tmp);
  return KIN_OK;
}

kin_status_t kin_frame(const kin_pose_t *p, const kin_vec_q4mm_t feet[KIN_NUM_LEGS],
                       uint16_t ticks[3 * KIN_NUM_LEGS], uint8_t *bad_leg) {
  /* One pass, with kin_frame_joints' verdict first: a reach or joint error
   * on any leg outranks a tick error on an earlier one. */
  uint16_t tmp[3 * KIN_NUM_LEGS];
  kin_status_t tick_st = KIN_OK;
  uint8_t tick_leg = 0;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    int16_t l[3];
    kin_joints_bam_t q;
    kin_status_t st = body_to_leg_q6(p, i, &feet[i], l);
    if (st == KIN_OK) st = ik_q6(l[0], l[1], l[2], &q);
    if (st != KIN_OK) {
      if (bad_leg) *bad_leg = i;
      return st;
    }
    if (tick_st == KIN_OK && leg_ticks(i, &q, &tmp[3 * i]) != KIN_OK) { /* limits checked by ik_q6 */
      tick_st = KIN_JOINT_LIMIT;
      tick_leg = i;
    }
  }
  if (tick_st != KIN_OK) {
    if (bad_leg) *bad_leg = tick_leg;
    return tick_st;
  }
  memcpy(ticks, tmp, sizeof tmp);
  return KIN_OK;
}

/* ---- stance ------------------------------------------------------------- */
KIN_COLD void kin_stance_foot_leg(int16_t radius_q4mm, int16_t height_q4mm, kin_vec_q4mm_t *foot_leg) {
  foot_leg->x = radius_q4mm;
  foot_leg->y = 0;
  foot_leg->z = (int16_t)-height_q4mm;
}

KIN_COLD kin_status_t kin_stance_foot_body(uint8_t leg_idx, int16_t radius_q4mm, int16_t height_q4mm,
                                  kin_vec_q4mm_t *foot_body) {
  if (leg_idx >= KIN_NUM_LEGS) return KIN_BAD_ARG;
  int32_t c = k_legs[leg_idx].cos_q14, s = k_legs[leg_idx].sin_q14;
  /* Q6 mount + Q14 x Q4 >> 12 (Q6), then Q6 -> Q4 */
  int32_t x = k_legs[leg_idx].x_q6 + ((c * radius_q4mm + (1l << 11)) >> 12);
  int32_t y = k_legs[leg_idx].y_q6 + ((s * radius_q4mm + (1l << 11)) >> 12);
  foot_body->x = (int16_t)((x + 2) >> 2);
  foot_body->y = (int16_t)((y + 2) >> 2);
  foot_body->z = (int16_t)-height_q4mm;
  return KIN_OK;
}

KIN_COLD kin_status_t kin_stance_foot_world(uint8_t leg_idx, int16_t radius_q4mm, int16_t height_q4mm,
                                   kin_vec_q4mm_t *foot_world) {
  kin_status_t st = kin_stance_foot_body(leg_idx, radius_q4mm, height_q4mm, foot_world);
  if (st == KIN_OK) foot_world->z = 0;
  return st;
}

KIN_COLD kin_status_t kin_leg_mount(uint8_t leg_idx, kin_vec_q4mm_t *coxa_q4mm, int16_t *yaw_bam) {
  if (leg_idx >= KIN_NUM_LEGS) return KIN_BAD_ARG;
  coxa_q4mm->x = q6_to_q4(k_legs[leg_idx].x_q6);
  coxa_q4mm->y = q6_to_q4(k_legs[leg_idx].y_q6);
  coxa_q4mm->z = 0;
  *yaw_bam = k_legs[leg_idx].yaw_bam;
  return KIN_OK;
}
