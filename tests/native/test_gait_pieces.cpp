// The gait check and start in pieces (gait_check_begin/step,
// gait_start_begin/step): what the application runs between control frames
// so that `walk` and `gait` never stall the loop.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "gait.h"
#include "kin.h"

namespace {

gait_params_t params(uint8_t type) {
  gait_params_t p;
  gait_defaults(&p);
  p.type = type;
  return p;
}

// Runs a check in pieces; returns the result, counts the pieces.
gait_status_t check_in_pieces(const gait_params_t &p, int *pieces, int16_t *margin = nullptr) {
  gait_check_begin(&p);
  gait_status_t st = GAIT_ERR_STATE;
  int n = 1;
  while (gait_check_step(&st)) {
    n++;
    if (n > 10000) break;
  }
  *pieces = n;
  if (margin) *margin = gait_check_margin_q4mm();
  return st;
}

std::vector<uint16_t> frames(int n, const gait_params_t *interleave = nullptr) {
  std::vector<uint16_t> out;
  for (int k = 0; k < n; k++) {
    uint16_t t[3 * KIN_NUM_LEGS];
    EXPECT_EQ(gait_frame(t, nullptr), GAIT_OK) << "frame " << k;
    out.insert(out.end(), t, t + 3 * KIN_NUM_LEGS);
    if (interleave) {
      // A few pieces of another check between frames, restarted when done.
      for (int j = 0; j < 5; j++) {
        gait_status_t st;
        if (!gait_check_step(&st)) gait_check_begin(interleave);
      }
    }
  }
  return out;
}

class GaitPieces : public ::testing::Test {
 protected:
  void TearDown() override { gait_halt(); }
};

}  // namespace

TEST_F(GaitPieces, CheckIsSpreadOverManyPiecesAndGivesTheWholeCheckAnswer) {
  int tripod = 0, wave = 0;
  int16_t m_pieces = 0, m_whole = -1;
  gait_params_t p = params(GAIT_TRIPOD);
  EXPECT_EQ(check_in_pieces(p, &tripod, &m_pieces), GAIT_OK);
  EXPECT_EQ(gait_check(&p, &m_whole), GAIT_OK);
  EXPECT_EQ(m_pieces, m_whole);
  EXPECT_GT(m_pieces, 0);
  // Ranges, 12 pieces per leg, stability samples: never one long call.
  EXPECT_GT(tripod, 6 * 12);
  gait_params_t w = params(GAIT_WAVE);
  EXPECT_EQ(check_in_pieces(w, &wave), GAIT_OK);
  EXPECT_GT(wave, tripod);  // six steps of stability samples instead of two
}

TEST_F(GaitPieces, RefusalsKeepTheirCodes) {
  int n = 0;
  gait_params_t p = params(GAIT_TRIPOD);
  p.period_ms = 100;  // too few frames per step: refused by the first piece
  EXPECT_EQ(check_in_pieces(p, &n), GAIT_ERR_BAD_PARAM);
  EXPECT_EQ(n, 1);
  p = params(GAIT_TRIPOD);
  p.step_length_q4mm = KIN_MM_TO_Q4(400.0);
  EXPECT_EQ(check_in_pieces(p, &n), GAIT_ERR_UNREACHABLE);
  EXPECT_EQ(gait_check(&p, nullptr), GAIT_ERR_UNREACHABLE);
  p = params(GAIT_TRIPOD);
  p.step_height_q4mm = KIN_MM_TO_Q4(100.0);  // the knee leaves its range at the apex
  gait_status_t whole = gait_check(&p, nullptr);
  EXPECT_NE(whole, GAIT_OK);
  EXPECT_EQ(check_in_pieces(p, &n), whole);
  EXPECT_GT(n, 1);
}

