// The gait engine (firmware/core/gait*.c): checks before moving, start and
// stop, phase events, support feet still in the world, continuity through
// changes, ticks.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "gait.h"
#include "kin.h"
#include "robot_config.h"
extern "C" {
#include "gait_internal.h"
}

namespace {

constexpr double kBamDeg = 360.0 / 65536.0;

struct Frame {
  kin_joints_bam_t q[KIN_NUM_LEGS];
  kin_vec_q4mm_t feet[KIN_NUM_LEGS];
  gait_events_t ev;
};

std::vector<Frame> run(int max_frames, int stop_at = -1) {
  std::vector<Frame> out;
  for (int k = 1; k <= max_frames; k++) {
    if (k == stop_at) EXPECT_EQ(gait_request_stop(), GAIT_OK);
    Frame f;
    gait_status_t st = gait_frame_joints(f.q, &f.ev);
    EXPECT_EQ(st, GAIT_OK) << "frame " << k;
    if (st != GAIT_OK) break;
    gait_feet_body(f.feet);
    out.push_back(f);
    if (f.ev.stopped) break;
  }
  return out;
}

gait_params_t params(uint8_t type, double heading_deg = 0, double turn_deg = 0) {
  gait_params_t p;
  gait_defaults(&p);
  p.type = type;
  p.heading_bam = (int16_t)std::lround(heading_deg / kBamDeg);
  p.turn_bam = (int16_t)std::lround(turn_deg / kBamDeg);
  return p;
}

kin_joints_bam_t stance_joints(uint8_t leg) {
  kin_vec_q4mm_t n, f;
  kin_joints_bam_t q;
  kin_stance_foot_body(leg, KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &n);
  kin_pose_t id;
  kin_pose_identity(&id);
  kin_body_to_leg(&id, leg, &n, &f);
  EXPECT_EQ(kin_leg_ik(&f, &q), KIN_OK);
  return q;
}

double max_joint_step_deg(const std::vector<Frame> &fr) {
  double worst = 0;
  for (size_t k = 1; k < fr.size(); k++)
    for (int i = 0; i < KIN_NUM_LEGS; i++) {
      const int16_t *a = &fr[k].q[i].t1, *b = &fr[k - 1].q[i].t1;
      for (int j = 0; j < 3; j++) worst = std::max(worst, std::fabs((a[j] - b[j]) * kBamDeg));
    }
  return worst;
}

// Largest change of the per-frame joint step (a velocity jump), in degrees.
double max_rate_change_deg(const std::vector<Frame> &fr) {
  double worst = 0;
  for (size_t k = 2; k < fr.size(); k++)
    for (int i = 0; i < KIN_NUM_LEGS; i++) {
      const int16_t *a = &fr[k].q[i].t1, *b = &fr[k - 1].q[i].t1, *c = &fr[k - 2].q[i].t1;
      for (int j = 0; j < 3; j++) worst = std::max(worst, std::fabs((a[j] - 2 * b[j] + c[j]) * kBamDeg));
    }
  return worst;
}

class Gait : public ::testing::Test {
 protected:
  void TearDown() override { gait_halt(); }
};

}  // namespace

TEST_F(Gait, DefaultsComeFromTheRobotDescriptionAndPassTheCheck) {
  gait_params_t p;
  gait_defaults(&p);
  EXPECT_EQ(p.step_length_q4mm, KIN_MM_TO_Q4(ROBOT_GAIT_STEP_LENGTH_MM));
  EXPECT_EQ(p.period_ms, (uint16_t)std::lround(ROBOT_GAIT_PERIOD_S * 1000));
  EXPECT_EQ(p.frame_hz, ROBOT_GAIT_FRAME_RATE_HZ);
  for (uint8_t t = 0; t < GAIT_NUM_TYPES; t++) {
    int16_t margin = -1;
    gait_params_t pt = params(t);
    EXPECT_EQ(gait_check(&pt, &margin), GAIT_OK) << int(t);
    EXPECT_GT(margin, 0);
  }
}

