/* gait_check.c - parameter, reach and static-stability checks of a gait
 * before anything moves, and the support-polygon margin. */
#include "gait.h"

#include <stddef.h>
#include <string.h>

#include "fixmath.h"
#include "gait_internal.h"

#define MAX_TURN_BAM 16384 /* 90 degrees per cycle */

/* Signed distance of the body centre from the edge a -> b (left positive);
 * INT16_MAX, which no margin exceeds, for a degenerate edge. */
GAIT_O2_BEGIN
static int32_t edge_margin(const kin_vec_q4mm_t *a, const kin_vec_q4mm_t *b) {
  int32_t dx = (int32_t)b->x - a->x, dy = (int32_t)b->y - a->y;
  uint32_t len = fix_sqrt_u32((uint32_t)(dx * dx + dy * dy));
  if (len == 0) return INT16_MAX;
  /* Legs are numbered counter-clockwise, so the body centre is on the left
   * of every edge (cross > 0) when it is inside. */
  int32_t cross = (int32_t)a->x * b->y - (int32_t)a->y * b->x;
  return cross / (int32_t)len; /* once per support change, not per frame */
}

int16_t gait_support_margin_q4mm(const kin_vec_q4mm_t feet[KIN_NUM_LEGS], uint8_t mask) {
  const kin_vec_q4mm_t *first = 0, *prev = 0;
  uint8_t n = 0;
  int32_t best = INT16_MAX;
  /* Edges between consecutive support feet, then the closing one. */
  for (uint8_t i = 0; i <= KIN_NUM_LEGS; i++, mask >>= 1) { /* bit 0: leg i */
    const kin_vec_q4mm_t *cur = first;
    if (i < KIN_NUM_LEGS) {
      if (!(mask & 1u)) continue;
      cur = &feet[i];
      n++;
    } else if (n < 3) {
      return INT16_MIN;
    }
    if (prev) {
      int32_t d = edge_margin(prev, cur);
      if (d < best) best = d;
    } else {
      first = cur;
    }
    prev = cur;
  }
  if (best < INT16_MIN) best = INT16_MIN;
  return (int16_t)best;
}
GAIT_O2_END

/* The swing's end rates must be representable (gait_joint_rates), for the
 * support motion m of leg `leg`. */
static gait_status_t rates_ok(uint8_t leg, const gait_motion_t *m, const kin_vec_q4mm_t *fl,
                              const kin_joints_bam_t *q, uint16_t n_sw) {
  int32_t p[2];
  gait_q4_to_q16(fl, p);
  int16_t v[3];
  return gait_support_rates(leg, m, 0, 0, p, q, n_sw, v);
}

/* The longest swing must fit the quintic's range (QUINTIC_MAX_BAM per
 * joint): a swing from a to b with the apex at b and no end rates. */
static bool swing_fits(const kin_joints_bam_t *a, const kin_joints_bam_t *b) {
  const int16_t *x = &a->t1, *y = &b->t1;
  quintic_joint_t sw;
  for (uint8_t j = 0; j < 3; j++)
    if (!quintic_joint_make(x[j], y[j], y[j], 0, 0, &sw)) return false;
  return true;
}

/* The check in pieces of about one IK each. Per leg (LEG_PIECES):
 *   0..5   reach of the neutral point, touch-down, lift-off, the longer
 *          lift-off of a change, and the support's quarter points;
 *   6..8   the apexes above lift-off/touch-down, change/touch-down and
 *          neutral/touch-down midpoints;
 *   9..11  the swing's end rates at touch-down, lift-off and change lift-off
 *          (the last one with the swing's range);
 * then three pieces per stability sample (step, side): the feet of legs
 * 0..2, those of legs 3..5, the margin. */
#define LEG_PIECES 12u
#define CK_IDLE 0u
#define CK_RUNNING 1u
#define CK_PASSED 2u

