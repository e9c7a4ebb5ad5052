/*
 * kin.c - leg IK/FK (eq 2), body transforms (eqs 3-4) and the tick mapping,
 * in integer arithmetic. Constants come from robot_config.h through constant
 * expressions that the compiler folds: no float reaches the target.
 *
 * Internal scales: leg-frame positions Q6 mm (int16, +/-511 mm), squared
 * lengths Q12 mm^2 (int32), radial distance Q16 mm, rotations Q14, unit
 * vectors Q15. Products go through fix_mul16 & co (inline MULs on the AVR).
 * On the AVR the per-frame path is inline assembly: the body transform
 * (b2l_q6_avr), the IK's arithmetic steps (sumsq, rho_refine, dist2, cos3,
 * l3_times, r_q7: inline in ik_q6), the tick conversion and the products of
 * kin_pose_prepare. Each has its portable C next to it (kin_*_c, exported
 * through kin_batch.h), which the other builds run and which the assembly
 * must match bit for bit (bench/avr_kin.c checks, error paths included).
 */
/* The file builds with the tree's -Os: the per-frame path is assembly on
 * the AVR (its 32-bit shifts would otherwise be bit-by-bit loops), and the
 * small helpers it is made of are forced inline (KIN_INLINE). */
#include "kin.h"

/* Off the per-frame path (commands, setup, tests). */
#define KIN_COLD
#if defined(__AVR__)
#define KIN_INLINE static inline __attribute__((always_inline))
#else
#define KIN_INLINE static inline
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
  int16_t trim_ticks[3];    /* (the directions are the signs of tick[].k) */
  /* ticks = (k * angle_bam + b) >> 20: direction, scale, centre angle,
   * centre tick, trim and rounding folded at compile time. */
  struct { int16_t k; int32_t b; } tick[3];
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
   (int16_t)ROUND_I32((c) * 16384.0), (int16_t)ROUND_I32((s) * 16384.0), {tr1, tr2, tr3}, \
   {{(int16_t)((d1) * TICKS_PER_BAM_Q20), TICK_B(d1, tr1, CENTRE_COXA_BAM)},              \
    {(int16_t)((d2) * TICKS_PER_BAM_Q20), TICK_B(d2, tr2, CENTRE_FEMUR_BAM)},             \
    {(int16_t)((d3) * TICKS_PER_BAM_Q20), TICK_B(d3, tr3, CENTRE_TIBIA_BAM)}}},

static FIX_ROM leg_desc_t k_legs[KIN_NUM_LEGS] = {ROBOT_LEGS(LEG_ROW)};

/* Leg frame yaws, for kin_leg_mount only: a table of their own, which the
 * linker drops when nothing asks for a mount. */
#define LEG_YAW(idx, name, mx, my, yaw, ...) (int16_t)(uint16_t)(uint32_t)ROUND_I32(DEG_BAM(yaw)),
static FIX_ROM int16_t k_leg_yaw_bam[KIN_NUM_LEGS] = {ROBOT_LEGS(LEG_YAW)};


/* ---- helpers ------------------------------------------------------------ */
/* |v| <= lim on int16 values, in 16-bit compares (lim < 32767). */
KIN_INLINE int within16(int16_t v, int16_t lim) { return v <= lim && v >= -lim; }

KIN_INLINE kin_status_t check_limits(int16_t t1, int16_t t2, int16_t t3) {
  if (t1 < COXA_MIN_BAM || t1 > COXA_MAX_BAM) return KIN_JOINT_LIMIT;
  if (t2 < FEMUR_MIN_BAM || t2 > FEMUR_MAX_BAM) return KIN_JOINT_LIMIT;
  if (t3 < TIBIA_MIN_BAM || t3 > TIBIA_MAX_BAM) return KIN_JOINT_LIMIT;
  return KIN_OK;
}

kin_status_t kin_joints_check(const kin_joints_bam_t *q) { return check_limits(q->t1, q->t2, q->t3); }

/* Arithmetic shift right by n (left for n < 0). */
static int32_t shr32(int32_t v, int8_t n) {
  if (n < 0) return (int32_t)((uint32_t)v << (uint8_t)-n);
  for (; n >= 8; n = (int8_t)(n - 8)) v >>= 8; /* byte moves */
  for (; n > 0; n--) v = fix_asr1(v);
  return v;
}

/* Saturate to +/-32767, testing the high word only (16-bit compares). */
KIN_INLINE int16_t sat16(int32_t v) {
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
  if (v > 0xFFFFFul) { v = fix_lsr1(fix_lsr1(fix_lsr1(fix_lsr1(v)))); n = (int8_t)(n + 4); }
  if (v > 0x3FFFFul) { v = fix_lsr1(fix_lsr1(v)); n = (int8_t)(n + 2); }
  if (v > 0x1FFFFul) { v = fix_lsr1(v); n++; }
  if (v > 0xFFFFul) { v = fix_lsr1(v); n++; }
  *s = n;
  return (uint16_t)v;
}

/* 2^n for a normaliser n in 0..15 (a table: the AVR shifts bit by bit). */
static FIX_ROM uint16_t k_pow2[16] = {1u, 2u, 4u, 8u, 16u, 32u, 64u, 128u,
                                      256u, 512u, 1024u, 2048u, 4096u, 8192u, 16384u, 32768u};
KIN_INLINE uint16_t pow2_16(int8_t n) { return k_pow2[(uint8_t)n & 15u]; }

/* Angles of unnormalised vectors: fix_angle_scaled_bam (fixmath.h). */
#define angle_yx fix_angle_scaled_bam

/* rho = sqrt(rho2) (Q12 mm^2) in Q16 mm, from fix_rsqrt's u16, g_q14 and k
 * (k <= -1): the rounded Q6 root, then one Newton step from the exact
 * square, rho = rho0 + (rho^2 - rho0^2) / (2 rho0), to 1.5e-5 mm: next to
 * the reach boundary t3 hangs on it. */
int32_t kin_rho_refine_c(uint32_t rho2, uint16_t u16, uint16_t g_q14, int8_t k) {
  int32_t rho0 = (int32_t)((fix_shr32u(fix_umul16(u16, g_q14), (uint8_t)(13 - k)) + 1u) >> 1); /* Q6 */
  int32_t e = (int32_t)rho2 - fix_mul16((int16_t)rho0, (int16_t)rho0); /* |e| < 2^17 */
  int32_t eg = fix_mul16((int16_t)(e >> 2), (int16_t)g_q14);
  return (int32_t)fix_umul16((uint16_t)rho0, 1024u) + ((shr32(eg, (int8_t)(18 + k)) + 1) >> 1); /* rounded */
}

