// The virtual AX-12A on its own: control table, access and ranges, every
// instruction, status return level, return delay timing, motion, faults.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

extern "C" {
#include "dxl_packet.h"
#include "vbus.h"
}

namespace {

using Bytes = std::vector<uint8_t>;
constexpr uint64_t kByteNs = 10000;  // 1 Mbps

struct Vax : ::testing::Test {
    vbus_t *bus = nullptr;
    uint64_t now = 0;
    uint64_t last_in = 0;        // when our last byte ended
    uint64_t first_out = 0;      // when the reply's first byte ended
    void SetUp() override {
        const uint8_t ids[2] = {1, 2};
        bus = vbus_create(ids, 2, 1000000);
        ASSERT_NE(bus, nullptr);
    }
    void TearDown() override { vbus_destroy(bus); }
    vax12_t *s1() { return vbus_servo(bus, 1); }

    // Sends a packet and returns the bytes that come back within 5 ms.
    Bytes xfer(const Bytes &pkt) {
        for (uint8_t b : pkt) {
            now += kByteNs;
            vbus_master_byte(bus, b, now);
        }
        last_in = now;
        Bytes r;
        uint64_t t;
        first_out = 0;
        while (vbus_peek_due(bus, &t) && t <= now + 5000000) {
            if (r.empty()) first_out = t;
            r.push_back((uint8_t)vbus_pop(bus));
        }
        now += 5000000;
        vbus_advance(bus, now);
        return r;
    }
    Bytes build_write(uint8_t id, uint8_t addr, Bytes data) {
        uint8_t out[64];
        uint8_t n = dxl_build_write(out, sizeof out, id, addr, data.data(), (uint8_t)data.size());
        return Bytes(out, out + n);
    }
    Bytes build_read(uint8_t id, uint8_t addr, uint8_t len) {
        uint8_t out[16];
        uint8_t n = dxl_build_read(out, sizeof out, id, addr, len);
        return Bytes(out, out + n);
    }
    // Error byte of a status reply (or -1 when there is none).
    static int err_of(const Bytes &r) { return r.size() >= 6 ? r[4] : -1; }
};

Bytes status(uint8_t id, uint8_t err, Bytes params = {}) {
    Bytes p{0xFF, 0xFF, id, (uint8_t)(params.size() + 2), err};
    for (uint8_t v : params) p.push_back(v);
    p.push_back(dxl_checksum(p.data() + 2, (uint8_t)(p.size() - 2)));
    return p;
}

TEST_F(Vax, FactoryTable) {
    vax12_t *s = s1();
    EXPECT_EQ(vax12_get_u16(s, 0), 12);
    EXPECT_EQ(vax12_get_u8(s, 3), 1);
    EXPECT_EQ(vax12_get_u8(s, 4), 1);
    EXPECT_EQ(vax12_get_u8(s, 5), 250);
    EXPECT_EQ(vax12_get_u16(s, 6), 0);
    EXPECT_EQ(vax12_get_u16(s, 8), 1023);
    EXPECT_EQ(vax12_get_u8(s, 11), 70);
    EXPECT_EQ(vax12_get_u8(s, 12), 60);
    EXPECT_EQ(vax12_get_u8(s, 13), 140);
    EXPECT_EQ(vax12_get_u16(s, 14), 1023);
    EXPECT_EQ(vax12_get_u8(s, 16), 2);
    EXPECT_EQ(vax12_get_u8(s, 17), 36);
    EXPECT_EQ(vax12_get_u8(s, 18), 36);
    EXPECT_EQ(vax12_get_u8(s, 24), 0);
    EXPECT_EQ(vax12_get_u8(s, 28), 32);
    EXPECT_EQ(vax12_get_u16(s, 34), 1023);  // copied from max torque
    EXPECT_EQ(vax12_get_u16(s, 36), 512);
    EXPECT_EQ(vax12_get_u16(s, 30), 512);   // goal = present: torque on does not jump
    EXPECT_EQ(vax12_get_u16(s, 48), 32);
}

TEST_F(Vax, ReadWorkedExampleAndReturnDelay) {
    Bytes r = xfer({0xFF, 0xFF, 0x01, 0x04, 0x02, 0x24, 0x02, 0xD2});
    EXPECT_EQ(r, (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x02, 0xF8}));
    // factory return delay 250 -> 500 us, plus ~20 us processing, plus the first byte
    EXPECT_EQ(first_out - last_in, 500000u + VAX12_PROCESS_NS + kByteNs);
    xfer(build_write(1, 5, {0}));
    r = xfer(build_read(1, 36, 2));
    EXPECT_EQ(first_out - last_in, VAX12_PROCESS_NS + kByteNs);
}

