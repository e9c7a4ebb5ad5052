// Swing quintics in fixed point (firmware/core/quintic.c) against the exact
// polynomials of quintic.h, boundary conditions and range checks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "quintic.h"

namespace {

double poly(const double c[6], double u) {
  double r = 0;
  for (int k = 5; k >= 0; k--) r = r * u + c[k];
  return r;
}

const double P[6] = {0, 0, 0, 640 / 96.0, -800 / 96.0, 256 / 96.0};
const double Q[6] = {0, 0, 0, -200 / 96.0, 310 / 96.0, -110 / 96.0};
const double V[6] = {0, 48 / 96.0, 0, -172 / 96.0, 173 / 96.0, -49 / 96.0};
const double W[6] = {0, 0, 0, 52 / 96.0, -83 / 96.0, 31 / 96.0};

double exact(const quintic_joint_t &j, double s) {
  double dm = j.dm_bam, d1 = j.d1_bam, v0 = j.v0_bam, v1 = j.v1_bam;
  if (s <= 0.5) {
    double u = 2 * s;
    return j.a0_bam + dm * poly(P, u) + d1 * poly(Q, u) + v0 * poly(V, u) + v1 * poly(W, u);
  }
  double w = 2 - 2 * s;
  return j.a0_bam + d1 + (dm - d1) * poly(P, w) - d1 * poly(Q, w) - v0 * poly(W, w) - v1 * poly(V, w);
}

quintic_joint_t random_joint(std::mt19937 &rng) {
  std::uniform_int_distribution<int> a(-12000, 12000), d(-6000, 6000), v(-6000, 6000);
  quintic_joint_t j;
  int a0 = a(rng);
  EXPECT_TRUE(quintic_joint_make((int16_t)a0, (int16_t)(a0 + d(rng)), (int16_t)(a0 + d(rng)),
                                 (int16_t)v(rng), (int16_t)v(rng), &j));
  return j;
}

}  // namespace

TEST(Quintic, PassesExactlyThroughLiftOffApexAndTouchDown) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 2000; trial++) {
    quintic_joint_t j = random_joint(rng);
    uint16_t n = (uint16_t)(2 * (2 + trial % 400));  // even: a frame at the apex
    int32_t inv = quintic_inv_q24(n);
    EXPECT_EQ(quintic_eval(&j, 0, n, inv), j.a0_bam);
    EXPECT_EQ(quintic_eval(&j, n / 2, n, inv), (int16_t)(j.a0_bam + j.dm_bam));
    EXPECT_EQ(quintic_eval(&j, n, n, inv), (int16_t)(j.a0_bam + j.d1_bam));
  }
}

TEST(Quintic, FollowsTheExactPolynomialsWithinTwoBam) {
  std::mt19937 rng(2);
  double worst = 0;
  for (int trial = 0; trial < 300; trial++) {
    quintic_joint_t j = random_joint(rng);
    uint16_t n = (uint16_t)(5 + trial * 7);
    int32_t inv = quintic_inv_q24(n);
    for (uint16_t k = 0; k <= n; k++) {
      double e = std::fabs(quintic_eval(&j, k, n, inv) - exact(j, (double)k / n));
      worst = std::max(worst, e);
    }
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_GT(worst, 0.0);  // it is fixed point: the comparison is not with itself
}

TEST(Quintic, StartsAndEndsWithTheGivenRates) {
  // One frame into the swing the angle has moved by v0 / n (to first order).
  quintic_joint_t j;
  ASSERT_TRUE(quintic_joint_make(1000, 3000, 1500, -2000, 1200, &j));
  const uint16_t n = 2000;
  int32_t inv = quintic_inv_q24(n);
  for (uint16_t k : {1, 2, 4}) {
    EXPECT_NEAR(quintic_eval(&j, k, n, inv) - 1000, -2000.0 * k / n, 1.0) << k;
    EXPECT_NEAR(quintic_eval(&j, (uint16_t)(n - k), n, inv) - 1500, -1200.0 * k / n, 1.0) << k;
  }
}

TEST(Quintic, ThreeJointsShareOneWeightEvaluation) {
  std::mt19937 rng(3);
  quintic_joint_t j[3] = {random_joint(rng), random_joint(rng), random_joint(rng)};
  int32_t inv = quintic_inv_q24(37);
  for (uint16_t k = 0; k <= 37; k++) {
    int16_t out[3];
    quintic_eval3(j, k, 37, inv, out);
    for (int i = 0; i < 3; i++) EXPECT_EQ(out[i], quintic_eval(&j[i], k, 37, inv));
  }
}

TEST(Quintic, RefusesDataThatWouldOverflowAndLeavesTheOutputAlone) {
  quintic_joint_t j = {7, 7, 7, 7, 7};
  EXPECT_FALSE(quintic_joint_make(-20000, 20000, 0, 0, 0, &j));  // dm = 40000
  EXPECT_FALSE(quintic_joint_make(0, 16000, -16000, 0, 0, &j));  // dm - d1 = 32000
  EXPECT_FALSE(quintic_joint_make(0, 0, 0, 0, -16384, &j));
  EXPECT_EQ(j.a0_bam, 7);
  EXPECT_EQ(j.v1_bam, 7);
  EXPECT_TRUE(quintic_joint_make(0, 16383, 0, 16383, -16383, &j));
}

TEST(Quintic, SmoothstepRestToRest) {
  EXPECT_EQ(quintic_smoothstep_q15(0), 0);
  EXPECT_EQ(quintic_smoothstep_q15(32768), 32768);
  EXPECT_NEAR(quintic_smoothstep_q15(16384), 16384, 2);
  int32_t prev = -1;
  for (uint32_t u = 0; u <= 32768; u += 256) {
    int32_t v = quintic_smoothstep_q15((uint16_t)u);
    EXPECT_GE(v, prev);
    double x = u / 32768.0;
    EXPECT_NEAR(v / 32768.0, x * x * x * (10 - 15 * x + 6 * x * x), 3e-4);
    prev = v;
  }
}