static struct {
  gait_params_t p;
  gait_timing_t t;
  gait_motion_t m;
  union {                 /* the leg pieces, then the stability pieces */
    struct {
      kin_vec_q4mm_t fl[4];   /* leg frame: neutral, touch-down, lift-off, change lift-off */
      kin_joints_bam_t q[4];  /* their joints */
    } leg;
    kin_vec_q4mm_t feet[KIN_NUM_LEGS]; /* the stability sample being built */
  } u;
  uint8_t mask;             /* its support feet */
  int16_t best;           /* smallest stability margin so far */
  uint16_t piece;         /* next piece; 0 = the range checks */
  uint8_t state;
} ck;

static bool same_params(const gait_params_t *a, const gait_params_t *b) {
  /* Field by field where padding may sit (after `type` on a PC). */
  return memcmp(a, b, offsetof(gait_params_t, type)) == 0 && a->type == b->type && a->frame_hz == b->frame_hz;
}

bool gait_check_passed(const gait_params_t *p) { return ck.state == CK_PASSED && same_params(p, &ck.p); }

void gait_check_begin(const gait_params_t *p) {
  ck.p = *p;
  ck.piece = 0;
  ck.best = INT16_MAX;
  ck.state = CK_RUNNING;
}

int16_t gait_check_margin_q4mm(void) { return ck.best; }
const gait_params_t *gait_check_params(void) { return &ck.p; }

static gait_status_t ranges(void) {
  const gait_params_t *p = &ck.p;
  if (gait_timing(p, &ck.t, &ck.m) != GAIT_OK) return GAIT_ERR_BAD_PARAM;
  if (p->step_length_q4mm < 0 || p->step_height_q4mm <= 0 || p->body_height_q4mm <= 0)
    return GAIT_ERR_BAD_PARAM;
  if (p->turn_bam > MAX_TURN_BAM || p->turn_bam < -MAX_TURN_BAM) return GAIT_ERR_BAD_PARAM;
  return GAIT_OK;
}

/* Multiple of half a frame's motion (gait_advance) of reach piece sub
 * (1..5): the speed ramps over a whole cycle, so a start drifts no farther
 * than steady walking; a change holds legs on the ground until the legs in
 * the air have landed, one step longer for ripple. */
static int16_t reach_at(uint8_t sub) {
  const gait_timing_t *t = &ck.t;
  /* Frame counts of a cycle (at most 6 * GAIT_MAX_FRAMES_PER_STEP): 16 bits. */
  int16_t s = (int16_t)t->support_frames;
  /* 1: s, 2: -s, 3: -s - 2 (swing - step), 4: s / 2, 5: -s / 2 */
  int16_t a = sub >= 4 ? (int16_t)(s / 2) : s;
  if (sub == 3) a = (int16_t)(a + 2 * ((int16_t)t->swing_frames - (int16_t)t->frames_per_step));
  return (sub == 1 || sub == 4) ? a : (int16_t)-a;
}

/* Reach, apex or rate piece `sub` of leg i. */
static gait_status_t leg_piece(uint8_t i, uint8_t sub) {
  const gait_timing_t *t = &ck.t;
  kin_vec_q4mm_t *fl = ck.u.leg.fl;
  kin_joints_bam_t *q = ck.u.leg.q;
  if (sub < 6) {
    kin_vec_q4mm_t f;
    kin_joints_bam_t qq;
    bool keep = sub < 4; /* the points the apex and rate pieces use */
    return gait_from_kin(gait_target(i, ck.p.body_height_q4mm, &ck.m, sub ? reach_at(sub) : 0,
                                     keep ? &fl[sub] : &f, keep ? &q[sub] : &qq));
  }
  /* Leg frame: the midpoint of two points there is the leg-frame image of
   * their midpoint in {B}. */
  if (sub < 9) {
    kin_joints_bam_t qa;
    return gait_from_kin(gait_apex_ik(&fl[(sub - 4u) & 3u], &fl[1], ck.p.step_height_q4mm, &qa));
  }
  uint8_t k = (uint8_t)(sub - 8); /* 1, 2, 3 */
  gait_status_t st = rates_ok(i, &ck.m, &fl[k], &q[k], t->swing_frames);
  if (st == GAIT_OK && k == 3 && !swing_fits(&q[3], &q[1])) st = GAIT_ERR_BAD_PARAM;
  return st;
}

