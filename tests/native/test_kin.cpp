// Behaviour of the fixed-point kinematics (firmware/core/kin.c): round trips
// through an independent double-precision eq 2, the edge cases and every
// error class. The large property tests against the numpy reference are in
// tests/host/test_kinematics_firmware.py.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

extern "C" {
#include "fixmath.h"
#include "kin.h"
}

namespace {
const double kPi = 3.14159265358979323846;
const double L1 = ROBOT_GEOMETRY_COXA_MM, L2 = ROBOT_GEOMETRY_FEMUR_MM, L3 = ROBOT_GEOMETRY_TIBIA_MM;

double bam_deg(int16_t b) { return b * 360.0 / 65536.0; }
int16_t deg_bam(double d) { return (int16_t)std::lround(d * 65536.0 / 360.0); }
int16_t q4(double mm) { return (int16_t)std::lround(mm * 16.0); }

// Eq 2 in double: joint angles (deg) -> foot (mm).
void fk_ref(double t1, double t2, double t3, double out[3]) {
  double a1 = t1 * kPi / 180, a2 = t2 * kPi / 180, a3 = t3 * kPi / 180;
  double rho = L1 + L2 * std::cos(a2) + L3 * std::cos(a2 - a3);
  out[0] = std::cos(a1) * rho;
  out[1] = std::sin(a1) * rho;
  out[2] = L2 * std::sin(a2) + L3 * std::sin(a2 - a3);
}

double fk_error_mm(const kin_vec_q4mm_t &p, const kin_joints_bam_t &q) {
  double f[3];
  fk_ref(bam_deg(q.t1), bam_deg(q.t2), bam_deg(q.t3), f);
  return std::hypot(f[0] - p.x / 16.0, f[1] - p.y / 16.0, f[2] - p.z / 16.0);
}

const kin_joints_bam_t kSentinel = {1111, 2222, 3333};
bool untouched(const kin_joints_bam_t &q) { return q.t1 == 1111 && q.t2 == 2222 && q.t3 == 3333; }
}  // namespace

TEST(Kin, RoundTripThroughEq2OverTheJointSpace) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u1(ROBOT_JOINTS_COXA_MIN_DEG, ROBOT_JOINTS_COXA_MAX_DEG);
  std::uniform_real_distribution<double> u2(ROBOT_JOINTS_FEMUR_MIN_DEG, ROBOT_JOINTS_FEMUR_MAX_DEG);
  std::uniform_real_distribution<double> u3(ROBOT_JOINTS_TIBIA_MIN_DEG, ROBOT_JOINTS_TIBIA_MAX_DEG);
  int ok = 0, in_front = 0;
  for (int i = 0; i < 20000; i++) {
    double t[3] = {u1(rng), u2(rng), u3(rng)}, f[3];
    fk_ref(t[0], t[1], t[2], f);
    // Feet folded behind the coxa axis need t1 +/- 180 deg: a joint limit.
    double rho = L1 + L2 * std::cos(t[1] * kPi / 180) + L3 * std::cos((t[1] - t[2]) * kPi / 180);
    if (rho > 1.0) in_front++;
    kin_vec_q4mm_t p = {q4(f[0]), q4(f[1]), q4(f[2])};
    kin_joints_bam_t q = kSentinel;
    kin_status_t st = kin_leg_ik(&p, &q);
    if (st != KIN_OK) {
      // Only rounding of the target next to a limit or the boundary may do this.
      EXPECT_TRUE(untouched(q));
      continue;
    }
    ok++;
    ASSERT_LT(fk_error_mm(p, q), 0.3) << f[0] << " " << f[1] << " " << f[2];
    // (The angles of the rounded target are compared with the float64
    // reference in tests/host/test_kinematics_firmware.py.)
    kin_vec_q4mm_t back;
    kin_leg_fk(&q, &back);
    EXPECT_LE(std::abs(back.x - p.x) + std::abs(back.y - p.y) + std::abs(back.z - p.z), 4);
  }
  EXPECT_GT(ok, in_front - in_front / 200);
}

