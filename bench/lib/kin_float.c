/* kin_float.c - textbook float IK (law of cosines, acos), as the common
 * firmwares for this robot write it; only the benchmark baseline. */
#include "kin_float.h"

#include <math.h>

#include "robot_config.h"

#define L1 ((float)ROBOT_GEOMETRY_COXA_MM)
#define L2 ((float)ROBOT_GEOMETRY_FEMUR_MM)
#define L3 ((float)ROBOT_GEOMETRY_TIBIA_MM)
#define RAD(d) ((float)((d) * (M_PI / 180.0)))

int kin_float_ik(float x_mm, float y_mm, float z_mm, float out_rad[3]) {
  float t1 = atan2(y_mm, x_mm);
  float r = sqrt(x_mm * x_mm + y_mm * y_mm) - L1;
  float d2 = r * r + z_mm * z_mm;
  float d = sqrt(d2);
  if (d > L2 + L3 || d < fabs(L2 - L3)) return 1;
  float t3 = acos((d2 - L2 * L2 - L3 * L3) / (2.0f * L2 * L3));
  float t2 = atan2(z_mm, r) + acos((L2 * L2 + d2 - L3 * L3) / (2.0f * L2 * d));
  if (t1 < RAD(ROBOT_JOINTS_COXA_MIN_DEG) || t1 > RAD(ROBOT_JOINTS_COXA_MAX_DEG) ||
      t2 < RAD(ROBOT_JOINTS_FEMUR_MIN_DEG) || t2 > RAD(ROBOT_JOINTS_FEMUR_MAX_DEG) ||
      t3 < RAD(ROBOT_JOINTS_TIBIA_MIN_DEG) || t3 > RAD(ROBOT_JOINTS_TIBIA_MAX_DEG))
    return 2;
  out_rad[0] = t1;
  out_rad[1] = t2;
  out_rad[2] = t3;
  return 0;
}
