/* gait.c - the walking engine's state machine, one call per control frame
 * (scheme in gait.h). */
/* Hot path: under -Os avr-gcc turns constant shifts into bit loops; -O2
 * emits byte moves. */
#if defined(__AVR__)
#pragma GCC optimize("O2")
#endif
#include "gait.h"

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

void gait_defaults(gait_params_t *p) {
  p->step_length_q4mm = KIN_MM_TO_Q4(ROBOT_GAIT_STEP_LENGTH_MM);
  p->step_height_q4mm = KIN_MM_TO_Q4(ROBOT_GAIT_STEP_HEIGHT_MM);
  p->period_ms = (uint16_t)(ROBOT_GAIT_PERIOD_S * 1000.0 + 0.5);
  p->heading_bam = 0;
  p->turn_bam = 0;
  p->body_height_q4mm = KIN_STANCE_HEIGHT_Q4MM;
  p->type = GAIT_TRIPOD;
  p->frame_hz = ROBOT_GAIT_FRAME_RATE_HZ;
}

static gait_status_t prepare_upto(uint8_t i, uint8_t stage);

GAIT_COLD_END
static gait_motion_t motion_at(uint32_t k) {
  if (g.pend_valid && k >= g.pend.k0) return gait_ramp_at(&g.pend, k);
  return gait_ramp_at(&g.act, k);
}

GAIT_COLD_BEGIN
/* No motion at frame k or after. */
static bool still_from(uint32_t k) {
  const gait_ramp_t *r = g.pend_valid ? &g.pend : &g.act;
  if (!gait_motion_zero(&r->to)) return false;
  return k >= r->k0 + r->len || (gait_motion_zero(&r->from) && gait_motion_zero(&r->to));
}

static void ramp_make(gait_ramp_t *r, const gait_motion_t *from, const gait_motion_t *to,
                      uint32_t k0, uint16_t len) {
  r->from = *from;
  r->to = *to;
  r->k0 = k0;
  r->len = len ? len : 1;
  r->inv_len_q24 = quintic_inv_q24(r->len);
}

GAIT_COLD_END
static void foot_q4(const leg_state_t *l, int16_t z, kin_vec_q4mm_t *f) {
  f->x = (int16_t)((l->p_q16mm[0] + 2048) >> 12);
  f->y = (int16_t)((l->p_q16mm[1] + 2048) >> 12);
  f->z = z;
}

GAIT_COLD_BEGIN
/* Lift-off pattern starting at frame ks with the leg on the ground longest. */
static void schedule(uint32_t ks) {
  uint8_t oldest = 0;
  uint32_t best_age = 0;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    const leg_state_t *l = &g.leg[i];
    uint32_t age = ks - l->k_td;
    if (i == 0 || age > best_age) {
      best_age = age;
      oldest = i;
    }
  }
  uint8_t n = g.timing.n_steps;
  uint8_t j0 = gait_slot(g.params.type, oldest);
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    uint8_t rel = (uint8_t)((gait_slot(g.params.type, i) + n - j0) % n);
    g.leg[i].next_lo = ks + (uint32_t)rel * g.timing.frames_per_step;
  }
}

/* Applies the stored request at the start of frame g.k (needs no pending ramp). */
static void apply_request(void) {
  uint32_t ks = g.k;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++)
    if (g.leg[i].swinging && g.leg[i].k_td > ks) ks = g.leg[i].k_td;
  gait_motion_t from = motion_at(ks + 1);
  g.params = g.request;
  gait_timing(&g.params, &g.timing); /* checked when requested */
  gait_motion_t to;
  gait_steady_motion(&g.params, &g.timing, &to);
  if (g.stopping) to.dx_q16mm = to.dy_q16mm = to.dpsi_q20rad = 0;
  ramp_make(&g.pend, &from, &to, ks + 1, g.timing.cycle_frames);
  g.pend_valid = true;
  schedule(ks);
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) g.leg[i].prepared = 0; /* planned for the old motion */
  g.have_request = false;
}

