/*
 * avr_kin.c - kinematics cycle counts on the ATmega644P (run by
 * bench/10_kinematics.sh under simrun).
 *
 *   ik_leg        kin_leg_ik, mean over random reachable targets
 *   ik_leg_max    its worst case over the same targets
 *   ik_leg_float  the float baseline (bench/lib/kin_float.c) on the same targets
 *   ik_speedup    ik_leg_float / ik_leg
 *   fk_leg        kin_leg_fk, mean
 *   ik_frame6     kin_pose_prepare + kin_frame (body transform, six legs, ticks),
 *                 mean over random body poses and foot targets
 *   pose_prepare, body_to_leg, joints_to_ticks: the parts of ik_frame6
 *   kin_fast_path_mismatch  AVR-only code against the portable C: the
 *                 assembly body transform on random poses and feet (near the
 *                 stance and anywhere in int16, so every error path runs; how
 *                 many were rejected is kin_fast_path_b2l_rejected), the
 *                 IK's steps (kin_rho_refine_fast, kin_dist2_fast,
 *                 kin_cos3_fast, kin_l3_times_fast, kin_r_q7_fast,
 *                 kin_sumsq_fast), the
 *                 tick conversion (kin_leg_ticks_fast, and the loop in
 *                 kin_joints_to_ticks), kin_pose_prepare
 *                 and the fused fix_sincos_q15; any difference fails the
 *                 bench
 */
#include <stdint.h>
#include <string.h>

#include "benchlib.h"
#include "fixmath.h"
#include "kin.h"
#include "kin_batch.h"
#include "kin_float.h"

#define N_TARGETS 200u
#define N_FRAMES 100u
#define N_CHECKS 3000u

/* Uniform integer in [lo, hi]. */
static int16_t rand_between(int32_t lo, int32_t hi) {
  uint32_t span = (uint32_t)(hi - lo + 1);
  return (int16_t)(lo + (int32_t)(((bench_rand() & 0xFFFFu) * span) >> 16));
}

/* A reachable target: random joint angles inside the limits through FK. */
static void random_target(kin_vec_q4mm_t *p) {
  for (;;) {
    kin_joints_bam_t q = {rand_between(FIX_DEG_TO_BAM(ROBOT_JOINTS_COXA_MIN_DEG), FIX_DEG_TO_BAM(ROBOT_JOINTS_COXA_MAX_DEG)),
                          rand_between(FIX_DEG_TO_BAM(ROBOT_JOINTS_FEMUR_MIN_DEG), FIX_DEG_TO_BAM(ROBOT_JOINTS_FEMUR_MAX_DEG)),
                          rand_between(FIX_DEG_TO_BAM(ROBOT_JOINTS_TIBIA_MIN_DEG), FIX_DEG_TO_BAM(ROBOT_JOINTS_TIBIA_MAX_DEG))};
    kin_joints_bam_t back;
    kin_leg_fk(&q, p);
    if (kin_leg_ik(p, &back) == KIN_OK) return;
  }
}

/* The assembly body transform (the firmware's) against the portable C on
 * random poses and feet: near the stance, then anywhere in int16 so that
 * every overflow path is taken. Returns the number of disagreements. */
static uint32_t b2l_rejected;
static uint32_t check_body_to_leg(void) {
  uint32_t bad = 0;
  for (uint16_t i = 0; i < N_CHECKS; i++) {
    uint8_t wide = (uint8_t)(i & 3u) == 3u, leg = (uint8_t)(i % KIN_NUM_LEGS);
    int32_t span = wide ? 32767 : 400 * 16;
    kin_vec_q4mm_t t = {rand_between(-span, span), rand_between(-span, span), rand_between(-span, span)};
    kin_vec_q4mm_t f = {rand_between(-span, span), rand_between(-span, span), rand_between(-span, span)};
    kin_pose_t pose;
    kin_pose_prepare(&pose, &t, (int16_t)bench_rand(), (int16_t)bench_rand(), (int16_t)bench_rand());
    int16_t a[3] = {0, 0, 0}, b[3] = {0, 0, 0};
    kin_status_t sa = kin_b2l_q6_c(&pose, leg, &f, a);
    kin_status_t sb = kin_b2l_q6_fast(&pose, leg, &f, b);
    if (sa != sb || (sa == KIN_OK && (a[0] != b[0] || a[1] != b[1] || a[2] != b[2]))) bad++;
    if (sa != KIN_OK) b2l_rejected++;
  }
  return bad;
}

/* kin_pose_prepare (assembly products) against its C on random angles. */
static uint32_t check_pose(void) {
  uint32_t bad = 0;
  for (uint16_t i = 0; i < N_CHECKS; i++) {
    kin_vec_q4mm_t t = {(int16_t)bench_rand(), (int16_t)bench_rand(), (int16_t)bench_rand()};
    int16_t r = (int16_t)bench_rand(), pi = (int16_t)bench_rand(), y = (int16_t)bench_rand();
    kin_pose_t a, b;
    kin_pose_prepare(&a, &t, r, pi, y);
    kin_pose_prepare_c(&b, &t, r, pi, y);
    bad += memcmp(&a, &b, sizeof a) != 0;
  }
  return bad;
}

