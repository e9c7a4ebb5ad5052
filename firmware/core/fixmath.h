/*
 * fixmath.h - integer trigonometry and roots for the kinematics (binary
 * scaling only: no float, no division by decimal constants).
 *
 * Units:
 *   _bam  binary angle, 65536 = one turn, stored in int16_t (wraps, so
 *         -32768..32767 covers -180..+180 degrees; 1 bam = 0.0055 deg).
 *   _q15  signed fraction * 32768 in int16_t (+1.0 saturates at 32767).
 *
 * Accuracy (measured by tests/native/test_fixmath.cpp over the whole domain):
 *   fix_sin_q15 / fix_cos_q15   |error| <= 2 q15 units (6.1e-5)
 *   fix_atan2_bam               |error| <= 1.25 bam (0.007 deg), any nonzero
 *                               int32 input; atan2(0, 0) = 0
 *   fix_angle_sc_bam            |error| <= 1 bam for a unit (sin, cos)
 *   fix_angle_scaled_bam        |error| <= 2 bam (measured 1.5) with the
 *                               scale of fix_rsqrt, as the IK uses it
 *   fix_rsqrt                   relative error <= 7e-5
 *   fix_sqrt_u32                exact floor(sqrt(v))
 *   fix_sqrt_frac_u32           exact floor(sqrt(v) * 2^frac_bits)
 */
#ifndef FIXMATH_H
#define FIXMATH_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Read-only tables: in flash on the AVR (GNU C named address space), plain
 * const elsewhere. */
#if defined(__AVR__) && defined(__FLASH)
#define FIX_ROM const __flash
#else
#define FIX_ROM const
#endif

#define FIX_BAM_PER_TURN 65536L
#define FIX_Q15_ONE 32768L

/* Degrees/radians to bam as a constant expression (for compile-time use only). */
#define FIX_DEG_TO_BAM(deg) \
  ((int16_t)((deg) * (65536.0 / 360.0) + ((deg) >= 0 ? 0.5 : -0.5)))

int16_t fix_sin_q15(int16_t angle_bam);
int16_t fix_cos_q15(int16_t angle_bam);
/* Both at once; neither pointer may be NULL. */
void fix_sincos_q15(int16_t angle_bam, int16_t *sin_q15, int16_t *cos_q15);

/* Angle of the vector (x, y), in bam; scale-free (one 16-step division). */
int16_t fix_atan2_bam(int32_t y, int32_t x);

/* floor(sqrt(v)). */
uint16_t fix_sqrt_u32(uint32_t v);
/* floor(sqrt(v) * 2^frac_bits), bit by bit: exact but slow (about 6,000
 * AVR cycles), a reference, not for the hot path. Always exact for
 * frac_bits <= 8; above 8
 * it is exact while v * 4^(frac_bits - 8) < 2^32, else returns 0xFFFFFF. */
uint32_t fix_sqrt_frac_u32(uint32_t v, uint8_t frac_bits);

/* Angle of a unit vector (sin, cos) in Q15, in bam (|error| <= 1 bam when
 * the vector's length is 1 within 5e-5). No division: one table lookup. */
int16_t fix_angle_sc_bam(int16_t sin_q15, int16_t cos_q15);

/* The same angle from the octant and the smaller component alone:
 * small_q15 = min(|sin|, |cos|) in Q15, octant = FIX_OCT_SWAP when |sin| >
 * |cos| (small_q15 is then |cos|), | FIX_OCT_XNEG when cos < 0, | FIX_OCT_YNEG
 * when sin < 0. A caller with an unnormalised vector then scales one
 * component instead of two. */
#define FIX_OCT_SWAP 1u
#define FIX_OCT_XNEG 2u
#define FIX_OCT_YNEG 4u
int16_t fix_angle_oct_bam(uint16_t small_q15, uint8_t octant);

/* Angle of (x, y) given its reciprocal length as pw * g_q14 / 2^14 (pw a
 * power of two, g_q14 from fix_rsqrt): the smaller component m gives
 * ((m * pw) mod 2^16) * g_q14 >> 14 = m / |(x, y)| in Q15, which must fit
 * 15 bits; then fix_angle_oct_bam. Only one component is scaled. */