/* Leg i on the ground at the stance foot n (leg frame), joints q. */
static void leg_reset(uint8_t i, const kin_vec_q4mm_t *n, const kin_joints_bam_t *q) {
  leg_state_t *l = &g.leg[i];
  l->p_q16mm[0] = (int32_t)n->x << 12;
  l->p_q16mm[1] = (int32_t)n->y << 12;
  l->q = *q;
  l->swinging = false;
  l->prepared = 0;
  l->k_td = 0;
}

/* gait_check, unless p passed the last one. */
static gait_status_t checked(const gait_params_t *p) {
  return gait_check_passed(p) ? GAIT_OK : gait_check(p, 0);
}

gait_status_t gait_start_begin(const gait_params_t *p) {
  if (g.walking) return GAIT_ERR_STATE;
  g.starting = false;
  gait_status_t st = checked(p);
  if (st != GAIT_OK) return st;
  g.params = *p;
  gait_timing(&g.params, &g.timing);
  g.k = 0;
  g.step = 0;
  g.stopping = false;
  g.have_request = false;
  g.pend_valid = false;
  /* The stance foot is the same point in every leg frame: one IK. */
  kin_vec_q4mm_t n;
  kin_joints_bam_t q;
  kin_stance_foot_leg(KIN_STANCE_RADIUS_Q4MM, g.params.body_height_q4mm, &n);
  kin_leg_ik(&n, &q); /* reachable: gait_check passed */
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) leg_reset(i, &n, &q);
  gait_motion_t zero = {0, 0, 0}, to;
  gait_steady_motion(&g.params, &g.timing, &to);
  ramp_make(&g.act, &zero, &to, GAIT_START_FRAMES + 1u, g.timing.cycle_frames);
  schedule(GAIT_START_FRAMES);
  g.support_mask = (uint8_t)((1u << KIN_NUM_LEGS) - 1u);
  g.cached.dx_q16mm = g.cached.dy_q16mm = g.cached.dpsi_q20rad = 1; /* none yet */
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
    gait_status_t ps = prepare_upto(i, (uint8_t)(l->prepared + 1u));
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
  g.request = g.have_request ? g.request : g.params;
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

GAIT_COLD_END
static bool same_motion(const gait_motion_t *a, const gait_motion_t *b) {
  return a->dx_q16mm == b->dx_q16mm && a->dy_q16mm == b->dy_q16mm && a->dpsi_q20rad == b->dpsi_q20rad;
}

/* Rotation and leg share of motion m for leg i: the cached ones when m is the
 * current frame's motion (always, when walking steadily). */
static const gait_leg_motion_t *cached_leg_motion(uint8_t i) {
  if (!(g.legm_valid & (1u << i))) {
    gait_leg_motion(i, &g.cached, &g.rot, &g.legm[i]);
    g.legm_valid |= (uint8_t)(1u << i);
  }
  return &g.legm[i];
}

GAIT_COLD_BEGIN
static void leg_motion_of(uint8_t i, const gait_motion_t *m, gait_rot_t *r, gait_leg_motion_t *c) {
  if (same_motion(m, &g.cached)) {
    *r = g.rot;
    *c = *cached_leg_motion(i);
    return;
  }
  gait_rot_make(m->dpsi_q20rad, r);
  gait_leg_motion(i, m, r, c);
}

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
static gait_status_t prepare_touchdown(uint8_t i) {
  leg_state_t *l = &g.leg[i];
  uint16_t n_sw = g.timing.swing_frames;
  gait_motion_t m_td = motion_at(l->next_lo + n_sw + 1);
  kin_vec_q4mm_t n, tdb, td;
  gait_neutral(i, g.params.body_height_q4mm, &n);
  gait_advance(&n, &m_td, g.timing.support_frames, &tdb);
  kin_status_t ks = gait_body_to_leg(i, &tdb, &td);
  kin_joints_bam_t q_td;
  if (ks == KIN_OK) ks = kin_leg_ik(&td, &q_td);
  if (ks != KIN_OK) return gait_from_kin(ks);
  int16_t v1[3];
  int32_t ptd[2] = {(int32_t)td.x << 12, (int32_t)td.y << 12};
  gait_rot_t r;
  gait_leg_motion_t c;
  leg_motion_of(i, &m_td, &r, &c);
  if (!gait_joint_rates(&q_td, ptd, &r, &c, n_sw, v1)) return GAIT_ERR_JOINT_LIMIT;
  l->u.pre.q_td = q_td;
  l->u.pre.td = td;
  for (uint8_t j = 0; j < 3; j++) l->u.pre.v1[j] = v1[j];
  l->prepared = 1;
  return GAIT_OK;
}

