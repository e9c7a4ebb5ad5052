// main() for `pio test -e native` only. PlatformIO's GoogleTest runner wants
// the test application to bring its own main; CMake links GTest::gtest_main
// instead and globs only test_*.cpp, so it never compiles this file.
#include <gtest/gtest.h>

int main(int argc, char **argv) {
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
