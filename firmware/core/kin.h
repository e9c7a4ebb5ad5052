/*
 * kin.h - leg and body kinematics in fixed point (paper eqs 2-4), and the
 * joint angle <-> AX-12 tick mapping. Frames, leg numbering and angle signs
 * are those of shared/robot.toml; every number comes from robot_config.h.
 *
 * Units: positions int16 in Q4 mm (_q4mm, 16 = 1 mm, +/-2047 mm);
 *        angles int16 in bam (65536 = one turn, see fixmath.h);
 *        rotations int16 Q14 (16384 = 1.0).
 * Legs are addressed by 0-based index leg_idx = leg number - 1
 *   (0 LF, 1 LM, 2 LR, 3 RR, 4 RM, 5 RF).
 * Tick arrays are 3 per leg in chain order coxa, femur, tibia; a frame is 18
 * ticks, leg 0 first.
 *
 * Every IK entry point classifies its target: KIN_OK, KIN_OUT_OF_REACH (no
 * knee-up solution with t3 >= 0), KIN_JOINT_LIMIT (a joint outside [joints]
 * or a tick outside the servo range after direction and trim). On any error
 * the outputs are left untouched, so an unreachable target can never become a
 * servo command.
 *
 * Accuracy against the float64 reference on the same rounded inputs
 * (host/hexapod/kinematics.py; tests/host/test_kinematics_firmware.py,
 * tests/native/test_kin.cpp):
 *   kin_leg_ik       angles within 0.05 deg over the whole workspace, the
 *                    reach boundary included (measured max 0.017 deg over
 *                    120,000 targets); FK(IK(p)) within 0.3 mm (measured 0.05).
 *                    Targets up to KIN_REACH_TOL_Q6MM beyond the boundary are
 *                    solved as fully stretched.
 *   kin_leg_fk       within 0.1 mm per axis.
 *   kin_body_to_leg  within 0.1 mm per axis (pose trig is Q14).
 *   kin_frame        angles as kin_leg_ik over 1,000 random body poses.
 *   ticks            nearest tick of the exact mapping of the angles
 *                    (|error| <= 0.51 tick).
 * Cost on the ATmega644P at 16 MHz (bench/10_kinematics.sh): kin_leg_ik
 * about 1,640 cycles (9x the avr-libc float IK), kin_pose_prepare +
 * kin_frame about 15,760 (0.98 ms; the budget is 16,000). On the AVR
 * the per-frame path is inline assembly (kin.c, fixmath.c), checked bit for
 * bit against the portable C by the bench.
 */
#ifndef KIN_H
#define KIN_H

#include <stdint.h>

#include "robot_config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KIN_NUM_LEGS ROBOT_NUM_LEGS
#define KIN_Q4MM_PER_MM 16
/* mm -> Q4 mm as a constant expression (compile time only). */
#define KIN_MM_TO_Q4(mm) ((int16_t)((mm) * 16.0 + ((mm) >= 0 ? 0.5 : -0.5)))

/* Targets up to this far (Q6 mm, 1/64 mm: below the Q4 input step) beyond
 * the outer reach boundary count as on it (fully stretched), so rounding
 * cannot reject a boundary target. Exported for the host reference. */
#define KIN_REACH_TOL_Q6MM 1
extern const int16_t kin_reach_tol_q6mm;

typedef struct { int16_t x, y, z; } kin_vec_q4mm_t;
typedef struct { int16_t t1, t2, t3; } kin_joints_bam_t; /* coxa, femur, tibia */

typedef enum {
  KIN_OK = 0,
  KIN_OUT_OF_REACH = 1, /* farther than femur + tibia, or closer than |femur - tibia| */
  KIN_JOINT_LIMIT = 2,  /* solution exists but a joint or tick is outside its limits */
  KIN_BAD_ARG = 3       /* leg_idx >= KIN_NUM_LEGS */
} kin_status_t;

/* Body pose in the world frame {G}: body origin position and roll (about x),
 * pitch (about y), yaw (about z), R = Rz(yaw) Ry(pitch) Rx(roll). Prepared
 * once per frame: holds R^T in Q14 and the translation. */
typedef struct {
  int16_t rt_q14[3][3];     /* (G R B)^T */
  kin_vec_q4mm_t t_q4mm;    /* G d B */
} kin_pose_t;