/* d^2 = (rho - L1)^2 + z^2 in Q12 mm^2, expanded as rho^2 - 2 L1 rho + L1^2
 * + z^2 so that it keeps the precision of rho2 and rho_q16 (0 <= rho_q16 <
 * 2^25); 2 L1 rho is split so that it fits 32 bits. */
int32_t kin_dist2_c(uint32_t rho2, int32_t rho_q16, int16_t z) {
  uint16_t rho_hi = (uint16_t)((uint32_t)rho_q16 >> 16), rho_lo = (uint16_t)rho_q16;
  int32_t two_l1_rho = (int32_t)((fix_umul16(TWO_L1_Q4, rho_hi) << 8) +
                                 ((fix_umul16(TWO_L1_Q4, rho_lo) + 128u) >> 8));
  return (int32_t)rho2 + fix_mul16(z, z) - two_l1_rho + L1SQ_Q12;
}

/* rho^2 = x^2 + y^2 in Q12 mm^2 (x, y in Q6). */
uint32_t kin_sumsq_c(int16_t x, int16_t y) { return (uint32_t)fix_mul16(x, x) + (uint32_t)fix_mul16(y, y); }

/* cos t3 in Q15 from d^2: (d^2 - L2^2 - L3^2) / (2 L2 L3), the division a
 * product with the constant reciprocal INVA / 2^INVA_SH, saturated.
 * |K / 4096 * INVA| reaches 2^30 at full stretch: no doubling trick here. */
int16_t kin_cos3_c(int32_t d2) {
  return sat16(shr15(fix_mulsu16((int16_t)fix_shr32(d2 - L23SQ_Q12, 12), INVA) + (1l << 14)));
}

/* (int16) (base_q7 + L3 * c_q15) in Q7 mm, rounded: the knee offsets of beta. */
int16_t kin_l3_times_c(int16_t c_q15, int16_t base_q7) {
  return (int16_t)(base_q7 + fix_rshr15(fix_mul16(L3_Q7, c_q15)));
}

/* (int16) ((rho_q16 - L1) >> 9) rounded: the coxa-to-foot distance in Q7. */
int16_t kin_r_q7_c(int32_t rho_q16) { return (int16_t)fix_shr32(rho_q16 - L1_Q16 + 256, 9); }

#if FIX_AVR_ASM
/* Unsigned 16 x 16 product of A and B into the 32-bit P (any registers);
 * %[z] holds 0. IK_SIGNA/IK_SIGNB then make it the product with A/B signed:
 * a negative operand adds -2^16 times the other to P. */
#define IK_SIGNA(P, A, B) "sbrs %B[" A "], 7\n\trjmp 0f\n\tsub %C[" P "], %A[" B "]\n\tsbc %D[" P "], %B[" B "]\n0:\t"
#define IK_SIGNB(P, A, B) IK_SIGNA(P, B, A)
#define IK_MULS(P, A, B) IK_MULU(P, A, B) IK_SIGNA(P, A, B) IK_SIGNB(P, A, B)
/* One-bit shifts of the 32-bit P (logical, arithmetic). */
#define IK_LSR1(P) "lsr %D[" P "]\n\tror %C[" P "]\n\tror %B[" P "]\n\tror %A[" P "]\n\t"
#define IK_ASR1(P) "asr %D[" P "]\n\tror %C[" P "]\n\tror %B[" P "]\n\tror %A[" P "]\n\t"
/* Unsigned 16 x 16 product into P. */
#define IK_MULU(P, A, B)                                                                  \
  "mul %B[" A "], %B[" B "]\n\tmovw %C[" P "], r0\n\tmul %A[" A "], %A[" B "]\n\tmovw %A[" P "], r0\n\t" \
  "mul %B[" A "], %A[" B "]\n\tadd %B[" P "], r0\n\tadc %C[" P "], r1\n\tadc %D[" P "], %[z]\n\t"      \
  "mul %B[" B "], %A[" A "]\n\tadd %B[" P "], r0\n\tadc %C[" P "], r1\n\tadc %D[" P "], %[z]\n\t"

/* kin_rho_refine_c in assembly: the variable shifts as a word move, a byte
 * move and a loop over the last bits. Inline, so that in ik_q6 the operands
 * stay in registers. */
KIN_INLINE int32_t rho_refine_avr(uint32_t rho2, uint16_t u16, uint16_t g_q14, int8_t k) {
  uint32_t p, q;
  uint16_t t;
  uint8_t z, n = (uint8_t)(13 - k), m = (uint8_t)(18 + k);
  __asm__("clr %[z]\n\t"
          /* p = u16 * g >> n, + 1, >> 1: rho0 (only its low word is used) */
          IK_MULU("p", "u", "g")
          "sbrs %[n], 4\n\trjmp 1f\n\tmovw %A[p], %C[p]\n\tclr %C[p]\n\tclr %D[p]\n"
          "1:\tsbrs %[n], 3\n\trjmp 2f\n\tmov %A[p], %B[p]\n\tmov %B[p], %C[p]\n\tmov %C[p], %D[p]\n\tclr %D[p]\n"
          "2:\tandi %[n], 7\n\tbreq 3f\n"
          "0:\t" IK_LSR1("p") "dec %[n]\n\tbrne 0b\n"
          "3:\tsec\n\tadc %A[p], %[z]\n\tadc %B[p], %[z]\n\tadc %C[p], %[z]\n\tlsr %C[p]\n\tror %B[p]\n\tror %A[p]\n\t"
          "movw %[t], %A[p]\n\t"
          /* e = rho2 - rho0^2 (the square of |rho0|), then (e >> 2) * g */
          "sbrs %B[t], 7\n\trjmp 0f\n\tneg %B[t]\n\tneg %A[t]\n\tsbc %B[t], %[z]\n0:\t"
          "mul %A[t], %A[t]\n\tmovw %A[q], r0\n\tmul %B[t], %B[t]\n\tmovw %C[q], r0\n\t"
          "mul %A[t], %B[t]\n\tadd %B[q], r0\n\tadc %C[q], r1\n\tadc %D[q], %[z]\n\t"
          "add %B[q], r0\n\tadc %C[q], r1\n\tadc %D[q], %[z]\n\t"
          "sub %A[r], %A[q]\n\tsbc %B[r], %B[q]\n\tsbc %C[r], %C[q]\n\tsbc %D[r], %D[q]\n\t"
          "asr %C[r]\n\tror %B[r]\n\tror %A[r]\n\tasr %C[r]\n\tror %B[r]\n\tror %A[r]\n\t"
          "movw %[t], %A[r]\n\t"
          IK_MULS("q", "t", "g")
          /* q >>= m (arithmetic), + 1, >> 1 */
          "sbrs %[m], 4\n\trjmp 4f\n\tmovw %A[q], %C[q]\n\tclr %C[q]\n\tsbrc %B[q], 7\n\tcom %C[q]\n\t"
          "mov %D[q], %C[q]\n"
          "4:\tsbrs %[m], 3\n\trjmp 5f\n\tmov %A[q], %B[q]\n\tmov %B[q], %C[q]\n\tmov %C[q], %D[q]\n\t"
          "clr %D[q]\n\tsbrc %C[q], 7\n\tcom %D[q]\n"
          "5:\tandi %[m], 7\n\tbreq 6f\n"
          "0:\t" IK_ASR1("q") "dec %[m]\n\tbrne 0b\n"
          "6:\tsec\n\tadc %A[q], %[z]\n\tadc %B[q], %[z]\n\tadc %C[q], %[z]\n\tadc %D[q], %[z]\n\t"
          "asr %D[q]\n\tror %C[q]\n\tror %B[q]\n\tror %A[q]\n\t"
          /* + rho0 << 10: (rho0 << 2) at byte 1 */
          "clr %C[p]\n\tlsl %A[p]\n\trol %B[p]\n\trol %C[p]\n\tlsl %A[p]\n\trol %B[p]\n\trol %C[p]\n\t"
          "add %B[q], %A[p]\n\tadc %C[q], %B[p]\n\tadc %D[q], %C[p]\n\t"
          "clr __zero_reg__"
          : [p] "=&r"(p), [q] "=&r"(q), [t] "=&r"(t), [z] "=&r"(z), [n] "+d"(n), [m] "+d"(m),
            [r] "+r"(rho2)
          : [u] "r"(u16), [g] "r"(g_q14)
          : "r0");
  return (int32_t)q;
}

