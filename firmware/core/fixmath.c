/*
 * fixmath.c - table-driven sin/cos and atan2, digit-by-digit square roots.
 * Only shifts, adds and 16x16 multiplies: the AVR has no divider and no
 * barrel shifter, so the one division (atan2's ratio) is a 16-step loop.
 */
/* The file builds with the tree's -Os: on the AVR what the kinematics call
 * per frame (sin, sincos, rsqrt, angle lookups) is assembly. */
#include "fixmath.h"

#include <stddef.h>
#include <stdint.h>

/* sin over a quarter turn in 128 steps: round(32768 * sin(i * pi / 256)),
 * i = 0..128 (entry 128 is 1.0 = 32768, hence uint16). */
static FIX_ROM uint16_t k_sin_q15[129] = {
  0, 402, 804, 1206, 1608, 2009, 2411, 2811, 3212, 3612,
  4011, 4410, 4808, 5205, 5602, 5998, 6393, 6787, 7180, 7571,
  7962, 8351, 8740, 9127, 9512, 9896, 10279, 10660, 11039, 11417,
  11793, 12167, 12540, 12910, 13279, 13646, 14010, 14373, 14733, 15091,
  15447, 15800, 16151, 16500, 16846, 17190, 17531, 17869, 18205, 18538,
  18868, 19195, 19520, 19841, 20160, 20475, 20788, 21097, 21403, 21706,
  22006, 22302, 22595, 22884, 23170, 23453, 23732, 24008, 24279, 24548,
  24812, 25073, 25330, 25583, 25833, 26078, 26320, 26557, 26791, 27020,
  27246, 27467, 27684, 27897, 28106, 28311, 28511, 28707, 28899, 29086,
  29269, 29448, 29622, 29792, 29957, 30118, 30274, 30425, 30572, 30715,
  30853, 30986, 31114, 31238, 31357, 31471, 31581, 31686, 31786, 31881,
  31972, 32058, 32138, 32214, 32286, 32352, 32413, 32470, 32522, 32568,
  32610, 32647, 32679, 32706, 32729, 32746, 32758, 32766, 32768,
};

/* atan(i / 64), i = 0..64, in quarter bam (131072 per pi radians):
 * round(atan(i / 64) * 131072 / pi). atan(1) = 32768. */
static FIX_ROM uint16_t k_atan_qbam[65] = {
  0, 652, 1303, 1954, 2604, 3253, 3900, 4545, 5188, 5829,
  6467, 7101, 7733, 8361, 8985, 9605, 10221, 10832, 11439, 12040,
  12637, 13228, 13814, 14394, 14968, 15537, 16100, 16656, 17206, 17750,
  18288, 18819, 19344, 19862, 20374, 20879, 21378, 21870, 22355, 22834,
  23306, 23771, 24230, 24682, 25128, 25568, 26001, 26427, 26848, 27262,
  27670, 28072, 28467, 28857, 29241, 29619, 29991, 30357, 30718, 31073,
  31423, 31767, 32106, 32439, 32768,
};

/* asin(i / 128), i = 0..96 (up to 0.75), in half bam (65536 per pi rad):
 * round(asin(i / 128) * 65536 / pi). Steps stay below 256. */
static FIX_ROM uint16_t k_asin_hbam[97] = {
  0, 163, 326, 489, 652, 815, 978, 1141, 1305, 1468,
  1631, 1795, 1959, 2122, 2286, 2450, 2614, 2779, 2943, 3108,
  3273, 3438, 3603, 3769, 3935, 4101, 4267, 4434, 4600, 4768,
  4935, 5103, 5271, 5440, 5608, 5778, 5947, 6117, 6288, 6459,
  6630, 6802, 6974, 7147, 7320, 7494, 7668, 7843, 8019, 8195,
  8372, 8549, 8727, 8906, 9085, 9265, 9446, 9628, 9810, 9993,
  10177, 10362, 10548, 10735, 10923, 11111, 11301, 11492, 11684, 11877,
  12071, 12266, 12462, 12660, 12859, 13060, 13261, 13465, 13669, 13876,
  14084, 14293, 14505, 14718, 14933, 15150, 15369, 15590, 15813, 16039,
  16267, 16497, 16730, 16966, 17205, 17446, 17691,
};

