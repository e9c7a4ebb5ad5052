/* gait.c - the walking engine's state machine, one call per control frame
 * (scheme in gait.h). */
/* Hot path: under -Os avr-gcc turns constant shifts into bit loops; -O2
 * emits byte moves. */
#if defined(__AVR__)
#pragma GCC optimize("O2")
#endif
#include "gait.h"

#include <string.h>

#include "flashstr.h"
#include "gait_internal.h"
#include "quintic.h"

/* Per leg; kept small (static RAM is 2 KB for everything). */
typedef struct {
  int32_t p_q16mm[2];       /* support foot (x, y) in the leg frame {0} (z is
                               the ground); while swinging, the touch-down point */
  kin_joints_bam_t q;       /* joints output at the current frame */
  union {
    quintic_joint_t sw[3];  /* swinging: the plan (touch-down joints = a0 + d1) */
    struct {                /* on the ground: the next swing, prepared early */
      kin_joints_bam_t q_m, q_td;
      int16_t v0[3], v1[3];
      kin_vec_q4mm_t td;    /* leg frame */
    } pre;
  } u;
  uint8_t prepared;         /* stages of the next swing in u.pre (0, 1, 2) */
  uint32_t k_td;            /* touch-down frame: of the swing, or the last one */
  uint32_t next_lo;         /* next lift-off frame */
  uint16_t n_sw;            /* frames of this swing */
  int32_t inv_sw_q24;
  bool swinging;
} leg_state_t;

static struct {
  bool walking, stopping, have_request;
  bool starting;            /* between gait_start_begin and its last step */
  gait_params_t params, request;
  gait_timing_t timing;
  gait_ramp_t act, pend;
  bool pend_valid;
  uint32_t k;               /* frame number; 0 = the stance at the start */
  uint16_t step;
  uint8_t support_mask;
  gait_motion_t cached;     /* the motion the next three are for */
  gait_rot_t rot;
  gait_leg_motion_t legm[KIN_NUM_LEGS];
  uint8_t legm_valid;       /* legs whose legm is computed */
  leg_state_t leg[KIN_NUM_LEGS];
} g;

GAIT_COLD_BEGIN
const char *gait_status_text(gait_status_t s) {
  switch (s) {
    case GAIT_OK: return "ok";
    case GAIT_ERR_BAD_PARAM: return "gait parameter out of range";
    case GAIT_ERR_UNREACHABLE: return "foot target out of reach";
    case GAIT_ERR_JOINT_LIMIT: return "foot target outside joint limits";
    case GAIT_ERR_UNSTABLE: return "stability margin would go negative";
    case GAIT_ERR_STATE: return "not allowed in this state";
  }
  return "unknown";
}

static const FLASH gait_params_t DEFAULTS = {
    KIN_MM_TO_Q4(ROBOT_GAIT_STEP_LENGTH_MM),
    KIN_MM_TO_Q4(ROBOT_GAIT_STEP_HEIGHT_MM),
    (uint16_t)(ROBOT_GAIT_PERIOD_S * 1000.0 + 0.5),
    0, /* heading */
    0, /* turn */
    KIN_STANCE_HEIGHT_Q4MM,
    GAIT_TRIPOD,
    ROBOT_GAIT_FRAME_RATE_HZ,
};

void gait_defaults(gait_params_t *p) { *p = DEFAULTS; }

/* The per-leg functions take both the leg's state l = &g.leg[i] and its
 * index: given only i, avr-gcc recomputes &g.leg[i] (a multiply by the
 * 60-byte stride) at many uses; 170 bytes less flash. */
static gait_status_t prepare_upto(leg_state_t *l, uint8_t i, uint8_t stage);

/* The ramp in force at frame k. */
static const gait_ramp_t *ramp_for(uint32_t k) { return (g.pend_valid && k >= g.pend.k0) ? &g.pend : &g.act; }

static gait_motion_t motion_at(uint32_t k) { return gait_ramp_at(ramp_for(k), k); }

