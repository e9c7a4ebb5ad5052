/*
 * quintic.h - the swing trajectory: two quintic segments joined at the apex.
 *
 * Normalised swing time s in [0, 1]: lift-off at 0, apex at 1/2, touch-down
 * at 1. Boundary data per joint (bam; rates in bam per unit s, i.e. the joint
 * rate times the swing duration):
 *   s = 0    angle a0, rate v0, acceleration 0   (lift-off, rate of support)
 *   s = 1/2  angle am                             (apex)
 *   s = 1    angle a1, rate v1, acceleration 0   (touch-down, rate of support)
 * The two quintics (12 coefficients) meet at the apex with equal position,
 * rate, acceleration, jerk and snap: 12 conditions, a unique solution that is
 * linear in the data. In the local time u = 2s of the first half and
 * w = 2 - 2s of the second half, with dm = am - a0 and d1 = a1 - a0:
 *   first half   a = a0 + dm P(u) + d1 Q(u) + v0 V(u) + v1 W(u)
 *   second half  a = a1 + (dm - d1) P(w) - d1 Q(w) - v0 W(w) - v1 V(w)
 *   P(u) = (640u^3 - 800u^4 + 256u^5) / 96
 *   Q(u) = (-200u^3 + 310u^4 - 110u^5) / 96
 *   V(u) = (48u - 172u^3 + 173u^4 - 49u^5) / 96
 *   W(u) = (52u^3 - 83u^4 + 31u^5) / 96
 * (host/hexapod/trajectory.py has the same in float with derivatives.)
 * Fixed point: weights in Q14 from the exact integer numerators over Q14
 * powers of u (16 x 16-bit products only); the angle error against the exact
 * polynomials is a few bam at most for |data| <= QUINTIC_MAX_BAM (tested).
 */
#ifndef QUINTIC_H
#define QUINTIC_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Largest |dm|, |d1|, |dm - d1|, |v0|, |v1| accepted (90 degrees): keeps
 * every sum in int32 and every difference in int16. */
#define QUINTIC_MAX_BAM 16383

/* One joint's swing: angles relative to the lift-off angle. */
typedef struct {
  int16_t a0_bam; /* lift-off angle */
  int16_t dm_bam; /* apex - lift-off */
  int16_t d1_bam; /* touch-down - lift-off */
  int16_t v0_bam; /* lift-off rate per unit s */
  int16_t v1_bam; /* touch-down rate per unit s */
} quintic_joint_t;

/* The four basis weights at one local time, Q14 (16384 = 1.0). */
typedef struct {
  int16_t p, q, v, w;
  bool second; /* second half (local time w = 2 - 2s) */
} quintic_weights_t;

/* Builds a joint's data from its angles and rates; false (and *out
 * untouched) when a difference or rate exceeds QUINTIC_MAX_BAM. */
bool quintic_joint_make(int16_t a0_bam, int16_t am_bam, int16_t a1_bam, int16_t v0_bam,
                        int16_t v1_bam, quintic_joint_t *out);

/* Weights at local time u_q15 in [0, 32768]. */
void quintic_weights(uint16_t u_q15, quintic_weights_t *wt);

/* Angle at swing time s = k / n (0 <= k <= n, n >= 1). inv_n_q24 is
 * round(2^24 / n) (from quintic_inv_q24), so no division runs per frame. */
int16_t quintic_eval(const quintic_joint_t *j, uint16_t k, uint16_t n, int32_t inv_n_q24);
/* The same for three joints at once (one weight evaluation). */
void quintic_eval3(const quintic_joint_t j[3], uint16_t k, uint16_t n, int32_t inv_n_q24,
                   int16_t out_bam[3]);

/* The same in two parts, so legs at the same swing time share the weights.
 * In the second half quintic_weights_at leaves the weights of (dm, d1, v0,
 * v1) there, (P, -P - Q, -W, -V) of the local time, and `second` set. */
void quintic_weights_at(uint16_t k, uint16_t n, int32_t inv_n_q24, quintic_weights_t *wt);
void quintic_apply3(const quintic_joint_t j[3], const quintic_weights_t *wt, int16_t out_bam[3]);

/* m / n in Q15 from inv_n_q24 = quintic_inv_q24(n), rounded, at most 1
 * (32768), exactly 1 from m = n on. */
uint16_t quintic_frac_q15(uint16_t m, uint16_t n, int32_t inv_n_q24);

/* round(2^24 / n), n >= 1; computed once per plan. */
int32_t quintic_inv_q24(uint16_t n);

/* Rest-to-rest quintic 10u^3 - 15u^4 + 6u^5 at u_q15, Q15 (posture moves). */
int32_t quintic_smoothstep_q15(uint16_t u_q15);

#ifdef __cplusplus
}
#endif
#endif /* QUINTIC_H */