int16_t fix_angle_scaled_bam(int16_t y, int16_t x, uint16_t pw, uint16_t g_q14);

/* Reciprocal square root without division, for v >= 1 (0 is taken as 1):
 *   v       ~= u16 * 2^(16 + 2k)    (u16 in [2^14, 2^16), k <= 0)
 *   1/sqrt(v) = g_q14 * 2^-(30 + k) (relative error <= 7e-5)
 *   sqrt(v)   = u16 * g_q14 * 2^(k - 14)                                    */
typedef struct {
  uint16_t u16;
  uint16_t g_q14;
  int8_t k;
} fix_rsqrt_t;
void fix_rsqrt(uint32_t v, fix_rsqrt_t *r);

/* On the AVR fix_sin_q15, fix_sincos_q15, fix_rsqrt, fix_angle_oct_bam and
 * fix_angle_scaled_bam are assembly; these are the portable C they must
 * match bit for bit (bench/avr_fixmath.c compares them), and what the other
 * builds run. */
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
#define FIX_AVR_ASM 1
#else
#define FIX_AVR_ASM 0
#endif
int16_t fix_sin_q15_c(int16_t angle_bam);
void fix_sincos_q15_c(int16_t angle_bam, int16_t *sin_q15, int16_t *cos_q15);
void fix_rsqrt_c(uint32_t v, fix_rsqrt_t *r);
int16_t fix_angle_oct_bam_c(uint16_t small_q15, uint8_t octant);
int16_t fix_angle_scaled_bam_c(int16_t y, int16_t x, uint16_t pw, uint16_t g_q14);

/* One-bit shifts of a 32-bit value: on the AVR four instructions, which
 * avr-gcc would otherwise fold back into a counted loop. */
#if defined(__AVR__)
static inline int32_t fix_asr1(int32_t v) {
  __asm__("asr %D0\n\tror %C0\n\tror %B0\n\tror %A0" : "+r"(v));
  return v;
}
static inline uint32_t fix_lsr1(uint32_t v) {
  __asm__("lsr %D0\n\tror %C0\n\tror %B0\n\tror %A0" : "+r"(v));
  return v;
}
#else
static inline int32_t fix_asr1(int32_t v) { return v >> 1; }
static inline uint32_t fix_lsr1(uint32_t v) { return v >> 1; }
#endif

/* v >> n (arithmetic), n <= 31, as at most two byte moves and seven single
 * shifts, straight-line: the AVR has no barrel shifter and avr-gcc loops one
 * bit at a time. With a constant n the branches fold away. */
static inline int32_t fix_shr32(int32_t v, uint8_t n) {
  if (n & 16u) v >>= 16;
  if (n & 8u) v >>= 8;
  if (n & 4u) v = fix_asr1(fix_asr1(fix_asr1(fix_asr1(v))));
  if (n & 2u) v = fix_asr1(fix_asr1(v));
  if (n & 1u) v = fix_asr1(v);
  return v;
}
static inline uint32_t fix_shr32u(uint32_t v, uint8_t n) {
  if (n & 16u) v >>= 16;
  if (n & 8u) v >>= 8;
  if (n & 4u) v = fix_lsr1(fix_lsr1(fix_lsr1(fix_lsr1(v))));
  if (n & 2u) v = fix_lsr1(fix_lsr1(v));
  if (n & 1u) v = fix_lsr1(v);
  return v;
}