/* ---- one leg, in its leg frame {0} (eq 2) ------------------------------- */
kin_status_t kin_leg_ik(const kin_vec_q4mm_t *foot_leg, kin_joints_bam_t *out);
void kin_leg_fk(const kin_joints_bam_t *q, kin_vec_q4mm_t *foot_leg);
/* Joint limits only (no reach test): KIN_OK or KIN_JOINT_LIMIT. */
kin_status_t kin_joints_check(const kin_joints_bam_t *q);

/* ---- body transforms (eqs 3-4) ------------------------------------------ */
void kin_pose_prepare(kin_pose_t *p, const kin_vec_q4mm_t *translation_q4mm,
                      int16_t roll_bam, int16_t pitch_bam, int16_t yaw_bam);
/* Identity pose: foot targets are then in the body frame {B}. */
void kin_pose_identity(kin_pose_t *p);
/* Foot in {G} (or {B} with the identity pose) -> foot in leg frame {0}.
 * Returns KIN_BAD_ARG for a bad leg_idx (out untouched), KIN_OUT_OF_REACH when
 * the result does not fit Q4 mm, else KIN_OK. */
kin_status_t kin_body_to_leg(const kin_pose_t *p, uint8_t leg_idx,
                             const kin_vec_q4mm_t *foot, kin_vec_q4mm_t *foot_leg);
/* The inverse: leg frame {0} -> {G} (or {B}). */
kin_status_t kin_leg_to_body(const kin_pose_t *p, uint8_t leg_idx,
                             const kin_vec_q4mm_t *foot_leg, kin_vec_q4mm_t *foot);

/* ---- servo ticks ([servo], [joints], per-leg dirs and trim_ticks) ------- */
kin_status_t kin_joints_to_ticks(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]);
/* Any tick value is accepted (0..1023 expected); no limit check. A bad
 * leg_idx leaves q untouched. */
void kin_ticks_to_joints(uint8_t leg_idx, const uint16_t ticks[3], kin_joints_bam_t *q);

/* ---- whole frame: all or nothing ---------------------------------------- */
/* feet[i] in {G} for pose p (or {B} with the identity pose). On error returns
 * the status, sets *bad_leg (0-based; may be NULL) and writes nothing. */
kin_status_t kin_frame_joints(const kin_pose_t *p, const kin_vec_q4mm_t feet[KIN_NUM_LEGS],
                              kin_joints_bam_t q[KIN_NUM_LEGS], uint8_t *bad_leg);
kin_status_t kin_frame(const kin_pose_t *p, const kin_vec_q4mm_t feet[KIN_NUM_LEGS],
                       uint16_t ticks[3 * KIN_NUM_LEGS], uint8_t *bad_leg);

/* ---- default stance ([stance]) ------------------------------------------ */
#define KIN_STANCE_RADIUS_Q4MM KIN_MM_TO_Q4(ROBOT_STANCE_FOOT_RADIUS_MM)
#define KIN_STANCE_HEIGHT_Q4MM KIN_MM_TO_Q4(ROBOT_STANCE_BODY_HEIGHT_MM)
#define KIN_SIT_RADIUS_Q4MM KIN_MM_TO_Q4(ROBOT_STANCE_SIT_FOOT_RADIUS_MM)
#define KIN_SIT_HEIGHT_Q4MM KIN_MM_TO_Q4(ROBOT_STANCE_SIT_BODY_HEIGHT_MM)

/* Foot straight out along x0 at radius_q4mm from the coxa axis, height_q4mm
 * below the coxa plane: (radius, 0, -height) in the leg frame. */
void kin_stance_foot_leg(int16_t radius_q4mm, int16_t height_q4mm, kin_vec_q4mm_t *foot_leg);
/* The same foot in the body frame {B} (KIN_BAD_ARG for a bad leg_idx). */
kin_status_t kin_stance_foot_body(uint8_t leg_idx, int16_t radius_q4mm, int16_t height_q4mm,
                                  kin_vec_q4mm_t *foot_body);
/* The same foot in the world frame {G} of a body standing height_q4mm above
 * the ground, level: z = 0. */
kin_status_t kin_stance_foot_world(uint8_t leg_idx, int16_t radius_q4mm, int16_t height_q4mm,
                                   kin_vec_q4mm_t *foot_world);

/* Mount of a leg in {B}: coxa position (Q4 mm) and the leg frame's yaw (bam). */
kin_status_t kin_leg_mount(uint8_t leg_idx, kin_vec_q4mm_t *coxa_q4mm, int16_t *yaw_bam);

#ifdef __cplusplus
}
#endif
#endif /* KIN_H */