/* The assembly tick conversion against its C: random angles near the
 * centre (mostly in range) and anywhere in int16 (out of range). */
static uint32_t check_leg_ticks(void) {
  uint32_t bad = 0;
  for (uint16_t i = 0; i < N_CHECKS; i++) {
    uint32_t r = bench_rand(), r2 = bench_rand();
    kin_joints_bam_t q = {(int16_t)r, (int16_t)(r >> 16), (int16_t)r2};
    if (i & 1u) { q.t1 = (int16_t)(q.t1 >> 2); q.t2 = (int16_t)(q.t2 >> 2); q.t3 = (int16_t)(q.t3 >> 2); }
    uint8_t leg = (uint8_t)(i % KIN_NUM_LEGS);
    uint16_t a[3] = {1, 2, 3}, b[3] = {1, 2, 3};
    kin_status_t sa = kin_leg_ticks_c(leg, &q, a), sb = kin_leg_ticks_fast(leg, &q, b);
    bad += sa != sb || a[0] != b[0] || a[1] != b[1] || a[2] != b[2];
    /* kin_joints_to_ticks (its own loop of the assembly): the C ticks for
     * joints inside their limits, else KIN_JOINT_LIMIT with c untouched. */
    uint16_t c[3] = {1, 2, 3};
    kin_status_t sc = kin_joints_to_ticks(leg, &q, c);
    kin_status_t se = kin_joints_check(&q) != KIN_OK ? KIN_JOINT_LIMIT : sa;
    bad += sc != se || (se == KIN_OK ? memcmp(c, a, sizeof c) != 0 : (c[0] != 1 || c[1] != 2 || c[2] != 3));
  }
  return bad;
}

/* The IK's steps in assembly against their C: rho and d^2 for rho2 over
 * the whole reach (and below 1 mm^2) with its own fix_rsqrt, z anywhere;
 * cos t3, (rho - L1) and L3 c on random int32/int16 arguments. */
static uint32_t check_rho_d2(void) {
  uint32_t bad = 0;
  for (uint16_t i = 0; i < N_CHECKS * 4u; i++) {
    uint32_t rho2 = (bench_rand() % (17600ul * 17600ul)) >> (i & 1u ? (bench_rand() & 31u) : 0);
    if (rho2 == 0) rho2 = 1;
    fix_rsqrt_t rs;
    fix_rsqrt(rho2, &rs);
    int32_t ra = kin_rho_refine_c(rho2, rs.u16, rs.g_q14, rs.k), rb = kin_rho_refine_fast(rho2, rs.u16, rs.g_q14, rs.k);
    int16_t z = (int16_t)bench_rand();
    if (i & 2u) z = (int16_t)(z >> 1);
    bad += ra != rb || kin_dist2_c(rho2, ra, z) != kin_dist2_fast(rho2, ra, z);
    int32_t d2 = (int32_t)bench_rand();
    if (i & 4u) d2 = (int32_t)((uint32_t)d2 >> 3); /* around the reach */
    int16_t c = (int16_t)bench_rand(), base = (int16_t)bench_rand();
    bad += kin_cos3_c(d2) != kin_cos3_fast(d2) || kin_r_q7_c(ra) != kin_r_q7_fast(ra) ||
           kin_r_q7_c(d2) != kin_r_q7_fast(d2) || kin_l3_times_c(c, base) != kin_l3_times_fast(c, base) ||
           kin_sumsq_c(c, base) != kin_sumsq_fast(c, base);
  }
  return bad;
}

/* fix_sincos_q15 (one quadrant reduction) against fix_sin_q15/fix_cos_q15. */
static uint32_t check_sincos(void) {
  uint32_t bad = 0;
  for (uint32_t a = 0; a < 65536u; a += 7u) {
    int16_t s, c;
    fix_sincos_q15((int16_t)(uint16_t)a, &s, &c);
    if (s != fix_sin_q15((int16_t)(uint16_t)a) || c != fix_cos_q15((int16_t)(uint16_t)a)) bad++;
  }
  return bad;
}