/* kin_dist2_c in assembly. */
KIN_INLINE int32_t dist2_avr(uint32_t rho2, int32_t rho_q16, int16_t z) {
  uint32_t p, q;
  uint16_t c = TWO_L1_Q4, zz = (uint16_t)z;
  uint8_t zr;
  __asm__("clr %[z]\n\t"
          /* p = 2 L1 rho_lo, rounded, >> 8 */
          IK_MULU("p", "c", "lo")
          "lsl %A[p]\n\tadc %B[p], %[z]\n\tadc %C[p], %[z]\n\tadc %D[p], %[z]\n\t" /* + 128: the carry of bit 7 */
          /* q = 2 L1 rho_hi; 2 L1 rho = (p >> 8) + (q << 8) in pB, pC, pD, qC */
          IK_MULU("q", "c", "hi")
          "add %C[p], %A[q]\n\tadc %D[p], %B[q]\n\tadc %C[q], %[z]\n\t"
          /* rho2 - that + z^2 + L1^2 */
          "sub %A[r], %B[p]\n\tsbc %B[r], %C[p]\n\tsbc %C[r], %D[p]\n\tsbc %D[r], %C[q]\n\t"
          IK_MULS("q", "zz", "zz")
          "add %A[r], %A[q]\n\tadc %B[r], %B[q]\n\tadc %C[r], %C[q]\n\tadc %D[r], %D[q]\n\t"
          "clr __zero_reg__"
          : [p] "=&r"(p), [q] "=&r"(q), [z] "=&r"(zr), [r] "+r"(rho2)
          : [c] "r"(c), [lo] "r"((uint16_t)rho_q16), [hi] "r"((uint16_t)((uint32_t)rho_q16 >> 16)),
            [zz] "r"(zz)
          : "r0");
  return (int32_t)rho2 + L1SQ_Q12;
}
/* kin_sumsq_c in assembly: squares of the magnitudes (three MULs each),
 * the second accumulated onto the first. */
KIN_INLINE uint32_t sumsq_avr(int16_t x, int16_t y) {
  uint32_t p;
  uint8_t z;
  __asm__("clr %[z]\n\t"
          "sbrs %B[x], 7\n\trjmp 1f\n\tneg %B[x]\n\tneg %A[x]\n\tsbc %B[x], %[z]\n"
          "1:\tsbrs %B[y], 7\n\trjmp 2f\n\tneg %B[y]\n\tneg %A[y]\n\tsbc %B[y], %[z]\n"
          "2:\tmul %A[x], %A[x]\n\tmovw %A[p], r0\n\tmul %B[x], %B[x]\n\tmovw %C[p], r0\n\t"
          "mul %A[x], %B[x]\n\tadd %B[p], r0\n\tadc %C[p], r1\n\tadc %D[p], %[z]\n\t"
          "add %B[p], r0\n\tadc %C[p], r1\n\tadc %D[p], %[z]\n\t"
          "mul %A[y], %A[y]\n\tadd %A[p], r0\n\tadc %B[p], r1\n\tadc %C[p], %[z]\n\tadc %D[p], %[z]\n\t"
          "mul %B[y], %B[y]\n\tadd %C[p], r0\n\tadc %D[p], r1\n\t"
          "mul %A[y], %B[y]\n\tadd %B[p], r0\n\tadc %C[p], r1\n\tadc %D[p], %[z]\n\t"
          "add %B[p], r0\n\tadc %C[p], r1\n\tadc %D[p], %[z]\n\t"
          "clr __zero_reg__"
          : [p] "=&r"(p), [z] "=&r"(z), [x] "+r"(x), [y] "+r"(y)
          :
          : "r0");
  return p;
}

/* kin_cos3_c in assembly up to the saturation: the >> 12 as bit shifts of
 * the top three bytes, the >> 15 as one left shift of them. */
KIN_INLINE int16_t cos3_avr(int32_t d2) {
  uint32_t p;
  uint16_t t, inva = INVA;
  uint8_t z;
  int32_t k = d2 - L23SQ_Q12;
  __asm__("clr %[z]\n\t"
          "asr %D[d]\n\tror %C[d]\n\tror %B[d]\n\tasr %D[d]\n\tror %C[d]\n\tror %B[d]\n\t"
          "asr %D[d]\n\tror %C[d]\n\tror %B[d]\n\tasr %D[d]\n\tror %C[d]\n\tror %B[d]\n\t"
          "mov %A[t], %B[d]\n\tmov %B[t], %C[d]\n\t"
          /* p = t (signed) * INVA (unsigned) + 2^14 */
          IK_MULU("p", "t", "i") IK_SIGNA("p", "t", "i")
          "add %B[p], %[c40]\n\tadc %C[p], %[z]\n\tadc %D[p], %[z]\n\t"
          /* >> 15: bits 15..30 in bytes 2 and 3, bit 31 (the carry) above */
          "lsl %B[p]\n\trol %C[p]\n\trol %D[p]\n\tsbc %A[p], %A[p]\n\tmov %B[p], %A[p]\n\t"
          "clr __zero_reg__"
          : [p] "=&r"(p), [t] "=&r"(t), [z] "=&r"(z), [d] "+r"(k)
          : [i] "r"(inva), [c40] "r"((uint8_t)0x40)
          : "r0");
  /* p holds the shifted value with its bytes rotated: low word on top */
  return sat16((int32_t)((p << 16) | (p >> 16)));
}