/* 1/sqrt(w) at w = (64 + j) / 256, j = 0..192, Q14: round(16384 / sqrt(w)).
 * Fine enough that linear interpolation needs no Newton step. */
static FIX_ROM uint16_t k_rsqrt_q14[193] = {
  32768, 32515, 32268, 32026, 31790, 31558, 31332, 31111, 30894, 30682,
  30474, 30270, 30070, 29874, 29682, 29494, 29309, 29127, 28949, 28774,
  28602, 28434, 28268, 28105, 27945, 27787, 27632, 27480, 27330, 27183,
  27038, 26895, 26755, 26617, 26481, 26346, 26214, 26084, 25956, 25830,
  25705, 25583, 25462, 25342, 25225, 25109, 24994, 24882, 24770, 24660,
  24552, 24445, 24339, 24235, 24132, 24031, 23930, 23831, 23733, 23637,
  23541, 23447, 23354, 23262, 23170, 23080, 22992, 22904, 22817, 22731,
  22646, 22562, 22479, 22396, 22315, 22235, 22155, 22077, 21999, 21922,
  21845, 21770, 21695, 21621, 21548, 21476, 21404, 21333, 21263, 21193,
  21124, 21056, 20988, 20921, 20855, 20789, 20724, 20660, 20596, 20533,
  20470, 20408, 20346, 20285, 20225, 20165, 20106, 20047, 19988, 19930,
  19873, 19816, 19760, 19704, 19649, 19594, 19539, 19485, 19431, 19378,
  19326, 19273, 19221, 19170, 19119, 19068, 19018, 18968, 18919, 18870,
  18821, 18773, 18725, 18677, 18630, 18583, 18536, 18490, 18444, 18399,
  18354, 18309, 18264, 18220, 18176, 18133, 18090, 18047, 18004, 17962,
  17920, 17878, 17837, 17795, 17755, 17714, 17674, 17634, 17594, 17554,
  17515, 17476, 17438, 17399, 17361, 17323, 17285, 17248, 17211, 17174,
  17137, 17100, 17064, 17028, 16992, 16957, 16921, 16886, 16851, 16817,
  16782, 16748, 16714, 16680, 16646, 16613, 16579, 16546, 16514, 16481,
  16448, 16416, 16384,
};

/* sin of a first-quadrant angle idx in 0..16384 (16384 = 90 deg), Q15 0..32768. */
static uint16_t sin_quadrant(uint16_t idx) {
  uint8_t seg = (uint8_t)(idx >> 7);
  uint8_t frac = (uint8_t)(idx & 127u);
  uint16_t a = k_sin_q15[seg];
  if (frac == 0) return a; /* also keeps seg + 1 inside the table at 90 deg */
  uint16_t b = k_sin_q15[seg + 1];
  return (uint16_t)(a + (uint16_t)(((uint16_t)(b - a) * frac + 64u) >> 7)); /* < 2^16: 403 * 127 */
}

static int16_t sat_q15(int32_t v) {
  return (int16_t)(v > 32767 ? 32767 : (v < -32767 ? -32767 : v));
}

int16_t fix_sin_q15_c(int16_t angle_bam) {
  uint16_t u = (uint16_t)angle_bam;
  uint16_t idx = u & 0x3FFFu;
  uint8_t quadrant = (uint8_t)(u >> 14);
  if (quadrant & 1u) idx = (uint16_t)(16384u - idx);
  int32_t v = sin_quadrant(idx);
  return sat_q15(quadrant & 2u ? -v : v);
}

int16_t fix_cos_q15(int16_t angle_bam) {
  return fix_sin_q15((int16_t)((uint16_t)angle_bam + 16384u));
}

