// Posture moves (firmware/core/posture.c): targets, rest-to-rest quintic in
// joint space, duration from the joint rate, checks before anything moves.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "kin.h"
#include "posture.h"

namespace {

void stance(kin_joints_bam_t q[KIN_NUM_LEGS]) {
  ASSERT_EQ(posture_target(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, nullptr, q), POSTURE_OK);
}

class Posture : public ::testing::Test {
 protected:
  void TearDown() override { posture_cancel(); }
};

}  // namespace

TEST_F(Posture, StanceTargetIsTheIkOfTheStanceFeet) {
  kin_joints_bam_t q[KIN_NUM_LEGS];
  stance(q);
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_vec_q4mm_t leg;
    kin_stance_foot_leg(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &leg);
    kin_joints_bam_t ref;
    ASSERT_EQ(kin_leg_ik(&leg, &ref), KIN_OK);
    EXPECT_NEAR(q[i].t1, ref.t1, 2);
    EXPECT_NEAR(q[i].t2, ref.t2, 2);
    EXPECT_NEAR(q[i].t3, ref.t3, 2);
  }
}

TEST_F(Posture, PoseOffsetMovesTheBodyNotTheFeet) {
  kin_joints_bam_t q[KIN_NUM_LEGS];
  kin_pose_t pose;
  kin_vec_q4mm_t up = {0, 0, KIN_MM_TO_Q4(20.0)};
  kin_pose_prepare(&pose, &up, 0, 0, FIX_DEG_TO_BAM(10.0));
  ASSERT_EQ(posture_target(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &pose, q), POSTURE_OK);
  // FK of the result, back through the body pose, lands on the stance feet.
  kin_pose_t body;
  kin_vec_q4mm_t t = {0, 0, (int16_t)(KIN_STANCE_HEIGHT_Q4MM + up.z)};
  kin_pose_prepare(&body, &t, 0, 0, FIX_DEG_TO_BAM(10.0));
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_vec_q4mm_t leg, world, want;
    kin_leg_fk(&q[i], &leg);
    ASSERT_EQ(kin_leg_to_body(&body, i, &leg, &world), KIN_OK);
    kin_stance_foot_world(i, KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &want);
    EXPECT_NEAR(world.x, want.x, 4) << int(i);
    EXPECT_NEAR(world.y, want.y, 4) << int(i);
    EXPECT_NEAR(world.z, want.z, 4) << int(i);
  }
}

TEST_F(Posture, UnreachableTargetIsRefusedAndChangesNothing) {
  kin_joints_bam_t q[KIN_NUM_LEGS] = {};
  EXPECT_EQ(posture_target(KIN_MM_TO_Q4(400.0), KIN_STANCE_HEIGHT_Q4MM, nullptr, q), POSTURE_ERR_UNREACHABLE);
  EXPECT_EQ(posture_target(0, KIN_STANCE_HEIGHT_Q4MM, nullptr, q), POSTURE_ERR_BAD_PARAM);
  for (auto &j : q) EXPECT_EQ(j.t1 | j.t2 | j.t3, 0);
  kin_joints_bam_t bad[KIN_NUM_LEGS];
  stance(bad);
  kin_joints_bam_t ok[KIN_NUM_LEGS];
  stance(ok);
  bad[3].t1 = FIX_DEG_TO_BAM(100.0);  // beyond the coxa limit
  EXPECT_EQ(posture_start(ok, bad, POSTURE_DEFAULT_RATE_BAM_PER_S, 50), POSTURE_ERR_JOINT_LIMIT);
  EXPECT_EQ(posture_start(ok, ok, 0, 50), POSTURE_ERR_BAD_PARAM);
  EXPECT_FALSE(posture_moving());
  bool done = false;
  EXPECT_EQ(posture_frame(q, nullptr, &done), POSTURE_ERR_STATE);
}

TEST_F(Posture, LowToStandIsARestToRestMoveAtTheGivenRate) {
  // A low crouch (feet in to 130 mm, body 40 mm up) to the stance.
  kin_joints_bam_t sit[KIN_NUM_LEGS], st[KIN_NUM_LEGS];
  ASSERT_EQ(posture_target(KIN_MM_TO_Q4(130.0), KIN_MM_TO_Q4(40.0), nullptr, sit), POSTURE_OK);
  stance(st);
  const uint16_t hz = 50, rate = (uint16_t)POSTURE_DEFAULT_RATE_BAM_PER_S;
  ASSERT_EQ(posture_start(sit, st, rate, hz), POSTURE_OK);
  int32_t worst = 0;
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    const int16_t *a = &sit[i].t1, *b = &st[i].t1;
    for (int j = 0; j < 3; j++) worst = std::max(worst, std::abs(a[j] - b[j]));
  }
  uint16_t n = posture_frames_total();
  EXPECT_EQ(n, (uint16_t)((worst * hz + rate - 1) / rate));
  kin_joints_bam_t prev[KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) prev[i] = sit[i];
  bool done = false;
  double max_step = 0;
  for (uint16_t k = 1; k <= n; k++) {
    kin_joints_bam_t q[KIN_NUM_LEGS];
    uint16_t ticks[18];
    ASSERT_EQ(posture_frame(q, ticks, &done), POSTURE_OK);
    EXPECT_EQ(done, k == n);
    for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
      const int16_t *a = &q[i].t1, *p = &prev[i].t1, *from = &sit[i].t1, *to = &st[i].t1;
      for (int j = 0; j < 3; j++) {
        // Monotonic from start to target, never past it.
        EXPECT_GE((a[j] - p[j]) * (to[j] - from[j]), 0);
        max_step = std::max(max_step, (double)std::abs(a[j] - p[j]));
      }
      uint16_t t[3];
      ASSERT_EQ(kin_joints_to_ticks(i, &q[i], t), KIN_OK);
      for (int j = 0; j < 3; j++) EXPECT_EQ(ticks[3 * i + j], t[j]);
      prev[i] = q[i];
    }
  }
  EXPECT_TRUE(done);
  EXPECT_FALSE(posture_moving());
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    EXPECT_EQ(prev[i].t1, st[i].t1);
    EXPECT_EQ(prev[i].t2, st[i].t2);
    EXPECT_EQ(prev[i].t3, st[i].t3);
  }
  // Peak rate of the quintic: 1.875 times the mean (rate), plus rounding.
  EXPECT_LE(max_step, 1.875 * rate / hz + 2);
  EXPECT_GE(max_step, 1.5 * rate / hz);
}