/* 16 x 16 -> 32 bit products. On the AVR a call to libgcc's widening
 * multiply costs about 50 cycles; these inline the four hardware MULs
 * (about 20). Elsewhere they are the plain C products. */
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
static inline int32_t fix_mul16(int16_t a, int16_t b) {
  int32_t r;
  uint8_t z;
  /* MULS/MULSU need their operands in r16..r23 ("a"). The cross products
   * are signed 16-bit values added at byte 1: their sign bit (carry after
   * MULSU) is subtracted from byte 3 first to extend them. */
  __asm__("clr %[z]\n\t"
          "muls %B[a], %B[b]\n\t"
          "mov %C[r], r0\n\t"
          "mov %D[r], r1\n\t"
          "mul %A[a], %A[b]\n\t"
          "mov %A[r], r0\n\t"
          "mov %B[r], r1\n\t"
          "mulsu %B[a], %A[b]\n\t"
          "sbc %D[r], %[z]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "mulsu %B[b], %A[a]\n\t"
          "sbc %D[r], %[z]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "clr __zero_reg__"
          : [r] "=&r"(r), [z] "=&r"(z)
          : [a] "a"(a), [b] "a"(b)
          : "r0");
  return r;
}
static inline uint32_t fix_umul16(uint16_t a, uint16_t b) {
  uint32_t r;
  uint8_t z;
  __asm__("clr %[z]\n\t"
          "mul %B[a], %B[b]\n\t"
          "mov %C[r], r0\n\t"
          "mov %D[r], r1\n\t"
          "mul %A[a], %A[b]\n\t"
          "mov %A[r], r0\n\t"
          "mov %B[r], r1\n\t"
          "mul %B[a], %A[b]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "mul %B[b], %A[a]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "clr __zero_reg__"
          : [r] "=&r"(r), [z] "=&r"(z)
          : [a] "r"(a), [b] "r"(b)
          : "r0");
  return r;
}
/* signed a times unsigned b */
static inline int32_t fix_mulsu16(int16_t a, uint16_t b) {
  int32_t r;
  uint8_t z;
  __asm__("clr %[z]\n\t"
          "mulsu %B[a], %B[b]\n\t"
          "mov %C[r], r0\n\t"
          "mov %D[r], r1\n\t"
          "mul %A[a], %A[b]\n\t"
          "mov %A[r], r0\n\t"
          "mov %B[r], r1\n\t"
          "mulsu %B[a], %A[b]\n\t"
          "sbc %D[r], %[z]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "mul %B[b], %A[a]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "clr __zero_reg__"
          : [r] "=&r"(r), [z] "=&r"(z)
          : [a] "a"(a), [b] "a"(b)
          : "r0");
  return r;
}
/* acc + a * b, accumulated in place (no 32-bit temporary to add). */
static inline int32_t fix_mac16(int32_t acc, int16_t a, int16_t b) {
  uint8_t z;
  __asm__("clr %[z]\n\t"
          "muls %B[a], %B[b]\n\t"
          "add %C[r], r0\n\t"
          "adc %D[r], r1\n\t"
          "mul %A[a], %A[b]\n\t"
          "add %A[r], r0\n\t"
          "adc %B[r], r1\n\t"
          "adc %C[r], %[z]\n\t"
          "adc %D[r], %[z]\n\t"
          "mulsu %B[a], %A[b]\n\t"
          "sbc %D[r], %[z]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "mulsu %B[b], %A[a]\n\t"
          "sbc %D[r], %[z]\n\t"
          "add %B[r], r0\n\t"
          "adc %C[r], r1\n\t"
          "adc %D[r], %[z]\n\t"
          "clr __zero_reg__"
          : [r] "+r"(acc), [z] "=&r"(z)
          : [a] "a"(a), [b] "a"(b)
          : "r0");
  return acc;
}
#else
static inline int32_t fix_mac16(int32_t acc, int16_t a, int16_t b) { return acc + (int32_t)a * b; }
static inline int32_t fix_mul16(int16_t a, int16_t b) { return (int32_t)a * b; }
static inline uint32_t fix_umul16(uint16_t a, uint16_t b) { return (uint32_t)a * b; }
static inline int32_t fix_mulsu16(int16_t a, uint16_t b) { return (int32_t)a * (int32_t)b; }
#endif

/* round(x / 2^15) for |x| < 2^30: one doubling and a high-word move. */
static inline int32_t fix_rshr15(int32_t x) { return (x * 2 + 32768l) >> 16; }

/* (a * b) >> 15 rounded; a or b may be any int16. */
static inline int16_t fix_mul_q15(int16_t a, int16_t b) {
  return (int16_t)(((int32_t)a * b + 16384) >> 15);
}

#ifdef __cplusplus
}
#endif
#endif /* FIXMATH_H */