static gait_status_t prepare_liftoff(uint8_t i) {
  leg_state_t *l = &g.leg[i];
  gait_rot_t r;
  gait_leg_motion_t c;
  const kin_vec_q4mm_t *td = &l->u.pre.td;
  kin_vec_q4mm_t apex = {(int16_t)((((l->p_q16mm[0] + 2048) >> 12) + td->x) >> 1),
                         (int16_t)((((l->p_q16mm[1] + 2048) >> 12) + td->y) >> 1),
                         (int16_t)(td->z + g.params.step_height_q4mm)};
  kin_joints_bam_t q_m;
  kin_status_t ks = kin_leg_ik(&apex, &q_m);
  if (ks != KIN_OK) return gait_from_kin(ks);
  int16_t v0[3];
  gait_motion_t m_now = motion_at(g.k + 1);
  leg_motion_of(i, &m_now, &r, &c);
  if (!gait_joint_rates(&l->q, l->p_q16mm, &r, &c, g.timing.swing_frames, v0))
    return GAIT_ERR_JOINT_LIMIT;
  l->u.pre.q_m = q_m;
  for (uint8_t j = 0; j < 3; j++) l->u.pre.v0[j] = v0[j];
  l->prepared = 2;
  return GAIT_OK;
}

/* Runs the stages of leg i due by now (stage 1 before stage 2). */
static gait_status_t prepare_upto(uint8_t i, uint8_t stage) {
  gait_status_t st = GAIT_OK;
  if (g.leg[i].prepared < 1 && stage >= 1) st = prepare_touchdown(i);
  if (st == GAIT_OK && g.leg[i].prepared < 2 && stage >= 2) st = prepare_liftoff(i);
  return st;
}

/* Lifts leg i off at frame g.k (its joints l->q are the last support
 * frame's) with the prepared plan. */
static gait_status_t lift_off(uint8_t i) {
  leg_state_t *l = &g.leg[i];
  gait_status_t st = prepare_upto(i, 2);
  if (st != GAIT_OK) return st;
  const int16_t *a0 = &l->q.t1, *am = &l->u.pre.q_m.t1, *a1 = &l->u.pre.q_td.t1;
  quintic_joint_t sw[3];
  for (uint8_t j = 0; j < 3; j++)
    if (!quintic_joint_make(a0[j], am[j], a1[j], l->u.pre.v0[j], l->u.pre.v1[j], &sw[j]))
      return GAIT_ERR_BAD_PARAM;
  kin_vec_q4mm_t td = l->u.pre.td;
  for (uint8_t j = 0; j < 3; j++) l->u.sw[j] = sw[j];
  l->p_q16mm[0] = (int32_t)td.x << 12;
  l->p_q16mm[1] = (int32_t)td.y << 12;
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
  kin_vec_q4mm_t n, f;
  kin_stance_foot_leg(KIN_STANCE_RADIUS_Q4MM, g.params.body_height_q4mm, &n);
  foot_q4(&g.leg[i], n.z, &f);
  int16_t dx = (int16_t)(f.x - n.x), dy = (int16_t)(f.y - n.y);
  return dx >= -1 && dx <= 1 && dy >= -1 && dy <= 1;
}

GAIT_COLD_END
static gait_status_t fail(gait_status_t st) {
  gait_halt();
  return st;
}