/* +/-m for a magnitude m <= 32768, saturated to +/-32767 as fix_sin_q15. */
static int16_t signed_q15(uint16_t m, uint8_t neg) {
  if (m > 32767u) m = 32767u;
  return neg ? (int16_t)-(int16_t)m : (int16_t)m;
}

void fix_sincos_q15_c(int16_t angle_bam, int16_t *sin_q15, int16_t *cos_q15) {
  /* One quadrant reduction for both: the same bits as fix_sin_q15 and
   * fix_cos_q15 (cos a = sin(a + 90 deg) moves one quadrant on). */
  uint16_t u = (uint16_t)angle_bam;
  uint16_t idx = u & 0x3FFFu;
  uint8_t quadrant = (uint8_t)(u >> 14);
  uint16_t sv = sin_quadrant(idx), cv = sin_quadrant((uint16_t)(16384u - idx));
  if (quadrant & 1u) {
    uint16_t t = sv;
    sv = cv;
    cv = t;
  }
  *sin_q15 = signed_q15(sv, (uint8_t)(quadrant & 2u));
  *cos_q15 = signed_q15(cv, (uint8_t)((quadrant ^ (quadrant >> 1)) & 1u));
}

#if FIX_AVR_ASM
/* sin_quadrant on fixed registers: the index in iL:iH (both clobbered), the
 * value out in oL:oH; r21, r23:r22 and Z are scratch, r1 must be 0. The
 * step (< 404) times the 7-bit fraction fits 16 bits; the row after the
 * last is read at 90 deg and multiplied by a zero fraction. */
#define FIX_SINQ_ASM(iL, iH, oL, oH)                                                          \
  "mov r21, " iL "\n\tlsl r21\n\tmov r21, " iH "\n\trol r21\n\t"                             \
  "ldi r30, lo8(%[tab])\n\tldi r31, hi8(%[tab])\n\t"                                         \
  "add r30, r21\n\tadc r31, __zero_reg__\n\tadd r30, r21\n\tadc r31, __zero_reg__\n\t"          \
  "lpm " oL ", Z+\n\tlpm " oH ", Z+\n\tlpm r21, Z+\n\tlpm " iH ", Z\n\t"                        \
  "sub r21, " oL "\n\tsbc " iH ", " oH "\n\tandi " iL ", 0x7F\n\t"                              \
  "mul r21, " iL "\n\tmovw r22, r0\n\tmul " iH ", " iL "\n\tadd r23, r0\n\tclr __zero_reg__\n\t" \
  "subi r22, 0xC0\n\tsbci r23, 0xFF\n\tlsl r22\n\trol r23\n\tclr r21\n\trol r21\n\t"          \
  "add " oL ", r23\n\tadc " oH ", r21\n\t"
/* +/-m (sign: bit 7 of S) for m <= 32768, 32768 saturated to 32767. */
#define FIX_SIGNQ_ASM(oL, oH, S, L)                                                           \
  "sbrs " oH ", 7\n\trjmp " L "f\n\tldi " oL ", 0xFF\n\tldi " oH ", 0x7F\n" L ":\t"                \
  "sbrs " S ", 7\n\trjmp " L "f\n\tneg " oH "\n\tneg " oL "\n\tsbc " oH ", __zero_reg__\n" L ":\t"

/* fix_sin_q15_c in assembly; the quadrant lookup is fix_sincos_q15's
 * subroutine (fix_sinq_asm: one copy of it in flash). */
int16_t fix_sin_q15(int16_t angle_bam) {
  register int16_t a __asm__("r24") = angle_bam;
  register int16_t v __asm__("r26");
  __asm__("mov r20, r25\n\tandi r25, 0x3F\n\t"
          "sbrs r20, 6\n\trjmp 1f\n\tldi r18, 0\n\tldi r19, 0x40\n\tsub r18, r24\n\tsbc r19, r25\n\t"
          "movw r24, r18\n"
          "1:\tcall fix_sinq_asm\n\t" FIX_SIGNQ_ASM("r26", "r27", "r20", "2")
          : "+d"(a), "=d"(v)
          :
          : "r0", "r18", "r19", "r20", "r21", "r22", "r23", "r30", "r31");
  return v;
}