/* No motion at frame k or after. */
static bool still_from(uint32_t k) {
  const gait_ramp_t *r = g.pend_valid ? &g.pend : &g.act;
  if (!gait_motion_zero(&r->to)) return false;
  return k >= r->k0 + r->len || gait_motion_zero(&r->from);
}

static void ramp_make(gait_ramp_t *r, const gait_motion_t *from, const gait_motion_t *to,
                      uint32_t k0, uint16_t len) {
  r->from = *from;
  r->to = *to;
  r->k0 = k0;
  r->len = len; /* a cycle: at least 2 * GAIT_MIN_FRAMES_PER_STEP frames */
  r->inv_len_q24 = quintic_inv_q24(r->len);
}

static void foot_q4(const leg_state_t *l, int16_t z, kin_vec_q4mm_t *f) {
  f->x = (int16_t)gait_q16_to_q4(l->p_q16mm[0]);
  f->y = (int16_t)gait_q16_to_q4(l->p_q16mm[1]);
  f->z = z;
}

/* Lift-off pattern starting at frame ks with the leg on the ground longest. */
static void schedule(uint32_t ks) {
  uint8_t oldest = 0;
  uint32_t best_age = 0;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    uint32_t age = ks - g.leg[i].k_td;
    if (age > best_age) { /* unsigned: leg 0 wins a tie at 0 */
      best_age = age;
      oldest = i;
    }
  }
  uint8_t n = g.timing.n_steps;
  uint8_t j0 = gait_slot(g.params.type, oldest);
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    uint8_t rel = (uint8_t)(gait_slot(g.params.type, i) + n - j0); /* slots are below n */
    if (rel >= n) rel = (uint8_t)(rel - n);
    /* Under a cycle (6 * GAIT_MAX_FRAMES_PER_STEP frames): a 16-bit product. */
    g.leg[i].next_lo = ks + (uint16_t)(rel * g.timing.frames_per_step);
  }
}

/* Timing of g.params and a ramp of the motion from `from` to its steady
 * motion (zero when stopping) over a cycle from frame k0; the lift-off
 * pattern from frame ks. */
static void plan(gait_ramp_t *r, const gait_motion_t *from, uint32_t k0, uint32_t ks) {
  gait_motion_t to;
  gait_timing(&g.params, &g.timing, &to); /* checked when requested */
  if (g.stopping) memset(&to, 0, sizeof to);
  ramp_make(r, from, &to, k0, g.timing.cycle_frames);
  schedule(ks);
}

/* Applies the stored request at the start of frame g.k (needs no pending ramp). */
GAIT_O2_BEGIN
static void apply_request(void) {
  uint32_t ks = g.k;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++)
    if (g.leg[i].swinging && g.leg[i].k_td > ks) ks = g.leg[i].k_td;
  gait_motion_t from = motion_at(ks + 1);
  g.params = g.request;
  plan(&g.pend, &from, ks + 1, ks);
  g.pend_valid = true;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) g.leg[i].prepared = 0; /* planned for the old motion */
  g.have_request = false;
}
GAIT_O2_END

/* gait_check, unless p passed the last one. */
static gait_status_t checked(const gait_params_t *p) {
  return gait_check_passed(p) ? GAIT_OK : gait_check(p, 0);
}

gait_status_t gait_start_begin(const gait_params_t *p) {
  if (g.walking) return GAIT_ERR_STATE;
  g.starting = false;
  gait_status_t st = checked(p);
  if (st != GAIT_OK) return st;
  /* Everything from scratch: flags off, every leg on the ground since frame
   * 0, nothing prepared; the cached motion is zero, the body's motion until
   * the first lift-offs, with its rotation (gait_rot_make(0) is all zero)
   * and no leg's share computed yet. */
  memset(&g, 0, sizeof g);
  g.params = *p;
  /* The stance foot is the same point in every leg frame: one IK. */
  kin_vec_q4mm_t n;
  kin_joints_bam_t q;
  kin_stance_foot_leg(KIN_STANCE_RADIUS_Q4MM, g.params.body_height_q4mm, &n);
  kin_leg_ik(&n, &q); /* reachable: gait_check passed */
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    gait_q4_to_q16(&n, g.leg[i].p_q16mm);
    g.leg[i].q = q;
  }
  plan(&g.act, &g.cached, GAIT_START_FRAMES + 1u, GAIT_START_FRAMES); /* from rest (zeroed) */
  g.support_mask = (uint8_t)((1u << KIN_NUM_LEGS) - 1u);
  g.starting = true;
  return GAIT_OK;
}

