/* gait_motion.c - timing, body motion per frame and foot geometry of the gait. */
/* Hot path: under -Os avr-gcc turns constant shifts into bit loops; -O2
 * emits byte moves. */
#if defined(__AVR__)
#pragma GCC optimize("O2")
#endif
#include "gait_internal.h"

#include "fixmath.h"
#include "flashstr.h"

/* Lift-off slots, leg_idx 0..5 = LF LM LR RR RM RF.
 * tripod: {LF, LR, RM} then {LM, RR, RF} (the paper's 1-3-5 / 2-4-6);
 * ripple: LR, RF, LM, RR, LF, RM, each swinging two of six steps, so the two
 *         legs in the air are always on opposite sides and not neighbours;
 * wave:   LR, LM, LF, RR, RM, RF, one leg at a time. */
static const FLASH uint8_t SLOTS[GAIT_NUM_TYPES][KIN_NUM_LEGS] = {
    {0, 1, 0, 1, 0, 1},
    {4, 2, 0, 3, 5, 1},
    {2, 1, 0, 3, 4, 5},
};
static const FLASH uint8_t N_STEPS[GAIT_NUM_TYPES] = {2, 6, 6};
static const FLASH uint8_t SWING_STEPS[GAIT_NUM_TYPES] = {1, 2, 1};

uint8_t gait_slot(uint8_t type, uint8_t leg_idx) { return SLOTS[type][leg_idx]; }

uint8_t gait_steps_per_cycle(uint8_t type) { return type < GAIT_NUM_TYPES ? N_STEPS[type] : 0; }

/* 2 pi 2^20 / 65536 in Q8: bam -> Q20 radians. */
#define RAD_Q20_PER_BAM_Q8 ((int32_t)(6.283185307179586 * 16.0 * 256.0 + 0.5))
/* 65536 / (2 pi): radians (Q16) -> bam (>> 16). */
#define BAM_PER_RAD ((int32_t)(65536.0 / 6.283185307179586 + 0.5))
/* Largest body translation per frame: 16 mm keeps the Q16 products in int32. */
#define MAX_STEP_Q16MM ((int32_t)16 << 16)

gait_status_t gait_timing(const gait_params_t *p, gait_timing_t *t) {
  if (p->type >= GAIT_NUM_TYPES) return GAIT_ERR_BAD_PARAM;
  if (p->frame_hz == 0 || p->frame_hz > ROBOT_GAIT_MAX_FRAME_RATE_HZ) return GAIT_ERR_BAD_PARAM;
  uint8_t n = N_STEPS[p->type];
  uint32_t num = (uint32_t)p->period_ms * p->frame_hz;
  uint32_t den = 1000u * n;
  uint32_t fps = (num + den / 2u) / den;
  if (fps < GAIT_MIN_FRAMES_PER_STEP || fps > GAIT_MAX_FRAMES_PER_STEP) return GAIT_ERR_BAD_PARAM;
  t->n_steps = n;
  t->swing_steps = SWING_STEPS[p->type];
  t->frames_per_step = (uint16_t)fps;
  t->swing_frames = (uint16_t)(fps * t->swing_steps);
  t->support_frames = (uint16_t)(fps * (n - t->swing_steps));
  t->cycle_frames = (uint16_t)(fps * n);
  return GAIT_OK;
}

/* a * f_q15 >> 15, rounded, for any int32 a (split so nothing overflows).
 * Out of line: eight call sites, none per frame when walking steadily. */
__attribute__((noinline)) static int32_t mul_q15_wide(int32_t a, int32_t f_q15) {
  int32_t hi = a >> 15;
  int32_t lo = a & 0x7FFF;
  return hi * f_q15 + ((lo * f_q15 + 16384) >> 15);
}

void gait_steady_motion(const gait_params_t *p, const gait_timing_t *t, gait_motion_t *m) {
  int32_t len_q16 = (int32_t)p->step_length_q4mm << 12;
  int32_t per = len_q16 / t->support_frames; /* once per change, not per frame */
  if (per > MAX_STEP_Q16MM) per = MAX_STEP_Q16MM;
  int16_t s, c;
  fix_sincos_q15(p->heading_bam, &s, &c);
  m->dx_q16mm = mul_q15_wide(per, c);
  m->dy_q16mm = mul_q15_wide(per, s);
  int32_t turn_q20 = ((int32_t)p->turn_bam * RAD_Q20_PER_BAM_Q8) >> 8;
  m->dpsi_q20rad = turn_q20 / t->cycle_frames;
}

