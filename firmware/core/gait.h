/*
 * gait.h - the walking engine, run once per control frame (fixed point only).
 *
 * Frames and legs are those of shared/robot.toml (leg_idx = leg number - 1;
 * support masks: bit leg_idx set = that foot is on the ground). Positions are
 * Q4 mm, angles bam (kin.h, fixmath.h).
 *
 * Scheme (the host reference hexapod/gait.py implements the same one):
 * - Time is counted in frames. A cycle is n_steps steps of frames_per_step
 *   frames (tripod 2 steps, ripple and wave 6); frames_per_step =
 *   round(period_ms * frame_hz / (1000 * n_steps)), so the period actually
 *   used is a whole number of steps. A swing lasts one step (tripod, wave) or
 *   two (ripple): duty factor 1/2, 2/3, 5/6.
 * - Body motion: every frame the body moves by a translation d (step length
 *   along `heading` over one support phase) and turns by dpsi (turn per cycle
 *   over one cycle), both in the body frame. Support feet are moved by the
 *   inverse of that motion, p <- R(-dpsi) (p - d): they stay still in the
 *   world (straight lines in the body frame when not turning, arcs when
 *   turning), and get their joints by IK every frame. The firmware keeps
 *   support feet in their leg frames, where the same motion is
 *   p <- R(-dpsi) p + c_leg, so no body transform runs per frame.
 * - Swing: joint space, from the lift-off joints, the apex joints (IK of the
 *   point step height above the midpoint of the foot and its touch-down
 *   point) and the touch-down joints, with the joint rates of the support at
 *   both ends (leg Jacobian of eq 2 applied to the support foot's velocity).
 *   Two quintic segments joined at the apex (quintic.h): position, rate,
 *   acceleration, jerk and snap continuous at the apex, rate equal to the
 *   support's at both ends, zero acceleration at both ends. The swing is
 *   prepared in the frames just before lift-off (touch-down side, then apex
 *   and lift-off rate from the support state then), two frames apart for legs
 *   lifting off together, so their IK is spread over frames.
 *   The touch-down point puts the foot at its neutral point (stance radius
 *   along the leg's mount direction, body_height below the body) in the
 *   middle of its next support phase, for the body motion planned then.
 * - Changes (gait_set_params, gait_request_stop) never touch a leg that is in
 *   the air: they take effect at the "switch frame", the first frame at which
 *   every leg that is airborne now has landed. Until then no new lift-off
 *   starts; at the switch frame the new lift-off pattern starts with the leg
 *   that has been on the ground longest, and the body velocity ramps linearly
 *   from its old to its new value over one cycle. Joint positions and
 *   rates stay continuous through every change, start and stop.
 * - Start: from the neutral stance at the requested body height (the
 *   application stands the robot there first, see posture.h). The first
 *   lift-offs come at frame GAIT_START_FRAMES (gait_start prepares their
 *   swings); the velocity ramps up from zero over one cycle from the frame
 *   after. Stop: velocity ramps to zero, then every foot that
 *   is not at its neutral point steps there; then the `stopped` event.
 * - Stability: the static margin is the smallest distance from the body
 *   centre (the CoM projection) to an edge of the support polygon (support
 *   feet in leg order, which is counter-clockwise); gait_check evaluates it at
 *   every support-set change of a steady cycle and refuses a margin <= 0.
 *
 * Nothing here blocks; gait_frame does a bounded amount of work.
 */
#ifndef GAIT_H
#define GAIT_H

#include <stdbool.h>
#include <stdint.h>

#include "kin.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { GAIT_TRIPOD = 0, GAIT_RIPPLE = 1, GAIT_WAVE = 2, GAIT_NUM_TYPES = 3 } gait_type_t;

typedef struct {
  int16_t step_length_q4mm; /* foot travel over one support phase, >= 0 */
  int16_t step_height_q4mm; /* apex above the ground, > 0 */
  uint16_t period_ms;       /* one whole gait cycle */
  int16_t heading_bam;      /* direction of travel in {B}: 0 forward, +16384 left */
  int16_t turn_bam;         /* body yaw per cycle, counter-clockwise positive */
  int16_t body_height_q4mm; /* body above the ground while walking */
  uint8_t type;             /* gait_type_t */
  uint16_t frame_hz;        /* control loop rate, 1..ROBOT_GAIT_MAX_FRAME_RATE_HZ */
} gait_params_t;

typedef enum {
  GAIT_OK = 0,
  GAIT_ERR_BAD_PARAM = 1,   /* a parameter out of range (see gait_check) */
  GAIT_ERR_UNREACHABLE = 2, /* a foot target is out of reach */
  GAIT_ERR_JOINT_LIMIT = 3, /* a foot target needs a joint outside its limits */
  GAIT_ERR_UNSTABLE = 4,    /* the static stability margin would go negative */
  GAIT_ERR_STATE = 5        /* not allowed now (start while walking, ...) */
} gait_status_t;

