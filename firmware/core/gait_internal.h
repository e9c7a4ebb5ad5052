/*
 * gait_internal.h - pieces of the gait engine shared by its files (not an
 * application interface; see gait.h).
 */
#ifndef GAIT_INTERNAL_H
#define GAIT_INTERNAL_H

#include <stdbool.h>
#include <stdint.h>

#include "gait.h"
#include "gait_cold.h"
#include "kin.h"
#include "quintic.h"

/* Body motion over one frame, in the body frame at the frame's start:
 * translation (dx, dy) in Q16 mm, then rotation dpsi in Q20 radians. */
typedef struct {
  int32_t dx_q16mm, dy_q16mm;
  int32_t dpsi_q20rad;
} gait_motion_t;

/* Small-angle rotation coefficients of -dpsi: sin and (cos - 1), Q20. */
typedef struct {
  int32_t s_q20, cm1_q20;
} gait_rot_t;

/* A linear ramp of the per-frame motion: `from` up to frame k0, `to` from
 * frame k0 + len, linear in between. */
typedef struct {
  gait_motion_t from, to;
  uint32_t k0;
  uint16_t len;
  int32_t inv_len_q24;
} gait_ramp_t;

/* Timing of a gait type at given parameters. */
typedef struct {
  uint8_t n_steps;          /* steps per cycle */
  uint8_t swing_steps;      /* steps one swing lasts */
  uint16_t frames_per_step;
  uint16_t swing_frames;    /* frames_per_step * swing_steps */
  uint16_t support_frames;  /* frames_per_step * (n_steps - swing_steps) */
  uint16_t cycle_frames;
} gait_timing_t;

/* Shared fixed-point idioms (out of line: each replaces a few dozen bytes of
 * inline 32-bit code). (a b + 2^15) >> 16; Q16 -> Q4 rounded; Q4 (x, y) -> Q16. */
int32_t gait_mul_q16(int32_t a, int32_t b);
/* (a x + b y + 2^14) >> 15: a rotation or weighted sum with Q15 factors. */
int32_t gait_dot_q15(int16_t a, int32_t x, int16_t b, int32_t y);
int32_t gait_q16_to_q4(int32_t v_q16);
void gait_q4_to_q16(const kin_vec_q4mm_t *v, int32_t p_q16mm[2]);

/* Lift-off slot (step index within the cycle) of each leg, per gait type. */
uint8_t gait_slot(uint8_t type, uint8_t leg_idx);

/* The quantised timing and the steady per-frame motion of the parameters
 * (step length over the support phase along the heading, turn per cycle
 * over the cycle). GAIT_ERR_BAD_PARAM when the type, frame rate or frames
 * per step are out of range (*m untouched) or the translation per frame had
 * to be clamped (gait_check refuses that; *t and *m are then still set). */
gait_status_t gait_timing(const gait_params_t *p, gait_timing_t *t, gait_motion_t *m);

void gait_rot_make(int32_t dpsi_q20rad, gait_rot_t *r);
/* Support update: p <- R(-dpsi) (p - d), positions Q16 mm. */
void gait_support_step(int32_t p_q16mm[2], const gait_motion_t *m, const gait_rot_t *r);
/* The point the body motion m, repeated half_frames2 / 2 times, carries the
 * point n to (negative counts go backwards): R(a) n + R(a / 2) (c d), with
 * c = half_frames2 / 2 and a = c dpsi. Q4 mm in and out. */
void gait_advance(const kin_vec_q4mm_t *n, const gait_motion_t *m, int32_t half_frames2,
                  kin_vec_q4mm_t *out);

gait_motion_t gait_ramp_at(const gait_ramp_t *r, uint32_t k);
bool gait_motion_zero(const gait_motion_t *m);

/* A leg's share of the body motion, in its own leg frame {0}: a support
 * foot moves p <- R(-dpsi) p + c there, with c = R(-yaw) (R(-dpsi) (m - d) - m)
 * (m the coxa joint in {B}, yaw the leg's mount). Planar rotations commute,
 * so this is p_B <- R(-dpsi) (p_B - d) seen from the leg, and needs no body
 * transform per frame. Q16 mm. */
typedef struct {
  int32_t cx_q16mm, cy_q16mm;
} gait_leg_motion_t;

void gait_leg_motion(uint8_t leg_idx, const gait_motion_t *m, const gait_rot_t *r,
                     gait_leg_motion_t *c);
/* p <- R(-dpsi) p + c, p in the leg frame, Q16 mm. */
void gait_leg_step(int32_t p_q16mm[2], const gait_rot_t *r, const gait_leg_motion_t *c);

/* Joint rates (bam per unit swing time: rate per frame times n_sw) of a
 * ground foot at p (Q16 mm in its leg frame, joints q) moving with the
 * support (r, c), from the leg Jacobian. false near a singular leg or when a
 * rate exceeds QUINTIC_MAX_BAM (v_bam may then be partly written). */
bool gait_joint_rates(const kin_joints_bam_t *q, const int32_t p_q16mm[2], const gait_rot_t *r,
                      const gait_leg_motion_t *c, uint16_t n_sw, int16_t v_bam[3]);

/* The same for leg leg_idx under the body motion m, with its rotation and
 * leg share (r, c) when known (else NULL: computed here);
 * GAIT_ERR_JOINT_LIMIT where gait_joint_rates fails. */
gait_status_t gait_support_rates(uint8_t leg_idx, const gait_motion_t *m, const gait_rot_t *r,
                                 const gait_leg_motion_t *c, const int32_t p_q16mm[2],
                                 const kin_joints_bam_t *q, uint16_t n_sw, int16_t v_bam[3]);

/* Foot in {B} -> leg frame (identity body pose). */
kin_status_t gait_body_to_leg(uint8_t leg_idx, const kin_vec_q4mm_t *body, kin_vec_q4mm_t *leg);

/* The identity body pose (feet in {B}), prepared once. */
const kin_pose_t *gait_identity_pose(void);
/* IK of a foot given in {B} for leg leg_idx (identity body pose). */
kin_status_t gait_ik_body(uint8_t leg_idx, const kin_vec_q4mm_t *foot_body, kin_joints_bam_t *q);
gait_status_t gait_from_kin(kin_status_t s);

/* p passed the last check run to its end (gait_check.c). */
bool gait_check_passed(const gait_params_t *p);

/* Neutral foot of a leg at the stance radius, body_height below {B}. */
void gait_neutral(uint8_t leg_idx, int16_t body_height_q4mm, kin_vec_q4mm_t *n);
/* The point half_frames2 / 2 frames of motion m from leg_idx's neutral point
 * (gait_advance; 0: the neutral point itself), in the leg frame (*fl), and
 * its joints: body transform and IK. */
kin_status_t gait_target(uint8_t leg_idx, int16_t body_height_q4mm, const gait_motion_t *m,
                         int32_t half_frames2, kin_vec_q4mm_t *fl, kin_joints_bam_t *q);
/* Joints of the swing apex: height above the midpoint of the ground points a
 * and b (leg frame, z of a). */
kin_status_t gait_apex_ik(const kin_vec_q4mm_t *a, const kin_vec_q4mm_t *b, int16_t height_q4mm,
                          kin_joints_bam_t *q);

#endif /* GAIT_INTERNAL_H */