TEST(Kin, FullyStretchedLeg) {
  kin_vec_q4mm_t p = {q4(L1 + L2 + L3), 0, 0};
  kin_joints_bam_t q = kSentinel;
  ASSERT_EQ(kin_leg_ik(&p, &q), KIN_OK);
  EXPECT_EQ(q.t1, 0);
  EXPECT_EQ(q.t2, 0);
  EXPECT_EQ(q.t3, 0);
  // Stretched downwards at 30 deg: t3 = 0, t2 = -30.
  double f[3];
  fk_ref(20.0, -30.0, 0.0, f);
  kin_vec_q4mm_t p2 = {q4(f[0]), q4(f[1]), q4(f[2])};
  ASSERT_EQ(kin_leg_ik(&p2, &q), KIN_OK);
  EXPECT_LT(fk_error_mm(p2, q), 0.1);
  // Next to the singularity 1/32 mm of rounding moves t3 by up to ~2 deg.
  EXPECT_NEAR(bam_deg(q.t2), -30.0, 1.5);
  EXPECT_LT(bam_deg(q.t3), 2.5);
}

TEST(Kin, OnTheReachBoundary) {
  // Points computed exactly on |r, z| = femur + tibia, then rounded to Q4:
  // they land within 1/32 mm of the boundary, inside the tolerance or not.
  for (int a = -80; a <= 60; a += 5) {
    double ang = a * kPi / 180;
    double rho = L1 + (L2 + L3) * std::cos(ang), z = (L2 + L3) * std::sin(ang);
    kin_vec_q4mm_t p = {q4(rho * std::cos(0.3)), q4(rho * std::sin(0.3)), q4(z)};
    kin_joints_bam_t q = kSentinel;
    kin_status_t st = kin_leg_ik(&p, &q);
    if (st == KIN_OK) {
      EXPECT_LT(fk_error_mm(p, q), 0.3) << a;
      EXPECT_LT(bam_deg(q.t3), 3.0) << a;
    } else {
      EXPECT_TRUE(untouched(q));
    }
    // One millimetre further is out of reach, whatever the rounding.
    kin_vec_q4mm_t far = {q4((rho + std::cos(ang)) * std::cos(0.3)), q4((rho + std::cos(ang)) * std::sin(0.3)),
                          q4(z + std::sin(ang))};
    EXPECT_EQ(kin_leg_ik(&far, &q), KIN_OUT_OF_REACH) << a;
  }
}

TEST(Kin, FootUnderTheCoxaAxis) {
  // x = y = 0: t1 is taken as 0 and the planar problem has r = -coxa.
  kin_vec_q4mm_t p = {0, 0, q4(-150.0)};
  kin_joints_bam_t q = kSentinel;
  ASSERT_EQ(kin_leg_ik(&p, &q), KIN_OK);
  EXPECT_EQ(q.t1, 0);
  EXPECT_LT(fk_error_mm(p, q), 0.3);
}

TEST(Kin, LeftRightMirror) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> ux(60, 220), uy(-120, 120), uz(-150, 60);
  int checked = 0;
  for (int i = 0; i < 5000; i++) {
    kin_vec_q4mm_t p = {q4(ux(rng)), q4(uy(rng)), q4(uz(rng))};
    kin_vec_q4mm_t m = {p.x, (int16_t)-p.y, p.z};
    kin_joints_bam_t a, b;
    kin_status_t sa = kin_leg_ik(&p, &a), sb = kin_leg_ik(&m, &b);
    ASSERT_EQ(sa, sb);
    if (sa != KIN_OK) continue;
    checked++;
    EXPECT_LE(std::abs(a.t1 + b.t1), 1);
    EXPECT_EQ(a.t2, b.t2);
    EXPECT_EQ(a.t3, b.t3);
  }
  EXPECT_GT(checked, 1000);
}