/* fix_sincos_q15_c in assembly: both quadrant values (one copy of the
 * lookup, the subroutine fix_sinq_asm called twice: r25:r24 in, r27:r26
 * out), swapped in the odd quadrants, then signs (cos: the xor of the two
 * quadrant bits). fix_sin_q15 calls fix_sinq_asm too, hence `used` (kept
 * when only fix_sin_q15 is called) and one copy only (noinline, noclone:
 * the label is global). */
__attribute__((used, noinline, noclone)) void fix_sincos_q15(int16_t angle_bam, int16_t *sin_q15,
                                                           int16_t *cos_q15) {
  register int16_t a __asm__("r24") = angle_bam;
  register int16_t sv __asm__("r26");
  register int16_t cv __asm__("r18");
  __asm__("movw r18, r24\n\tandi r19, 0x3F\n\tmov r20, r25\n\t"
          "ldi r24, 0\n\tldi r25, 0x40\n\tsub r24, r18\n\tsbc r25, r19\n\t"
          "rcall 8f\n\tmovw r24, r18\n\tmovw r18, r26\n\trcall 8f\n\trjmp 9f\n" /* cv, then sv */
          ".global fix_sinq_asm\nfix_sinq_asm:\n8:\t" FIX_SINQ_ASM("r24", "r25", "r26", "r27") "ret\n"
          "9:\tsbrs r20, 6\n\trjmp 1f\n\tmovw r24, r26\n\tmovw r26, r18\n\tmovw r18, r24\n"
          "1:\tmov r21, r20\n\tlsl r21\n\teor r21, r20\n\t"
          FIX_SIGNQ_ASM("r26", "r27", "r20", "2") FIX_SIGNQ_ASM("r18", "r19", "r21", "3")
          : "+d"(a), "=d"(sv), "=d"(cv)
          : [tab] "i"(k_sin_q15)
          : "r0", "r20", "r21", "r22", "r23", "r30", "r31");
  *sin_q15 = sv;
  *cos_q15 = cv;
}
#else
int16_t fix_sin_q15(int16_t angle_bam) { return fix_sin_q15_c(angle_bam); }
void fix_sincos_q15(int16_t angle_bam, int16_t *sin_q15, int16_t *cos_q15) {
  fix_sincos_q15_c(angle_bam, sin_q15, cos_q15);
}
#endif

/* floor(num * 65536 / den) for 0 <= num <= den, 0 < den < 65536: restoring
 * division on 16-bit words, the carry out of the shift kept by hand. */
static uint32_t ratio_q16(uint16_t num, uint16_t den) {
  if (num >= den) return 65536u;
  uint16_t rem = num, q = 0;
  for (uint8_t i = 0; i < 16; i++) {
    uint8_t carry = (uint8_t)(rem >> 15);
    rem <<= 1;
    q <<= 1;
    if (carry || rem >= den) {
      rem -= den;
      q |= 1u;
    }
  }
  return q;
}