TEST_F(Vax, WriteWorkedExamples) {
    EXPECT_EQ(xfer({0xFF, 0xFF, 0x01, 0x04, 0x03, 0x18, 0x01, 0xDE}), status(1, 0));
    EXPECT_EQ(vax12_get_u8(s1(), 24), 1);
    EXPECT_EQ(xfer({0xFF, 0xFF, 0x01, 0x05, 0x03, 0x1E, 0x00, 0x02, 0xD6}), status(1, 0));
    EXPECT_EQ(vax12_get_u16(s1(), 30), 512);
}

TEST_F(Vax, AccessAndRanges) {
    // read-only: present position
    EXPECT_EQ(err_of(xfer(build_write(1, 36, {0x10, 0x00}))), 0x08);
    EXPECT_EQ(vax12_get_u16(s1(), 36), 512);
    // reserved address 10 and model number
    EXPECT_EQ(err_of(xfer(build_write(1, 10, {1}))), 0x08);
    EXPECT_EQ(err_of(xfer(build_write(1, 0, {1}))), 0x08);
    // out of range values change nothing
    EXPECT_EQ(err_of(xfer(build_write(1, 30, {0x00, 0x04}))), 0x08);  // 1024
    EXPECT_EQ(err_of(xfer(build_write(1, 16, {3}))), 0x08);
    EXPECT_EQ(err_of(xfer(build_write(1, 3, {254}))), 0x08);
    EXPECT_EQ(err_of(xfer(build_write(1, 48, {0x10, 0x00}))), 0x08);  // punch below 32
    EXPECT_EQ(vax12_get_u8(s1(), 16), 2);
    EXPECT_EQ(vax12_get_u8(s1(), 3), 1);
    // a multi-item write is all or nothing
    EXPECT_EQ(err_of(xfer(build_write(1, 24, {1, 1, 5, 5, 32, 32, 0x00, 0x05}))), 0x08);
    EXPECT_EQ(vax12_get_u8(s1(), 24), 0);
    EXPECT_EQ(err_of(xfer(build_write(1, 24, {1, 1, 5, 5, 32, 32, 0x00, 0x01}))), 0);
    EXPECT_EQ(vax12_get_u8(s1(), 26), 5);
    EXPECT_EQ(vax12_get_u16(s1(), 30), 256);
    // the high byte of a word alone is checked as the whole word
    EXPECT_EQ(err_of(xfer(build_write(1, 31, {0x04}))), 0x08);
    EXPECT_EQ(err_of(xfer(build_write(1, 31, {0x03}))), 0);
    EXPECT_EQ(vax12_get_u16(s1(), 30), 0x0300);
    // reading past the table
    uint8_t rd[] = {0xFF, 0xFF, 0x01, 0x04, 0x02, 0x30, 0x05, 0};
    rd[7] = dxl_checksum(rd + 2, 5);
    EXPECT_EQ(xfer(Bytes(rd, rd + 8)), status(1, 0x08));
}

TEST_F(Vax, AngleLimitRefusesGoal) {
    xfer(build_write(1, 6, {0x00, 0x01, 0x00, 0x03}));  // CW 256, CCW 768
    EXPECT_EQ(err_of(xfer(build_write(1, 30, {0x00, 0x00}))), 0x02);
    EXPECT_EQ(vax12_get_u16(s1(), 30), 512);
    EXPECT_EQ(err_of(xfer(build_write(1, 30, {0x00, 0x01}))), 0);
    EXPECT_EQ(vax12_get_u16(s1(), 30), 256);
}