void gait_rot_make(int32_t dpsi_q20rad, gait_rot_t *r) {
  int32_t a17 = dpsi_q20rad >> 3;                    /* Q17, |a| < 0.25 rad */
  int32_t sq_q20 = (a17 * a17 + 8192) >> 14;          /* a^2 */
  int32_t sq2_q20 = ((sq_q20 >> 2) * (sq_q20 >> 2) + 32768) >> 16; /* a^4 */
  /* cos a - 1 = -a^2/2 + a^4/24; sin a = a - a^3/6 (1/24, 1/6 as Q16 factors). */
  r->cm1_q20 = -(sq_q20 >> 1) + ((sq2_q20 * 2731 + 32768) >> 16);
  int32_t cube_q20 = ((dpsi_q20rad >> 4) * sq_q20 + 32768) >> 16;
  /* sin(-a) = -sin a: the support feet turn against the body. */
  r->s_q20 = -(dpsi_q20rad - ((cube_q20 * 10923 + 32768) >> 16));
}

void gait_support_step(int32_t p_q16mm[2], const gait_motion_t *m, const gait_rot_t *r) {
  int32_t qx = p_q16mm[0] - m->dx_q16mm;
  int32_t qy = p_q16mm[1] - m->dy_q16mm;
  /* Q4 mm fits int16 (feet are within +/-2 m): 32 x 16-bit products. */
  int16_t qx4 = (int16_t)((qx + 2048) >> 12);
  int16_t qy4 = (int16_t)((qy + 2048) >> 12);
  /* R(-a) = [c -s'; s' c] with s' = sin(-a): x' = c x - s' y, y' = s' x + c y. */
  p_q16mm[0] = qx + ((r->cm1_q20 * qx4 - r->s_q20 * qy4 + 128) >> 8);
  p_q16mm[1] = qy + ((r->cm1_q20 * qy4 + r->s_q20 * qx4 + 128) >> 8);
}

void gait_leg_step(int32_t p_q16mm[2], const gait_rot_t *r, const gait_leg_motion_t *c) {
  int16_t x4 = (int16_t)((p_q16mm[0] + 2048) >> 12);
  int16_t y4 = (int16_t)((p_q16mm[1] + 2048) >> 12);
  p_q16mm[0] += ((r->cm1_q20 * x4 - r->s_q20 * y4 + 128) >> 8) + c->cx_q16mm;
  p_q16mm[1] += ((r->cm1_q20 * y4 + r->s_q20 * x4 + 128) >> 8) + c->cy_q16mm;
}

/* Coxa joint (Q16 mm) and mount direction (Q15) of every leg, from the
 * robot description, kept in flash. */
#define Q16_OF(v) ((int32_t)((v) * 65536.0 + ((v) >= 0 ? 0.5 : -0.5)))
#define Q15_OF(v) ((int16_t)((v) >= 1.0 ? 32767 : ((v) <= -1.0 ? -32767 : (v) * 32768.0 + ((v) >= 0 ? 0.5 : -0.5))))
#define LEG_ROW(idx, name, mx, my, yaw, c, s, ...) {Q16_OF(mx), Q16_OF(my), Q15_OF(c), Q15_OF(s)},
static const FLASH struct {
  int32_t x_q16mm, y_q16mm;
  int16_t cos_q15, sin_q15;
} LEG_MOUNTS[KIN_NUM_LEGS] = {ROBOT_LEGS(LEG_ROW)};

void gait_leg_motion(uint8_t leg_idx, const gait_motion_t *m, const gait_rot_t *r,
                     gait_leg_motion_t *c) {
  int32_t mq[2] = {LEG_MOUNTS[leg_idx].x_q16mm, LEG_MOUNTS[leg_idx].y_q16mm};
  int16_t cy = LEG_MOUNTS[leg_idx].cos_q15, sy = LEG_MOUNTS[leg_idx].sin_q15;
  int32_t w[2] = {mq[0], mq[1]};
  gait_support_step(w, m, r);
  int32_t vx = w[0] - mq[0], vy = w[1] - mq[1];
  c->cx_q16mm = mul_q15_wide(vx, cy) + mul_q15_wide(vy, sy);
  c->cy_q16mm = mul_q15_wide(vy, cy) - mul_q15_wide(vx, sy);
}

