/* kin_batch.c - see kin_batch.h. */
#include "kin_batch.h"

uint32_t kin_batch_ik(const int16_t *feet_q4mm, uint32_t n, int16_t *q_bam, uint8_t *status) {
  uint32_t ok = 0;
  for (uint32_t i = 0; i < n; i++) {
    const kin_vec_q4mm_t p = {feet_q4mm[3 * i], feet_q4mm[3 * i + 1], feet_q4mm[3 * i + 2]};
    kin_joints_bam_t q;
    kin_status_t st = kin_leg_ik(&p, &q);
    status[i] = (uint8_t)st;
    if (st == KIN_OK) {
      q_bam[3 * i] = q.t1;
      q_bam[3 * i + 1] = q.t2;
      q_bam[3 * i + 2] = q.t3;
      ok++;
    }
  }
  return ok;
}

void kin_batch_fk(const int16_t *q_bam, uint32_t n, int16_t *feet_q4mm) {
  for (uint32_t i = 0; i < n; i++) {
    const kin_joints_bam_t q = {q_bam[3 * i], q_bam[3 * i + 1], q_bam[3 * i + 2]};
    kin_vec_q4mm_t p;
    kin_leg_fk(&q, &p);
    feet_q4mm[3 * i] = p.x;
    feet_q4mm[3 * i + 1] = p.y;
    feet_q4mm[3 * i + 2] = p.z;
  }
}

uint32_t kin_batch_body_to_leg(const kin_pose_t *p, const uint8_t *leg_idx, const int16_t *feet_q4mm,
                               uint32_t n, int16_t *feet_leg_q4mm, uint8_t *status) {
  uint32_t ok = 0;
  for (uint32_t i = 0; i < n; i++) {
    const kin_vec_q4mm_t f = {feet_q4mm[3 * i], feet_q4mm[3 * i + 1], feet_q4mm[3 * i + 2]};
    kin_vec_q4mm_t l;
    kin_status_t st = kin_body_to_leg(p, leg_idx[i], &f, &l);
    status[i] = (uint8_t)st;
    if (st == KIN_OK) {
      feet_leg_q4mm[3 * i] = l.x;
      feet_leg_q4mm[3 * i + 1] = l.y;
      feet_leg_q4mm[3 * i + 2] = l.z;
      ok++;
    }
  }
  return ok;
}
