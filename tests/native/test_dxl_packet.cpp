// Protocol 1.0 instruction builders, byte-exact against the e-Manual examples
// quoted in shared/reference/hardware.md, and their argument checks.
#include <gtest/gtest.h>

#include <vector>

extern "C" {
#include "dxl_packet.h"
}

using Bytes = std::vector<uint8_t>;

static Bytes built(uint8_t n, const uint8_t *buf) { return Bytes(buf, buf + n); }

TEST(DxlPacket, WriteGoalPositionWorkedExample) {
    uint8_t out[32];
    const uint8_t v[2] = {0x00, 0x02};  // 512
    uint8_t n = dxl_build_write(out, sizeof out, 1, 30, v, 2);
    EXPECT_EQ(built(n, out), (Bytes{0xFF, 0xFF, 0x01, 0x05, 0x03, 0x1E, 0x00, 0x02, 0xD6}));
}

TEST(DxlPacket, WriteTorqueEnableWorkedExample) {
    uint8_t out[32];
    const uint8_t v = 1;
    uint8_t n = dxl_build_write(out, sizeof out, 1, 24, &v, 1);
    EXPECT_EQ(built(n, out), (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x03, 0x18, 0x01, 0xDE}));
}

TEST(DxlPacket, ReadPresentPositionWorkedExample) {
    uint8_t out[32];
    uint8_t n = dxl_build_read(out, sizeof out, 1, 36, 2);
    EXPECT_EQ(built(n, out), (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x24, 0x02, 0xD2}));
}

TEST(DxlPacket, SyncWriteWorkedExample) {
    uint8_t out[32];
    const uint8_t ids[2] = {1, 2};
    const uint16_t goals[2] = {0x0200, 0x03FF};
    uint8_t n = dxl_build_sync_goal(out, sizeof out, ids, goals, nullptr, 2);
    const Bytes want{0xFF, 0xFF, 0xFE, 0x0A, 0x83, 0x1E, 0x02, 0x01, 0x00, 0x02, 0x02, 0xFF, 0x03, 0x4D};
    EXPECT_EQ(built(n, out), want);
    // The generic builder gives the same bytes from raw data.
    const uint8_t data[4] = {0x00, 0x02, 0xFF, 0x03};
    uint8_t out2[32];
    uint8_t n2 = dxl_build_sync_write(out2, sizeof out2, 30, 2, ids, data, 2);
    EXPECT_EQ(built(n2, out2), want);
}

TEST(DxlPacket, PingActionResetRegWrite) {
    uint8_t out[32];
    uint8_t n = dxl_build_ping(out, sizeof out, 1);
    EXPECT_EQ(built(n, out), (Bytes{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}));
    n = dxl_build_action(out, sizeof out, DXL_BROADCAST_ID);
    EXPECT_EQ(built(n, out), (Bytes{0xFF, 0xFF, 0xFE, 0x02, 0x05, 0xFA}));
    n = dxl_build_reset(out, sizeof out, 0);
    EXPECT_EQ(built(n, out), (Bytes{0xFF, 0xFF, 0x00, 0x02, 0x06, 0xF7}));
    const uint8_t v[2] = {0x00, 0x02};
    n = dxl_build_reg_write(out, sizeof out, 1, 30, v, 2);
    // Same as the WRITE example with INST 4: checksum one lower.
    EXPECT_EQ(built(n, out), (Bytes{0xFF, 0xFF, 0x01, 0x05, 0x04, 0x1E, 0x00, 0x02, 0xD5}));
}

TEST(DxlPacket, ChecksumMatchesStatusExample) {
    // Reply to the READ example for 512: FF FF 01 04 00 00 02 F8
    const uint8_t status[] = {0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x02};
    EXPECT_EQ(dxl_checksum(status + 2, 5), 0xF8);
}

TEST(DxlPacket, EighteenGoalsAre62BytesWithSpeeds98) {
    uint8_t ids[18];
    uint16_t goals[18], speeds[18];
    for (int i = 0; i < 18; i++) {
        ids[i] = (uint8_t)(i + 1);
        goals[i] = (uint16_t)(100 + 50 * i);
        speeds[i] = (uint16_t)(10 * i);
    }
    uint8_t out[128];
    uint8_t n = dxl_build_sync_goal(out, sizeof out, ids, goals, nullptr, 18);
    EXPECT_EQ(n, 62);
    EXPECT_EQ(n, DXL_SYNC_WRITE_BYTES(2, 18));
    EXPECT_EQ(out[3], n - 4);
    EXPECT_EQ(out[n - 1], dxl_checksum(out + 2, (uint8_t)(n - 3)));
    // servo 18's entry is the last three bytes before the checksum
    EXPECT_EQ(out[n - 4], 18);
    EXPECT_EQ(out[n - 3] | out[n - 2] << 8, goals[17]);
    n = dxl_build_sync_goal(out, sizeof out, ids, goals, speeds, 18);
    EXPECT_EQ(n, 98);
    EXPECT_EQ(out[6], 4);  // data length: goal + speed
    EXPECT_EQ(out[n - 6], 18);
    EXPECT_EQ(out[n - 3] | out[n - 2] << 8, speeds[17]);
}

TEST(DxlPacket, BadArgumentsBuildNothing) {
    uint8_t out[16];
    const uint8_t v[4] = {1, 2, 3, 4};
    EXPECT_EQ(dxl_build_ping(out, sizeof out, 0xFF), 0);           // no ID 255
    EXPECT_EQ(dxl_build_read(out, sizeof out, 1, 49, 2), 0);       // past the table
    EXPECT_EQ(dxl_build_read(out, sizeof out, 1, 36, 0), 0);       // nothing to read
    EXPECT_EQ(dxl_build_write(out, sizeof out, 1, 30, v, 0), 0);
    EXPECT_EQ(dxl_build_write(out, sizeof out, 1, 48, v, 4), 0);   // past the table
    EXPECT_EQ(dxl_build_write(out, 8, 1, 30, v, 2), 0);            // 9 bytes do not fit in 8
    EXPECT_EQ(dxl_build_write(out, 9, 1, 30, v, 2), 9);
    const uint8_t ids[2] = {1, 0xFE};
    const uint16_t goals[2] = {512, 512};
    uint8_t big[64];
    EXPECT_EQ(dxl_build_sync_goal(big, sizeof big, ids, goals, nullptr, 2), 0);  // broadcast ID as target
    const uint8_t ids_ok[2] = {1, 2};
    const uint16_t too_far[2] = {512, 1024};
    EXPECT_EQ(dxl_build_sync_goal(big, sizeof big, ids_ok, too_far, nullptr, 2), 0);
    EXPECT_EQ(dxl_build_sync_goal(big, 13, ids_ok, goals, nullptr, 2), 0);  // needs 14
    EXPECT_EQ(dxl_build_sync_goal(big, sizeof big, ids_ok, goals, nullptr, 0), 0);
}
