/*
 * posture.h - smooth joint-space moves from the current joints to a target
 * posture (the app's `stand`, `sit` and `pose` commands), one frame at a time.
 *
 * Every joint follows the same rest-to-rest quintic in normalised time
 * (10u^3 - 15u^4 + 6u^5, zero rate and acceleration at both ends), so all 18
 * joints start and arrive together. The duration is the largest joint
 * excursion divided by max_rate, at least one frame. Targets are checked
 * (reach, joint limits) before anything moves; every frame's ticks go through
 * kin_joints_to_ticks, so nothing outside the limits is ever commanded.
 */
#ifndef POSTURE_H
#define POSTURE_H

#include <stdbool.h>
#include <stdint.h>

#include "fixmath.h"
#include "kin.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Joint rate of the largest excursion used by posture moves (a comfortable
 * speed for AX-12s under load: 60 deg/s). */
#define POSTURE_DEFAULT_RATE_BAM_PER_S FIX_DEG_TO_BAM(60.0)

typedef enum {
  POSTURE_OK = 0,
  POSTURE_ERR_BAD_PARAM = 1,   /* rate or frame rate zero, bad leg data */
  POSTURE_ERR_UNREACHABLE = 2, /* a foot target is out of reach */
  POSTURE_ERR_JOINT_LIMIT = 3, /* a joint or tick outside its limits */
  POSTURE_ERR_STATE = 4        /* no move in progress */
} posture_status_t;

/* Joints of the stance: every foot straight out at radius_q4mm from its coxa
 * axis, the body height_q4mm above the ground, then the body moved by `pose`
 * (translation and roll/pitch/yaw of the body relative to that stance; NULL
 * for none). All or nothing. */
posture_status_t posture_target(int16_t radius_q4mm, int16_t height_q4mm,
                                const kin_pose_t *pose, kin_joints_bam_t q[KIN_NUM_LEGS]);

/* Plans a move from `from` to `to` (both checked against the joint limits).
 * max_rate_bam_per_s > 0 sets the duration; frame_hz is the loop rate. */
posture_status_t posture_start(const kin_joints_bam_t from[KIN_NUM_LEGS],
                               const kin_joints_bam_t to[KIN_NUM_LEGS],
                               uint16_t max_rate_bam_per_s, uint16_t frame_hz);

/* Advances one frame: joints (and, when ticks is not NULL, the 18 goal
 * ticks). *done becomes true on the frame that reaches the target.
 * POSTURE_ERR_STATE when no move is in progress. */
posture_status_t posture_frame(kin_joints_bam_t q[KIN_NUM_LEGS], uint16_t ticks[3 * KIN_NUM_LEGS],
                               bool *done);

bool posture_moving(void);
/* Frames the planned move takes (0 when idle). */
uint16_t posture_frames_total(void);
void posture_cancel(void);

#ifdef __cplusplus
}
#endif
#endif /* POSTURE_H */
