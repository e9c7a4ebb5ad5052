/* quintic.c - swing quintics in fixed point (scheme in quintic.h). */
/* Hot path: under -Os avr-gcc turns constant shifts into bit loops; -O2
 * emits byte moves. */
#if defined(__AVR__)
#pragma GCC optimize("O2")
#endif
#include "quintic.h"

#include "gait_cold.h"

/* The weights are numerators with the exact integer coefficients (n/96 of
 * the header) over unsigned Q16 powers of u (16 x 16-bit products, cheap on
 * the AVR), then one scaling by 1/384 to Q14. u = 1 (the apex, or the ends
 * of the second half's local time) is exact by definition. */
static uint16_t mul_u16(uint16_t a, uint16_t b) {
  return (uint16_t)(((uint32_t)a * b + 32768u) >> 16);
}

/* Q16 x 96 numerator -> Q14 weight: (n >> 8) * 2 / 3, 2/3 as 43690.67 / 2^16.
 * |n >> 8| < 2^15 (weights are below 1.3), so the product is 16 x 16-bit. */
static int16_t over96(int32_t num) {
  int16_t x = (int16_t)((num + 128) >> 8);
  return (int16_t)(((int32_t)x * (uint16_t)43691u + 32768) >> 16);
}

void quintic_weights(uint16_t u_q15, quintic_weights_t *wt) {
  if (u_q15 >= 32768u) { /* u = 1: P = 1, Q = V = W = 0 */
    wt->p = 16384;
    wt->q = wt->v = wt->w = 0;
    return;
  }
  uint16_t u = (uint16_t)(u_q15 << 1); /* Q16, below 1 */
  uint16_t u2 = mul_u16(u, u);
  uint16_t u3 = mul_u16(u2, u);
  uint16_t u4 = mul_u16(u3, u);
  uint16_t u5 = mul_u16(u4, u);
  wt->p = over96((int32_t)640 * u3 - (int32_t)800 * u4 + (int32_t)256 * u5);
  wt->q = over96((int32_t)-200 * u3 + (int32_t)310 * u4 - (int32_t)110 * u5);
  wt->v = over96((int32_t)48 * u - (int32_t)172 * u3 + (int32_t)173 * u4 - (int32_t)49 * u5);
  wt->w = over96((int32_t)52 * u3 - (int32_t)83 * u4 + (int32_t)31 * u5);
}

GAIT_COLD_BEGIN
static bool small(int32_t v) { return v >= -QUINTIC_MAX_BAM && v <= QUINTIC_MAX_BAM; }

bool quintic_joint_make(int16_t a0_bam, int16_t am_bam, int16_t a1_bam, int16_t v0_bam,
                        int16_t v1_bam, quintic_joint_t *out) {
  /* Joint angles never wrap (limits are well inside +/-180 deg), so plain
   * int16 differences are the true ones. */
  int32_t dm = (int32_t)am_bam - a0_bam;
  int32_t d1 = (int32_t)a1_bam - a0_bam;
  if (!small(dm) || !small(d1) || !small(dm - d1) || !small(v0_bam) || !small(v1_bam)) return false;
  out->a0_bam = a0_bam;
  out->dm_bam = (int16_t)dm;
  out->d1_bam = (int16_t)d1;
  out->v0_bam = v0_bam;
  out->v1_bam = v1_bam;
  return true;
}

int32_t quintic_inv_q24(uint16_t n) {
  if (n == 0) n = 1;
  return (int32_t)((((uint32_t)1 << 24) + (n >> 1)) / n);
}

/* Local time and half: first half u = 2k/n, second half w = 2 - 2k/n. */
GAIT_COLD_END
static bool local_time(uint16_t k, uint16_t n, int32_t inv_n_q24, uint16_t *u_q15) {
  if (k > n) k = n;
  uint16_t k2 = (uint16_t)(2u * k);
  bool second = k2 > n;
  uint32_t m = second ? (uint32_t)(2u * n - k2) : k2; /* 0..n */
  /* m / n in Q15 = m * 2^24/n >> 9; m <= n keeps the product below 2^25 * n / n. */
  uint32_t u = ((uint32_t)m * (uint32_t)inv_n_q24 + 256u) >> 9;
  if (u > 32768u) u = 32768u;
  if (m == n) u = 32768u;
  *u_q15 = (uint16_t)u;
  return second;
}

static int16_t eval_one(const quintic_joint_t *j, const quintic_weights_t *wt, bool second) {
  int32_t acc;
  if (!second) {
    acc = (int32_t)j->dm_bam * wt->p + (int32_t)j->d1_bam * wt->q + (int32_t)j->v0_bam * wt->v +
          (int32_t)j->v1_bam * wt->w;
    return (int16_t)(j->a0_bam + ((acc + 8192) >> 14));
  }
  /* dm - d1 fits int16: quintic_joint_make checked it. */
  acc = (int32_t)(int16_t)(j->dm_bam - j->d1_bam) * wt->p - (int32_t)j->d1_bam * wt->q -
        (int32_t)j->v0_bam * wt->w - (int32_t)j->v1_bam * wt->v;
  return (int16_t)(j->a0_bam + j->d1_bam + ((acc + 8192) >> 14));
}

int16_t quintic_eval(const quintic_joint_t *j, uint16_t k, uint16_t n, int32_t inv_n_q24) {
  uint16_t u;
  bool second = local_time(k, n, inv_n_q24, &u);
  quintic_weights_t wt;
  quintic_weights(u, &wt);
  return eval_one(j, &wt, second);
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
}

void quintic_apply3(const quintic_joint_t j[3], const quintic_weights_t *wt, int16_t out_bam[3]) {
  for (uint8_t i = 0; i < 3; i++) out_bam[i] = eval_one(&j[i], wt, wt->second);
}

GAIT_COLD_BEGIN
int32_t quintic_smoothstep_q15(uint16_t u_q15) {
  if (u_q15 >= 32768u) return 32768;
  uint16_t u = (uint16_t)(u_q15 << 1); /* Q16 */
  uint16_t u3 = mul_u16(mul_u16(u, u), u);
  uint16_t u4 = mul_u16(u3, u);
  uint16_t u5 = mul_u16(u4, u);
  /* (10 u^3 - 15 u^4 + 6 u^5) in Q16, to Q15. */
  int32_t v = (10 * (int32_t)u3 - 15 * (int32_t)u4 + 6 * (int32_t)u5 + 1) >> 1;
  return v < 0 ? 0 : (v > 32768 ? 32768 : v); /* rounding near the ends */
}
GAIT_COLD_END