/* The first swings are prepared before walking, not in the first frames
 * (the body stands still until they lift off, so the plan is the same):
 * one stage a call, legs in order. */
bool gait_start_step(gait_status_t *result) {
  if (!g.starting) {
    *result = g.walking ? GAIT_OK : GAIT_ERR_STATE;
    return false;
  }
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    leg_state_t *l = &g.leg[i];
    if (l->next_lo != GAIT_START_FRAMES || l->prepared >= 2) continue;
    gait_status_t ps = prepare_upto(l, i, (uint8_t)(l->prepared + 1u));
    if (ps == GAIT_OK) return true;
    g.starting = false;
    *result = ps;
    return false;
  }
  g.starting = false;
  g.walking = true;
  *result = GAIT_OK;
  return false;
}

gait_status_t gait_start(const gait_params_t *p) {
  gait_status_t st = gait_start_begin(p);
  if (st != GAIT_OK) return st;
  while (gait_start_step(&st)) {
  }
  return st;
}

gait_status_t gait_set_params(const gait_params_t *p) {
  if (!g.walking || g.stopping) return GAIT_ERR_STATE;
  if (p->body_height_q4mm != g.params.body_height_q4mm || p->frame_hz != g.params.frame_hz)
    return GAIT_ERR_BAD_PARAM;
  gait_status_t st = checked(p);
  if (st != GAIT_OK) return st;
  g.request = *p;
  g.have_request = true;
  return GAIT_OK;
}

gait_status_t gait_request_stop(void) {
  if (!g.walking) return GAIT_ERR_STATE;
  if (g.stopping) return GAIT_OK;
  if (!g.have_request) g.request = g.params;
  g.stopping = true;
  g.have_request = true;
  return GAIT_OK;
}

void gait_halt(void) {
  g.walking = false;
  g.starting = false;
  g.stopping = false;
  g.have_request = false;
}

static bool same_motion(const gait_motion_t *a, const gait_motion_t *b) {
  return memcmp(a, b, sizeof *a) == 0;
}

/* Rotation and leg share of motion m for leg i: the cached ones when m is the
 * current frame's motion (always, when walking steadily). */
static const gait_leg_motion_t *cached_leg_motion(uint8_t i) {
  uint8_t bit = (uint8_t)(1u << i);
  gait_leg_motion_t *c = &g.legm[i];
  if (!(g.legm_valid & bit)) {
    gait_leg_motion(i, &g.cached, &g.rot, c);
    g.legm_valid |= bit;
  }
  return c;
}

/* Joint rates of leg i's foot on the ground at p (leg frame, joints q)
 * under the support motion m, over n_sw frames of swing. */
GAIT_O2_BEGIN
static gait_status_t ground_rates(uint8_t i, const gait_motion_t *m, const int32_t p_q16mm[2],
                                  const kin_joints_bam_t *q, uint16_t n_sw, int16_t v[3]) {
  bool cached = same_motion(m, &g.cached);
  return gait_support_rates(i, m, cached ? &g.rot : 0, cached ? cached_leg_motion(i) : 0, p_q16mm, q, n_sw,
                            v);
}
GAIT_O2_END

/* A swing is prepared in two stages, a frame apart, before its lift-off,
 * so that legs lifting off together do not all cost their IK in one frame:
 *   stage 1: the touch-down point, its joints (IK) and rate;
 *   stage 2: the apex joints (IK of the point step height above the
 *            midpoint of this foot now and its touch-down point; the foot
 *            lifts off a few frames of support later, a few mm behind) and
 *            the lift-off rate: the support's now (equal to the one at
 *            lift-off up to the support's small joint acceleration over the
 *            frames between).
 * A stage not done in time (start, after a change) is done at lift-off. */