TEST_F(Vax, LockProtectsEepromUntilPowerCycle) {
    EXPECT_EQ(err_of(xfer(build_write(1, 47, {1}))), 0);
    EXPECT_EQ(err_of(xfer(build_write(1, 5, {0}))), 0x08);
    EXPECT_EQ(err_of(xfer(build_write(1, 47, {0}))), 0x08);
    EXPECT_EQ(err_of(xfer(build_write(1, 25, {1}))), 0);  // RAM still writable
    xfer(build_write(1, 24, {1}));
    vax12_power_cycle(s1(), now);
    EXPECT_EQ(vax12_get_u8(s1(), 47), 0);
    EXPECT_EQ(vax12_get_u8(s1(), 25), 0);  // RAM back to initial
    EXPECT_EQ(vax12_get_u8(s1(), 24), 0);
    EXPECT_EQ(err_of(xfer(build_write(1, 5, {0}))), 0);
    vax12_power_cycle(s1(), now);
    EXPECT_EQ(vax12_get_u8(s1(), 5), 0);  // EEPROM kept
}

TEST_F(Vax, InstructionAndChecksumErrors) {
    EXPECT_EQ(err_of(xfer({0xFF, 0xFF, 0x01, 0x02, 0x07, 0xF5})), 0x40);  // no instruction 7
    EXPECT_EQ(err_of(xfer({0xFF, 0xFF, 0x01, 0x02, 0x05, 0xF7})), 0x40);  // ACTION, nothing registered
    EXPECT_EQ(err_of(xfer({0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFA})), 0x10);  // PING, bad checksum
    EXPECT_EQ(s1()->packets_bad, 1u);
    EXPECT_EQ(err_of(xfer({0xFF, 0xFF, 0x01, 0x03, 0x02, 0x24, 0xD5})), 0x40);  // READ needs 2 params
}

TEST_F(Vax, PingAndFramingInNoise) {
    EXPECT_EQ(xfer({0x00, 0xFF, 0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}), status(1, 0));
    EXPECT_EQ(xfer({0xFF, 0xFF, 0x02, 0x02, 0x01, 0xFA}), status(2, 0));
    // a packet to someone else is not answered and does not confuse the next
    EXPECT_TRUE(xfer({0xFF, 0xFF, 0x09, 0x04, 0x02, 0xFF, 0xFF, 0xEB}).empty());
    EXPECT_EQ(xfer({0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}), status(1, 0));
}

TEST_F(Vax, GapOver100msDropsThePacket) {
    Bytes p{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB};
    for (int i = 0; i < 3; i++) {
        now += kByteNs;
        vbus_master_byte(bus, p[i], now);
    }
    now += 150000000;  // 150 ms silence
    for (int i = 3; i < 6; i++) {
        now += kByteNs;
        vbus_master_byte(bus, p[i], now);
    }
    uint64_t t;
    EXPECT_FALSE(vbus_peek_due(bus, &t));
    EXPECT_EQ(xfer(p), status(1, 0));
}

TEST_F(Vax, StatusReturnLevelAndBroadcast) {
    xfer(build_write(1, 16, {1}));
    EXPECT_TRUE(xfer(build_write(1, 25, {1})).empty());       // write: silent at level 1
    EXPECT_EQ(vax12_get_u8(s1(), 25), 1);
    EXPECT_EQ(xfer(build_read(1, 25, 1)), status(1, 0, {1}));  // read answers
    xfer(build_write(1, 16, {0}));
    EXPECT_TRUE(xfer(build_read(1, 25, 1)).empty());
    EXPECT_EQ(xfer({0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}), status(1, 0));  // ping always
    // broadcast: both execute, none answers
    EXPECT_TRUE(xfer(build_write(0xFE, 25, {0})).empty());
    EXPECT_EQ(vax12_get_u8(s1(), 25), 0);
    EXPECT_TRUE(xfer({0xFF, 0xFF, 0xFE, 0x02, 0x01, 0xFE}).empty());  // broadcast ping
    EXPECT_EQ(vbus_collisions(bus), 0u);
}

