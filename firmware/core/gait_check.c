/* gait_check.c - parameter, reach and static-stability checks of a gait
 * before anything moves, and the support-polygon margin. */
#include "gait.h"

#include "fixmath.h"
#include "gait_internal.h"

#define MAX_TURN_BAM 16384 /* 90 degrees per cycle */

int16_t gait_support_margin_q4mm(const kin_vec_q4mm_t feet[KIN_NUM_LEGS], uint8_t mask) {
  uint8_t idx[KIN_NUM_LEGS], n = 0;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++)
    if (mask & (1u << i)) idx[n++] = i;
  if (n < 3) return INT16_MIN;
  int32_t best = INT16_MAX;
  for (uint8_t e = 0; e < n; e++) {
    const kin_vec_q4mm_t *a = &feet[idx[e]], *b = &feet[idx[(uint8_t)((e + 1) % n)]];
    int32_t dx = (int32_t)b->x - a->x, dy = (int32_t)b->y - a->y;
    uint32_t len = fix_sqrt_u32((uint32_t)(dx * dx + dy * dy));
    if (len == 0) continue;
    /* Legs are numbered counter-clockwise, so the body centre is on the left
     * of every edge (cross > 0) when it is inside. */
    int32_t cross = (int32_t)a->x * b->y - (int32_t)a->y * b->x;
    int32_t d = cross / (int32_t)len; /* once per support change, not per frame */
    if (d < best) best = d;
  }
  if (best < INT16_MIN) best = INT16_MIN;
  return (int16_t)best;
}

/* IK of a body-frame point: its leg-frame position (Q4) and joints. */
static gait_status_t reach(uint8_t leg, const kin_vec_q4mm_t *f, kin_vec_q4mm_t *fl,
                           kin_joints_bam_t *q) {
  kin_status_t ks = gait_body_to_leg(leg, f, fl);
  if (ks == KIN_OK) ks = kin_leg_ik(fl, q);
  return gait_from_kin(ks);
}

/* The swing's end rates must be representable (gait_joint_rates). */
static gait_status_t rates_ok(const kin_vec_q4mm_t *fl, const kin_joints_bam_t *q,
                              const gait_rot_t *r, const gait_leg_motion_t *c, uint16_t n_sw) {
  int32_t p[2] = {(int32_t)fl->x << 12, (int32_t)fl->y << 12};
  int16_t v[3];
  return gait_joint_rates(q, p, r, c, n_sw, v) ? GAIT_OK : GAIT_ERR_JOINT_LIMIT;
}

/* The longest swing must fit the quintic's range (QUINTIC_MAX_BAM per joint). */
static bool swing_fits(const kin_joints_bam_t *a, const kin_joints_bam_t *b) {
  const int16_t *x = &a->t1, *y = &b->t1;
  for (uint8_t j = 0; j < 3; j++) {
    int32_t d = (int32_t)y[j] - x[j];
    if (d > QUINTIC_MAX_BAM || d < -QUINTIC_MAX_BAM) return false;
  }
  return true;
}

/* Apex above the midpoint of two ground points (leg frame, Q4): reachable? */
static gait_status_t apex_reach(const kin_vec_q4mm_t *a, const kin_vec_q4mm_t *b, int16_t height_q4mm) {
  kin_vec_q4mm_t m = {(int16_t)(((int32_t)a->x + b->x) >> 1), (int16_t)(((int32_t)a->y + b->y) >> 1),
                      (int16_t)(a->z + height_q4mm)};
  kin_joints_bam_t q;
  return gait_from_kin(kin_leg_ik(&m, &q));
}