static gait_status_t prepare_touchdown(leg_state_t *l, uint8_t i) {
  gait_motion_t m_td = motion_at(l->next_lo + g.timing.swing_frames + 1);
  /* Written in place: on an error the gait halts and the plan is not used. */
  gait_status_t st = gait_from_kin(gait_target(i, g.params.body_height_q4mm, &m_td, g.timing.support_frames,
                                               &l->u.pre.td, &l->u.pre.q_td));
  if (st != GAIT_OK) return st;
  int32_t ptd[2];
  gait_q4_to_q16(&l->u.pre.td, ptd);
  st = ground_rates(i, &m_td, ptd, &l->u.pre.q_td, g.timing.swing_frames, l->u.pre.v1);
  if (st == GAIT_OK) l->prepared = 1;
  return st;
}

static gait_status_t prepare_liftoff(leg_state_t *l, uint8_t i) {
  kin_vec_q4mm_t f;
  foot_q4(l, l->u.pre.td.z, &f);
  gait_status_t st = gait_from_kin(gait_apex_ik(&f, &l->u.pre.td, g.params.step_height_q4mm, &l->u.pre.q_m));
  gait_motion_t m_now = motion_at(g.k + 1);
  if (st == GAIT_OK) st = ground_rates(i, &m_now, l->p_q16mm, &l->q, g.timing.swing_frames, l->u.pre.v0);
  if (st == GAIT_OK) l->prepared = 2;
  return st;
}

/* Runs the stages of leg i due by now (stage 1 before stage 2). */
static gait_status_t prepare_upto(leg_state_t *l, uint8_t i, uint8_t stage) {
  gait_status_t st = GAIT_OK;
  if (l->prepared < 1 && stage >= 1) st = prepare_touchdown(l, i);
  if (st == GAIT_OK && l->prepared < 2 && stage >= 2) st = prepare_liftoff(l, i);
  return st;
}

/* Lifts leg i off at frame g.k (its joints l->q are the last support
 * frame's) with the prepared plan. */
static gait_status_t lift_off(leg_state_t *l, uint8_t i) {
  gait_status_t st = prepare_upto(l, i, 2);
  if (st != GAIT_OK) return st;
  const int16_t *a0 = &l->q.t1, *am = &l->u.pre.q_m.t1, *a1 = &l->u.pre.q_td.t1;
  quintic_joint_t sw[3];
  for (uint8_t j = 0; j < 3; j++)
    if (!quintic_joint_make(a0[j], am[j], a1[j], l->u.pre.v0[j], l->u.pre.v1[j], &sw[j]))
      return GAIT_ERR_BAD_PARAM;
  gait_q4_to_q16(&l->u.pre.td, l->p_q16mm);
  memcpy(l->u.sw, sw, sizeof sw);
  l->n_sw = g.timing.swing_frames;
  l->k_td = g.k + l->n_sw;
  l->inv_sw_q24 = quintic_inv_q24(l->n_sw);
  l->swinging = true;
  l->prepared = 0;
  return GAIT_OK;
}

GAIT_COLD_END
/* Frame of stage 2 of leg i's next swing: one frame before its lift-off,
 * two more for each lower-numbered leg lifting off with it; stage 1 is the
 * frame before that. */
static uint32_t prepare_frame(uint8_t i) {
  uint32_t k = g.leg[i].next_lo - 1u;
  for (uint8_t j = 0; j < i; j++)
    if (g.leg[j].next_lo == g.leg[i].next_lo) k -= 2u;
  return k;
}