/* kin_l3_times_c in assembly (L3 in Q7 is below 2^15: a signed times
 * unsigned product). */
_Static_assert(L3_Q7 < 32768, "L3 in Q7 must be a positive int16");
KIN_INLINE int16_t l3_times_avr(int16_t c_q15, int16_t base_q7) {
  uint32_t p;
  uint16_t l3 = L3_Q7;
  uint8_t z;
  __asm__("clr %[z]\n\t"
          IK_MULU("p", "c", "l") IK_SIGNA("p", "c", "l")
          "clr __zero_reg__\n\t"
          /* (2 p + 2^15) >> 16, + base */
          "lsl %A[p]\n\trol %B[p]\n\trol %C[p]\n\trol %D[p]\n\t"
          "lsl %B[p]\n\tadc %C[p], %[z]\n\tadc %D[p], %[z]\n\t" /* + 2^15: the carry of bit 15 */
          "add %C[p], %A[b]\n\tadc %D[p], %B[b]"
          : [p] "=&r"(p), [z] "=&r"(z)
          : [c] "r"(c_q15), [l] "r"(l3), [b] "r"(base_q7)
          : "r0");
  return (int16_t)(p >> 16);
}

/* kin_r_q7_c in assembly: bytes 1..3, one more bit. */
KIN_INLINE int16_t r_q7_avr(int32_t rho_q16) {
  int32_t v = rho_q16 - (L1_Q16 - 256);
  __asm__("asr %D[r]\n\tror %C[r]\n\tror %B[r]" : [r] "+r"(v));
  return (int16_t)(uint16_t)((uint32_t)v >> 8);
}

/* The same code out of line, for the bench's comparison. */
int32_t kin_rho_refine_fast(uint32_t rho2, uint16_t u16, uint16_t g_q14, int8_t k) {
  return rho_refine_avr(rho2, u16, g_q14, k);
}
int32_t kin_dist2_fast(uint32_t rho2, int32_t rho_q16, int16_t z) { return dist2_avr(rho2, rho_q16, z); }
int16_t kin_cos3_fast(int32_t d2) { return cos3_avr(d2); }
uint32_t kin_sumsq_fast(int16_t x, int16_t y) { return sumsq_avr(x, y); }
int16_t kin_l3_times_fast(int16_t c_q15, int16_t base_q7) { return l3_times_avr(c_q15, base_q7); }
int16_t kin_r_q7_fast(int32_t rho_q16) { return r_q7_avr(rho_q16); }
#define rho_refine rho_refine_avr
#define dist2 dist2_avr
#define cos3 cos3_avr
#define sumsq sumsq_avr
#define l3_times l3_times_avr
#define r_q7_of r_q7_avr
#else
#define rho_refine kin_rho_refine_c
#define dist2 kin_dist2_c
#define cos3 kin_cos3_c
#define sumsq kin_sumsq_c
#define l3_times kin_l3_times_c
#define r_q7_of kin_r_q7_c
#endif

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
  uint32_t rho2 = sumsq(x, y); /* Q12 */
  if (rho2 > (uint32_t)REACH_Q6 * (uint32_t)REACH_Q6) return KIN_OUT_OF_REACH;
  fix_rsqrt_t rs;
  int16_t t1 = 0;
  int32_t rho_q16 = 0;
  if (rho2) {
    fix_rsqrt(rho2, &rs);
    rho_q16 = rho_refine(rho2, rs.u16, rs.g_q14, rs.k);
    /* x / rho in Q15 = x * g >> (15 + k) = (x << (-k - 1)) * g >> 14; k <= -1
     * as rho2 < 2^30, and |x| << (-k - 1) < 2^15. */
    t1 = angle_yx(y, x, pow2_16((int8_t)(-rs.k - 1)), rs.g_q14);
  }
  int32_t d2 = dist2(rho2, rho_q16, z);
  int32_t p = RMAX2_Q12 - d2;
  int32_t q = d2 - RMIN2_Q12;
  if (p < -PTOL_Q12 || q < 0) return KIN_OUT_OF_REACH;
  if (p < 0) p = 0; /* within the tolerance: treat as fully stretched */

  /* cos t3 and sin t3 in Q15 (A is a constant: multiply by its reciprocal). */
  int16_t c3 = cos3(d2);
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
  int16_t r_q7 = r_q7_of(rho_q16);
  int16_t z_q7 = (int16_t)(z * 2);
  int16_t bc_q7 = l3_times(c3, L2_Q7);
  int16_t bs_q7 = l3_times(s3, 0);
  int16_t alpha = angle_yx(z_q7, r_q7, pw_d, rs.g_q14);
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
  int16_t rho_q6 = (int16_t)shr32(rho_q19 + (1l << 12), 13);
  foot_leg->x = (int16_t)shr32(fix_mul16(c1, rho_q6) + (1l << 16), 17);
  foot_leg->y = (int16_t)shr32(fix_mul16(s1, rho_q6) + (1l << 16), 17);
  foot_leg->z = (int16_t)fix_rshr15(z_q19);
}

/* ---- body transforms ---------------------------------------------------- */
/* Sums of products below can exceed 1.0 by rounding: kept in int32. */
static inline int16_t q15_to_q14(int32_t v_q15) { return (int16_t)((v_q15 + 1) >> 1); }
static inline int32_t mulq15(int16_t a, int16_t b) { return fix_rshr15(fix_mul16(a, b)); }
static inline int16_t q30_to_q14(int32_t v_q30) { return (int16_t)((v_q30 + 32768l) >> 16); }

