// Replays the fuzz seed corpus and every kept regression input through the
// same checks the libFuzzer targets make (tests/fuzz/harness_*.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../fuzz/harness_dxl_parser.h"
#include "../fuzz/harness_dxl_txn.h"
#include "../fuzz/harness_vax12.h"

namespace fs = std::filesystem;

// CMake passes the checkout; other runners (pio test) start in it.
#ifndef HEXAPOD_ROOT
#define HEXAPOD_ROOT "."
#endif

namespace {

std::vector<fs::path> inputs(const std::string &target) {
    std::vector<fs::path> files;
    for (const char *dir : {"tests/fuzz/corpus/", "tests/fuzz/regressions/"}) {
        fs::path d = fs::path(HEXAPOD_ROOT) / (std::string(dir) + target);
        if (!fs::is_directory(d)) continue;
        for (const auto &e : fs::directory_iterator(d))
            if (e.is_regular_file()) files.push_back(e.path());
    }
    return files;
}

std::vector<uint8_t> slurp(const fs::path &p) {
    std::ifstream f(p, std::ios::binary);
    return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

TEST(FuzzRegressions, StatusParser) {
    auto files = inputs("dxl_parser");
    ASSERT_FALSE(files.empty()) << "seed corpus missing";
    for (const auto &p : files) {
        auto b = slurp(p);
        EXPECT_EQ(harness_dxl_parser(b.data(), b.size()), 0) << p;
    }
}

TEST(FuzzRegressions, VirtualServo) {
    auto files = inputs("vax12");
    ASSERT_FALSE(files.empty()) << "seed corpus missing";
    for (const auto &p : files) {
        auto b = slurp(p);
        EXPECT_EQ(harness_vax12(b.data(), b.size()), 0) << p;
    }
}

TEST(FuzzRegressions, DriverTransaction) {
    auto files = inputs("dxl_txn");
    ASSERT_FALSE(files.empty()) << "seed corpus missing";
    for (const auto &p : files) {
        auto b = slurp(p);
        EXPECT_EQ(harness_dxl_txn(b.data(), b.size()), 0) << p;
    }
    hal_native_reset();
}

TEST(FuzzRegressions, HarnessChecksCanFail) {
    // A status hidden in the bytes is found, a near miss is not.
    const uint8_t ok[] = {0x00, 0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x02, 0xF8};
    const uint8_t want[2] = {0x00, 0x02}, other[2] = {0x01, 0x02};
    EXPECT_TRUE(harness_has_status(ok, sizeof ok, 1, want, 2));
    EXPECT_FALSE(harness_has_status(ok, sizeof ok, 1, other, 2));
    EXPECT_FALSE(harness_has_status(ok, sizeof ok, 2, want, 2));
    // The table check is what catches a servo that accepted a bad write: a
    // table with ID 254 must be reported.
    vax12_t s;
    vax12_init(&s, 1, 0);
    EXPECT_EQ(harness_vax12_table_ok(&s), 0);
    s.table[3] = 254;
    EXPECT_NE(harness_vax12_table_ok(&s), 0);
}

}  // namespace