TEST_F(Gait, BadParametersAreRefusedBeforeAnythingMoves) {
  struct Case {
    void (*edit)(gait_params_t *);
    gait_status_t want;
  } cases[] = {
      {[](gait_params_t *p) { p->type = 3; }, GAIT_ERR_BAD_PARAM},
      {[](gait_params_t *p) { p->frame_hz = 0; }, GAIT_ERR_BAD_PARAM},
      {[](gait_params_t *p) { p->frame_hz = ROBOT_GAIT_MAX_FRAME_RATE_HZ + 1; }, GAIT_ERR_BAD_PARAM},
      {[](gait_params_t *p) { p->period_ms = 100; }, GAIT_ERR_BAD_PARAM},
      {[](gait_params_t *p) { p->step_length_q4mm = -16; }, GAIT_ERR_BAD_PARAM},
      {[](gait_params_t *p) { p->step_height_q4mm = 0; }, GAIT_ERR_BAD_PARAM},
      {[](gait_params_t *p) { p->turn_bam = 20000; }, GAIT_ERR_BAD_PARAM},
      {[](gait_params_t *p) { p->step_length_q4mm = KIN_MM_TO_Q4(400.0); }, GAIT_ERR_UNREACHABLE},
      {[](gait_params_t *p) { p->body_height_q4mm = KIN_MM_TO_Q4(260.0); }, GAIT_ERR_UNREACHABLE},
  };
  for (auto &c : cases) {
    gait_params_t p = params(GAIT_TRIPOD);
    c.edit(&p);
    EXPECT_EQ(gait_check(&p, nullptr), c.want);
    EXPECT_EQ(gait_start(&p), c.want);
    EXPECT_FALSE(gait_walking());
    uint16_t ticks[18] = {0};
    EXPECT_EQ(gait_frame(ticks, nullptr), GAIT_ERR_STATE);
    for (uint16_t t : ticks) EXPECT_EQ(t, 0);
  }
  EXPECT_STRNE(gait_status_text(GAIT_ERR_UNSTABLE), gait_status_text(GAIT_ERR_UNREACHABLE));
}

TEST_F(Gait, SupportMarginOfAPolygon) {
  kin_vec_q4mm_t feet[KIN_NUM_LEGS] = {};
  // A square of side 200 mm centred on the body: 100 mm margin.
  feet[0] = {1600, 1600, 0};
  feet[2] = {-1600, 1600, 0};
  feet[3] = {-1600, -1600, 0};
  feet[5] = {1600, -1600, 0};
  EXPECT_NEAR(gait_support_margin_q4mm(feet, 0x2D), 1600, 1);
  // Moved 150 mm forward the body centre is 50 mm outside.
  for (auto &f : feet) f.x = (int16_t)(f.x + 2400);
  EXPECT_NEAR(gait_support_margin_q4mm(feet, 0x2D), -800, 1);
  EXPECT_EQ(gait_support_margin_q4mm(feet, 0x05), INT16_MIN);  // two feet: no polygon
}

TEST_F(Gait, TripodStartsFromTheStanceAlternatesAndStopsIntoIt) {
  gait_params_t p = params(GAIT_TRIPOD);
  ASSERT_EQ(gait_start(&p), GAIT_OK);
  EXPECT_TRUE(gait_walking());
  std::vector<Frame> fr = run(2000, 301);
  ASSERT_FALSE(fr.empty());
  EXPECT_TRUE(fr.back().ev.stopped);
  EXPECT_FALSE(gait_walking());
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    kin_joints_bam_t s = stance_joints(i);
    // First and last frames are the stance (start and stop without a jump).
    EXPECT_NEAR(fr.front().q[i].t2, s.t2, 1);
    EXPECT_EQ(fr.back().q[i].t1, s.t1);
    EXPECT_EQ(fr.back().q[i].t2, s.t2);
    EXPECT_EQ(fr.back().q[i].t3, s.t3);
  }
  std::vector<uint8_t> masks;
  for (auto &f : fr)
    if (f.ev.phase_changed) masks.push_back(f.ev.support_mask);
  ASSERT_GE(masks.size(), 6u);
  for (size_t i = 0; i + 1 < masks.size(); i++) {
    EXPECT_TRUE(masks[i] == 0x15 || masks[i] == 0x2A) << int(masks[i]);
    EXPECT_NE(masks[i], masks[i + 1]);  // tripods 1-3-5 and 2-4-6 take turns
  }
  EXPECT_EQ(fr.back().ev.step, masks.size());
}