void kin_pose_prepare_c(kin_pose_t *p, const kin_vec_q4mm_t *translation_q4mm, int16_t roll_bam,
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

#if FIX_AVR_ASM
/* ACC (r27..r24) = a * b, += a * b, -= a * b: signed products of operands
 * in r16..r23; the cross terms are sign-extended through the carry MULSU
 * leaves. %[z] holds 0. */
#define PM_MUL(aL, aH, bL, bH)                                                                 \
  "muls " aH ", " bH "\n\tmovw r26, r0\n\tmul " aL ", " bL "\n\tmovw r24, r0\n\t"                \
  "mulsu " aH ", " bL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t"      \
  "mulsu " bH ", " aL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t"
#define PM_MAC(aL, aH, bL, bH)                                                                 \
  "muls " aH ", " bH "\n\tadd r26, r0\n\tadc r27, r1\n\t"                                      \
  "mul " aL ", " bL "\n\tadd r24, r0\n\tadc r25, r1\n\tadc r26, %[z]\n\tadc r27, %[z]\n\t"      \
  "mulsu " aH ", " bL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t"      \
  "mulsu " bH ", " aL "\n\tsbc r27, %[z]\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, %[z]\n\t"
#define PM_MSC(aL, aH, bL, bH)                                                                 \
  "muls " aH ", " bH "\n\tsub r26, r0\n\tsbc r27, r1\n\t"                                      \
  "mul " aL ", " bL "\n\tsub r24, r0\n\tsbc r25, r1\n\tsbc r26, %[z]\n\tsbc r27, %[z]\n\t"      \
  "mulsu " aH ", " bL "\n\tadc r27, %[z]\n\tsub r25, r0\n\tsbc r26, r1\n\tsbc r27, %[z]\n\t"      \
  "mulsu " bH ", " aL "\n\tadc r27, %[z]\n\tsub r25, r0\n\tsbc r26, r1\n\tsbc r27, %[z]\n\t"
/* q30_to_q14: ACC + 2^15, high word, stored at Z + off. */
#define PM_STORE(off) \
  "subi r25, 0x80\n\tsbci r26, 0xFF\n\tsbci r27, 0xFF\n\tstd Z+" #off ", r26\n\tstd Z+" #off "+1, r27\n\t"
/* mulq15: (2 ACC + 2^15) >> 16 into the register pair (lo, hi). */
#define PM_Q15(lo, hi)                                                                          \
  "lsl r24\n\trol r25\n\trol r26\n\trol r27\n\tsubi r25, 0x80\n\tsbci r26, 0xFF\n\tsbci r27, 0xFF\n\t" \
  "movw " lo ", r26\n\t"

/* kin_pose_prepare_c with the products in assembly. Every plain product
 * has r22 as one operand and r16 or r18 as the other: two subroutines (2:
 * r16 x r22, 3: r18 x r22), called ten times; the four sums add or
 * subtract r20 x r16/r18 inline. Operands wait in r4..r15. */
void kin_pose_prepare(kin_pose_t *p, const kin_vec_q4mm_t *translation_q4mm, int16_t roll_bam,
                      int16_t pitch_bam, int16_t yaw_bam) {
  int16_t tr[6]; /* sr cr sp cp cy sy */
  fix_sincos_q15(roll_bam, &tr[0], &tr[1]);
  fix_sincos_q15(pitch_bam, &tr[2], &tr[3]);
  fix_sincos_q15(yaw_bam, &tr[5], &tr[4]);
  const int16_t *xp = tr;
  kin_pose_t *zp = p;
  uint8_t z;
  __asm__ volatile(
      "clr %[z]\n\trjmp 1f\n"
      "2:\t" PM_MUL("r16", "r17", "r22", "r23") "ret\n"
      "3:\t" PM_MUL("r18", "r19", "r22", "r23") "ret\n"
      "1:\tld r16, X+\n\tld r17, X+\n\tld r18, X+\n\tld r19, X+\n\tld r22, X+\n\tld r23, X+\n\t"
      "ld r14, X+\n\tld r15, X+\n\tld r8, X+\n\tld r9, X+\n\tld r6, X+\n\tld r7, X\n\t" /* X then carries ACC */
      "rcall 2b\n\t" PM_Q15("r12", "r13")                        /* spsr */
      "rcall 3b\n\t" PM_Q15("r10", "r11")                        /* spcr */
      "movw r22, r14\n\trcall 2b\n\t" PM_STORE(10)               /* cp sr */
      "rcall 3b\n\t" PM_STORE(16)                                 /* cp cr */
      "movw r4, r16\n\tmovw r20, r18\n\tmovw r16, r8\n\tmovw r18, r6\n\t" /* sr; cr; cy; sy */
      "rcall 2b\n\t" PM_STORE(0)                                  /* cy cp */
      "rcall 3b\n\t" PM_STORE(2)                                  /* sy cp */
      "movw r22, r12\n\t"                                          /* spsr */
      "rcall 2b\n\t" PM_MSC("r18", "r19", "r20", "r21") PM_STORE(6)
      "rcall 3b\n\t" PM_MAC("r16", "r17", "r20", "r21") PM_STORE(8)
      "movw r22, r10\n\tmovw r20, r4\n\t"                        /* spcr, sr */
      "rcall 2b\n\t" PM_MAC("r18", "r19", "r20", "r21") PM_STORE(12)
      "rcall 3b\n\t" PM_MSC("r16", "r17", "r20", "r21") PM_STORE(14)
      "clr __zero_reg__"
      : [z] "=&r"(z), "+x"(xp), "+z"(zp)
      :
      : "r0", "r4", "r5", "r6", "r7", "r8", "r9", "r10", "r11", "r12", "r13", "r14", "r15", "r16", "r17",
        "r18", "r19", "r20", "r21", "r22", "r23", "r24", "r25", "memory");
  p->rt_q14[0][2] = q15_to_q14(-(int32_t)tr[2]);
  p->t_q4mm = *translation_q4mm;
}
#else
void kin_pose_prepare(kin_pose_t *p, const kin_vec_q4mm_t *translation_q4mm, int16_t roll_bam,
                      int16_t pitch_bam, int16_t yaw_bam) {
  kin_pose_prepare_c(p, translation_q4mm, roll_bam, pitch_bam, yaw_bam);
}
#endif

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
 * through the carry MULSU leaves. r15 holds 0. */
#define B2L_MUL(aL, aH, bL, bH)                                                 \
  "muls " aH ", " bH "\n\tmovw r26, r0\n\t"                                     \
  "mul " aL ", " bL "\n\tmovw r24, r0\n\t"                                      \
  "mulsu " aH ", " bL "\n\tsbc r27, r15\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, r15\n\t" \
  "mulsu " bH ", " aL "\n\tsbc r27, r15\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, r15\n\t"
#define B2L_MAC(aL, aH, bL, bH)                                                 \
  "muls " aH ", " bH "\n\tadd r26, r0\n\tadc r27, r1\n\t"                       \
  "mul " aL ", " bL "\n\tadd r24, r0\n\tadc r25, r1\n\tadc r26, r15\n\tadc r27, r15\n\t" \
  "mulsu " aH ", " bL "\n\tsbc r27, r15\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, r15\n\t" \
  "mulsu " bH ", " aL "\n\tsbc r27, r15\n\tadd r25, r0\n\tadc r26, r1\n\tadc r27, r15\n\t"
/* One left shift of ACC bytes 1..3; a sign change (V) means the value does
 * not fit: out of reach (jump to fail label L). */
#define B2L_SHL_CHECK(L) "lsl r25\n\trol r26\n\trol r27\n\tbrvc 1f\n\trjmp " L "\n1:\n\t"
/* ACC rounded and shifted right by 12 (14) into r27:r26, failing when it
 * does not fit int16: fit_round_shr() of the C version, bit for bit. */
/* For the >> 12 the value fits when bits 27..31 agree: one test of the top
 * byte (r23 is free then), then plain shifts. */
#define B2L_ROUND12(L) "subi r25, 0xF8\n\tsbci r26, 0xFF\n\tsbci r27, 0xFF\n\t"           \
  "mov r23, r27\n\tandi r23, 0xF8\n\tbreq 1f\n\tcpi r23, 0xF8\n\tbreq 1f\n\trjmp " L "\n1:\t" \
  "lsl r25\n\trol r26\n\trol r27\n\tlsl r25\n\trol r26\n\trol r27\n\t"                    \
  "lsl r25\n\trol r26\n\trol r27\n\tlsl r25\n\trol r26\n\trol r27\n\t"
#define B2L_ROUND14(L) "subi r25, 0xE0\n\tsbci r26, 0xFF\n\tsbci r27, 0xFF\n\t" B2L_SHL_CHECK(L) B2L_SHL_CHECK(L)
#define B2L_COEF(off) "ldd r22, Y+" #off "\n\tldd r23, Y+" #off "+1\n\t"

/* The same transform with every product accumulated in registers (avr-gcc
 * 5.4 spills the C version's sums), as a whole function on the argument
 * registers (p r25:r24, leg_idx r22, foot r21:r20, out_q6 r19:r18): no C
 * prologue (-mcall-prologues would save through the shared routine, the
 * slowest way), only the five registers it uses pushed. Y walks the rows
 * of R^T; dz and dx wait on the stack; the results leave in Z (lx), X (ly)
 * and r25:r24 (dz) and are stored through out_q6, popped into Y. noclone:
 * its callers must use exactly this calling convention. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wreturn-type" /* the asm returns, in r24 */
static __attribute__((naked, noinline, noclone, used)) kin_status_t b2l_q6_avr(const kin_pose_t *p, uint8_t leg_idx,
                                                                            const kin_vec_q4mm_t *foot,
                                                                            int16_t out_q6[3]) {
  (void)p;
  (void)leg_idx;
  (void)foot;
  (void)out_q6;
  __asm__ volatile(
      "push r15\n\tpush r16\n\tpush r17\n\tpush r28\n\tpush r29\n\tpush r18\n\tpush r19\n\t"
      "movw r28, r24\n\tmovw r26, r20\n\tclr r15\n\t"
      /* Z = the leg's row (flash) */
      "ldi r23, %[rowsz]\n\tmul r22, r23\n\tmovw r30, r0\n\tclr __zero_reg__\n\t"
      "subi r30, lo8(-(%[legs]))\n\tsbci r31, hi8(-(%[legs]))\n\t"
      /* v = foot - t, 16-bit, overflow (V) is out of reach */
      "ld r16, X+\n\tld r17, X+\n\tld r18, X+\n\tld r19, X+\n\tld r20, X+\n\tld r21, X+\n\t"
      B2L_COEF(18) "sub r16, r22\n\tsbc r17, r23\n\tbrvc 1f\n\trjmp 9f\n1:\n\t"
      B2L_COEF(20) "sub r18, r22\n\tsbc r19, r23\n\tbrvc 1f\n\trjmp 9f\n1:\n\t"
      B2L_COEF(22) "sub r20, r22\n\tsbc r21, r23\n\tbrvc 1f\n\trjmp 9f\n1:\n\t"
      /* row 2: dz, onto the stack */
      "adiw r28, 12\n\trcall 5f\n\t"
      B2L_ROUND12("9f") "push r26\n\tpush r27\n\t"
      /* row 0 minus the coxa x: dx, onto the stack */
      "sbiw r28, 12\n\trcall 5f\n\t"
      "lpm r22, Z+\n\tlpm r23, Z+\n\tsub r24, r22\n\tsbc r25, r23\n\t"
      "lpm r22, Z+\n\tlpm r23, Z+\n\tsbc r26, r22\n\tsbc r27, r23\n\t"
      B2L_ROUND12("7f") "push r26\n\tpush r27\n\t"
      /* row 1 minus the coxa y: dy */
      "adiw r28, 6\n\trcall 5f\n\t"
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
      "pop r29\n\tpop r28\n\t" /* out_q6 */
      "st Y, r30\n\tstd Y+1, r31\n\tstd Y+2, r26\n\tstd Y+3, r27\n\tstd Y+4, r24\n\tstd Y+5, r25\n\t"
      "ldi r24, %[ok]\n\trjmp 8f\n"
      /* ACC = the row of R^T at Y times v: one copy for the three rows */
      "5:\t" B2L_COEF(0) B2L_MUL("r22", "r23", "r16", "r17")
      B2L_COEF(2) B2L_MAC("r22", "r23", "r18", "r19")
      B2L_COEF(4) B2L_MAC("r22", "r23", "r20", "r21") "ret\n"
      "6:\n\tpop r0\n\tpop r0\n"
      "7:\n\tpop r0\n\tpop r0\n"
      "9:\n\tpop r0\n\tpop r0\n\tldi r24, %[oor]\n" /* out_q6 dropped, untouched */
      "8:\n\tclr __zero_reg__\n\tpop r29\n\tpop r28\n\tpop r17\n\tpop r16\n\tpop r15\n\tret"
      :
      : [legs] "i"(k_legs), [rowsz] "n"(sizeof(leg_desc_t)), [ok] "n"(KIN_OK), [oor] "n"(KIN_OUT_OF_REACH)
      /* Every call-clobbered register, for -fipa-ra (enabled at -Os): it
       * takes a function's clobbers from its body, and this body is asm. */
      : "r0", "r18", "r19", "r20", "r21", "r22", "r23", "r24", "r25", "r26", "r27", "r30", "r31", "memory");
}
#pragma GCC diagnostic pop

kin_status_t kin_b2l_q6_fast(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot, int16_t out_q6[3]) {
  return b2l_q6_avr(p, leg_idx, foot, out_q6);
}
#define body_to_leg_q6 b2l_q6_avr
#else
#define body_to_leg_q6 kin_b2l_q6_c
#endif

/* round(v / 4) = floor((floor(v / 2) + 1) / 2), in 16 bits. */
static int16_t q6_to_q4(int16_t v) { return (int16_t)(((int16_t)(v >> 1) + 1) >> 1); }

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
kin_status_t kin_leg_ticks_c(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]) {
  FIX_ROM leg_desc_t *leg = &k_legs[leg_idx];
  int16_t a = tick_of(leg->tick[0].k, leg->tick[0].b, q->t1);
  int16_t b = tick_of(leg->tick[1].k, leg->tick[1].b, q->t2);
  int16_t c = tick_of(leg->tick[2].k, leg->tick[2].b, q->t3);
  if (!tick_ok(a) || !tick_ok(b) || !tick_ok(c)) return KIN_JOINT_LIMIT;
  ticks[0] = (uint16_t)a;
  ticks[1] = (uint16_t)b;
  ticks[2] = (uint16_t)c;
  return KIN_OK;
}

