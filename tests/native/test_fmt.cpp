#include <gtest/gtest.h>

#include <climits>
#include <string>

extern "C" {
#include "fmt.h"
}

static std::string I(int32_t v) { char b[16]; uint8_t n = fmt_i32(b, v); EXPECT_EQ(n, std::string(b).size()); return b; }
static std::string F(int32_t v, uint8_t d) { char b[16]; uint8_t n = fmt_fixed(b, v, d); EXPECT_EQ(n, std::string(b).size()); return b; }

TEST(Fmt, Integers) {
    EXPECT_EQ(I(0), "0");
    EXPECT_EQ(I(7), "7");
    EXPECT_EQ(I(-42), "-42");
    EXPECT_EQ(I(INT32_MAX), "2147483647");
    EXPECT_EQ(I(INT32_MIN), "-2147483648");
}

TEST(Fmt, FixedPoint) {
    EXPECT_EQ(F(-1234, 2), "-12.34");
    EXPECT_EQ(F(5, 2), "0.05");
    EXPECT_EQ(F(-5, 3), "-0.005");
    EXPECT_EQ(F(100, 2), "1.00");
    EXPECT_EQ(F(0, 1), "0.0");
    EXPECT_EQ(F(42, 0), "42");
}