static int16_t rad_q20_to_bam(int32_t a_q20) {
  return (int16_t)(((a_q20 >> 4) * BAM_PER_RAD + 32768) >> 16);
}

/* Out of line too: twice per gait_advance (checks and swing preparation only). */
__attribute__((noinline)) static void rotate_q4(int32_t x, int32_t y, int16_t ang_bam, int32_t *ox,
                                               int32_t *oy) {
  int16_t s, c;
  fix_sincos_q15(ang_bam, &s, &c);
  *ox = (x * c - y * s + 16384) >> 15;
  *oy = (x * s + y * c + 16384) >> 15;
}

void gait_advance(const kin_vec_q4mm_t *n, const gait_motion_t *m, int32_t half_frames2,
                  kin_vec_q4mm_t *out) {
  int32_t a_q20 = (half_frames2 * m->dpsi_q20rad) / 2;
  int32_t dx4 = ((half_frames2 * m->dx_q16mm) / 2 + 2048) >> 12;
  int32_t dy4 = ((half_frames2 * m->dy_q16mm) / 2 + 2048) >> 12;
  int32_t nx, ny, tx, ty;
  rotate_q4(n->x, n->y, rad_q20_to_bam(a_q20), &nx, &ny);
  rotate_q4(dx4, dy4, rad_q20_to_bam(a_q20 / 2), &tx, &ty);
  out->x = (int16_t)(nx + tx);
  out->y = (int16_t)(ny + ty);
  out->z = n->z;
}

gait_motion_t gait_ramp_at(const gait_ramp_t *r, uint32_t k) {
  if (k <= r->k0) return r->from;
  uint32_t i = k - r->k0;
  if (i >= r->len) return r->to;
  int32_t f = (int32_t)(((uint32_t)i * (uint32_t)r->inv_len_q24 + 256u) >> 9); /* Q15 */
  gait_motion_t m;
  m.dx_q16mm = r->from.dx_q16mm + mul_q15_wide(r->to.dx_q16mm - r->from.dx_q16mm, f);
  m.dy_q16mm = r->from.dy_q16mm + mul_q15_wide(r->to.dy_q16mm - r->from.dy_q16mm, f);
  m.dpsi_q20rad = r->from.dpsi_q20rad + mul_q15_wide(r->to.dpsi_q20rad - r->from.dpsi_q20rad, f);
  return m;
}

bool gait_motion_zero(const gait_motion_t *m) {
  return m->dx_q16mm == 0 && m->dy_q16mm == 0 && m->dpsi_q20rad == 0;
}

const kin_pose_t *gait_identity_pose(void) {
  static kin_pose_t identity;
  static bool ready;
  if (!ready) {
    kin_pose_identity(&identity);
    ready = true;
  }
  return &identity;
}

kin_status_t gait_body_to_leg(uint8_t leg_idx, const kin_vec_q4mm_t *body, kin_vec_q4mm_t *leg) {
  return kin_body_to_leg(gait_identity_pose(), leg_idx, body, leg);
}

kin_status_t gait_ik_body(uint8_t leg_idx, const kin_vec_q4mm_t *foot_body, kin_joints_bam_t *q) {
  kin_vec_q4mm_t leg;
  kin_status_t s = kin_body_to_leg(gait_identity_pose(), leg_idx, foot_body, &leg);
  if (s != KIN_OK) return s;
  return kin_leg_ik(&leg, q);
}

gait_status_t gait_from_kin(kin_status_t s) {
  switch (s) {
    case KIN_OK: return GAIT_OK;
    case KIN_OUT_OF_REACH: return GAIT_ERR_UNREACHABLE;
    case KIN_JOINT_LIMIT: return GAIT_ERR_JOINT_LIMIT;
    default: return GAIT_ERR_BAD_PARAM;
  }
}

void gait_neutral(uint8_t leg_idx, int16_t body_height_q4mm, kin_vec_q4mm_t *n) {
  kin_stance_foot_body(leg_idx, KIN_STANCE_RADIUS_Q4MM, body_height_q4mm, n);
}