int16_t fix_atan2_bam(int32_t y, int32_t x) {
  uint32_t ax = x < 0 ? (uint32_t)0 - (uint32_t)x : (uint32_t)x;
  uint32_t ay = y < 0 ? (uint32_t)0 - (uint32_t)y : (uint32_t)y;
  if ((ax | ay) == 0) return 0;
  /* Scale both down together until they fit 16 bits: bytes first (cheap on
   * an 8-bit core), then bits. */
  while ((ax | ay) > 0xFFFFFFu) {
    ax >>= 8;
    ay >>= 8;
  }
  while ((ax | ay) > 0xFFFFu) {
    ax >>= 1;
    ay >>= 1;
  }
  uint8_t swapped = ay > ax;
  uint32_t t = swapped ? ratio_q16((uint16_t)ax, (uint16_t)ay) : ratio_q16((uint16_t)ay, (uint16_t)ax);
  /* Linear interpolation in the 64-segment table; t is Q16 in 0..65536. */
  uint8_t seg = (uint8_t)(t >> 10);
  uint16_t frac = (uint16_t)(t & 1023u);
  uint16_t a = k_atan_qbam[seg];
  uint32_t qbam = a;
  if (frac) qbam += (fix_umul16((uint16_t)(k_atan_qbam[seg + 1] - a), frac) + 512u) >> 10;
  if (swapped) qbam = 65536u - qbam;      /* 90 deg - atan(x / y) */
  int32_t ang = (int32_t)qbam;            /* first quadrant, quarter bam */
  if (x < 0) ang = 131072 - ang;          /* 180 deg - a */
  if (y < 0) ang = -ang;
  return (int16_t)(uint16_t)(uint32_t)((ang + 2) >> 2);
}

/* Digit-by-digit root: each step brings down two bits of v (then zeros for
 * the fractional bits); the remainder stays below 2 * root + 1. */
static uint32_t sqrt_steps(uint32_t v, uint8_t steps) {
  uint32_t rem = 0, root = 0;
  for (uint8_t i = 0; i < steps; i++) {
    rem = (rem << 2) | (v >> 30);
    v <<= 2;
    root <<= 1;
    uint32_t trial = (root << 1) | 1u;
    if (rem >= trial) {
      rem -= trial;
      root |= 1u;
    }
  }
  return root;
}

/* Called by the gait's checks in loops: -O2 keeps its 32-bit shifts byte moves. */
#if defined(__AVR__)
__attribute__((optimize("O2")))
#endif
uint16_t fix_sqrt_u32(uint32_t v) {
  uint32_t res = 0, bit = 1ul << 30;
  while (bit > v) bit >>= 2;
  while (bit) {
    if (v >= res + bit) {
      v -= res + bit;
      res = (res >> 1) + bit;
    } else {
      res >>= 1;
    }
    bit >>= 2;
  }
  return (uint16_t)res;
}

uint32_t fix_sqrt_frac_u32(uint32_t v, uint8_t frac_bits) {
  if (frac_bits > 8) {
    /* Move the extra fractional bits into v when they fit (exact). */
    uint8_t extra = (uint8_t)(frac_bits - 8);
    if (extra > 15 || (v >> (32 - 2 * extra)) != 0) return 0xFFFFFFul;
    v <<= 2 * extra;
    frac_bits = 8;
  }
  /* Skip the leading zero bit pairs: they leave root and remainder at 0. */
  uint8_t steps = (uint8_t)(16 + frac_bits);
  while (steps > frac_bits && (v >> 30) == 0) {
    v <<= 2;
    steps--;
  }
  return sqrt_steps(v, steps);
}

void fix_rsqrt_c(uint32_t v, fix_rsqrt_t *r) {
  int8_t k = 0;
  if (v == 0) v = 1;
  /* v = vn * 4^k with vn in [2^30, 2^32), in byte, nibble and bit-pair steps. */
  if (v < (1ul << 16)) { v <<= 16; k = (int8_t)(k - 8); }
  if (v < (1ul << 24)) { v <<= 8; k = (int8_t)(k - 4); }
  if (v < (1ul << 28)) { v <<= 4; k = (int8_t)(k - 2); }
  if (v < (1ul << 30)) { v <<= 2; k = (int8_t)(k - 1); }
  uint16_t u = (uint16_t)(v >> 16);
  if (((uint16_t)v & 0x8000u) && u != 0xFFFFu) u++; /* round, not truncate */
  /* Table at w = u / 2^16 in [1/4, 1), interpolated on the low byte; the
   * steps are below 256, so the product stays in 16 bits. */
  uint8_t j = (uint8_t)((uint8_t)(u >> 8) - 64u);
  uint8_t frac = (uint8_t)u;
  uint16_t g0 = k_rsqrt_q14[j], g1 = k_rsqrt_q14[j + 1];
  uint16_t gn = (uint16_t)(g0 - (uint16_t)(((uint16_t)(g0 - g1) * frac + 128u) >> 8));
  r->u16 = u;
  r->g_q14 = gn > 32767u ? 32767u : gn;
  r->k = k;
}