TEST_F(Vax, RegWriteAction) {
    uint8_t out[16];
    const uint8_t one = 1;
    uint8_t n = dxl_build_reg_write(out, sizeof out, 2, 25, &one, 1);
    EXPECT_EQ(xfer(Bytes(out, out + n)), status(2, 0));
    EXPECT_EQ(vax12_get_u8(vbus_servo(bus, 2), 44), 1);
    EXPECT_EQ(vax12_get_u8(vbus_servo(bus, 2), 25), 0);
    n = dxl_build_action(out, sizeof out, 0xFE);
    EXPECT_TRUE(xfer(Bytes(out, out + n)).empty());
    EXPECT_EQ(vax12_get_u8(vbus_servo(bus, 2), 25), 1);
    EXPECT_EQ(vax12_get_u8(vbus_servo(bus, 2), 44), 0);
}

TEST_F(Vax, SyncWriteOnlyTouchesListedServos) {
    uint8_t out[32];
    const uint8_t ids[1] = {2};
    const uint16_t goal[1] = {700};
    uint8_t n = dxl_build_sync_goal(out, sizeof out, ids, goal, nullptr, 1);
    EXPECT_TRUE(xfer(Bytes(out, out + n)).empty());
    EXPECT_EQ(vax12_get_u16(vbus_servo(bus, 2), 30), 700);
    EXPECT_EQ(vax12_get_u16(s1(), 30), 512);
    // a malformed sync write (groups do not divide) is ignored
    Bytes bad{0xFF, 0xFF, 0xFE, 0x06, 0x83, 0x1E, 0x02, 0x02, 0x00, 0};
    bad[9] = dxl_checksum(bad.data() + 2, 7);
    EXPECT_TRUE(xfer(bad).empty());
    EXPECT_EQ(vax12_get_u16(vbus_servo(bus, 2), 30), 700);
}

TEST_F(Vax, ResetRestoresFactoryAndIdOne) {
    vax12_t *s2 = vbus_servo(bus, 2);
    xfer(build_write(2, 5, {10}));
    EXPECT_EQ(xfer({0xFF, 0xFF, 0x02, 0x02, 0x06, 0xF5}), status(2, 0));
    EXPECT_EQ(vax12_id(s2), 1);
    EXPECT_EQ(vax12_get_u8(s2, 5), 250);
}

TEST_F(Vax, MovesTowardGoalAtMovingSpeed) {
    vax12_t *s = s1();
    xfer(build_write(1, 5, {0}));
    xfer(build_write(1, 32, {100, 0}));  // 100 * 0.111 rpm = 227 ticks/s
    xfer(build_write(1, 30, {0x00, 0x03}));  // goal 768, torque still off
    vbus_advance(bus, now + 500000000);
    EXPECT_EQ(vax12_get_u16(s, 36), 512);  // no torque, no motion
    now += 500000000;
    xfer(build_write(1, 24, {1}));
    uint64_t t_on = last_in;  // torque came on with the last byte
    vbus_advance(bus, t_on + 500000000);
    double want = 512 + vax12_speed_ticks_per_s(100) * 0.5;
    EXPECT_NEAR(vax12_get_u16(s, 36), want, 1.0);
    EXPECT_NEAR(vax12_speed_ticks_per_s(100), 227.3, 0.1);
    EXPECT_EQ(vax12_get_u8(s, 46), 1);
    EXPECT_EQ(vax12_get_u16(s, 38), 100);
    vbus_advance(bus, t_on + 3000000000ull);
    EXPECT_EQ(vax12_get_u16(s, 36), 768);
    EXPECT_EQ(vax12_get_u8(s, 46), 0);
    EXPECT_EQ(vax12_get_u16(s, 38), 0);
    // moving back is CW: bit 10 of present speed
    now = t_on + 3000000000ull;
    xfer(build_write(1, 30, {0x00, 0x02}));
    vbus_advance(bus, now + 100000000);
    EXPECT_EQ(vax12_get_u16(s, 38), 0x400 | 100);
    // speed 0 is the maximum, ~114 rpm
    EXPECT_NEAR(vax12_speed_ticks_per_s(0), 114 * 6 * 1024 / 300.0, 0.5);
}

