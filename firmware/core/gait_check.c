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

/* The swing's end rates must be representable (gait_joint_rates), for the
 * support motion m of leg `leg`. */
static gait_status_t rates_ok(uint8_t leg, const gait_motion_t *m, const kin_vec_q4mm_t *fl,
                              const kin_joints_bam_t *q, uint16_t n_sw) {
  gait_rot_t r;
  gait_leg_motion_t c;
  gait_rot_make(m->dpsi_q20rad, &r);
  gait_leg_motion(leg, m, &r, &c);
  int32_t p[2] = {(int32_t)fl->x << 12, (int32_t)fl->y << 12};
  int16_t v[3];
  return gait_joint_rates(q, p, &r, &c, n_sw, v) ? GAIT_OK : GAIT_ERR_JOINT_LIMIT;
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
  return a->step_length_q4mm == b->step_length_q4mm && a->step_height_q4mm == b->step_height_q4mm &&
         a->period_ms == b->period_ms && a->heading_bam == b->heading_bam && a->turn_bam == b->turn_bam &&
         a->body_height_q4mm == b->body_height_q4mm && a->type == b->type && a->frame_hz == b->frame_hz;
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
  if (gait_timing(p, &ck.t) != GAIT_OK) return GAIT_ERR_BAD_PARAM;
  if (p->step_length_q4mm < 0 || p->step_height_q4mm <= 0 || p->body_height_q4mm <= 0)
    return GAIT_ERR_BAD_PARAM;
  if (p->turn_bam > MAX_TURN_BAM || p->turn_bam < -MAX_TURN_BAM) return GAIT_ERR_BAD_PARAM;
  if (((int32_t)p->step_length_q4mm << 12) / ck.t.support_frames > ((int32_t)16 << 16))
    return GAIT_ERR_BAD_PARAM;
  gait_steady_motion(p, &ck.t, &ck.m);
  return GAIT_OK;
}

/* Reach, apex or rate piece `sub` of leg i. */
static gait_status_t leg_piece(uint8_t i, uint8_t sub) {
  const gait_timing_t *t = &ck.t;
  if (sub < 6) {
    /* Points as multiples of half a frame's motion (gait_advance): the speed
     * ramps over a whole cycle, so a start drifts no farther than steady
     * walking; a change holds legs on the ground until the legs in the air
     * have landed, one step longer for ripple. */
    int32_t s = t->support_frames;
    int32_t extra = 2 * (int32_t)(t->swing_steps - 1) * t->frames_per_step;
    int32_t at[6] = {0, s, -s, -s - extra, s / 2, -s / 2};
    kin_vec_q4mm_t n, b, fl;
    kin_joints_bam_t q;
    gait_neutral(i, ck.p.body_height_q4mm, &n);
    if (sub) gait_advance(&n, &ck.m, at[sub], &b);
    gait_status_t st = reach(i, sub ? &b : &n, &fl, &q);
    if (sub < 4) {
      ck.u.leg.fl[sub] = fl;
      ck.u.leg.q[sub] = q;
    }
    return st;
  }
  /* Leg frame: the midpoint of two points there is the leg-frame image of
   * their midpoint in {B}. */
  const kin_vec_q4mm_t *fl = ck.u.leg.fl;
  const kin_joints_bam_t *q = ck.u.leg.q;
  if (sub < 9) return apex_reach(&fl[sub == 6 ? 2 : sub == 7 ? 3 : 0], &fl[1], ck.p.step_height_q4mm);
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
  int32_t s = t->support_frames;
  uint32_t c = (uint32_t)j * t->frames_per_step + (side ? t->frames_per_step - 1u : 1u);
  uint8_t i0 = part ? KIN_NUM_LEGS / 2u : 0u;
  if (!part) ck.mask = 0;
  for (uint8_t i = i0; i < i0 + KIN_NUM_LEGS / 2u; i++) {
    uint32_t lo = (uint32_t)gait_slot(p->type, i) * t->frames_per_step;
    uint32_t since_lo = (c + t->cycle_frames - lo) % t->cycle_frames;
    if (since_lo > 0 && since_lo < t->swing_frames) continue;
    uint32_t tau = (since_lo + t->cycle_frames - t->swing_frames) % t->cycle_frames;
    kin_vec_q4mm_t n;
    gait_neutral(i, p->body_height_q4mm, &n);
    gait_advance(&n, &ck.m, s - 2 * (int32_t)tau, &ck.u.feet[i]);
    ck.mask |= (uint8_t)(1u << i);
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