TEST(Kin, EveryErrorClassLeavesTheOutputAlone) {
  kin_joints_bam_t q = kSentinel;
  kin_vec_q4mm_t far = {q4(L1 + L2 + L3 + 1.0), 0, 0};
  EXPECT_EQ(kin_leg_ik(&far, &q), KIN_OUT_OF_REACH);
  kin_vec_q4mm_t huge = {32767, -32768, 32767};
  EXPECT_EQ(kin_leg_ik(&huge, &q), KIN_OUT_OF_REACH);
  kin_vec_q4mm_t inner = {q4(L1 + 10.0), 0, 0};  // closer than |femur - tibia| to the femur joint
  EXPECT_EQ(kin_leg_ik(&inner, &q), KIN_OUT_OF_REACH);
  kin_vec_q4mm_t behind = {q4(-100.0), 0, q4(-60.0)};  // coxa would need 180 deg
  EXPECT_EQ(kin_leg_ik(&behind, &q), KIN_JOINT_LIMIT);
  kin_vec_q4mm_t above = {q4(L1 + 10.0), 0, q4(200.0)};  // femur beyond +100 deg
  EXPECT_EQ(kin_leg_ik(&above, &q), KIN_JOINT_LIMIT);
  EXPECT_TRUE(untouched(q));

  uint16_t ticks[3] = {7, 7, 7};
  kin_joints_bam_t over = {deg_bam(ROBOT_JOINTS_COXA_MAX_DEG + 0.1), 0, deg_bam(90)};
  EXPECT_EQ(kin_joints_check(&over), KIN_JOINT_LIMIT);
  EXPECT_EQ(kin_joints_to_ticks(0, &over, ticks), KIN_JOINT_LIMIT);
  kin_joints_bam_t fine = {0, 0, deg_bam(90)};
  EXPECT_EQ(kin_joints_to_ticks(KIN_NUM_LEGS, &fine, ticks), KIN_BAD_ARG);
  EXPECT_EQ(ticks[0], 7);
  EXPECT_EQ(ticks[2], 7);

  kin_pose_t pose;
  kin_pose_identity(&pose);
  kin_vec_q4mm_t out = {5, 5, 5};
  EXPECT_EQ(kin_body_to_leg(&pose, KIN_NUM_LEGS, &far, &out), KIN_BAD_ARG);
  EXPECT_EQ(kin_stance_foot_body(200, 0, 0, &out), KIN_BAD_ARG);
  EXPECT_EQ(out.x, 5);
}

TEST(Kin, TicksFollowTheServoMapping) {
  const int8_t dirs[6][3] = {
#define DIRS(i, n, mx, my, yaw, c, s, a, b, cc, d1, d2, d3, t1, t2, t3) {d1, d2, d3},
      ROBOT_LEGS(DIRS)
#undef DIRS
  };
  const int16_t trims[6][3] = {
#define TRIMS(i, n, mx, my, yaw, c, s, a, b, cc, d1, d2, d3, t1, t2, t3) {t1, t2, t3},
      ROBOT_LEGS(TRIMS)
#undef TRIMS
  };
  for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++) {
    kin_joints_bam_t centre = {deg_bam(ROBOT_JOINTS_COXA_ANGLE_AT_CENTRE_DEG), deg_bam(ROBOT_JOINTS_FEMUR_ANGLE_AT_CENTRE_DEG),
                               deg_bam(ROBOT_JOINTS_TIBIA_ANGLE_AT_CENTRE_DEG)};
    uint16_t t[3];
    ASSERT_EQ(kin_joints_to_ticks(leg, &centre, t), KIN_OK);
    for (int j = 0; j < 3; j++) EXPECT_EQ(t[j], ROBOT_SERVO_CENTRE_TICKS + trims[leg][j]);
    // 30 degrees more on each joint moves each servo by 30 / deg_per_tick in its direction.
    kin_joints_bam_t moved = {(int16_t)(centre.t1 + deg_bam(30)), (int16_t)(centre.t2 + deg_bam(30)),
                              (int16_t)(centre.t3 + deg_bam(30))};
    ASSERT_EQ(kin_joints_to_ticks(leg, &moved, t), KIN_OK);
    for (int j = 0; j < 3; j++)
      EXPECT_NEAR(t[j], ROBOT_SERVO_CENTRE_TICKS + trims[leg][j] + dirs[leg][j] * 30.0 / ROBOT_SERVO_DEG_PER_TICK, 0.51);
    // Ticks back to joints and again: the same ticks.
    kin_joints_bam_t back;
    kin_ticks_to_joints(leg, t, &back);
    uint16_t t2[3];
    ASSERT_EQ(kin_joints_to_ticks(leg, &back, t2), KIN_OK);
    EXPECT_EQ(0, std::memcmp(t, t2, sizeof t));
  }
}