int main(void) {
  bench_init();
  uint32_t sum_fix = 0, sum_float = 0, max_fix = 0, sum_fk = 0, n_float = 0, wrong = 0;
  for (uint16_t i = 0; i < N_TARGETS; i++) {
    kin_vec_q4mm_t p;
    kin_joints_bam_t q;
    float qf[3];
    random_target(&p);
    uint32_t t0 = bench_cycles();
    kin_leg_ik(&p, &q);
    uint32_t c = bench_elapsed(t0);
    sum_fix += c;
    if (c > max_fix) max_fix = c;
    float x = p.x * (1.0f / 16), y = p.y * (1.0f / 16), z = p.z * (1.0f / 16);
    t0 = bench_cycles();
    int st = kin_float_ik(x, y, z, qf);
    c = bench_elapsed(t0);
    if (st == 0) { /* the float test may disagree right at a limit */
      sum_float += c;
      n_float++;
    }
    kin_vec_q4mm_t back;
    t0 = bench_cycles();
    kin_leg_fk(&q, &back);
    sum_fk += bench_elapsed(t0);
    /* The AVR build (inline-assembly products) must still solve the target:
     * FK(IK(p)) within 0.3 mm (5 Q4 units per axis). */
    int16_t ex = (int16_t)(back.x - p.x), ey = (int16_t)(back.y - p.y), ez = (int16_t)(back.z - p.z);
    if (ex > 5 || ex < -5 || ey > 5 || ey < -5 || ez > 5 || ez < -5) wrong++;
  }

  uint32_t sum_frame = 0, failed = 0, sum_pose = 0, sum_b2l = 0, sum_ticks = 0;
  for (uint16_t i = 0; i < N_FRAMES; i++) {
    kin_vec_q4mm_t t = {rand_between(-20 * 16, 20 * 16), rand_between(-20 * 16, 20 * 16),
                        (int16_t)(KIN_STANCE_HEIGHT_Q4MM + rand_between(-15 * 16, 15 * 16))};
    int16_t roll = rand_between(-FIX_DEG_TO_BAM(8.0), FIX_DEG_TO_BAM(8.0));
    int16_t pitch = rand_between(-FIX_DEG_TO_BAM(8.0), FIX_DEG_TO_BAM(8.0));
    int16_t yaw = rand_between(-FIX_DEG_TO_BAM(12.0), FIX_DEG_TO_BAM(12.0));
    kin_vec_q4mm_t feet[KIN_NUM_LEGS];
    for (uint8_t l = 0; l < KIN_NUM_LEGS; l++) {
      kin_stance_foot_world(l, KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &feet[l]);
      feet[l].x = (int16_t)(feet[l].x + rand_between(-20 * 16, 20 * 16));
      feet[l].y = (int16_t)(feet[l].y + rand_between(-20 * 16, 20 * 16));
      feet[l].z = rand_between(0, 30 * 16);
    }
    kin_pose_t pose;
    uint16_t ticks[3 * KIN_NUM_LEGS];
    uint8_t bad;
    uint32_t t0 = bench_cycles();
    kin_pose_prepare(&pose, &t, roll, pitch, yaw);
    kin_status_t st = kin_frame(&pose, feet, ticks, &bad);
    uint32_t c = bench_elapsed(t0);
    if (st == KIN_OK) sum_frame += c;
    else failed++;
    t0 = bench_cycles();
    kin_pose_prepare(&pose, &t, roll, pitch, yaw);
    sum_pose += bench_elapsed(t0);
    kin_vec_q4mm_t leg;
    kin_joints_bam_t q;
    t0 = bench_cycles();
    kin_body_to_leg(&pose, (uint8_t)(i % KIN_NUM_LEGS), &feet[i % KIN_NUM_LEGS], &leg);
    sum_b2l += bench_elapsed(t0);
    kin_leg_ik(&leg, &q);
    t0 = bench_cycles();
    kin_joints_to_ticks((uint8_t)(i % KIN_NUM_LEGS), &q, ticks);
    sum_ticks += bench_elapsed(t0);
  }
  uint32_t n_frames = N_FRAMES - failed;

  bench_report("ik_leg", "cycles", sum_fix / N_TARGETS);
  bench_report("ik_leg_max", "cycles", max_fix);
  bench_report("ik_leg_float", "cycles", n_float ? sum_float / n_float : 0);
  bench_report_ratio("ik_speedup", "ratio", n_float ? sum_float / n_float : 0, sum_fix / N_TARGETS);
  bench_report("fk_leg", "cycles", sum_fk / N_TARGETS);
  bench_report("ik_frame6", "cycles", n_frames ? sum_frame / n_frames : 0);
  bench_report("ik_frame6_rejected", "frames", failed);
  bench_report("pose_prepare", "cycles", sum_pose / N_FRAMES);
  bench_report("body_to_leg", "cycles", sum_b2l / N_FRAMES);
  bench_report("joints_to_ticks", "cycles", sum_ticks / N_FRAMES);
  /* After the timed loops, so that they see the same random inputs as before. */
  uint32_t b2l_mismatch = check_body_to_leg() + check_sincos() + check_leg_ticks() + check_rho_d2() + check_pose();
  bench_report("kin_fast_path_mismatch", "count", b2l_mismatch);
  bench_report("kin_fast_path_b2l_rejected", "cases", b2l_rejected); /* of N_CHECKS: error paths taken */
  if (b2l_mismatch) {
    bench_puts("kin: an assembly path (body transform, IK step, ticks, pose) or fused sincos differs from the portable C\n");
    bench_exit(1);
  }
  if (wrong) {
    bench_puts("kin: FK(IK(p)) off by more than 0.3 mm on the AVR build\n");
    bench_exit(1);
  }
  bench_exit(n_frames && n_float ? 0 : 1);
}