#if FIX_AVR_ASM
/* fix_rsqrt_c in assembly on the argument registers (v in r25..r22, k in
 * r18, g in r21:r20): the same normalisation steps, rounding and
 * interpolation (the table step is below 256, so one 8 x 8 MUL). */
void fix_rsqrt(uint32_t v, fix_rsqrt_t *r) {
  register uint32_t rv __asm__("r22") = v;
  register fix_rsqrt_t *rp __asm__("r26") = r;
  _Static_assert(offsetof(fix_rsqrt_t, u16) == 0 && offsetof(fix_rsqrt_t, g_q14) == 2 &&
                 offsetof(fix_rsqrt_t, k) == 4, "fix_rsqrt_t layout");
  __asm__ volatile(
      "clr r18\n\t"
      "cp r22, __zero_reg__\n\tcpc r23, __zero_reg__\n\tcpc r24, __zero_reg__\n\tcpc r25, __zero_reg__\n\t"
      "brne 1f\n\tinc r22\n"
      "1:\tcp r24, __zero_reg__\n\tcpc r25, __zero_reg__\n\tbrne 2f\n\t"
      "movw r24, r22\n\tclr r22\n\tclr r23\n\tsubi r18, 8\n"
      "2:\ttst r25\n\tbrne 3f\n\tmov r25, r24\n\tmov r24, r23\n\tmov r23, r22\n\tclr r22\n\tsubi r18, 4\n"
      "3:\tcpi r25, 0x10\n\tbrsh 4f\n\t"
      "lsl r22\n\trol r23\n\trol r24\n\trol r25\n\tlsl r22\n\trol r23\n\trol r24\n\trol r25\n\t"
      "lsl r22\n\trol r23\n\trol r24\n\trol r25\n\tlsl r22\n\trol r23\n\trol r24\n\trol r25\n\t"
      "subi r18, 2\n"
      "4:\tcpi r25, 0x40\n\tbrsh 5f\n\t"
      "lsl r22\n\trol r23\n\trol r24\n\trol r25\n\tlsl r22\n\trol r23\n\trol r24\n\trol r25\n\t"
      "subi r18, 1\n"
      /* u = v >> 16, rounded up when bit 15 is set (unless 0xFFFF) */
      "5:\tsbrs r23, 7\n\trjmp 6f\n\tcpi r24, 0xFF\n\tldi r19, 0xFF\n\tcpc r25, r19\n\tbreq 6f\n\t"
      "subi r24, 0xFF\n\tsbci r25, 0xFF\n"
      /* Z = &table[(u >> 8) - 64]; g = g0 - ((g0 - g1) * frac + 128 >> 8) */
      "6:\tst X+, r24\n\tst X+, r25\n\t"
      "ldi r30, lo8(%[tab])\n\tldi r31, hi8(%[tab])\n\tmov r19, r25\n\tsubi r19, 64\n\t"
      "add r30, r19\n\tadc r31, __zero_reg__\n\tadd r30, r19\n\tadc r31, __zero_reg__\n\t"
      "lpm r20, Z+\n\tlpm r21, Z+\n\tlpm r19, Z\n\tmov r22, r20\n\tsub r22, r19\n\t"
      "mul r22, r24\n\tlsl r0\n\tsbc r20, r1\n\tclr __zero_reg__\n\tsbc r21, __zero_reg__\n\t"
      /* saturate 32768 to 32767 */
      "sbrs r21, 7\n\trjmp 7f\n\tldi r20, 0xFF\n\tldi r21, 0x7F\n"
      "7:\tst X+, r20\n\tst X+, r21\n\tst X, r18"
      : "+r"(rv), "+r"(rp)
      : [tab] "i"(k_rsqrt_q14)
      : "r0", "r18", "r19", "r20", "r21", "r30", "r31", "memory");
}
#else
void fix_rsqrt(uint32_t v, fix_rsqrt_t *r) { fix_rsqrt_c(v, r); }
#endif

