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

/* a * f_q15 >> 15, rounded, for any int32 a (split so nothing overflows).
 * Out of line: seven call sites, none per frame when walking steadily. */
__attribute__((noinline)) static int32_t mul_q15_wide(int32_t a, int32_t f_q15) {
  int32_t hi = fix_shr32(a, 15);
  int32_t lo = a & 0x7FFF;
  return hi * f_q15 + fix_shr32(lo * f_q15 + 16384, 15);
}

__attribute__((noinline)) int32_t gait_mul_q16(int32_t a, int32_t b) { return (a * b + 32768) >> 16; }

/* Per support foot and frame: the straight-line shift (a byte move and four
 * single shifts), not a 12-step loop. */
int32_t gait_q16_to_q4(int32_t v_q16) { return fix_shr32(v_q16 + 2048, 12); }

void gait_q4_to_q16(const kin_vec_q4mm_t *v, int32_t p_q16mm[2]) {
  p_q16mm[0] = (int32_t)v->x << 12;
  p_q16mm[1] = (int32_t)v->y << 12;
}

GAIT_COLD_BEGIN
gait_status_t gait_timing(const gait_params_t *p, gait_timing_t *t, gait_motion_t *m) {
  if (p->type >= GAIT_NUM_TYPES) return GAIT_ERR_BAD_PARAM;
  if (p->frame_hz == 0 || p->frame_hz > ROBOT_GAIT_MAX_FRAME_RATE_HZ) return GAIT_ERR_BAD_PARAM;
  uint8_t n = N_STEPS[p->type];
  uint32_t num = (uint32_t)p->period_ms * p->frame_hz;
  uint32_t den = 1000u * n;
  uint32_t fps32 = (num + den / 2u) / den;
  if (fps32 < GAIT_MIN_FRAMES_PER_STEP || fps32 > GAIT_MAX_FRAMES_PER_STEP) return GAIT_ERR_BAD_PARAM;
  uint16_t fps = (uint16_t)fps32; /* 16-bit products from here */
  uint8_t sw = SWING_STEPS[p->type];
  t->n_steps = n;
  t->swing_steps = sw;
  t->frames_per_step = fps;
  t->swing_frames = (uint16_t)(fps * sw);
  t->support_frames = (uint16_t)(fps * (uint8_t)(n - sw));
  t->cycle_frames = (uint16_t)(fps * n);
  /* Steady motion: the step length over the support phase along the
   * heading, the turn per cycle over the cycle (once per change). */
  int32_t len_q16 = (int32_t)p->step_length_q4mm << 12;
  int32_t per = len_q16 / t->support_frames;
  bool fits = per <= MAX_STEP_Q16MM;
  if (!fits) per = MAX_STEP_Q16MM;
  int16_t s, c;
  fix_sincos_q15(p->heading_bam, &s, &c);
  m->dx_q16mm = mul_q15_wide(per, c);
  m->dy_q16mm = mul_q15_wide(per, s);
  int32_t turn_q20 = ((int32_t)p->turn_bam * RAD_Q20_PER_BAM_Q8) >> 8;
  m->dpsi_q20rad = turn_q20 / t->cycle_frames;
  return fits ? GAIT_OK : GAIT_ERR_BAD_PARAM;
}
GAIT_COLD_END

void gait_rot_make(int32_t dpsi_q20rad, gait_rot_t *r) {
  int32_t a17 = dpsi_q20rad >> 3;                    /* Q17, |a| < 0.25 rad */
  int32_t sq_q20 = fix_shr32(a17 * a17 + 8192, 14);   /* a^2 */
  int32_t sq2_q20 = gait_mul_q16(sq_q20 >> 2, sq_q20 >> 2); /* a^4 */
  /* cos a - 1 = -a^2/2 + a^4/24; sin a = a - a^3/6 (1/24, 1/6 as Q16 factors). */
  r->cm1_q20 = -(sq_q20 >> 1) + gait_mul_q16(sq2_q20, 2731);
  int32_t cube_q20 = gait_mul_q16(dpsi_q20rad >> 4, sq_q20);
  /* sin(-a) = -sin a: the support feet turn against the body. */
  r->s_q20 = -(dpsi_q20rad - gait_mul_q16(cube_q20, 10923));
}

