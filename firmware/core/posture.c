/* posture.c - rest-to-rest joint-space moves between postures (posture.h). */
#include "posture.h"

#include <string.h>

#include "gait_internal.h"
#include "quintic.h"

static struct {
  bool moving;
  kin_joints_bam_t from[KIN_NUM_LEGS];
  kin_joints_bam_t to[KIN_NUM_LEGS];
  uint16_t n, k;
  int32_t inv_n_q24;
} g_post;

/* The kinematics' codes map to the same numbers as the gait's. */
static posture_status_t from_kin(kin_status_t s) { return (posture_status_t)gait_from_kin(s); }

posture_status_t posture_target(int16_t radius_q4mm, int16_t height_q4mm,
                                const kin_pose_t *pose, kin_joints_bam_t q[KIN_NUM_LEGS]) {
  if (radius_q4mm <= 0 || height_q4mm < 0) return POSTURE_ERR_BAD_PARAM;
  kin_pose_t body;
  if (pose) {
    body = *pose;
  } else {
    kin_pose_identity(&body);
  }
  /* The offset is relative to the stance: the body stands height_q4mm up. */
  int32_t z = (int32_t)body.t_q4mm.z + height_q4mm;
  if (z > INT16_MAX) return POSTURE_ERR_UNREACHABLE;
  body.t_q4mm.z = (int16_t)z;
  kin_vec_q4mm_t feet[KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) kin_stance_foot_world(i, radius_q4mm, height_q4mm, &feet[i]);
  /* All or nothing: q is written only on success. */
  return from_kin(kin_frame_joints(&body, feet, q, 0));
}

posture_status_t posture_start(const kin_joints_bam_t from[KIN_NUM_LEGS],
                               const kin_joints_bam_t to[KIN_NUM_LEGS],
                               uint16_t max_rate_bam_per_s, uint16_t frame_hz) {
  if (max_rate_bam_per_s == 0 || frame_hz == 0) return POSTURE_ERR_BAD_PARAM;
  uint16_t worst = 0; /* largest |to - from|: any two int16 are within 65535 */
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    if (kin_joints_check(&from[i]) != KIN_OK || kin_joints_check(&to[i]) != KIN_OK)
      return POSTURE_ERR_JOINT_LIMIT;
    const int16_t *a = &from[i].t1, *b = &to[i].t1;
    for (uint8_t j = 0; j < 3; j++) {
      uint16_t ua = (uint16_t)a[j], ub = (uint16_t)b[j];
      uint16_t d = b[j] > a[j] ? (uint16_t)(ub - ua) : (uint16_t)(ua - ub);
      if (d > worst) worst = d;
    }
  }
  /* Frames = excursion / rate * frame rate; the quintic's peak rate is 1.875
   * times its mean, the price of starting and ending at rest. */
  uint32_t frames = ((uint32_t)worst * frame_hz + max_rate_bam_per_s - 1u) / max_rate_bam_per_s;
  if (frames < 1u) frames = 1u;
  if (frames > 60000u) frames = 60000u;
  memcpy(g_post.from, from, sizeof g_post.from);
  memcpy(g_post.to, to, sizeof g_post.to);
  g_post.n = (uint16_t)frames;
  g_post.k = 0;
  g_post.inv_n_q24 = quintic_inv_q24(g_post.n);
  g_post.moving = true;
  return POSTURE_OK;
}

posture_status_t posture_frame(kin_joints_bam_t q[KIN_NUM_LEGS], uint16_t ticks[3 * KIN_NUM_LEGS],
                               bool *done) {
  if (!g_post.moving) return POSTURE_ERR_STATE;
  uint16_t k = (uint16_t)(g_post.k + 1u);
  bool fin = k >= g_post.n;
  /* w = 1 at the end: every joint lands exactly on its target. */
  int32_t w = quintic_smoothstep_q15(quintic_frac_q15(k, g_post.n, g_post.inv_n_q24));
  kin_joints_bam_t out[KIN_NUM_LEGS];
  uint16_t t[3 * KIN_NUM_LEGS];
  const int16_t *a = &g_post.from[0].t1, *b = &g_post.to[0].t1;
  int16_t *o = &out[0].t1;
  for (uint8_t j = 0; j < 3 * KIN_NUM_LEGS; j++)
    o[j] = (int16_t)(a[j] + ((((int32_t)b[j] - a[j]) * w + 16384) >> 15));
  /* Between two in-limit postures every joint stays in its limits (each
   * joint moves monotonically); the tick conversion checks again. */
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_status_t s = kin_joints_to_ticks(i, &out[i], &t[3 * i]);
    if (s != KIN_OK) {
      g_post.moving = false;
      return from_kin(s);
    }
  }
  memcpy(q, out, sizeof out);
  if (ticks) memcpy(ticks, t, sizeof t);
  g_post.k = k;
  if (fin) g_post.moving = false;
  if (done) *done = fin;
  return POSTURE_OK;
}

bool posture_moving(void) { return g_post.moving; }
uint16_t posture_frames_total(void) { return g_post.moving ? g_post.n : 0; }
void posture_cancel(void) { g_post.moving = false; }