#if FIX_AVR_ASM && ROBOT_SERVO_MIN_TICKS == 0 && ROBOT_SERVO_MAX_TICKS == 1023
_Static_assert(offsetof(leg_desc_t, tick) + sizeof(((leg_desc_t *)0)->tick) == sizeof(leg_desc_t) &&
               sizeof(((leg_desc_t *)0)->tick[0]) == 6, "leg_desc_t tick rows");
/* One servo: H = high word of k * angle + b (angle from X+, k and b from
 * Z+), as fix_mul16 + b; the tick is H >> 4, inside 0..1023 exactly when
 * the top two bits of H are clear. */
#define TICK_ASM(H)                                                              \
  "ld %A[a], X+\n\tld %B[a], X+\n\tlpm %A[k], Z+\n\tlpm %B[k], Z+\n\t"            \
  "lpm %[b0], Z+\n\tlpm %[b1], Z+\n\tlpm %A[" H "], Z+\n\tlpm %B[" H "], Z+\n\t"    \
  "muls %B[k], %B[a]\n\tadd %A[" H "], r0\n\tadc %B[" H "], r1\n\t"                 \
  "mul %A[k], %A[a]\n\tadd %[b0], r0\n\tadc %[b1], r1\n\t"                          \
  "adc %A[" H "], %[z]\n\tadc %B[" H "], %[z]\n\t"                                   \
  "mulsu %B[k], %A[a]\n\tsbc %B[" H "], %[z]\n\tadd %[b1], r0\n\t"                   \
  "adc %A[" H "], r1\n\tadc %B[" H "], %[z]\n\t"                                     \
  "mulsu %B[a], %A[k]\n\tsbc %B[" H "], %[z]\n\tadd %[b1], r0\n\t"                   \
  "adc %A[" H "], r1\n\tadc %B[" H "], %[z]\n\t"                                     \
  "or %[bad], %B[" H "]\n\t"                                                      \
  "lsr %B[" H "]\n\tror %A[" H "]\n\tlsr %B[" H "]\n\tror %A[" H "]\n\t"               \
  "lsr %B[" H "]\n\tror %A[" H "]\n\tlsr %B[" H "]\n\tror %A[" H "]\n\t"