/* (a x - b y + 128) >> 8: one row of the small-angle rotation, Q20 x Q4 -> Q16. */
__attribute__((noinline)) static int32_t rot_row(int32_t a_q20, int32_t b_q20, int16_t x_q4,
                                                int16_t y_q4) {
  return (a_q20 * x_q4 - b_q20 * y_q4 + 128) >> 8;
}

/* R(-a) = [c -s'; s' c] with s' = sin(-a): x' = c x - s' y, y' = s' x + c y,
 * as p + (c - 1) p + s' p_perp. Q4 mm fits int16 (feet are within +/-2 m):
 * 32 x 16-bit products. */
GAIT_COLD_BEGIN
void gait_leg_step(int32_t p_q16mm[2], const gait_rot_t *r, const gait_leg_motion_t *c) {
  int16_t v4[2] = {(int16_t)gait_q16_to_q4(p_q16mm[0]), (int16_t)gait_q16_to_q4(p_q16mm[1])};
  const int32_t *cc = &c->cx_q16mm;
  int32_t s = r->s_q20;
  for (uint8_t j = 0; j < 2; j++) {
    p_q16mm[j] += rot_row(r->cm1_q20, s, v4[j], v4[1 - j]) + cc[j];
    s = -s;
  }
}
GAIT_COLD_END

void gait_support_step(int32_t p_q16mm[2], const gait_motion_t *m, const gait_rot_t *r) {
  gait_leg_motion_t none = {0, 0};
  p_q16mm[0] -= m->dx_q16mm;
  p_q16mm[1] -= m->dy_q16mm;
  gait_leg_step(p_q16mm, r, &none);
}

/* Coxa joint (Q16 mm) and mount direction (Q15) of every leg, from the
 * robot description, kept in flash. */
#define Q16_OF(v) ((int32_t)((v) * 65536.0 + ((v) >= 0 ? 0.5 : -0.5)))
#define Q15_OF(v) ((int16_t)((v) >= 1.0 ? 32767 : ((v) <= -1.0 ? -32767 : (v) * 32768.0 + ((v) >= 0 ? 0.5 : -0.5))))
#define LEG_ROW(idx, name, mx, my, yaw, c, s, ...) {{Q16_OF(mx), Q16_OF(my)}, Q15_OF(c), Q15_OF(s)},
typedef struct {
  int32_t m_q16mm[2];
  int16_t cos_q15, sin_q15;
} leg_mount_t;
static const FLASH leg_mount_t LEG_MOUNTS[KIN_NUM_LEGS] = {ROBOT_LEGS(LEG_ROW)};

void gait_leg_motion(uint8_t leg_idx, const gait_motion_t *m, const gait_rot_t *r,
                     gait_leg_motion_t *c) {
  const FLASH leg_mount_t *mt = &LEG_MOUNTS[leg_idx];
  int32_t m0[2] = {mt->m_q16mm[0], mt->m_q16mm[1]};
  int16_t cy = mt->cos_q15, sy = mt->sin_q15;
  int32_t w[2] = {m0[0], m0[1]};
  gait_support_step(w, m, r);
  int32_t vx = w[0] - m0[0], vy = w[1] - m0[1];
  c->cx_q16mm = mul_q15_wide(vx, cy) + mul_q15_wide(vy, sy);
  c->cy_q16mm = mul_q15_wide(vy, cy) - mul_q15_wide(vx, sy);
}

__attribute__((noinline)) static int16_t rad_q20_to_bam(int32_t a_q20) {
  return (int16_t)gait_mul_q16(a_q20 >> 4, BAM_PER_RAD);
}

GAIT_COLD_BEGIN
/* Six calls per joint-rate evaluation, four per gait_advance: the
 * straight-line shift, not a 15-step loop. */
__attribute__((noinline)) int32_t gait_dot_q15(int16_t a, int32_t x, int16_t b, int32_t y) {
  return fix_shr32(a * x + b * y + 16384, 15);
}

