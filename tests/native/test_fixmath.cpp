// Accuracy of the fixed-point primitives against <cmath>, over their whole
// domain where that is cheap (every bam angle) and random samples elsewhere.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

extern "C" {
#include "fixmath.h"
}

static const double kPi = 3.14159265358979323846;
static double bam_to_rad(double b) { return b * 2.0 * kPi / 65536.0; }
static double wrap_bam(double d) { return std::remainder(d, 65536.0); }

TEST(FixMath, SinCosEveryAngleWithinTwoUnits) {
  int worst = 0;
  for (int32_t a = -32768; a <= 32767; a++) {
    double ang = bam_to_rad(a);
    int es = std::abs(fix_sin_q15((int16_t)a) - (int)std::lround(std::fmin(32767.0, std::fmax(-32767.0, 32768.0 * std::sin(ang)))));
    int ec = std::abs(fix_cos_q15((int16_t)a) - (int)std::lround(std::fmin(32767.0, std::fmax(-32767.0, 32768.0 * std::cos(ang)))));
    worst = std::max(worst, std::max(es, ec));
  }
  EXPECT_LE(worst, 2);
  EXPECT_EQ(fix_sin_q15(0), 0);
  EXPECT_EQ(fix_cos_q15(0), 32767);  // +1.0 saturates
  EXPECT_EQ(fix_sin_q15(-16384), -32767);
}

TEST(FixMath, Atan2WithinAQuarterBamOverOne) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int32_t> any(INT32_MIN, INT32_MAX);
  std::uniform_int_distribution<int32_t> small(-300, 300);
  double worst = 0;
  for (int i = 0; i < 200000; i++) {
    int32_t y = (i & 1) ? any(rng) : small(rng), x = (i & 1) ? any(rng) : small(rng);
    if (x == 0 && y == 0) continue;
    double ref = std::atan2((double)y, (double)x) * 65536.0 / (2.0 * kPi);
    worst = std::max(worst, std::fabs(wrap_bam(fix_atan2_bam(y, x) - ref)));
  }
  EXPECT_LE(worst, 1.25);
  EXPECT_EQ(fix_atan2_bam(0, 0), 0);
  EXPECT_EQ(fix_atan2_bam(0, 5), 0);
  EXPECT_EQ(fix_atan2_bam(5, 0), 16384);
  EXPECT_EQ(fix_atan2_bam(-5, 0), -16384);
  EXPECT_EQ((uint16_t)fix_atan2_bam(0, -5), 32768u);
  EXPECT_EQ(fix_atan2_bam(INT32_MIN, INT32_MIN), -24576);
}

TEST(FixMath, SqrtIsExactFloor) {
  std::mt19937 rng(3);
  for (int i = 0; i < 200000; i++) {
    uint32_t v = rng();
    if (i < 1000) v = (uint32_t)i;
    uint64_t r = fix_sqrt_u32(v);
    EXPECT_LE(r * r, v);
    EXPECT_GT((r + 1) * (r + 1), v);
  }
  EXPECT_EQ(fix_sqrt_u32(UINT32_MAX), 65535u);
}

TEST(FixMath, SqrtFracIsExactFloor) {
  std::mt19937 rng(5);
  for (int i = 0; i < 50000; i++) {
    uint8_t f = (uint8_t)(i % 9);
    uint32_t v = rng();
    uint64_t r = fix_sqrt_frac_u32(v, f);
    unsigned __int128 scaled = (unsigned __int128)v << (2 * f);
    ASSERT_LE((unsigned __int128)r * r, scaled) << v << " " << (int)f;
    ASSERT_GT((unsigned __int128)(r + 1) * (r + 1), scaled) << v << " " << (int)f;
  }
  EXPECT_EQ(fix_sqrt_frac_u32(2, 12), 5792u);  // sqrt(2) * 4096, via the frac > 8 path
  EXPECT_EQ(fix_sqrt_frac_u32(UINT32_MAX, 12), 0xFFFFFFu);  // would not fit: saturates
}

TEST(FixMath, RsqrtRelativeError) {
  std::mt19937 rng(11);
  double worst = 0;
  for (int i = 0; i < 200000; i++) {
    uint32_t v = rng() >> (i % 32);
    if (v == 0) v = 1;
    fix_rsqrt_t r;
    fix_rsqrt(v, &r);
    ASSERT_GE(r.u16, 16384u);
    ASSERT_LE(r.k, 0);
    double got = r.g_q14 * std::ldexp(1.0, -(30 + r.k));
    worst = std::max(worst, std::fabs(got * std::sqrt((double)v) - 1.0));
    double sq = (double)r.u16 * r.g_q14 * std::ldexp(1.0, r.k - 14);
    ASSERT_NEAR(sq / std::sqrt((double)v), 1.0, 1e-4);
  }
  EXPECT_LE(worst, 7e-5);
}

TEST(FixMath, AngleOfUnitVectorWithinOneBam) {
  double worst = 0;
  for (int32_t a = -32768; a <= 32767; a += 3) {
    double ang = bam_to_rad(a);
    int16_t s = (int16_t)std::lround(32767.0 * std::sin(ang));
    int16_t c = (int16_t)std::lround(32767.0 * std::cos(ang));
    worst = std::max(worst, std::fabs(wrap_bam((double)fix_angle_sc_bam(s, c) - a)));
  }
  EXPECT_LE(worst, 1.0);
}

// The IK's angle step: a vector (Q6 mm) and the fix_rsqrt of its square,
// with pw = 2^(-k - 1) as kin.c uses it, against atan2.
TEST(FixMath, ScaledAngleWithinTwoBam) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<int32_t> c(-16000, 16000);
  double worst = 0;
  for (int i = 0; i < 200000; i++) {
    int32_t x = c(rng), y = c(rng);
    if (i & 1) { x /= 37; y /= 37; }  // short vectors: large normalisers
    if (x == 0 && y == 0) continue;
    fix_rsqrt_t rs;
    fix_rsqrt((uint32_t)(x * x + y * y), &rs);
    ASSERT_LE(rs.k, -1);
    uint16_t pw = (uint16_t)(1u << (-rs.k - 1));
    int16_t a = fix_angle_scaled_bam((int16_t)y, (int16_t)x, pw, rs.g_q14);
    EXPECT_EQ(a, fix_angle_scaled_bam_c((int16_t)y, (int16_t)x, pw, rs.g_q14));
    double ref = std::atan2((double)y, (double)x) * 65536.0 / (2.0 * kPi);
    worst = std::max(worst, std::fabs(wrap_bam(a - ref)));
  }
  EXPECT_LE(worst, 2.0);  // measured 1.47
}

TEST(FixMath, ShiftsMatchTheOperator) {
  std::mt19937 rng(13);
  for (int i = 0; i < 10000; i++) {
    int32_t v = (int32_t)rng();
    uint8_t n = (uint8_t)(i % 32);
    EXPECT_EQ(fix_shr32(v, n), v >> n);
    EXPECT_EQ(fix_shr32u((uint32_t)v, n), (uint32_t)v >> n);
    int32_t w = v / 4;  // |w| < 2^30
    EXPECT_EQ(fix_rshr15(w), (int32_t)std::floor(w / 32768.0 + 0.5));
  }
}