/* Short English reason for a status, for `error <code>: <message>` lines. */
const char *gait_status_text(gait_status_t s);

/* Ranges gait_check enforces (besides reach and stability). */
#define GAIT_MIN_FRAMES_PER_STEP 4
/* Frame of the first lift-offs after gait_start (frame 0 is the stance). */
#define GAIT_START_FRAMES 1u
#define GAIT_MAX_FRAMES_PER_STEP 2000

/* [gait] and [stance] defaults of shared/robot.toml, tripod, straight ahead. */
void gait_defaults(gait_params_t *p);

/* Validates p without moving anything: ranges, reach of every foot target of
 * a steady cycle (and the longer drift of a start or a change), joint limits,
 * stability. *margin_q4mm (may be NULL) gets the smallest stability margin. */
gait_status_t gait_check(const gait_params_t *p, int16_t *margin_q4mm);

/* gait_check in pieces of bounded work (about one IK each, under 1 ms on
 * the AVR), for a caller that keeps a control loop running meanwhile:
 * gait_check_begin, then gait_check_step until it returns false; *result is
 * then what gait_check returns for the same parameters, and
 * gait_check_margin_q4mm() its margin (after GAIT_OK or GAIT_ERR_UNSTABLE).
 * One check at a time (gait_check, gait_start and gait_set_params use the
 * same one); it touches no walking state. */
void gait_check_begin(const gait_params_t *p);
bool gait_check_step(gait_status_t *result);
int16_t gait_check_margin_q4mm(void);
const gait_params_t *gait_check_params(void); /* those of the last begin */

/* Starts walking from the neutral stance at p->body_height_q4mm. Checks
 * first; on error nothing changes. GAIT_ERR_STATE when already walking.
 * The check is skipped when p passed the last gait_check (it would give the
 * same answer), so a caller that ran it in pieces does not pay twice. */
gait_status_t gait_start(const gait_params_t *p);
/* gait_start in pieces: gait_start_begin checks (at once: run the check in
 * pieces first) and sets up; on GAIT_OK call gait_start_step until it
 * returns false, each call preparing one stage of a first swing. *result is
 * then gait_start's result; on GAIT_OK the gait walks from then on. Until
 * then gait_walking() is false; gait_halt abandons the start. */
gait_status_t gait_start_begin(const gait_params_t *p);
bool gait_start_step(gait_status_t *result);
/* New parameters while walking (gait type, speed, direction, turn, height of
 * step, period), blended as described above. Checked first (skipped as in
 * gait_start when p passed the last check). The body height
 * and the frame rate cannot change while walking (GAIT_ERR_BAD_PARAM). */
gait_status_t gait_set_params(const gait_params_t *p);
/* Finish the steps under way, ramp down, step into the stance, then stop. */
gait_status_t gait_request_stop(void);
/* Stops at once: the next gait_frame returns nothing; joints hold. */
void gait_halt(void);

typedef struct {
  bool phase_changed;   /* the support set changed this frame */
  bool stopped;         /* the walk ended this frame; the robot stands */
  uint16_t step;        /* number of support-set changes since the start */
  uint8_t support_mask; /* legs on the ground after this frame */
} gait_events_t;

/* Advances one frame. On GAIT_OK writes the 18 goal ticks (leg 0 first,
 * coxa/femur/tibia) and the events. When not walking returns GAIT_ERR_STATE
 * and writes nothing. When a target is unreachable or outside the joint
 * limits it writes nothing, halts the gait and returns the error. */
gait_status_t gait_frame(uint16_t ticks[3 * KIN_NUM_LEGS], gait_events_t *ev);
/* The same, yielding joint angles instead of ticks (tests, reference runs). */
gait_status_t gait_frame_joints(kin_joints_bam_t q[KIN_NUM_LEGS], gait_events_t *ev);

/* ---- queries -------------------------------------------------------------- */
bool gait_walking(void);       /* started and not yet stopped or halted */
bool gait_stopping(void);      /* a stop has been requested */
uint16_t gait_step(void);
uint8_t gait_support_mask(void);
/* Margin of the current support polygon (support feet of the last frame),
 * computed when called: a few square roots and divisions. */
int16_t gait_margin_q4mm(void);
/* Frames per step and steps per cycle in use (the quantised period). */
uint16_t gait_frames_per_step(void);
uint8_t gait_steps_per_cycle(uint8_t type);
/* Current foot positions in {B} (support feet exact; swing feet from FK). */
void gait_feet_body(kin_vec_q4mm_t feet[KIN_NUM_LEGS]);

/* Static margin (Q4 mm) of the CoM at the body centre over the polygon of the
 * feet in `mask` (at least three, in leg order); negative when outside. */
int16_t gait_support_margin_q4mm(const kin_vec_q4mm_t feet[KIN_NUM_LEGS], uint8_t mask);

#ifdef __cplusplus
}
#endif
#endif /* GAIT_H */