GAIT_COLD_BEGIN
static bool at_neutral(uint8_t i) {
  /* The neutral point is (stance radius, 0) in every leg frame
   * (kin_stance_foot_leg); within 1/16 mm of it in x and y. */
  kin_vec_q4mm_t f;
  foot_q4(&g.leg[i], 0, &f);
  int16_t dx = (int16_t)(f.x - KIN_STANCE_RADIUS_Q4MM), dy = f.y;
  return dx >= -1 && dx <= 1 && dy >= -1 && dy <= 1;
}

static bool all_at_neutral(void) {
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++)
    if (!at_neutral(i)) return false;
  return true;
}

GAIT_COLD_END
static gait_status_t fail(gait_status_t st) {
  gait_halt();
  return st;
}

/* Quintic weights of the last swing time evaluated this frame. */
typedef struct {
  quintic_weights_t w;
  uint16_t k, n; /* swing frame and length they are for */
} weights_cache_t;

/* Joints of leg i at frame k = g.k: the touch-down joints when its swing
 * ends, the quintic while it swings (weights shared by legs at the same
 * swing time), else the IK of its support foot moved by this frame's motion. */
GAIT_COLD_BEGIN
static gait_status_t leg_joints(leg_state_t *l, uint8_t i, uint32_t k, weights_cache_t *wc) {
  int16_t *q = &l->q.t1;
  if (l->swinging && k >= l->k_td) {
    l->swinging = false; /* p_q16mm already holds the touch-down point */
    for (uint8_t j = 0; j < 3; j++) q[j] = (int16_t)(l->u.sw[j].a0_bam + l->u.sw[j].d1_bam);
    return GAIT_OK;
  }
  if (l->swinging) {
    uint16_t kk = (uint16_t)(k + l->n_sw - l->k_td);
    if (kk != wc->k || l->n_sw != wc->n) {
      quintic_weights_at(kk, l->n_sw, l->inv_sw_q24, &wc->w);
      wc->k = kk;
      wc->n = l->n_sw;
    }
    union {
      int16_t a[3]; /* as quintic_apply3 writes them: no copy */
      kin_joints_bam_t q;
    } qs;
    quintic_apply3(l->u.sw, &wc->w, qs.a);
    if (kin_joints_check(&qs.q) != KIN_OK) return GAIT_ERR_JOINT_LIMIT;
    l->q = qs.q;
    return GAIT_OK;
  }
  gait_leg_step(l->p_q16mm, &g.rot, cached_leg_motion(i));
  kin_vec_q4mm_t f;
  foot_q4(l, (int16_t)-g.params.body_height_q4mm, &f);
  return gait_from_kin(kin_leg_ik(&f, &l->q));
}
GAIT_COLD_END

/* Swing preparation and lift-off of leg i (on the ground) at frame k = g.k;
 * *lifted is set when it lifts off. */
static gait_status_t leg_schedule(leg_state_t *l, uint8_t i, uint32_t k, bool *lifted) {
  if (k < l->next_lo) {
    uint32_t ahead = prepare_frame(i) - k; /* 0: stage 2 is due, 1: stage 1 */
    return ahead < 2u ? prepare_upto(l, i, (uint8_t)(2u - ahead)) : GAIT_OK;
  }
  if (g.stopping && still_from(k) && at_neutral(i)) {
    l->prepared = 0;
  } else {
    gait_status_t st = lift_off(l, i);
    if (st != GAIT_OK) return st;
    *lifted = true;
  }
  l->next_lo = k + g.timing.cycle_frames;
  return GAIT_OK;
}

