/* gait_rate.c - joint rates of a support foot, from the leg Jacobian (eq 2
 * differentiated), for the swing's boundary conditions. */
#if defined(__AVR__)
#pragma GCC optimize("O2")
#endif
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

static int32_t rad_q16_to_bam(int32_t r) { return (r * BAM_PER_RAD + 32768) >> 16; }

static bool rate_small(int32_t w) { return w > -MAX_RATE_Q16 && w < MAX_RATE_Q16; }

bool gait_joint_rates(const kin_joints_bam_t *q, const int32_t p_q16mm[2], const gait_rot_t *r,
                      const gait_leg_motion_t *c, uint16_t n_sw, int16_t v_bam[3]) {
  /* Foot displacement over one frame of support, times the swing's frames:
   * the support velocity per unit of swing time, Q7 mm in the leg frame. */
  int32_t p1[2] = {p_q16mm[0], p_q16mm[1]};
  gait_leg_step(p1, r, c);
  int32_t ux = ((p1[0] - p_q16mm[0]) * (int32_t)n_sw + 256) >> 9;
  int32_t uy = ((p1[1] - p_q16mm[1]) * (int32_t)n_sw + 256) >> 9;
  int16_t sa, ca, s2, c2, s23, c23;
  /* The leg's plane points at t1 in the leg frame: radial and tangential parts. */
  fix_sincos_q15(q->t1, &sa, &ca);
  fix_sincos_q15(q->t2, &s2, &c2);
  fix_sincos_q15((int16_t)(q->t2 - q->t3), &s23, &c23);
  int32_t s3 = ((int32_t)s2 * c23 - (int32_t)c2 * s23 + 16384) >> 15; /* sin(t2 - (t2 - t3)) */
  int32_t rdot = (ca * ux + sa * uy + 16384) >> 15;
  int32_t tang = (ca * uy - sa * ux + 16384) >> 15;
  int32_t rh = L1_Q4 + ((L2_Q4 * c2 + L3_Q4 * c23 + 16384) >> 15);
  if (rh < MIN_RH_Q4 || s3 < MIN_S3_Q15) return false;
  /* Ground feet (no vertical rate), eq 2 differentiated:
   *   t1' = tang / rh,  t2' = -cos(t2-t3) r' / (femur sin t3),
   *   (t2 - t3)' = cos(t2) r' / (tibia sin t3). */
  int32_t w1 = (tang * 8192) / rh;          /* Q16 rad */
  int32_t t = (rdot * 32768) / s3;          /* r' / sin t3, Q7 mm */
  int32_t w2 = -((((int32_t)c23 * t + 16384) >> 15) * INV_L2_Q8 + 128) >> 8;
  int32_t wphi = ((((int32_t)c2 * t + 16384) >> 15) * INV_L3_Q8 + 128) >> 8;
  if (!rate_small(w1) || !rate_small(w2) || !rate_small(wphi)) return false;
  int32_t v[3] = {rad_q16_to_bam(w1), rad_q16_to_bam(w2), rad_q16_to_bam(w2 - wphi)};
  for (uint8_t j = 0; j < 3; j++) {
    if (v[j] < -QUINTIC_MAX_BAM || v[j] > QUINTIC_MAX_BAM) return false;
    v_bam[j] = (int16_t)v[j];
  }
  return true;
}
