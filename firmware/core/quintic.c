/* quintic.c - swing quintics in fixed point (scheme in quintic.h). */
/* Built for size, and said so explicitly: the pragma marks every function
 * -Os, which under LTO also sets how they inline into the gait's -O2 code.
 * 98 bytes less flash than -O2 (and 150 less than no pragma) for about 110
 * more cycles per ripple/wave frame (bench/20_gait.sh). */
#if defined(__AVR__)
#pragma GCC optimize("Os")
#endif
#include "quintic.h"

#include "fixmath.h"
#include "flashstr.h"
#include "gait_cold.h"

/* The weights are numerators with the exact integer coefficients (n/96 of
 * the header) over unsigned Q16 powers of u (16 x 16-bit products, cheap on
 * the AVR), then one scaling by 1/384 to Q14. u = 1 (the apex, or the ends
 * of the second half's local time) is exact by definition. */
__attribute__((noinline)) static uint16_t mul_u16(uint16_t a, uint16_t b) {
  return (uint16_t)(((uint32_t)a * b + 32768u) >> 16);
}

/* Q16 x 96 numerator -> Q14 weight: (n >> 8) * 2 / 3, 2/3 as 43690.67 / 2^16.
 * |n >> 8| < 2^15 (weights are below 1.3), so the product is 16 x 16-bit. */
static int16_t over96(int32_t num) {
  int16_t x = (int16_t)((num + 128) >> 8);
  return (int16_t)(((int32_t)x * (uint16_t)43691u + 32768) >> 16);
}

/* Integer coefficients of u, u^3, u^4, u^5: the weights P, Q, V, W (times
 * 96, quintic.h) and the rest-to-rest quintic 10u^3 - 15u^4 + 6u^5. */
static const FLASH int16_t POLY[5][4] = {
    {0, 640, -800, 256}, {0, -200, 310, -110}, {48, -172, 173, -49}, {0, 52, -83, 31}, {0, 10, -15, 6},
};
#define POLY_SMOOTH 4u

/* u^1, u^3, u^4, u^5 of u (unsigned Q16, below 1). */
static void powers(uint16_t u, uint16_t pw[4]) {
  uint16_t u2 = mul_u16(u, u);
  pw[0] = u;
  pw[1] = mul_u16(u2, u);
  pw[2] = mul_u16(pw[1], u);
  pw[3] = mul_u16(pw[2], u);
}

/* Polynomial `row` of POLY at the powers pw (exact integer sum). */
static int32_t poly(uint8_t row, const uint16_t pw[4]) {
  int32_t acc = 0;
  for (uint8_t i = 0; i < 4; i++) acc += fix_mulsu16(POLY[row][i], pw[i]);
  return acc;
}

void quintic_weights(uint16_t u_q15, quintic_weights_t *wt) {
  int16_t *w = &wt->p;
  if (u_q15 >= 32768u) { /* u = 1: P = 1, Q = V = W = 0 */
    w[0] = 16384;
    w[1] = w[2] = w[3] = 0;
    return;
  }
  uint16_t pw[4];
  powers((uint16_t)(u_q15 << 1), pw); /* Q16, below 1 */
  for (uint8_t r = 0; r < 4; r++) w[r] = over96(poly(r, pw));
}

GAIT_COLD_BEGIN
bool quintic_joint_make(int16_t a0_bam, int16_t am_bam, int16_t a1_bam, int16_t v0_bam,
                        int16_t v1_bam, quintic_joint_t *out) {
  /* Joint angles never wrap (limits are well inside +/-180 deg), so plain
   * int16 differences are the true ones. dm, d1, dm - d1, v0, v1: */
  int32_t d[5] = {(int32_t)am_bam - a0_bam, (int32_t)a1_bam - a0_bam, 0, v0_bam, v1_bam};
  d[2] = d[0] - d[1];
  for (uint8_t i = 0; i < 5; i++)
    if ((uint32_t)(d[i] + QUINTIC_MAX_BAM) > 2u * QUINTIC_MAX_BAM) return false;
  out->a0_bam = a0_bam;
  out->dm_bam = (int16_t)d[0];
  out->d1_bam = (int16_t)d[1];
  out->v0_bam = v0_bam;
  out->v1_bam = v1_bam;
  return true;
}

