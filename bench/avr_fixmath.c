/*
 * avr_fixmath.c - cycle counts of the fixed-point primitives under the
 * kinematics (run by bench/10_kinematics.sh): mean over random arguments.
 * fixmath_asm_mismatch counts where the AVR assembly (fix_sin_q15,
 * fix_sincos_q15, fix_rsqrt, fix_angle_oct_bam, fix_angle_scaled_bam)
 * differs from the portable C; any difference fails.
 */
#include <stdint.h>

#include "benchlib.h"
#include "fixmath.h"

#define N 200u

static volatile int32_t g_sink;

/* The inline-assembly products and shifts against libgcc's (plain C here):
 * a wrong result fails the bench. */
static volatile int16_t g_a, g_b;
static uint8_t check_products(void) {
  for (uint16_t i = 0; i < 20000u; i++) {
    uint32_t r = bench_rand();
    g_a = (int16_t)r;
    g_b = (int16_t)(r >> 16);
    if (i < 4) { g_a = (int16_t)(i & 1 ? -32768 : 32767); g_b = (int16_t)(i & 2 ? -32768 : 32767); }
    int16_t a = g_a, b = g_b;
    if (fix_mul16(a, b) != (int32_t)a * b) return 1;
    if (fix_umul16((uint16_t)a, (uint16_t)b) != (uint32_t)(uint16_t)a * (uint16_t)b) return 1;
    if (fix_mulsu16(a, (uint16_t)b) != (int32_t)a * (int32_t)(uint16_t)b) return 1;
    int32_t v = (int32_t)bench_rand();
    uint8_t n = (uint8_t)(i & 31u);
    if (fix_shr32(v, n) != v >> n || fix_shr32u((uint32_t)v, n) != (uint32_t)v >> n) return 1;
  }
  return 0;
}

/* The assembly fix_sin_q15 and fix_sincos_q15 (every angle), fix_rsqrt,
 * fix_angle_oct_bam and fix_angle_scaled_bam against their portable C:
 * every smaller component 0..32768 under every
 * octant, the whole uint16 range in steps, random arguments of every bit
 * length for fix_rsqrt (0, powers of two and their neighbours included),
 * random vectors and scales. Returns the number of disagreements. */
static uint32_t rsqrt_differs(uint32_t v) {
  fix_rsqrt_t a, b;
  fix_rsqrt_c(v, &a);
  fix_rsqrt(v, &b);
  return a.u16 != b.u16 || a.g_q14 != b.g_q14 || a.k != b.k;
}
static uint32_t check_asm(void) {
  uint32_t bad = 0;
  for (uint32_t a = 0; a < 65536u; a++) {
    int16_t s, c, s_c, c_c;
    fix_sincos_q15((int16_t)(uint16_t)a, &s, &c);
    fix_sincos_q15_c((int16_t)(uint16_t)a, &s_c, &c_c);
    bad += s != s_c || c != c_c || fix_sin_q15((int16_t)(uint16_t)a) != fix_sin_q15_c((int16_t)(uint16_t)a);
  }
  for (uint32_t u = 0; u < 65536u; u += (u < 32769u ? 1u : 7u))
    for (uint8_t oct = 0; oct < 8; oct++)
      bad += fix_angle_oct_bam((uint16_t)u, oct) != fix_angle_oct_bam_c((uint16_t)u, oct);
  for (uint8_t b = 0; b < 32; b++) {
    uint32_t p = 1ul << b;
    bad += rsqrt_differs(p) + rsqrt_differs(p - 1u) + rsqrt_differs(p + 1u) + rsqrt_differs(~p);
    bad += rsqrt_differs(p | (p >> 1)) + rsqrt_differs((p << 1) - 1u + p);
  }
  bad += rsqrt_differs(0) + rsqrt_differs(0xFFFFFFFFul);
  /* fix_angle_scaled_bam: random vectors, every pw = 2^0..2^15 (products
   * that wrap included), g random and as fix_rsqrt gives it. */
  for (uint16_t i = 0; i < 12000u; i++) {
    uint32_t r = bench_rand(), r2 = bench_rand();
    int16_t y = (int16_t)r, x = (int16_t)(r >> 16);
    uint8_t n = (uint8_t)(r2 & 15u);
    if (i & 1u) { y = (int16_t)(y >> n); x = (int16_t)(x >> n); } /* mostly in range */
    uint16_t pw = (uint16_t)(1u << n), g = (uint16_t)(r2 >> 16);
    if (i & 2u) g = (uint16_t)(16384u + (g & 16383u));
    if (i < 4) { y = (int16_t)(i & 1u ? -32768 : 32767); x = (int16_t)(i & 2u ? -32768 : 0); }
    bad += fix_angle_scaled_bam(y, x, pw, g) != fix_angle_scaled_bam_c(y, x, pw, g);
  }
  for (uint16_t i = 0; i < 20000u; i++) {
    uint32_t v = bench_rand();
    bad += rsqrt_differs(v >> (bench_rand() & 31u));
  }
  return bad;
}