gait_status_t gait_check(const gait_params_t *p, int16_t *margin_q4mm) {
  gait_timing_t t;
  if (gait_timing(p, &t) != GAIT_OK) return GAIT_ERR_BAD_PARAM;
  if (p->step_length_q4mm < 0 || p->step_height_q4mm <= 0 || p->body_height_q4mm <= 0)
    return GAIT_ERR_BAD_PARAM;
  if (p->turn_bam > MAX_TURN_BAM || p->turn_bam < -MAX_TURN_BAM) return GAIT_ERR_BAD_PARAM;
  if (((int32_t)p->step_length_q4mm << 12) / t.support_frames > ((int32_t)16 << 16))
    return GAIT_ERR_BAD_PARAM;
  gait_motion_t m;
  gait_steady_motion(p, &t, &m);

  /* Reach: touch-down, lift-off, quarter points of the support, the longer
   * drift of a change, the apexes between them and the swing's range. */
  int32_t s = t.support_frames;
  /* The speed ramps over a whole cycle, so a start drifts no farther than
   * steady walking; a change holds legs on the ground until the legs in the
   * air have landed, one step longer for ripple (frames, doubled for
   * gait_advance). */
  int32_t extra = 2 * (int32_t)(t.swing_steps - 1) * t.frames_per_step;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_vec_q4mm_t n, td, lo, lox, q1, q3;
    gait_neutral(i, p->body_height_q4mm, &n);
    gait_advance(&n, &m, s, &td);
    gait_advance(&n, &m, -s, &lo);
    gait_advance(&n, &m, -s - extra, &lox);
    gait_advance(&n, &m, s / 2, &q1);
    gait_advance(&n, &m, -s / 2, &q3);
    /* Leg frame: the midpoint of two points there is the leg-frame image of
     * their midpoint in {B}. */
    const kin_vec_q4mm_t *pts[6] = {&n, &td, &lo, &lox, &q1, &q3};
    kin_vec_q4mm_t fl[6];
    kin_joints_bam_t q[6];
    for (uint8_t k = 0; k < 6; k++) {
      gait_status_t st = reach(i, pts[k], &fl[k], &q[k]);
      if (st != GAIT_OK) return st;
    }
    gait_rot_t r;
    gait_leg_motion_t c;
    gait_rot_make(m.dpsi_q20rad, &r);
    gait_leg_motion(i, &m, &r, &c);
    gait_status_t st = apex_reach(&fl[2], &fl[1], p->step_height_q4mm);
    if (st == GAIT_OK) st = apex_reach(&fl[3], &fl[1], p->step_height_q4mm);
    if (st == GAIT_OK) st = apex_reach(&fl[0], &fl[1], p->step_height_q4mm);
    if (st == GAIT_OK) st = rates_ok(&fl[1], &q[1], &r, &c, t.swing_frames);
    if (st == GAIT_OK) st = rates_ok(&fl[2], &q[2], &r, &c, t.swing_frames);
    if (st == GAIT_OK) st = rates_ok(&fl[3], &q[3], &r, &c, t.swing_frames);
    if (st == GAIT_OK && !swing_fits(&q[3], &q[1])) st = GAIT_ERR_BAD_PARAM;
    if (st != GAIT_OK) return st;
  }

  /* Stability over a steady cycle, just after each set of lift-offs and just
   * before the next. */
  int16_t best = INT16_MAX;
  for (uint8_t j = 0; j < t.n_steps; j++) {
    for (uint8_t side = 0; side < 2; side++) {
      uint32_t c = (uint32_t)j * t.frames_per_step + (side ? t.frames_per_step - 1u : 1u);
      kin_vec_q4mm_t feet[KIN_NUM_LEGS];
      uint8_t mask = 0;
      for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
        uint32_t lo = (uint32_t)gait_slot(p->type, i) * t.frames_per_step;
        uint32_t since_lo = (c + t.cycle_frames - lo) % t.cycle_frames;
        if (since_lo > 0 && since_lo < t.swing_frames) continue;
        uint32_t tau = (since_lo + t.cycle_frames - t.swing_frames) % t.cycle_frames;
        kin_vec_q4mm_t n;
        gait_neutral(i, p->body_height_q4mm, &n);
        gait_advance(&n, &m, s - 2 * (int32_t)tau, &feet[i]);
        mask |= (uint8_t)(1u << i);
      }
      int16_t mg = gait_support_margin_q4mm(feet, mask);
      if (mg < best) best = mg;
    }
  }
  if (margin_q4mm) *margin_q4mm = best;
  if (best <= 0) return GAIT_ERR_UNSTABLE;
  return GAIT_OK;
}