/* kin_leg_ticks_c in assembly: the three products accumulated onto their
 * offsets in registers. */
kin_status_t kin_leg_ticks_fast(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]) {
  uint16_t zp = (uint16_t)(uintptr_t)&k_legs[leg_idx].tick[0];
  const kin_joints_bam_t *xp = q;
  uint16_t h0, h1, h2, a, k;
  uint8_t b0, b1, z, bad;
  __asm__("clr %[z]\n\tclr %[bad]\n\t" TICK_ASM("h0") TICK_ASM("h1") TICK_ASM("h2")
          "clr __zero_reg__\n\tandi %[bad], 0xC0"
          : [h0] "=&r"(h0), [h1] "=&r"(h1), [h2] "=&r"(h2), [a] "=&a"(a), [k] "=&a"(k),
            [b0] "=&r"(b0), [b1] "=&r"(b1), [z] "=&r"(z), [bad] "=&d"(bad), "+x"(xp), "+z"(zp)
          :
          : "r0", "memory");
  if (bad) return KIN_JOINT_LIMIT;
  ticks[0] = h0;
  ticks[1] = h1;
  ticks[2] = h2;
  return KIN_OK;
}
#define leg_ticks kin_leg_ticks_fast

/* The same arithmetic as a loop over the three servos, each tick stored as
 * it comes (no range result): for callers whose angles cannot map outside
 * the servo range (TICKS_ALWAYS_IN_RANGE), which is what kin_joints_to_ticks
 * and kin_frame run; 154 bytes less than the unrolled version, and no
 * slower, as there is no range result to test and copy. The unrolled
 * kin_leg_ticks_fast is the range-checking fallback. */
static void leg_ticks_loop(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]) {
  uint16_t zp = (uint16_t)(uintptr_t)&k_legs[leg_idx].tick[0];
  const kin_joints_bam_t *xp = q;
  uint16_t *yp = ticks;
  uint16_t h, a, k;
  uint8_t b0, b1, z, bad, n = 3;
  __asm__ volatile("clr %[z]\n"
                   "0:\t" TICK_ASM("h") "st %a[y]+, %A[h]\n\tst %a[y]+, %B[h]\n\tdec %[n]\n\tbrne 0b\n\t"
                   "clr __zero_reg__"
                   : [h] "=&r"(h), [a] "=&a"(a), [k] "=&a"(k), [b0] "=&r"(b0), [b1] "=&r"(b1), [z] "=&r"(z),
                     [bad] "=&r"(bad), [n] "+r"(n), "+x"(xp), "+z"(zp), [y] "+b"(yp)
                   :
                   : "r0", "memory");
}
#define leg_ticks_in_range leg_ticks_loop
#else
#if FIX_AVR_ASM
kin_status_t kin_leg_ticks_fast(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]) {
  return kin_leg_ticks_c(leg_idx, q, ticks);
}
#endif
#define leg_ticks kin_leg_ticks_c
#define leg_ticks_in_range(i, q, t) ((void)kin_leg_ticks_c(i, q, t))
#endif

/* Whether every angle inside a joint's limits maps to a tick inside the
 * servo range (tick_of is monotonic: the two limits decide), for every
 * servo of robot_config.h: a compile-time constant. Then a frame whose IK
 * succeeded cannot fail on ticks, and kin_frame writes them in place. */
#define TICK_X(d, tr, centre, a) \
  ((int64_t)(int16_t)((d) * TICKS_PER_BAM_Q20) * (int64_t)(a) + (int64_t)TICK_B(d, tr, centre))
