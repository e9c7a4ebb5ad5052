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

/* The body transform of kin_body_to_leg before its Q6 -> Q4 rounding (leg
 * frame in Q6 mm, no leg_idx check): the portable C, and on the AVR the
 * assembly the firmware runs, which must give the same bits (bench/avr_kin.c
 * compares them). */
kin_status_t kin_b2l_q6_c(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot, int16_t out_q6[3]);
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
kin_status_t kin_b2l_q6_fast(const kin_pose_t *p, uint8_t leg_idx, const kin_vec_q4mm_t *foot, int16_t out_q6[3]);
#endif

#ifdef __cplusplus
}
#endif
#endif /* KIN_BATCH_H */