TEST_F(Gait, SupportFeetStayStillInTheWorld) {
  // Integrate the body pose with the nominal motion and look at every
  // support phase of every leg: within 0.5 mm for each gait, heading, turn.
  const double headings[] = {0, 60, 180, -100};
  const double turns[] = {0, 25, -40};
  static_assert(sizeof(turns) > 0, "");
  for (uint8_t type = 0; type < GAIT_NUM_TYPES; type++)
    for (double h : headings)
      for (double tr : turns) {
        gait_params_t p = params(type, h, tr);
        ASSERT_EQ(gait_start(&p), GAIT_OK);
        std::vector<Frame> fr = run(3 * 100 + 50);
        gait_halt();
        double x = 0, y = 0, psi = 0, worst = 0;
        double wx[KIN_NUM_LEGS], wy[KIN_NUM_LEGS];
        bool on[KIN_NUM_LEGS] = {};
        uint16_t fps = gait_frames_per_step();
        uint8_t n = gait_steps_per_cycle(type);
        uint8_t sw = type == GAIT_RIPPLE ? 2 : 1;
        double per = p.step_length_q4mm / 16.0 / (fps * (n - sw));
        double dpsi = p.turn_bam * kBamDeg * M_PI / 180.0 / (fps * n);
        double hd = p.heading_bam * kBamDeg * M_PI / 180.0;
        for (size_t k = 0; k < fr.size(); k++) {
          int frame = (int)k + 1;
          // The start ramps the speed over one cycle from the first lift-off.
          double k0 = GAIT_START_FRAMES + 1.0;
          double f = std::min(1.0, std::max(0.0, (frame - k0) / (fps * n)));
          double dx = per * f * std::cos(hd), dy = per * f * std::sin(hd);
          x += std::cos(psi) * dx - std::sin(psi) * dy;
          y += std::sin(psi) * dx + std::cos(psi) * dy;
          psi += dpsi * f;
          for (int i = 0; i < KIN_NUM_LEGS; i++) {
            bool sup = fr[k].ev.support_mask & (1u << i);
            double bx = fr[k].feet[i].x / 16.0, by = fr[k].feet[i].y / 16.0;
            double gx = x + std::cos(psi) * bx - std::sin(psi) * by;
            double gy = y + std::sin(psi) * bx + std::cos(psi) * by;
            if (sup && on[i]) worst = std::max(worst, std::hypot(gx - wx[i], gy - wy[i]));
            if (sup && !on[i]) {
              wx[i] = gx;
              wy[i] = gy;
            }
            on[i] = sup;
          }
        }
        EXPECT_LE(worst, 0.5) << "type " << int(type) << " heading " << h << " turn " << tr;
      }
}

