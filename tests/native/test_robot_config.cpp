// The generated header carries the robot description's numbers.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

extern "C" {
#include "robot_config.h"
}

TEST(RobotConfig, SixLegsEighteenUniqueServos) {
    const int ids[] = {
#define X(i, name, mx, my, yaw, c, s, id0, id1, id2, ...) id0, id1, id2,
        ROBOT_LEGS(X)
#undef X
    };
    ASSERT_EQ(sizeof ids / sizeof ids[0], (size_t)ROBOT_NUM_SERVOS);
    for (int a = 0; a < ROBOT_NUM_SERVOS; a++)
        for (int b = a + 1; b < ROBOT_NUM_SERVOS; b++) EXPECT_NE(ids[a], ids[b]);
}

TEST(RobotConfig, HeaderMatchesDescriptionFile) {
    // The femur length in the header is the one in the TOML the build used.
    std::ifstream f(HEXAPOD_ROBOT);
    ASSERT_TRUE(f.good());
    std::string line;
    double femur = -1;
    bool in_geom = false;
    while (std::getline(f, line)) {
        if (line.rfind("[", 0) == 0) in_geom = (line == "[geometry]");
        if (in_geom && line.rfind("femur_mm", 0) == 0) femur = std::stod(line.substr(line.find('=') + 1));
    }
    EXPECT_DOUBLE_EQ(femur, ROBOT_GEOMETRY_FEMUR_MM);
}