gait_status_t gait_frame_joints(kin_joints_bam_t q[KIN_NUM_LEGS], gait_events_t *ev) {
  if (!g.walking) return GAIT_ERR_STATE;
  g.k++;
  if (g.pend_valid && g.k >= g.pend.k0) {
    g.act = g.pend;
    g.pend_valid = false;
  }
  if (g.have_request && !g.pend_valid) apply_request();

  gait_motion_t m = motion_at(g.k);
  if (!same_motion(&m, &g.cached)) { /* constant while walking steadily */
    gait_rot_make(m.dpsi_q20rad, &g.rot);
    g.cached = m;
    g.legm_valid = 0; /* each leg's share is computed when first needed */
  }
  int16_t ground = (int16_t)-g.params.body_height_q4mm;
  bool lifted = false;
  quintic_weights_t wt;
  uint16_t wt_k = 0xFFFFu, wt_n = 0; /* weights cached for this swing time */

  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    leg_state_t *l = &g.leg[i];
    if (l->swinging && g.k >= l->k_td) {
      l->swinging = false; /* p_q16mm already holds the touch-down point */
      l->q.t1 = (int16_t)(l->u.sw[0].a0_bam + l->u.sw[0].d1_bam);
      l->q.t2 = (int16_t)(l->u.sw[1].a0_bam + l->u.sw[1].d1_bam);
      l->q.t3 = (int16_t)(l->u.sw[2].a0_bam + l->u.sw[2].d1_bam);
    } else if (l->swinging) {
      uint16_t kk = (uint16_t)(g.k + l->n_sw - l->k_td);
      int16_t a[3];
      if (kk != wt_k || l->n_sw != wt_n) {
        quintic_weights_at(kk, l->n_sw, l->inv_sw_q24, &wt);
        wt_k = kk;
        wt_n = l->n_sw;
      }
      quintic_apply3(l->u.sw, &wt, a);
      kin_joints_bam_t qs = {a[0], a[1], a[2]};
      if (kin_joints_check(&qs) != KIN_OK) return fail(GAIT_ERR_JOINT_LIMIT);
      l->q = qs;
    } else {
      gait_leg_step(l->p_q16mm, &g.rot, cached_leg_motion(i));
      kin_vec_q4mm_t f;
      foot_q4(l, ground, &f);
      kin_status_t ks = kin_leg_ik(&f, &l->q);
      if (ks != KIN_OK) return fail(gait_from_kin(ks));
    }
  }
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    leg_state_t *l = &g.leg[i];
    if (l->swinging) continue;
    if (g.k < l->next_lo) {
      uint32_t k2 = prepare_frame(i);
      uint8_t due = g.k == k2 ? 2 : (g.k + 1u == k2 ? 1 : 0);
      if (due) {
        gait_status_t st = prepare_upto(i, due);
        if (st != GAIT_OK) return fail(st);
      }
      continue;
    }
    if (g.stopping && still_from(g.k) && at_neutral(i)) {
      l->prepared = 0;
    } else {
      gait_status_t st = lift_off(i);
      if (st != GAIT_OK) return fail(st);
      lifted = true;
    }
    l->next_lo = g.k + g.timing.cycle_frames;
  }

  uint8_t mask = 0;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++)
    if (!g.leg[i].swinging) mask |= (uint8_t)(1u << i);
  g.support_mask = mask;
  if (lifted) g.step++;
  bool stopped = false;
  if (g.stopping && !g.have_request && mask == (uint8_t)((1u << KIN_NUM_LEGS) - 1u) && still_from(g.k + 1)) {
    bool all = true;
    for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) all = all && at_neutral(i);
    if (all) {
      stopped = true;
      g.walking = false;
      g.stopping = false;
    }
  }
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) q[i] = g.leg[i].q;
  if (ev) {
    ev->phase_changed = lifted;
    ev->stopped = stopped;
    ev->step = g.step;
    ev->support_mask = mask;
  }
  return GAIT_OK;
}

gait_status_t gait_frame(uint16_t ticks[3 * KIN_NUM_LEGS], gait_events_t *ev) {
  kin_joints_bam_t q[KIN_NUM_LEGS];
  gait_events_t e;
  gait_status_t st = gait_frame_joints(q, &e);
  if (st != GAIT_OK) return st;
  uint16_t t[3 * KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_status_t ks = kin_joints_to_ticks(i, &q[i], &t[3 * i]);
    if (ks != KIN_OK) return fail(gait_from_kin(ks));
  }
  for (uint8_t i = 0; i < 3 * KIN_NUM_LEGS; i++) ticks[i] = t[i];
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
