/*
 * avr_gait.c - cycle counts of one full gait control frame on the ATmega644P
 * (run by bench/20_gait.sh under simrun): gait for six legs (support update
 * or swing quintic, swing planning at lift-off), body transform, IK of the
 * support feet and the conversion of all 18 joints to ticks, i.e. one
 * gait_frame() call.
 *
 *   gait_frame        mean (cycles) and worst frame (max_cycles) over two
 *                     steady cycles of the default walk of shared/robot.toml
 *   gait_frame_start  the same over the start, from standing until the speed
 *                     has ramped up (a cycle; each leg's share of the body
 *                     motion is recomputed every frame meanwhile)
 *   gait_frame_<type>_turn  tripod, ripple and wave with a heading and a turn
 *   gait_check, gait_start  the checks before moving (command handling time)
 *   gait_check_piece_max, gait_start_piece_max  the longest single piece of
 *                     them (gait_check_step, gait_start_begin/step) over the
 *                     three gaits with a heading and a turn
 */
#include <stdint.h>

#include "benchlib.h"
#include "gait.h"
#include "gait_internal.h"
#include "quintic.h"

#define CYCLES_MEASURED 2u

static void run(const char *name, const gait_params_t *p) {
  if (gait_start(p) != GAIT_OK) bench_exit(2);
  uint16_t ticks[3 * KIN_NUM_LEGS];
  gait_events_t ev;
  uint32_t frames_per_cycle = (uint32_t)gait_frames_per_step() * gait_steps_per_cycle(p->type);
  /* The first cycle (speed ramping up: the per-leg motion changes every
   * frame) on its own, then whole steady cycles. */
  uint32_t sum = 0, worst = 0, n = frames_per_cycle + GAIT_START_FRAMES + 1u;
  for (uint32_t k = 0; k < n; k++) {
    uint32_t t0 = bench_cycles();
    gait_status_t st = gait_frame(ticks, &ev);
    uint32_t c = bench_elapsed(t0);
    if (st != GAIT_OK) bench_exit(3);
    sum += c;
    if (c > worst) worst = c;
  }
  bench_puts("bench ");
  bench_puts(name);
  bench_puts("_start cycles=");
  bench_put_u32(sum / n);
  bench_puts(" max_cycles=");
  bench_put_u32(worst);
  bench_puts("\n");
  sum = 0;
  worst = 0;
  n = CYCLES_MEASURED * frames_per_cycle;
  for (uint32_t k = 0; k < n; k++) {
    uint32_t t0 = bench_cycles();
    gait_status_t st = gait_frame(ticks, &ev);
    uint32_t c = bench_elapsed(t0);
    if (st != GAIT_OK) bench_exit(4);
    sum += c;
    if (c > worst) worst = c;
  }
  gait_halt();
  bench_puts("bench ");
  bench_puts(name);
  bench_puts(" cycles=");
  bench_put_u32(sum / n);
  bench_puts(" max_cycles=");
  bench_put_u32(worst);
  bench_puts(" frames=");
  bench_put_u32(n);
  bench_puts("\n");
}