/* Stability over a steady cycle, just after the lift-offs of step j (side 0)
 * or just before the next ones (side 1): the feet of legs 0..2 (part 0), of
 * legs 3..5 (part 1), then the margin (part 2). */
static void stability_piece(uint8_t j, uint8_t side, uint8_t part) {
  if (part == 2) {
    int16_t mg = gait_support_margin_q4mm(ck.u.feet, ck.mask);
    if (mg < ck.best) ck.best = mg;
    return;
  }
  const gait_timing_t *t = &ck.t;
  const gait_params_t *p = &ck.p;
  int16_t s = (int16_t)t->support_frames;
  /* Frames within the cycle: below 2 * 6 * GAIT_MAX_FRAMES_PER_STEP, 16 bits. */
  uint16_t fps = t->frames_per_step, cyc = t->cycle_frames;
  uint16_t c = (uint16_t)(j * fps + (side ? fps - 1u : 1u));
  uint8_t i0 = part ? KIN_NUM_LEGS / 2u : 0u;
  if (!part) ck.mask = 0;
  uint8_t bit = part ? (uint8_t)(1u << (KIN_NUM_LEGS / 2u)) : 1u; /* bit of leg i0 */
  for (uint8_t i = i0; i < i0 + KIN_NUM_LEGS / 2u; i++, bit = (uint8_t)(bit << 1)) {
    uint16_t lo = (uint16_t)(gait_slot(p->type, i) * fps);
    uint16_t since_lo = (uint16_t)((c + cyc - lo) % cyc);
    if (since_lo > 0 && since_lo < t->swing_frames) continue;
    uint16_t tau = (uint16_t)((since_lo + cyc - t->swing_frames) % cyc);
    kin_vec_q4mm_t n;
    gait_neutral(i, p->body_height_q4mm, &n);
    gait_advance(&n, &ck.m, (int16_t)(s - 2 * (int16_t)tau), &ck.u.feet[i]);
    ck.mask |= bit;
  }
}

bool gait_check_step(gait_status_t *result) {
  if (ck.state != CK_RUNNING) {
    *result = ck.state == CK_PASSED ? GAIT_OK : GAIT_ERR_STATE;
    return false;
  }
  uint16_t n = ck.piece++;
  gait_status_t st = GAIT_OK;
  uint16_t legs_end = 1u + LEG_PIECES * KIN_NUM_LEGS;
  if (n == 0) {
    st = ranges();
  } else if (n < legs_end) {
    st = leg_piece((uint8_t)((n - 1u) / LEG_PIECES), (uint8_t)((n - 1u) % LEG_PIECES));
  } else {
    uint16_t k = (uint16_t)(n - legs_end); /* 6 per step: 2 sides, 3 parts */
    uint8_t sample = (uint8_t)(k / 3u);
    stability_piece((uint8_t)(sample >> 1), (uint8_t)(sample & 1u), (uint8_t)(k % 3u));
    if (k + 1u < 6u * ck.t.n_steps) return true;
    if (ck.best <= 0) st = GAIT_ERR_UNSTABLE;
    else {
      ck.state = CK_PASSED;
      *result = GAIT_OK;
      return false;
    }
  }
  if (st == GAIT_OK) return true;
  ck.state = CK_IDLE;
  *result = st;
  return false;
}

gait_status_t gait_check(const gait_params_t *p, int16_t *margin_q4mm) {
  gait_status_t st;
  gait_check_begin(p);
  while (gait_check_step(&st)) {
  }
  /* The margin is known once every leg has been reached. */
  if (margin_q4mm && (st == GAIT_OK || st == GAIT_ERR_UNSTABLE)) *margin_q4mm = ck.best;
  return st;
}