/* asin of u in Q15, 0 <= u (clamped to 0.75), in half bam. 16-bit only. */
static uint16_t asin_hbam(uint16_t u) {
  if (u > 24576u) u = 24576u;
  uint8_t i = (uint8_t)(u >> 8);
  uint8_t frac = (uint8_t)u;
  uint16_t a = k_asin_hbam[i];
  if (frac == 0) return a;
  /* step < 256 half bam, so step * frac < 2^16 */
  return (uint16_t)(a + (uint16_t)(((uint16_t)(k_asin_hbam[i + 1] - a) * frac + 128u) >> 8));
}

int16_t fix_angle_oct_bam_c(uint16_t small_q15, uint8_t octant) {
  /* asin of the smaller component: well conditioned (below 45 deg). */
  uint16_t a = asin_hbam(small_q15);
  if (octant & FIX_OCT_SWAP) a = (uint16_t)(32768u - a);
  a = (uint16_t)((a + 1u) >> 1); /* bam, first quadrant */
  if (octant & FIX_OCT_XNEG) a = (uint16_t)(32768u - a);
  if (octant & FIX_OCT_YNEG) a = (uint16_t)-a;
  return (int16_t)a;
}

int16_t fix_angle_scaled_bam_c(int16_t y, int16_t x, uint16_t pw, uint16_t g_q14) {
  uint16_t ay = (uint16_t)y, ax = (uint16_t)x;
  uint8_t oct = 0;
  if (y < 0) { ay = (uint16_t)-ay; oct |= FIX_OCT_YNEG; }
  if (x < 0) { ax = (uint16_t)-ax; oct |= FIX_OCT_XNEG; }
  if (ay > ax) { ay = ax; oct |= FIX_OCT_SWAP; }
  return fix_angle_oct_bam_c((uint16_t)(fix_umul16((uint16_t)(ay * pw), g_q14) >> 14), oct);
}

#if FIX_AVR_ASM
/* fix_angle_scaled_bam_c and fix_angle_oct_bam_c as one piece of assembly
 * on the argument registers: fix_angle_scaled_bam finds the octant (r26),
 * the smaller component (r25:r24), its 16-bit product with pw (r31:r30)
 * and bits 14..29 of the product with g (the top word after two left
 * shifts of bytes 1..3: byte 0 never carries), then runs on into the
 * second entry point, fix_angle_oct_bam (component r25:r24, octant r22):
 * one copy of the lookup. Naked, so no C code around it; `used` keeps it
 * (and so the second entry) when only fix_angle_oct_bam is called. In the
 * lookup the row after the last is read (and multiplied by a zero
 * fraction) instead of branching around it. */
