/*
 * avr_fixmath.c - cycle counts of the fixed-point primitives under the
 * kinematics (run by bench/10_kinematics.sh): mean over random arguments.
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
  bench_exit(0);
}