TEST_F(Gait, ChangesWhileWalkingBlendWithoutJumps) {
  // Faster, sideways, turning, another gait, another, back, and a stop.
  struct Change {
    uint8_t type;
    double heading, turn, length_mm;
  } changes[] = {{GAIT_TRIPOD, 0, 0, 50},  {GAIT_TRIPOD, 30, 10, 70}, {GAIT_WAVE, 90, -20, 40},
                 {GAIT_RIPPLE, -45, 30, 50}, {GAIT_TRIPOD, 0, 0, 50}};
  auto make = [](const Change &c) {
    gait_params_t q = params(c.type, c.heading, c.turn);
    q.frame_hz = 100;
    q.step_length_q4mm = KIN_MM_TO_Q4(c.length_mm);
    return q;
  };
  // Each parameter set walked on its own, start to stop: the yardstick.
  double steady_step = 0, steady_jerk = 0;
  for (auto &c : changes) {
    gait_params_t q = make(c);
    ASSERT_EQ(gait_start(&q), GAIT_OK);
    std::vector<Frame> fr = run(3000, 450);
    ASSERT_TRUE(fr.back().ev.stopped);
    steady_step = std::max(steady_step, max_joint_step_deg(fr));
    steady_jerk = std::max(steady_jerk, max_rate_change_deg(fr));
  }
  gait_params_t q = make(changes[0]);
  ASSERT_EQ(gait_start(&q), GAIT_OK);
  std::vector<Frame> all = run(450);
  for (size_t i = 1; i < sizeof(changes) / sizeof(changes[0]); i++) {
    q = make(changes[i]);
    ASSERT_EQ(gait_set_params(&q), GAIT_OK);
    std::vector<Frame> part = run(450);
    all.insert(all.end(), part.begin(), part.end());
  }
  std::vector<Frame> stop = run(3000, 1);
  all.insert(all.end(), stop.begin(), stop.end());
  ASSERT_TRUE(all.back().ev.stopped);
  // The rate never jumps: its change from frame to frame stays within that of
  // the walks being blended. The swings of a change can be longer than
  // steady ones (legs held on the ground until the airborne ones land), so
  // the rate itself may exceed the steady one somewhat.
  EXPECT_LE(max_joint_step_deg(all), 1.5 * steady_step);
  EXPECT_LE(max_rate_change_deg(all), 1.5 * steady_jerk);
  EXPECT_GT(steady_jerk, 0.0);
}

TEST_F(Gait, SetParamsNeedsAWalkAndKeepsHeightAndRate) {
  gait_params_t p = params(GAIT_TRIPOD);
  EXPECT_EQ(gait_set_params(&p), GAIT_ERR_STATE);
  EXPECT_EQ(gait_request_stop(), GAIT_ERR_STATE);
  ASSERT_EQ(gait_start(&p), GAIT_OK);
  EXPECT_EQ(gait_start(&p), GAIT_ERR_STATE);
  gait_params_t q = p;
  q.body_height_q4mm = (int16_t)(q.body_height_q4mm + 16);
  EXPECT_EQ(gait_set_params(&q), GAIT_ERR_BAD_PARAM);
  q = p;
  q.step_length_q4mm = KIN_MM_TO_Q4(400.0);
  EXPECT_EQ(gait_set_params(&q), GAIT_ERR_UNREACHABLE);
}

TEST_F(Gait, FrameTicksAreTheJointsThroughTheServoMapping) {
  gait_params_t p = params(GAIT_RIPPLE, 30, 15);
  ASSERT_EQ(gait_start(&p), GAIT_OK);
  for (int k = 0; k < 150; k++) {
    uint16_t ticks[18];
    gait_events_t ev;
    ASSERT_EQ(gait_frame(ticks, &ev), GAIT_OK);
    kin_vec_q4mm_t feet[KIN_NUM_LEGS];
    gait_feet_body(feet);
    for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
      kin_joints_bam_t back;
      kin_ticks_to_joints(i, &ticks[3 * i], &back);
      kin_joints_bam_t q;
      kin_vec_q4mm_t leg;
      kin_pose_t id;
      kin_pose_identity(&id);
      kin_body_to_leg(&id, i, &feet[i], &leg);
      ASSERT_EQ(kin_leg_ik(&leg, &q), KIN_OK);
      // One tick is 0.293 degrees: ticks back to joints land within a tick.
      EXPECT_NEAR(back.t2 * kBamDeg, q.t2 * kBamDeg, 0.35);
      EXPECT_NEAR(back.t1 * kBamDeg, q.t1 * kBamDeg, 0.35);
      for (int j = 0; j < 3; j++) EXPECT_LE(ticks[3 * i + j], 1023);
    }
  }
  gait_halt();
  uint16_t t[18];
  EXPECT_EQ(gait_frame(t, nullptr), GAIT_ERR_STATE);
}

// gait_start_begin starts from a zeroed state: the cached body motion is
// zero (the body's motion until the first lift-offs) and its cached rotation
// the all-zero one, which must be what gait_rot_make gives for no turn.
TEST_F(Gait, RotationOfNoTurnIsAllZero) {
  gait_rot_t r = {123, 456};
  gait_rot_make(0, &r);
  EXPECT_EQ(r.s_q20, 0);
  EXPECT_EQ(r.cm1_q20, 0);
}