/* Out of line too: twice per gait_advance (checks and swing preparation only). */
__attribute__((noinline)) static void rotate_q4(int32_t x, int32_t y, int16_t ang_bam, int32_t *o) {
  int16_t s, c;
  fix_sincos_q15(ang_bam, &s, &c);
  o[0] = gait_dot_q15(c, x, s, -y);
  o[1] = gait_dot_q15(s, x, c, y);
}

/* x / 2 as C rounds it (towards zero), with a shift: -Os would call the
 * 32-bit division. */
static int32_t half_trunc(int32_t x) { return (x + (x < 0)) >> 1; }

void gait_advance(const kin_vec_q4mm_t *n, const gait_motion_t *m, int32_t half_frames2,
                  kin_vec_q4mm_t *out) {
  const int32_t *mv = &m->dx_q16mm;
  int32_t c[3]; /* the motion times half_frames2 / 2 */
  for (uint8_t j = 0; j < 3; j++) c[j] = half_trunc(half_frames2 * mv[j]);
  int32_t a_q20 = c[2];
  int32_t np[2], tp[2];
  rotate_q4(n->x, n->y, rad_q20_to_bam(a_q20), np);
  rotate_q4(gait_q16_to_q4(c[0]), gait_q16_to_q4(c[1]), rad_q20_to_bam(half_trunc(a_q20)), tp);
  out->x = (int16_t)(np[0] + tp[0]);
  out->y = (int16_t)(np[1] + tp[1]);
  out->z = n->z;
}

gait_motion_t gait_ramp_at(const gait_ramp_t *r, uint32_t k) {
  if (k <= r->k0) return r->from;
  uint32_t i = k - r->k0;
  if (i >= r->len) return r->to;
  int32_t f = quintic_frac_q15((uint16_t)i, r->len, r->inv_len_q24); /* i / len, Q15 */
  gait_motion_t m;
  const int32_t *a = &r->from.dx_q16mm, *b = &r->to.dx_q16mm;
  int32_t *o = &m.dx_q16mm;
  for (uint8_t j = 0; j < 3; j++) o[j] = a[j] + mul_q15_wide(b[j] - a[j], f);
  return m;
}
GAIT_COLD_END

bool gait_motion_zero(const gait_motion_t *m) {
  const uint8_t *b = (const uint8_t *)m; /* zero exactly when every byte is */
  uint8_t any = 0;
  for (uint8_t j = 0; j < sizeof *m; j++) any |= b[j];
  return any == 0;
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

GAIT_COLD_BEGIN
void gait_neutral(uint8_t leg_idx, int16_t body_height_q4mm, kin_vec_q4mm_t *n) {
  kin_stance_foot_body(leg_idx, KIN_STANCE_RADIUS_Q4MM, body_height_q4mm, n);
}
GAIT_COLD_END

kin_status_t gait_target(uint8_t leg_idx, int16_t body_height_q4mm, const gait_motion_t *m,
                         int32_t half_frames2, kin_vec_q4mm_t *fl, kin_joints_bam_t *q) {
  kin_vec_q4mm_t n;
  gait_neutral(leg_idx, body_height_q4mm, &n);
  if (half_frames2) gait_advance(&n, m, half_frames2, &n);
  kin_status_t ks = gait_body_to_leg(leg_idx, &n, fl);
  return ks == KIN_OK ? kin_leg_ik(fl, q) : ks;
}

/* floor((a + b) / 2) without a 32-bit sum: the halves and the carry of
 * their low bits. */
static int16_t mid16(int16_t a, int16_t b) { return (int16_t)((a >> 1) + (b >> 1) + (a & b & 1)); }

/* Once per swing and per check: -Os. */
GAIT_COLD_BEGIN
kin_status_t gait_apex_ik(const kin_vec_q4mm_t *a, const kin_vec_q4mm_t *b, int16_t height_q4mm,
                          kin_joints_bam_t *q) {
  kin_vec_q4mm_t m = {mid16(a->x, b->x), mid16(a->y, b->y), (int16_t)(a->z + height_q4mm)};
  return kin_leg_ik(&m, q);
}
GAIT_COLD_END