int main(void) {
  bench_init();
  if (check_products()) {
    bench_puts("fixmath: inline multiply or shift disagrees with libgcc\n");
    bench_exit(1);
  }
  int16_t ma = (int16_t)bench_rand(), mb = (int16_t)bench_rand();
  uint32_t t0m = bench_cycles();
  int32_t mr = fix_mul16(ma, mb);
  bench_report("fix_mul16", "cycles", bench_elapsed(t0m));
  g_sink = mr;
  uint32_t s_sin = 0, s_atan = 0, s_sqrt = 0, s_sqrtf = 0, s_rsqrt = 0, s_sc = 0;
  for (uint16_t i = 0; i < N; i++) {
    int16_t a = (int16_t)bench_rand();
    int32_t y = (int32_t)(bench_rand() >> 4) - (1l << 27), x = (int32_t)(bench_rand() >> 4) - (1l << 27);
    uint32_t v = bench_rand() >> 2;
    uint32_t t0 = bench_cycles();
    int16_t s = fix_sin_q15(a);
    s_sin += bench_elapsed(t0);
    t0 = bench_cycles();
    int16_t t = fix_atan2_bam(y, x);
    s_atan += bench_elapsed(t0);
    t0 = bench_cycles();
    uint16_t r = fix_sqrt_u32(v);
    s_sqrt += bench_elapsed(t0);
    t0 = bench_cycles();
    uint32_t rf = fix_sqrt_frac_u32(v >> 5, 6);
    s_sqrtf += bench_elapsed(t0);
    fix_rsqrt_t rs;
    t0 = bench_cycles();
    fix_rsqrt(v, &rs);
    s_rsqrt += bench_elapsed(t0);
    int16_t c = fix_cos_q15(a);
    t0 = bench_cycles();
    int16_t u = fix_angle_sc_bam(s, c);
    s_sc += bench_elapsed(t0);
    g_sink = s + t + r + (int32_t)rf + rs.g_q14 + u;
  }
  bench_report("fix_sin", "cycles", s_sin / N);
  bench_report("fix_atan2", "cycles", s_atan / N);
  bench_report("fix_sqrt", "cycles", s_sqrt / N);
  bench_report("fix_sqrt_frac6", "cycles", s_sqrtf / N);
  bench_report("fix_rsqrt", "cycles", s_rsqrt / N);
  bench_report("fix_angle_sc", "cycles", s_sc / N);
  /* After the timed loop, so that it sees the same random inputs as before. */
  uint32_t asm_bad = check_asm();
  bench_report("fixmath_asm_mismatch", "count", asm_bad);
  if (asm_bad) {
    bench_puts("fixmath: assembly sin, fix_rsqrt or angle lookup differs from the portable C\n");
    bench_exit(1);
  }
  bench_exit(0);
}