TEST(Kin, FrameIsAllOrNothing) {
  kin_pose_t pose;
  kin_vec_q4mm_t t = {0, 0, KIN_STANCE_HEIGHT_Q4MM};
  kin_pose_prepare(&pose, &t, 0, 0, 0);
  kin_vec_q4mm_t feet[KIN_NUM_LEGS];
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++)
    ASSERT_EQ(kin_stance_foot_world(i, KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &feet[i]), KIN_OK);
  uint16_t ticks[3 * KIN_NUM_LEGS];
  uint8_t bad = 99;
  ASSERT_EQ(kin_frame(&pose, feet, ticks, &bad), KIN_OK);
  // Every leg in the stance has the same joints as the leg-frame stance foot.
  kin_vec_q4mm_t leg_foot;
  kin_stance_foot_leg(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &leg_foot);
  kin_joints_bam_t q0;
  ASSERT_EQ(kin_leg_ik(&leg_foot, &q0), KIN_OK);
  for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
    uint16_t one[3];
    ASSERT_EQ(kin_joints_to_ticks(i, &q0, one), KIN_OK);
    for (int j = 0; j < 3; j++) EXPECT_LE(std::abs((int)one[j] - (int)ticks[3 * i + j]), 1) << (int)i;
  }
  // Move one foot out of reach: error, that leg reported, no tick written.
  uint16_t before[3 * KIN_NUM_LEGS];
  std::memset(ticks, 0xAB, sizeof ticks);
  std::memcpy(before, ticks, sizeof ticks);
  feet[4].x = (int16_t)(feet[4].x * 3);
  feet[4].y = (int16_t)(feet[4].y * 3);
  EXPECT_EQ(kin_frame(&pose, feet, ticks, &bad), KIN_OUT_OF_REACH);
  EXPECT_EQ(bad, 4);
  EXPECT_EQ(0, std::memcmp(before, ticks, sizeof ticks));
  kin_joints_bam_t q[KIN_NUM_LEGS];
  std::memset(q, 0x5A, sizeof q);
  EXPECT_EQ(kin_frame_joints(&pose, feet, q, &bad), KIN_OUT_OF_REACH);
  EXPECT_EQ(q[0].t1, 0x5A5A);
}

// kin_frame converts every joint to ticks in place once all IKs succeeded
// (a tick error cannot follow, see TICKS_ALWAYS_IN_RANGE in kin.c): check
// that premise over every joint angle inside the limits, and that the
// frame's ticks are exactly those of its joints.
TEST(Kin, EveryAngleInsideTheLimitsHasATick) {
  const double lo[3] = {ROBOT_JOINTS_COXA_MIN_DEG, ROBOT_JOINTS_FEMUR_MIN_DEG, ROBOT_JOINTS_TIBIA_MIN_DEG};
  const double hi[3] = {ROBOT_JOINTS_COXA_MAX_DEG, ROBOT_JOINTS_FEMUR_MAX_DEG, ROBOT_JOINTS_TIBIA_MAX_DEG};
  for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++)
    for (int j = 0; j < 3; j++) {
      kin_joints_bam_t q = {deg_bam(0.5 * (lo[0] + hi[0])), deg_bam(0.5 * (lo[1] + hi[1])), deg_bam(0.5 * (lo[2] + hi[2]))};
      int16_t *a = j == 0 ? &q.t1 : j == 1 ? &q.t2 : &q.t3;
      int checked = 0;
      for (int32_t b = -32768; b <= 32767; b++) {
        *a = (int16_t)b;
        if (kin_joints_check(&q) != KIN_OK) continue;
        uint16_t t[3];
        ASSERT_EQ(kin_joints_to_ticks(leg, &q, t), KIN_OK) << (int)leg << " " << j << " " << b;
        checked++;
      }
      EXPECT_GT(checked, 1000);
    }
}