TEST_F(GaitPieces, StartSkipsNothingAfterAFailedOrDifferentCheck) {
  int n = 0;
  gait_params_t bad = params(GAIT_TRIPOD);
  bad.step_length_q4mm = KIN_MM_TO_Q4(400.0);
  EXPECT_EQ(check_in_pieces(bad, &n), GAIT_ERR_UNREACHABLE);
  EXPECT_EQ(gait_start(&bad), GAIT_ERR_UNREACHABLE);
  gait_params_t good = params(GAIT_TRIPOD);
  EXPECT_EQ(check_in_pieces(good, &n), GAIT_OK);
  EXPECT_EQ(gait_start(&bad), GAIT_ERR_UNREACHABLE);  // passed params were others
  EXPECT_FALSE(gait_walking());
  // A check abandoned half way by a new one: the new one's answer.
  gait_check_begin(&bad);
  gait_status_t st;
  EXPECT_TRUE(gait_check_step(&st));
  EXPECT_EQ(check_in_pieces(good, &n), GAIT_OK);
  EXPECT_EQ(gait_start(&good), GAIT_OK);
  EXPECT_TRUE(gait_walking());
}

TEST_F(GaitPieces, StartInPiecesWalksExactlyLikeStart) {
  gait_params_t p = params(GAIT_TRIPOD);
  ASSERT_EQ(gait_start(&p), GAIT_OK);
  std::vector<uint16_t> whole = frames(120);
  gait_halt();

  ASSERT_EQ(gait_start_begin(&p), GAIT_OK);
  EXPECT_FALSE(gait_walking());
  uint16_t t[3 * KIN_NUM_LEGS];
  EXPECT_EQ(gait_frame(t, nullptr), GAIT_ERR_STATE);  // nothing moves before the last piece
  int pieces = 1;
  gait_status_t st = GAIT_ERR_STATE;
  while (gait_start_step(&st)) pieces++;
  EXPECT_EQ(st, GAIT_OK);
  // Two stages for each of the three legs lifting off first, plus the last call.
  EXPECT_EQ(pieces, 2 * 3 + 1);
  EXPECT_TRUE(gait_walking());
  EXPECT_EQ(frames(120), whole);
}

TEST_F(GaitPieces, HaltAbandonsAStartInPieces) {
  gait_params_t p = params(GAIT_RIPPLE);
  ASSERT_EQ(gait_start_begin(&p), GAIT_OK);
  gait_status_t st;
  EXPECT_TRUE(gait_start_step(&st));
  gait_halt();
  EXPECT_FALSE(gait_start_step(&st));
  EXPECT_EQ(st, GAIT_ERR_STATE);
  EXPECT_FALSE(gait_walking());
  uint16_t t[3 * KIN_NUM_LEGS];
  EXPECT_EQ(gait_frame(t, nullptr), GAIT_ERR_STATE);
}

TEST_F(GaitPieces, ACheckBetweenFramesLeavesTheWalkAlone) {
  gait_params_t p = params(GAIT_TRIPOD);
  ASSERT_EQ(gait_start(&p), GAIT_OK);
  std::vector<uint16_t> plain = frames(150);
  gait_halt();
  gait_params_t other = params(GAIT_WAVE);
  other.step_length_q4mm = KIN_MM_TO_Q4(20.0);
  other.turn_bam = 2000;
  ASSERT_EQ(gait_start(&p), GAIT_OK);
  gait_check_begin(&other);
  EXPECT_EQ(frames(150, &other), plain);
}

TEST_F(GaitPieces, ChangeAfterACheckInPiecesIsTakenWhileWalking) {
  gait_params_t p = params(GAIT_TRIPOD);
  ASSERT_EQ(gait_start(&p), GAIT_OK);
  frames(30);
  gait_params_t q = params(GAIT_RIPPLE);
  int n = 0;
  ASSERT_EQ(check_in_pieces(q, &n), GAIT_OK);
  frames(10);  // frames go on between the check and the change
  EXPECT_EQ(gait_set_params(&q), GAIT_OK);
  frames(300);
  EXPECT_TRUE(gait_walking());
  // Ripple's 6 steps per cycle: the frames per step are those of the new gait.
  EXPECT_EQ(gait_frames_per_step(), (uint16_t)((q.period_ms * q.frame_hz / 1000 + 3) / 6));
}