TEST_F(Vax, OverheatShutsDownAndReports) {
    vax12_t *s = s1();
    xfer(build_write(1, 5, {0}));
    xfer(build_write(1, 24, {1}));
    vax12_set_fault(s, VAX12_FAULT_OVERHEAT, 0, 0);
    Bytes r = xfer(build_write(1, 30, {0x00, 0x03}));
    EXPECT_EQ(err_of(r), 0x04);
    vbus_advance(bus, now + 1000000000);
    EXPECT_EQ(vax12_get_u16(s, 34), 0);   // torque limit dropped by shutdown
    EXPECT_EQ(vax12_get_u16(s, 36), 512); // so it does not move
    vax12_clear_faults(s);
    vax12_power_cycle(s, now);
    EXPECT_EQ(err_of(xfer(build_read(1, 43, 1))), 0);
}

TEST_F(Vax, VoltageOutsideLimitsSetsBit0) {
    vax12_set_voltage_dv(s1(), 145);
    EXPECT_EQ(err_of(xfer({0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB})), 0x01);
    vax12_set_voltage_dv(s1(), 120);
    EXPECT_EQ(err_of(xfer({0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB})), 0);
}

TEST_F(Vax, ReplyFaultsCountDown) {
    vax12_set_fault(s1(), VAX12_FAULT_WRONG_ID, 9, 2);
    Bytes ping{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB};
    EXPECT_EQ(xfer(ping), status(9, 0));
    EXPECT_EQ(xfer(ping), status(9, 0));
    EXPECT_EQ(xfer(ping), status(1, 0));
    vax12_set_fault(s1(), VAX12_FAULT_CORRUPT, 0xFF, 1);
    Bytes r = xfer(ping);
    ASSERT_EQ(r.size(), 6u);
    EXPECT_NE(r[5], status(1, 0)[5]);  // checksum byte flipped
    vax12_set_fault(s1(), VAX12_FAULT_NO_REPLY, 0, 1);
    EXPECT_TRUE(xfer(ping).empty());
    EXPECT_EQ(xfer(ping), status(1, 0));
    vax12_set_fault(s1(), VAX12_FAULT_LATE, 300, 1);
    xfer(ping);
    EXPECT_EQ(first_out - last_in, 500000u + 300000u + VAX12_PROCESS_NS + kByteNs);
}

TEST_F(Vax, DuplicateIdsCollide) {
    const uint8_t ids[2] = {3, 3};
    vbus_t *dup = vbus_create(ids, 2, 1000000);
    ASSERT_NE(dup, nullptr);
    std::swap(dup, bus);
    xfer({0xFF, 0xFF, 0x03, 0x02, 0x01, 0xF9});
    EXPECT_EQ(vbus_collisions(bus), 1u);
    std::swap(dup, bus);
    vbus_destroy(dup);
}

TEST(VbusCreate, RefusesBadArguments) {
    const uint8_t ids[1] = {1};
    EXPECT_EQ(vbus_create(ids, 0, 1000000), nullptr);
    EXPECT_EQ(vbus_create(ids, 1, 0), nullptr);
    EXPECT_EQ(vbus_create(nullptr, 1, 1000000), nullptr);
    vbus_t *b = vbus_create(ids, 1, 57600);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(vbus_byte_ns(b), 173611u);  // 10 bits at 57600 baud
    EXPECT_FALSE(vbus_set_fault(b, 2, VAX12_FAULT_NO_REPLY, 0, 0));
    vbus_destroy(b);
}

TEST(VbusLog, PacketsBothWays) {
    const uint8_t ids[1] = {1};
    vbus_t *b = vbus_create(ids, 1, 1000000);
    std::vector<std::pair<int, Bytes>> seen;
    vbus_set_logger(b, [](void *ctx, uint64_t, vbus_dir_t dir, const uint8_t *p, uint16_t n) {
        static_cast<std::vector<std::pair<int, Bytes>> *>(ctx)->push_back({dir, Bytes(p, p + n)});
    }, &seen);
    Bytes ping{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB};
    uint64_t t = 0;
    for (uint8_t c : ping) vbus_master_byte(b, c, t += kByteNs);
    ASSERT_EQ(seen.size(), 2u);
    EXPECT_EQ(seen[0].first, VBUS_TO_SERVOS);
    EXPECT_EQ(seen[0].second, ping);
    EXPECT_EQ(seen[1].first, VBUS_FROM_SERVOS);
    EXPECT_EQ(seen[1].second, status(1, 0));
    vbus_destroy(b);
}

}  // namespace