#define TICK_IN(d, tr, centre, a)                                          \
  (TICK_X(d, tr, centre, a) >= (int64_t)ROBOT_SERVO_MIN_TICKS * 1048576 && \
   TICK_X(d, tr, centre, a) < ((int64_t)ROBOT_SERVO_MAX_TICKS + 1) * 1048576)
#define JOINT_TICKS_IN(d, tr, centre, lo, hi) (TICK_IN(d, tr, centre, lo) && TICK_IN(d, tr, centre, hi))
#define LEG_TICKS_IN(idx, name, mx, my, yaw, c, s, id1, id2, id3, d1, d2, d3, tr1, tr2, tr3) \
  &&JOINT_TICKS_IN(d1, tr1, CENTRE_COXA_BAM, COXA_MIN_BAM, COXA_MAX_BAM) &&                  \
      JOINT_TICKS_IN(d2, tr2, CENTRE_FEMUR_BAM, FEMUR_MIN_BAM, FEMUR_MAX_BAM) &&             \
      JOINT_TICKS_IN(d3, tr3, CENTRE_TIBIA_BAM, TIBIA_MIN_BAM, TIBIA_MAX_BAM)
#define TICKS_ALWAYS_IN_RANGE (1 ROBOT_LEGS(LEG_TICKS_IN))

kin_status_t kin_joints_to_ticks(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]) {
  if (leg_idx >= KIN_NUM_LEGS) return KIN_BAD_ARG;
  if (check_limits(q->t1, q->t2, q->t3) != KIN_OK) return KIN_JOINT_LIMIT;
  if (TICKS_ALWAYS_IN_RANGE) { /* joints inside their limits: ticks inside the range */
    leg_ticks_in_range(leg_idx, q, ticks);
    return KIN_OK;
  }
  return leg_ticks(leg_idx, q, ticks);
}

/* A servo's direction from its tick slope: negative exactly when the high
 * byte is (one byte to read). */
#define DIR_OF(k) ((int8_t)((uint16_t)(k) >> 8))

/* One servo's tick -> joint angle (bam), any tick value (dir: its sign). */
static __attribute__((noinline)) int16_t tick_angle(uint16_t tick, int16_t trim_ticks, int8_t dir, int16_t centre_bam) {
  int32_t d = (int32_t)tick - ROBOT_SERVO_CENTRE_TICKS - trim_ticks;
  if (dir < 0) d = -d;
  return (int16_t)(uint16_t)(uint32_t)(centre_bam + ((d * BAM_PER_TICK_Q8 + 128) >> 8));
}

KIN_COLD void kin_ticks_to_joints(uint8_t leg_idx, const uint16_t ticks[3], kin_joints_bam_t *q) {
  if (leg_idx >= KIN_NUM_LEGS) return;
  FIX_ROM leg_desc_t *leg = &k_legs[leg_idx];
  kin_joints_bam_t r = {tick_angle(ticks[0], leg->trim_ticks[0], DIR_OF(leg->tick[0].k), CENTRE_COXA_BAM),
                        tick_angle(ticks[1], leg->trim_ticks[1], DIR_OF(leg->tick[1].k), CENTRE_FEMUR_BAM),
                        tick_angle(ticks[2], leg->trim_ticks[2], DIR_OF(leg->tick[2].k), CENTRE_TIBIA_BAM)};
  *q = r;
}

/* ---- whole frame -------------------------------------------------------- */
/* Body transform and IK of every leg into q (written up to the bad leg). */
static kin_status_t frame_ik(const kin_pose_t *p, const kin_vec_q4mm_t feet[KIN_NUM_LEGS],
                             kin_joints_bam_t q[KIN_NUM_LEGS], uint8_t *bad_leg) {
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    int16_t l[3];
    kin_status_t st = body_to_leg_q6(p, i, &feet[i], l);
    if (st == KIN_OK) st = ik_q6(l[0], l[1], l[2], &q[i]);
    if (st != KIN_OK) {
      if (bad_leg) *bad_leg = i;
      return st;
    }
  }
  return KIN_OK;
}

kin_status_t kin_frame_joints(const kin_pose_t *p, const kin_vec_q4mm_t feet[KIN_NUM_LEGS],
                              kin_joints_bam_t q[KIN_NUM_LEGS], uint8_t *bad_leg) {
  kin_joints_bam_t tmp[KIN_NUM_LEGS];
  kin_status_t st = frame_ik(p, feet, tmp, bad_leg);
  if (st == KIN_OK) memcpy(q, tmp, sizeof tmp);
  return st;
}

kin_status_t kin_frame(const kin_pose_t *p, const kin_vec_q4mm_t feet[KIN_NUM_LEGS],
                       uint16_t ticks[3 * KIN_NUM_LEGS], uint8_t *bad_leg) {
  /* The IK of every leg first: a reach or joint error on any leg outranks
   * a tick error on an earlier one. */
  kin_joints_bam_t q[KIN_NUM_LEGS];
  kin_status_t st = frame_ik(p, feet, q, bad_leg);
  if (st != KIN_OK) return st;
  if (TICKS_ALWAYS_IN_RANGE) { /* the firmware's own path (kin_joints_to_ticks) */
    for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) leg_ticks_in_range(i, &q[i], &ticks[3 * i]);
    return KIN_OK;
  }
  uint16_t tmp[3 * KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    if (leg_ticks(i, &q[i], &tmp[3 * i]) != KIN_OK) { /* limits checked by ik_q6 */
      if (bad_leg) *bad_leg = i;
      return KIN_JOINT_LIMIT;
    }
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

/* One axis of the stance foot in {B}: Q6 mount + Q14 x Q4 >> 12 (Q6),
 * then Q6 -> Q4, each step rounded. */
static int16_t stance_axis(int16_t mount_q6, int16_t cs_q14, int16_t radius_q4mm) {
  int32_t v = mount_q6 + shr32(fix_mul16(cs_q14, radius_q4mm) + (1l << 11), 12);
  return (int16_t)shr32(v + 2, 2);
}

KIN_COLD kin_status_t kin_stance_foot_body(uint8_t leg_idx, int16_t radius_q4mm, int16_t height_q4mm,
                                  kin_vec_q4mm_t *foot_body) {
  if (leg_idx >= KIN_NUM_LEGS) return KIN_BAD_ARG;
  FIX_ROM leg_desc_t *leg = &k_legs[leg_idx];
  foot_body->x = stance_axis(leg->x_q6, leg->cos_q14, radius_q4mm);
  foot_body->y = stance_axis(leg->y_q6, leg->sin_q14, radius_q4mm);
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
  *yaw_bam = k_leg_yaw_bam[leg_idx];
  return KIN_OK;
}