/* Cost of the pieces one frame is made of, for the report. */
static void parts(void) {
  kin_vec_q4mm_t n;
  kin_joints_bam_t q;
  uint16_t t[3];
  gait_neutral(0, KIN_STANCE_HEIGHT_Q4MM, &n);
  uint32_t t0 = bench_cycles();
  gait_ik_body(0, &n, &q);
  bench_report("gait_part_ik_body", "cycles", bench_elapsed(t0));
  t0 = bench_cycles();
  kin_joints_to_ticks(0, &q, t);
  bench_report("gait_part_ticks_leg", "cycles", bench_elapsed(t0));
  gait_motion_t m = {40000, 3000, 3000};
  gait_rot_t r;
  t0 = bench_cycles();
  gait_rot_make(m.dpsi_q20rad, &r);
  bench_report("gait_part_rot_make", "cycles", bench_elapsed(t0));
  gait_leg_motion_t lm;
  t0 = bench_cycles();
  gait_leg_motion(0, &m, &r, &lm);
  bench_report("gait_part_leg_motion", "cycles", bench_elapsed(t0));
  int32_t p[2] = {(int32_t)KIN_STANCE_RADIUS_Q4MM << 12, 0};
  t0 = bench_cycles();
  gait_leg_step(p, &r, &lm);
  bench_report("gait_part_support_step", "cycles", bench_elapsed(t0));
  quintic_joint_t j[3];
  for (uint8_t i = 0; i < 3; i++) quintic_joint_make(1000, 3000, 2000, -500, -400, &j[i]);
  int16_t a[3];
  int32_t inv = quintic_inv_q24(50);
  t0 = bench_cycles();
  quintic_eval3(j, 17, 50, inv, a);
  bench_report("gait_part_quintic3", "cycles", bench_elapsed(t0));
  quintic_weights_t wt;
  t0 = bench_cycles();
  quintic_weights_at(17, 50, inv, &wt);
  bench_report("gait_part_quintic_weights", "cycles", bench_elapsed(t0));
  t0 = bench_cycles();
  quintic_apply3(j, &wt, a);
  bench_report("gait_part_quintic_apply3", "cycles", bench_elapsed(t0));
  int16_t v[3];
  int32_t pp[2] = {(int32_t)n.x << 12, (int32_t)n.y << 12};
  t0 = bench_cycles();
  gait_joint_rates(&q, pp, &r, &lm, 50, v);
  bench_report("gait_part_joint_rates", "cycles", bench_elapsed(t0));
  kin_vec_q4mm_t out;
  t0 = bench_cycles();
  gait_advance(&n, &m, 100, &out);
  bench_report("gait_part_advance", "cycles", bench_elapsed(t0));
}

/* Worst single piece of the check and of the start (gait_check_step,
 * gait_start_begin/step), which run between control frames: each must stay
 * well inside a 200 Hz frame. */
static void pieces_worst(void) {
  uint32_t check_max = 0, start_max = 0;
  for (uint8_t t = 0; t < GAIT_NUM_TYPES; t++) {
    gait_params_t p;
    gait_defaults(&p);
    p.type = t;
    p.heading_bam = 4096;
    p.turn_bam = 2731;
    gait_status_t st;
    gait_check_begin(&p);
    bool more = true;
    while (more) {
      uint32_t t0 = bench_cycles();
      more = gait_check_step(&st);
      uint32_t c = bench_elapsed(t0);
      if (c > check_max) check_max = c;
    }
    if (st != GAIT_OK) bench_exit(6);
    uint32_t t0 = bench_cycles();
    st = gait_start_begin(&p);
    uint32_t c = bench_elapsed(t0);
    if (c > start_max) start_max = c;
    if (st != GAIT_OK) bench_exit(6);
    more = true;
    while (more) {
      t0 = bench_cycles();
      more = gait_start_step(&st);
      c = bench_elapsed(t0);
      if (c > start_max) start_max = c;
    }
    if (st != GAIT_OK) bench_exit(6);
    gait_halt();
  }
  bench_report("gait_check_piece_max", "cycles", check_max);
  bench_report("gait_start_piece_max", "cycles", start_max);
}

int main(void) {
  bench_init();
  parts();
  pieces_worst();
  {
    /* The checks gait_start and gait_set_params run before anything moves
     * (command handling, not the frame). */
    gait_params_t p;
    gait_defaults(&p);
    int16_t margin;
    uint32_t t0 = bench_cycles();
    gait_status_t st = gait_check(&p, &margin);
    uint32_t c = bench_elapsed(t0);
    if (st != GAIT_OK) bench_exit(5);
    bench_report("gait_check", "cycles", c);
    t0 = bench_cycles();
    st = gait_start(&p);
    c = bench_elapsed(t0);
    if (st != GAIT_OK) bench_exit(5);
    gait_halt();
    bench_report("gait_start", "cycles", c);
  }
  gait_params_t p;
  gait_defaults(&p);
  run("gait_frame", &p);
  static const char *const names[GAIT_NUM_TYPES] = {"gait_frame_tripod_turn", "gait_frame_ripple_turn",
                                                   "gait_frame_wave_turn"};
  for (uint8_t t = 0; t < GAIT_NUM_TYPES; t++) {
    gait_defaults(&p);
    p.type = t;
    p.heading_bam = 4096;  /* 22.5 degrees left of forward */
    p.turn_bam = 2731;     /* 15 degrees per cycle */
    run(names[t], &p);
  }
  bench_exit(0);
}
