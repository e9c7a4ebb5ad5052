/*
 * kin_batch.h - array entry points over kin.h for the host test harness
 * (ctypes on libhexcore.so): one call for many targets. Arrays are
 * row-major, 3 int16 per row. Not used by the firmware (the linker drops it).
 */
#ifndef KIN_BATCH_H
#define KIN_BATCH_H

#include <stdint.h>

#include "kin.h"

#ifdef __cplusplus
extern "C" {
#endif

/* kin_leg_ik on n Q4 mm leg-frame targets; rows of q_bam are written only
 * where status[i] == KIN_OK. Returns how many were KIN_OK. */
uint32_t kin_batch_ik(const int16_t *feet_q4mm, uint32_t n, int16_t *q_bam, uint8_t *status);
/* kin_leg_fk on n joint rows (bam). */
void kin_batch_fk(const int16_t *q_bam, uint32_t n, int16_t *feet_q4mm);
/* kin_body_to_leg for one pose on n feet, leg index per row. */
uint32_t kin_batch_body_to_leg(const kin_pose_t *p, const uint8_t *leg_idx, const int16_t *feet_q4mm,
                               uint32_t n, int16_t *feet_leg_q4mm, uint8_t *status);

/* kin_pose_prepare's portable C (on the AVR the products are assembly). */
void kin_pose_prepare_c(kin_pose_t *p, const kin_vec_q4mm_t *translation_q4mm, int16_t roll_bam,
                        int16_t pitch_bam, int16_t yaw_bam);
/* The body transform of kin_body_to_leg before its Q6 -> Q4 rounding (leg
 * frame in Q6 mm, no leg_idx check): the portable C, and on the AVR the
 * assembly the firmware runs, which must give the same bits (bench/avr_kin.c
 * compares them). */
kin_status_t kin_b2l_q6_c(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot, int16_t out_q6[3]);
/* Joint angles (any int16, no limit check) -> ticks of one leg, KIN_OK or
 * KIN_JOINT_LIMIT (ticks untouched then); no leg_idx check. */
kin_status_t kin_leg_ticks_c(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]);
/* The IK's steps (ik_q6 in kin.c), C and (AVR) assembly: the Q16 radial
 * distance from rho2 and its fix_rsqrt (k <= -1), and its d^2. */
int32_t kin_rho_refine_c(uint32_t rho2, uint16_t u16, uint16_t g_q14, int8_t k);
int32_t kin_dist2_c(uint32_t rho2, int32_t rho_q16, int16_t z);
/* Its cos t3 (Q15) from d^2, x^2 + y^2, (int16) (base + L3 c) in Q7 and
 * (rho - L1) in Q7. */
int16_t kin_cos3_c(int32_t d2);
uint32_t kin_sumsq_c(int16_t x, int16_t y);
int16_t kin_l3_times_c(int16_t c_q15, int16_t base_q7);
int16_t kin_r_q7_c(int32_t rho_q16);
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
int32_t kin_rho_refine_fast(uint32_t rho2, uint16_t u16, uint16_t g_q14, int8_t k);
int32_t kin_dist2_fast(uint32_t rho2, int32_t rho_q16, int16_t z);
int16_t kin_cos3_fast(int32_t d2);
uint32_t kin_sumsq_fast(int16_t x, int16_t y);
int16_t kin_l3_times_fast(int16_t c_q15, int16_t base_q7);
int16_t kin_r_q7_fast(int32_t rho_q16);
kin_status_t kin_leg_ticks_fast(uint8_t leg_idx, const kin_joints_bam_t *q, uint16_t ticks[3]);
kin_status_t kin_b2l_q6_fast(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot, int16_t out_q6[3]);
#endif

#ifdef __cplusplus
}
#endif
#endif /* KIN_BATCH_H */
