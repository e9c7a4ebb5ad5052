/* gait_rate.c - joint rates of a support foot, from the leg Jacobian (eq 2
 * differentiated), for the swing's boundary conditions. */
/* Runs once per swing (its preparation) and in the checks, never per frame:
 * built for size (-Os). */
#include "fixmath.h"
#include "gait_internal.h"

#define L1_Q4 ((int32_t)KIN_MM_TO_Q4(ROBOT_GEOMETRY_COXA_MM))
#define L2_Q4 ((int32_t)KIN_MM_TO_Q4(ROBOT_GEOMETRY_FEMUR_MM))
#define L3_Q4 ((int32_t)KIN_MM_TO_Q4(ROBOT_GEOMETRY_TIBIA_MM))
#define BAM_PER_RAD ((int32_t)(65536.0 / 6.283185307179586 + 0.5))
/* Q7 mm -> Q16 rad over femur and tibia: 2^9 / link_mm in Q8, folded. */
#define INV_L2_Q8 ((int32_t)(131072.0 / ROBOT_GEOMETRY_FEMUR_MM + 0.5))
#define INV_L3_Q8 ((int32_t)(131072.0 / ROBOT_GEOMETRY_TIBIA_MM + 0.5))
/* Below sin t3 = 1/64 (Q15) the leg is too close to stretched for its
 * Jacobian to be inverted; the coxa axis needs 1 mm of radius. */
#define MIN_S3_Q15 512
#define MIN_RH_Q4 16
#define MAX_RATE_Q16 131072 /* 2 rad per swing: far beyond any QUINTIC_MAX_BAM */

/* A displacement per frame (Q16 mm) times the swing's frames, in Q7 mm. */
__attribute__((noinline)) static int32_t per_swing(int32_t d_q16mm, uint16_t n_sw) {
  return (d_q16mm * (int32_t)n_sw + 256) >> 9;
}

/* cos t / link, negated before the rounding shift when `neg` (Q7 mm -> Q16
 * rad), t = r' / sin t3. */
static int32_t link_rate(int16_t c_q15, int32_t t, int32_t inv_link_q8, bool neg) {
  int32_t x = gait_dot_q15(c_q15, t, 0, 0) * inv_link_q8 + 128;
  return (neg ? -x : x) >> 8;
}

bool gait_joint_rates(const kin_joints_bam_t *q, const int32_t p_q16mm[2], const gait_rot_t *r,
                      const gait_leg_motion_t *c, uint16_t n_sw, int16_t v_bam[3]) {
  /* Foot displacement over one frame of support, times the swing's frames:
   * the support velocity per unit of swing time, Q7 mm in the leg frame. */
  /* Block scopes: their address-taken locals share stack slots, keeping
   * the frame (with gait_support_rates' inlined around it) within the 64
   * bytes one instruction reaches. */
  int32_t rdot, tang;
  {
    int32_t p1[2] = {p_q16mm[0], p_q16mm[1]};
    gait_leg_step(p1, r, c);
    int32_t u[2] = {per_swing(p1[0] - p_q16mm[0], n_sw), per_swing(p1[1] - p_q16mm[1], n_sw)};
    /* The leg's plane points at t1 in the leg frame: radial and tangential parts. */
    int16_t sa, ca;
    fix_sincos_q15(q->t1, &sa, &ca);
    rdot = gait_dot_q15(ca, u[0], sa, u[1]);
    tang = gait_dot_q15(ca, u[1], sa, -u[0]);
  }
  int16_t s2, c2, s23, c23;
  fix_sincos_q15(q->t2, &s2, &c2);
  fix_sincos_q15((int16_t)(q->t2 - q->t3), &s23, &c23);
  int32_t s3 = gait_dot_q15(s2, c23, c2, -(int32_t)s23); /* sin(t2 - (t2 - t3)) */
  int32_t rh = L1_Q4 + gait_dot_q15(L2_Q4, c2, L3_Q4, c23);
  if (rh < MIN_RH_Q4 || s3 < MIN_S3_Q15) return false;
  /* Ground feet (no vertical rate), eq 2 differentiated:
   *   t1' = tang / rh,  t2' = -cos(t2-t3) r' / (femur sin t3),
   *   (t2 - t3)' = cos(t2) r' / (tibia sin t3). */
  int32_t t = (rdot * 32768) / s3; /* r' / sin t3, Q7 mm */
  int32_t w[3] = {(tang * 8192) / rh, link_rate(c23, t, INV_L2_Q8, true), /* Q16 rad */
                  link_rate(c2, t, INV_L3_Q8, false)};
  for (uint8_t j = 0; j < 3; j++)
    if (w[j] <= -MAX_RATE_Q16 || w[j] >= MAX_RATE_Q16) return false;
  w[2] = w[1] - w[2]; /* t3' = t2' - (t2 - t3)' */
  /* v_bam may be partly written when false (callers then drop it). */
  for (uint8_t j = 0; j < 3; j++) {
    int32_t v = gait_mul_q16(w[j], BAM_PER_RAD);
    if (v < -QUINTIC_MAX_BAM || v > QUINTIC_MAX_BAM) return false;
    v_bam[j] = (int16_t)v;
  }
  return true;
}

gait_status_t gait_support_rates(uint8_t leg_idx, const gait_motion_t *m, const gait_rot_t *r,
                                 const gait_leg_motion_t *c, const int32_t p_q16mm[2],
                                 const kin_joints_bam_t *q, uint16_t n_sw, int16_t v_bam[3]) {
  gait_rot_t rm;
  gait_leg_motion_t cm;
  if (!r) {
    gait_rot_make(m->dpsi_q20rad, &rm);
    gait_leg_motion(leg_idx, m, &rm, &cm);
    r = &rm;
    c = &cm;
  }
  return gait_joint_rates(q, p_q16mm, r, c, n_sw, v_bam) ? GAIT_OK : GAIT_ERR_JOINT_LIMIT;
}