/* Advances the state by one frame; the joints are then g.leg[i].q. */
static gait_status_t frame_step(gait_events_t *ev) {
  if (!g.walking) return GAIT_ERR_STATE;
  uint32_t k = ++g.k; /* constant for the rest of the frame */
  if (g.pend_valid && k >= g.pend.k0) {
    g.act = g.pend;
    g.pend_valid = false;
  }
  if (g.have_request && !g.pend_valid) apply_request();

  gait_motion_t m = motion_at(k);
  if (!same_motion(&m, &g.cached)) { /* constant while walking steadily */
    gait_rot_make(m.dpsi_q20rad, &g.rot);
    g.cached = m;
    g.legm_valid = 0; /* each leg's share is computed when first needed */
  }
  bool lifted = false;
  weights_cache_t wc;
  wc.k = 0xFFFFu; /* none yet */
  wc.n = 0;
  gait_status_t st = GAIT_OK;
  for (uint8_t i = 0; i < KIN_NUM_LEGS && st == GAIT_OK; i++) st = leg_joints(&g.leg[i], i, k, &wc);
  for (uint8_t i = 0; i < KIN_NUM_LEGS && st == GAIT_OK; i++)
    if (!g.leg[i].swinging) st = leg_schedule(&g.leg[i], i, k, &lifted);
  if (st != GAIT_OK) return fail(st);

  uint8_t mask = 0;
  for (uint8_t i = KIN_NUM_LEGS; i-- > 0;) /* leg 0 ends in bit 0: no variable shift */
    mask = (uint8_t)((mask << 1) | !g.leg[i].swinging);
  g.support_mask = mask;
  if (lifted) g.step++;
  bool stopped = false;
  if (g.stopping && !g.have_request && mask == (uint8_t)((1u << KIN_NUM_LEGS) - 1u) && still_from(k + 1) &&
      all_at_neutral()) {
    stopped = true;
    g.walking = false;
    g.stopping = false;
  }
  ev->phase_changed = lifted;
  ev->stopped = stopped;
  ev->step = g.step;
  ev->support_mask = mask;
  return GAIT_OK;
}

gait_status_t gait_frame_joints(kin_joints_bam_t q[KIN_NUM_LEGS], gait_events_t *ev) {
  gait_events_t e;
  gait_status_t st = frame_step(&e);
  if (st != GAIT_OK) return st;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) q[i] = g.leg[i].q;
  if (ev) *ev = e;
  return GAIT_OK;
}

/* Ticks straight from the leg states: no copy of the joints on the
 * stack, whose frame then stays within the 64 bytes one instruction reaches. */
gait_status_t gait_frame(uint16_t ticks[3 * KIN_NUM_LEGS], gait_events_t *ev) {
  gait_events_t e;
  gait_status_t st = frame_step(&e);
  if (st != GAIT_OK) return st;
  uint16_t t[3 * KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_status_t ks = kin_joints_to_ticks(i, &g.leg[i].q, &t[3 * i]);
    if (ks != KIN_OK) return fail(gait_from_kin(ks));
  }
  memcpy(ticks, t, sizeof t);
  if (ev) *ev = e;
  return GAIT_OK;
}

GAIT_COLD_BEGIN
bool gait_walking(void) { return g.walking; }
bool gait_stopping(void) { return g.walking && g.stopping; }
uint16_t gait_step(void) { return g.step; }
uint8_t gait_support_mask(void) { return g.support_mask; }
int16_t gait_margin_q4mm(void) {
  /* Computed when asked (a square root and a division per edge): the frame
   * does not pay for it. */
  int16_t ground = (int16_t)-g.params.body_height_q4mm;
  kin_vec_q4mm_t feet[KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_vec_q4mm_t leg;
    foot_q4(&g.leg[i], ground, &leg);
    kin_leg_to_body(gait_identity_pose(), i, &leg, &feet[i]);
  }
  return gait_support_margin_q4mm(feet, g.support_mask);
}
uint16_t gait_frames_per_step(void) { return g.timing.frames_per_step; }

void gait_feet_body(kin_vec_q4mm_t feet[KIN_NUM_LEGS]) {
  int16_t ground = (int16_t)-g.params.body_height_q4mm;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    const leg_state_t *l = &g.leg[i];
    if (!l->swinging) {
      kin_vec_q4mm_t leg;
      foot_q4(l, ground, &leg);
      kin_leg_to_body(gait_identity_pose(), i, &leg, &feet[i]);
    } else {
      kin_vec_q4mm_t leg;
      kin_leg_fk(&l->q, &leg);
      kin_leg_to_body(gait_identity_pose(), i, &leg, &feet[i]);
    }
  }
}
GAIT_COLD_END