int32_t quintic_inv_q24(uint16_t n) {
  if (n == 0) n = 1;
  return (int32_t)((((uint32_t)1 << 24) + (n >> 1)) / n);
}

uint16_t quintic_frac_q15(uint16_t m, uint16_t n, int32_t inv_n_q24) {
  if (m >= n) return 32768u;
  /* m / n in Q15 = m * 2^24/n >> 9; m < n keeps the product below 2^25. */
  uint32_t u = ((uint32_t)m * (uint32_t)inv_n_q24 + 256u) >> 9;
  return u > 32768u ? 32768u : (uint16_t)u;
}

GAIT_COLD_END
/* Local time and half: first half u = 2k/n, second half w = 2 - 2k/n. */
static bool local_time(uint16_t k, uint16_t n, int32_t inv_n_q24, uint16_t *u_q15) {
  if (k > n) k = n;
  uint16_t k2 = (uint16_t)(2u * k);
  bool second = k2 > n;
  uint32_t m = second ? (uint32_t)(2u * n - k2) : k2; /* 0..n */
  *u_q15 = quintic_frac_q15((uint16_t)m, n, inv_n_q24);
  return second;
}

/* First half: a0 + dm P + d1 Q + v0 V + v1 W. Second half (time w = 2 - 2s):
 * a1 + (dm - d1) P - d1 Q - v1 V - v0 W, a1 = a0 + d1, which is
 * a1 + dm P + d1 (-P - Q) + v0 (-W) + v1 (-V): the same sum over (dm, d1, v0,
 * v1) with the weights folded once per time (quintic_weights_at), exact in
 * integers. */
GAIT_COLD_BEGIN
static int16_t eval_one(const quintic_joint_t *j, const quintic_weights_t *wt) {
  const int16_t *c = &j->dm_bam, *w = &wt->p; /* dm, d1, v0, v1 and their weights */
  int32_t acc = 8192;
  for (uint8_t i = 0; i < 4; i++) acc = fix_mac16(acc, c[i], w[i]);
  int16_t base = wt->second ? (int16_t)(j->a0_bam + j->d1_bam) : j->a0_bam;
  /* Only the low 16 bits of acc >> 14 reach the int16 result: bits 14..29,
   * the high half of acc << 2 (two shifts and a byte move on the AVR). */
  return (int16_t)(base + (uint16_t)(((uint32_t)acc << 2) >> 16));
}
GAIT_COLD_END

int16_t quintic_eval(const quintic_joint_t *j, uint16_t k, uint16_t n, int32_t inv_n_q24) {
  quintic_weights_t wt;
  quintic_weights_at(k, n, inv_n_q24, &wt);
  return eval_one(j, &wt);
}

void quintic_eval3(const quintic_joint_t j[3], uint16_t k, uint16_t n, int32_t inv_n_q24,
                   int16_t out_bam[3]) {
  quintic_weights_t wt;
  quintic_weights_at(k, n, inv_n_q24, &wt);
  quintic_apply3(j, &wt, out_bam);
}

void quintic_weights_at(uint16_t k, uint16_t n, int32_t inv_n_q24, quintic_weights_t *wt) {
  uint16_t u;
  wt->second = local_time(k, n, inv_n_q24, &u);
  quintic_weights(u, wt);
  if (wt->second) {
    int16_t p = wt->p, q = wt->q, v = wt->v;
    wt->q = (int16_t)(-p - q);
    wt->v = (int16_t)-wt->w;
    wt->w = (int16_t)-v;
  }
}

void quintic_apply3(const quintic_joint_t j[3], const quintic_weights_t *wt, int16_t out_bam[3]) {
  for (uint8_t i = 0; i < 3; i++) out_bam[i] = eval_one(&j[i], wt);
}

GAIT_COLD_BEGIN
int32_t quintic_smoothstep_q15(uint16_t u_q15) {
  if (u_q15 >= 32768u) return 32768;
  uint16_t pw[4];
  powers((uint16_t)(u_q15 << 1), pw); /* Q16 */
  /* (10 u^3 - 15 u^4 + 6 u^5) in Q16, to Q15. */
  int32_t v = (poly(POLY_SMOOTH, pw) + 1) >> 1;
  return v < 0 ? 0 : (v > 32768 ? 32768 : v); /* rounding near the ends */
}
GAIT_COLD_END