TEST(Kin, FrameTicksAreThoseOfItsJoints) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> off(-20 * 16, 20 * 16), tilt(-deg_bam(8), deg_bam(8));
  int ok = 0;
  for (int n = 0; n < 500; n++) {
    kin_pose_t pose;
    kin_vec_q4mm_t t = {(int16_t)off(rng), (int16_t)off(rng), (int16_t)(KIN_STANCE_HEIGHT_Q4MM + off(rng) / 2)};
    kin_pose_prepare(&pose, &t, (int16_t)tilt(rng), (int16_t)tilt(rng), (int16_t)tilt(rng));
    kin_vec_q4mm_t feet[KIN_NUM_LEGS];
    for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
      ASSERT_EQ(kin_stance_foot_world(i, KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &feet[i]), KIN_OK);
      feet[i].x = (int16_t)(feet[i].x + off(rng));
      feet[i].y = (int16_t)(feet[i].y + off(rng));
      feet[i].z = (int16_t)std::abs(off(rng));
    }
    uint16_t ticks[3 * KIN_NUM_LEGS];
    kin_joints_bam_t q[KIN_NUM_LEGS];
    uint8_t bad_a = 99, bad_b = 99;
    kin_status_t sa = kin_frame(&pose, feet, ticks, &bad_a), sb = kin_frame_joints(&pose, feet, q, &bad_b);
    ASSERT_EQ(sa, sb);
    if (sa != KIN_OK) {
      EXPECT_EQ(bad_a, bad_b);
      continue;
    }
    ok++;
    for (uint8_t i = 0; i < KIN_NUM_LEGS; i++) {
      uint16_t one[3];
      ASSERT_EQ(kin_joints_to_ticks(i, &q[i], one), KIN_OK);
      EXPECT_EQ(0, std::memcmp(one, &ticks[3 * i], sizeof one)) << (int)i;
    }
  }
  EXPECT_GT(ok, 400);
}

TEST(Kin, BodyTransformRoundTrip) {
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> ang(-deg_bam(20), deg_bam(20)), off(-30 * 16, 30 * 16), pos(-250 * 16, 250 * 16);
  for (int i = 0; i < 2000; i++) {
    kin_pose_t pose;
    kin_vec_q4mm_t t = {(int16_t)off(rng), (int16_t)off(rng), (int16_t)(KIN_STANCE_HEIGHT_Q4MM + off(rng))};
    kin_pose_prepare(&pose, &t, (int16_t)ang(rng), (int16_t)ang(rng), (int16_t)ang(rng));
    kin_vec_q4mm_t w = {(int16_t)pos(rng), (int16_t)pos(rng), (int16_t)off(rng)}, l, back;
    uint8_t leg = (uint8_t)(i % KIN_NUM_LEGS);
    ASSERT_EQ(kin_body_to_leg(&pose, leg, &w, &l), KIN_OK);
    ASSERT_EQ(kin_leg_to_body(&pose, leg, &l, &back), KIN_OK);
    EXPECT_LE(std::abs(back.x - w.x), 2);
    EXPECT_LE(std::abs(back.y - w.y), 2);
    EXPECT_LE(std::abs(back.z - w.z), 2);
  }
  // The identity pose puts the coxa joint at the leg-frame origin.
  kin_pose_t id;
  kin_pose_identity(&id);
  for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++) {
    kin_vec_q4mm_t coxa, l;
    int16_t yaw;
    ASSERT_EQ(kin_leg_mount(leg, &coxa, &yaw), KIN_OK);
    ASSERT_EQ(kin_body_to_leg(&id, leg, &coxa, &l), KIN_OK);
    EXPECT_EQ(l.x, 0);
    EXPECT_EQ(l.y, 0);
    EXPECT_EQ(l.z, 0);
  }
}