__attribute__((naked, used, noinline)) int16_t fix_angle_scaled_bam(int16_t y, int16_t x, uint16_t pw,
                                                                     uint16_t g_q14) {
  (void)y;
  (void)x;
  (void)pw;
  (void)g_q14;
  __asm__ volatile(
      "clr r26\n\t"
      "sbrs r25, 7\n\trjmp 1f\n\tneg r25\n\tneg r24\n\tsbc r25, __zero_reg__\n\tori r26, 4\n"
      "1:\tsbrs r23, 7\n\trjmp 2f\n\tneg r23\n\tneg r22\n\tsbc r23, __zero_reg__\n\tori r26, 2\n"
      "2:\tcp r22, r24\n\tcpc r23, r25\n\tbrsh 3f\n\tmovw r24, r22\n\tori r26, 1\n"
      "3:\tmul r24, r20\n\tmovw r30, r0\n\tmul r25, r20\n\tadd r31, r0\n\tmul r24, r21\n\tadd r31, r0\n\t"
      "clr r27\n\tmul r30, r18\n\tmov r20, r1\n\tmul r31, r19\n\tmov r21, r0\n\tmov r23, r1\n\t"
      "mul r31, r18\n\tadd r20, r0\n\tadc r21, r1\n\tadc r23, r27\n\t"
      "mul r30, r19\n\tadd r20, r0\n\tadc r21, r1\n\tadc r23, r27\n\tclr __zero_reg__\n\t"
      "lsl r20\n\trol r21\n\trol r23\n\tlsl r20\n\trol r21\n\trol r23\n\t"
      "mov r24, r21\n\tmov r25, r23\n\tmov r22, r26\n"
      ".global fix_angle_oct_bam\n\t.type fix_angle_oct_bam, @function\n"
      "fix_angle_oct_bam:\n\t"
      /* clamp to 0.75, Z = &table[u >> 8], a = t0 + ((t1 - t0) * frac + 128 >> 8) */
      "cpi r24, 1\n\tldi r18, 0x60\n\tcpc r25, r18\n\tbrlo 4f\n\tldi r24, 0\n\tldi r25, 0x60\n"
      "4:\tldi r30, lo8(%[tab])\n\tldi r31, hi8(%[tab])\n\t"
      "add r30, r25\n\tadc r31, __zero_reg__\n\tadd r30, r25\n\tadc r31, __zero_reg__\n\t"
      "lpm r20, Z+\n\tlpm r21, Z+\n\tlpm r18, Z\n\tsub r18, r20\n\t"
      "mul r18, r24\n\tlsl r0\n\tadc r20, r1\n\tclr __zero_reg__\n\tadc r21, __zero_reg__\n\t"
      "movw r24, r20\n\t"
      /* octant fold; a = 32768 - a is a negation plus 0x80 in the high byte */
      "sbrs r22, 0\n\trjmp 5f\n\tneg r25\n\tneg r24\n\tsbc r25, __zero_reg__\n\tsubi r25, 0x80\n"
      "5:\tsubi r24, 0xFF\n\tsbci r25, 0xFF\n\tlsr r25\n\tror r24\n\t"
      "sbrs r22, 1\n\trjmp 6f\n\tneg r25\n\tneg r24\n\tsbc r25, __zero_reg__\n\tsubi r25, 0x80\n"
      "6:\tsbrs r22, 2\n\tret\n\tneg r25\n\tneg r24\n\tsbc r25, __zero_reg__\n\tret"
      :
      : [tab] "i"(k_asin_hbam)
      /* Every call-clobbered register, for -fipa-ra (enabled at -Os): it
       * takes a function's clobbers from its body, and this body is asm. */
      : "r0", "r18", "r19", "r20", "r21", "r22", "r23", "r24", "r25", "r26", "r27", "r30", "r31");
}
#else
int16_t fix_angle_oct_bam(uint16_t small_q15, uint8_t octant) { return fix_angle_oct_bam_c(small_q15, octant); }
int16_t fix_angle_scaled_bam(int16_t y, int16_t x, uint16_t pw, uint16_t g_q14) {
  return fix_angle_scaled_bam_c(y, x, pw, g_q14);
}
#endif

int16_t fix_angle_sc_bam(int16_t sin_q15, int16_t cos_q15) {
  uint16_t as = sin_q15 < 0 ? (uint16_t)-sin_q15 : (uint16_t)sin_q15;
  uint16_t ac = cos_q15 < 0 ? (uint16_t)-cos_q15 : (uint16_t)cos_q15;
  uint8_t oct = (uint8_t)((cos_q15 < 0 ? FIX_OCT_XNEG : 0) | (sin_q15 < 0 ? FIX_OCT_YNEG : 0));
  if (as <= ac) return fix_angle_oct_bam(as, oct);
  return fix_angle_oct_bam(ac, (uint8_t)(oct | FIX_OCT_SWAP));
}
