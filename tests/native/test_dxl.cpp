// Driver transactions against the virtual AX-12 bus through the PC HAL and
// its virtual clock: every instruction, sync write to 18, faults, echo,
// garbage, start-up, scan.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

extern "C" {
#include "dxl.h"
#include "hal.h"
#include "hal_native_bus.h"
#include "robot_config.h"
#include "vbus.h"
}

namespace {

struct DxlBus : ::testing::Test {
    vbus_t *bus = nullptr;
    dxl_t d;

    void make_bus(const uint8_t *ids, uint8_t n, bool fast = true) {
        hal_native_reset();
        bus = vbus_create(ids, n, ROBOT_SERVO_BUS_BAUD);
        ASSERT_NE(bus, nullptr);
        hal_native_bus_attach(bus);
        dxl_init(&d);
        // Most tests start from servos already set up (return delay 0); the
        // start-up tests use the factory state.
        if (fast)
            for (uint8_t i = 0; i < n; i++) vbus_servo_at(bus, i)->table[DXL_ADDR_RETURN_DELAY] = 0;
    }
    void SetUp() override { make_bus(dxl_robot_ids, dxl_robot_id_count); }
    void TearDown() override {
        hal_native_reset();
        vbus_destroy(bus);
    }
    vax12_t *servo(uint8_t id) { return vbus_servo(bus, id); }
    uint64_t elapsed_us(uint64_t since_ns) { return (hal_native_now_ns() - since_ns) / 1000u; }
};

// Worst case an attempt may take: our bytes, the timeout, the reply's bytes,
// plus the HAL's time for the final poll.
uint64_t attempt_bound_us(const dxl_t &d, unsigned tx_bytes, unsigned reply_params) {
    return tx_bytes * DXL_BYTE_US + d.timeout_us + (DXL_OVERHEAD_BYTES + reply_params) * DXL_BYTE_US + 5;
}

TEST_F(DxlBus, RobotIdsComeFromTheDescription) {
    ASSERT_EQ(dxl_robot_id_count, ROBOT_NUM_SERVOS);
    EXPECT_EQ(dxl_robot_ids[0], ROBOT_LEG1_COXA_ID);
    EXPECT_EQ(dxl_robot_ids[1], ROBOT_LEG1_FEMUR_ID);
    EXPECT_EQ(dxl_robot_ids[2], ROBOT_LEG1_TIBIA_ID);
    EXPECT_EQ(dxl_robot_ids[17], ROBOT_LEG6_TIBIA_ID);
}

TEST_F(DxlBus, PingEveryServo) {
    for (uint8_t i = 0; i < dxl_robot_id_count; i++) {
        EXPECT_EQ(dxl_ping(&d, dxl_robot_ids[i]), DXL_OK) << int(dxl_robot_ids[i]);
        EXPECT_EQ(d.last_attempts, 1);
    }
    EXPECT_EQ(vbus_collisions(bus), 0u);
}

TEST_F(DxlBus, ReadTakesAbout180usAtReturnDelayZero) {
    uint64_t t0 = hal_native_now_ns();
    uint16_t pos = 0;
    ASSERT_EQ(dxl_read_u16(&d, 1, DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
    EXPECT_EQ(pos, 512);
    // 8 bytes out, ~20 us in the servo, 8 bytes back (hardware.md: about 180 us)
    uint64_t us = elapsed_us(t0);
    EXPECT_GE(us, 180u);
    EXPECT_LE(us, 200u);
}

TEST_F(DxlBus, ReadModelAndWholeTable) {
    uint16_t model = 0;
    ASSERT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_MODEL, &model), DXL_OK);
    EXPECT_EQ(model, 12);
    uint8_t table[DXL_TABLE_BYTES];
    ASSERT_EQ(dxl_read(&d, 5, 0, DXL_TABLE_BYTES, table), DXL_OK);
    EXPECT_EQ(table[DXL_ADDR_ID], 5);
    EXPECT_EQ(0, std::memcmp(table, servo(5)->table, DXL_TABLE_BYTES));
    EXPECT_EQ(dxl_read(&d, 5, 49, 2, table), DXL_BAD_ARG);  // past the table: nothing sent
    EXPECT_EQ(dxl_read(&d, 0xFE, 0, 1, table), DXL_BAD_ARG);
}

TEST_F(DxlBus, WriteThenReadBack) {
    ASSERT_EQ(dxl_write_u16(&d, 3, DXL_ADDR_MOVING_SPEED, 300), DXL_OK);
    EXPECT_EQ(vax12_get_u16(servo(3), DXL_ADDR_MOVING_SPEED), 300);
    uint16_t v = 0;
    ASSERT_EQ(dxl_read_u16(&d, 3, DXL_ADDR_MOVING_SPEED, &v), DXL_OK);
    EXPECT_EQ(v, 300);
    // Out of range: the servo says so and keeps the old value.
    EXPECT_EQ(dxl_write_u16(&d, 3, DXL_ADDR_MOVING_SPEED, 2000), DXL_SERVO_ERROR);
    EXPECT_EQ(d.last_error, DXL_ERR_RANGE);
    EXPECT_EQ(d.last_attempts, 1);  // a servo error is an answer: no retry
    EXPECT_EQ(vax12_get_u16(servo(3), DXL_ADDR_MOVING_SPEED), 300);
}

TEST_F(DxlBus, RegWriteWaitsForAction) {
    ASSERT_EQ(dxl_write_u8(&d, 7, DXL_ADDR_TORQUE_ENABLE, 1), DXL_OK);
    const uint8_t goal[2] = {0x00, 0x01};  // 256
    ASSERT_EQ(dxl_reg_write(&d, 7, DXL_ADDR_GOAL_POSITION, goal, 2), DXL_OK);
    EXPECT_EQ(vax12_get_u8(servo(7), DXL_ADDR_REGISTERED), 1);
    EXPECT_EQ(vax12_get_u16(servo(7), DXL_ADDR_GOAL_POSITION), 512);
    ASSERT_EQ(dxl_action(&d, DXL_BROADCAST_ID), DXL_OK);
    hal_native_advance_ns(1000000);
    (void)hal_bus_tx_done();
    EXPECT_EQ(vax12_get_u16(servo(7), DXL_ADDR_GOAL_POSITION), 256);
    EXPECT_EQ(vax12_get_u8(servo(7), DXL_ADDR_REGISTERED), 0);
    // ACTION with nothing registered: instruction error, not repeated.
    EXPECT_EQ(dxl_action(&d, 7), DXL_SERVO_ERROR);
    EXPECT_EQ(d.last_error, DXL_ERR_INSTRUCTION);
    EXPECT_EQ(d.last_attempts, 1);
}

TEST_F(DxlBus, FactoryResetMakesIdOne) {
    const uint8_t ids[1] = {40};
    TearDown();
    make_bus(ids, 1);
    ASSERT_EQ(dxl_write_u16(&d, 40, DXL_ADDR_CW_LIMIT, 100), DXL_OK);
    ASSERT_EQ(dxl_factory_reset(&d, 40), DXL_OK);
    EXPECT_EQ(dxl_ping(&d, 40), DXL_TIMEOUT);
    ASSERT_NE(servo(1), nullptr);
    EXPECT_EQ(vax12_get_u16(servo(1), DXL_ADDR_CW_LIMIT), 0);
    EXPECT_EQ(vax12_get_u8(servo(1), DXL_ADDR_RETURN_DELAY), 250);
}

TEST_F(DxlBus, SyncWriteMovesAll18AtTheirSpeed) {
    ASSERT_EQ(dxl_torque_all(&d, true), DXL_OK);
    uint16_t goals[18], speeds[18];
    for (int i = 0; i < 18; i++) {
        goals[i] = (uint16_t)(300 + 25 * i);
        speeds[i] = (uint16_t)(100 + 20 * i);
    }
    uint32_t tx0 = hal_native_bus_tx_count();
    ASSERT_EQ(dxl_sync_goal(&d, dxl_robot_ids, goals, speeds, 18), DXL_OK);
    while (!hal_bus_tx_done()) {
    }
    EXPECT_EQ(hal_native_bus_tx_count() - tx0, 98u);
    EXPECT_EQ(vbus_servo_bytes(bus), 0u);  // broadcast: nobody answers
    hal_native_advance_ns(100000000);  // 100 ms
    vbus_advance(bus, hal_native_now_ns());
    for (int i = 0; i < 18; i++) {
        vax12_t *s = servo(dxl_robot_ids[i]);
        EXPECT_EQ(vax12_get_u16(s, DXL_ADDR_GOAL_POSITION), goals[i]);
        double moved = vax12_get_u16(s, DXL_ADDR_PRESENT_POSITION) - 512.0;
        double dist = goals[i] - 512.0;
        double step = std::min(std::fabs(dist), vax12_speed_ticks_per_s(speeds[i]) * 0.1);
        double want = dist < 0 ? -step : step;
        EXPECT_NEAR(moved, want, 1.0) << "servo " << int(dxl_robot_ids[i]);
    }
    hal_native_advance_ns(2000000000);  // long enough for all
    vbus_advance(bus, hal_native_now_ns());
    for (int i = 0; i < 18; i++) {
        uint16_t pos = 0;
        ASSERT_EQ(dxl_read_u16(&d, dxl_robot_ids[i], DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
        EXPECT_EQ(pos, goals[i]);
    }
}

TEST_F(DxlBus, SyncGoalOnlyIs62BytesAndRefusesBadTicks) {
    uint16_t goals[18];
    for (int i = 0; i < 18; i++) goals[i] = 512;
    uint32_t tx0 = hal_native_bus_tx_count();
    ASSERT_EQ(dxl_sync_goal(&d, dxl_robot_ids, goals, nullptr, 18), DXL_OK);
    while (!hal_bus_tx_done()) {
    }
    EXPECT_EQ(hal_native_bus_tx_count() - tx0, 62u);
    goals[4] = 1024;
    tx0 = hal_native_bus_tx_count();
    EXPECT_EQ(dxl_sync_goal(&d, dxl_robot_ids, goals, nullptr, 18), DXL_BAD_ARG);
    EXPECT_EQ(hal_native_bus_tx_count(), tx0);  // nothing sent
}

TEST_F(DxlBus, SyncWriteThenReadImmediately) {
    // The sync write returns while its bytes are still going out; the next
    // transaction waits for them instead of clobbering the buffer.
    uint16_t goals[18];
    for (int i = 0; i < 18; i++) goals[i] = (uint16_t)(400 + i);
    ASSERT_EQ(dxl_sync_goal(&d, dxl_robot_ids, goals, nullptr, 18), DXL_OK);
    uint16_t g = 0;
    ASSERT_EQ(dxl_read_u16(&d, dxl_robot_ids[17], DXL_ADDR_GOAL_POSITION, &g), DXL_OK);
    EXPECT_EQ(g, 417);
}

TEST_F(DxlBus, GenericSyncWriteOfOneByte) {
    // LED (address 25) on for every other servo, one packet.
    uint8_t on[18];
    for (int i = 0; i < 18; i++) on[i] = (uint8_t)(i % 2);
    ASSERT_EQ(dxl_sync_write(&d, DXL_ADDR_LED, 1, dxl_robot_ids, on, 18), DXL_OK);
    while (!hal_bus_tx_done()) {
    }
    EXPECT_EQ(hal_native_bus_tx_count(), (uint32_t)DXL_SYNC_WRITE_BYTES(1, 18));
    for (int i = 0; i < 18; i++) EXPECT_EQ(vax12_get_u8(servo(dxl_robot_ids[i]), DXL_ADDR_LED), i % 2);
    EXPECT_EQ(dxl_sync_write(&d, 49, 2, dxl_robot_ids, on, 1), DXL_BAD_ARG);  // past the table
}

TEST_F(DxlBus, TorqueAllIsOneBroadcast) {
    ASSERT_EQ(dxl_torque_all(&d, true), DXL_OK);
    while (!hal_bus_tx_done()) {
    }
    EXPECT_EQ(hal_native_bus_tx_count(), 8u);
    for (uint8_t i = 0; i < 18; i++) EXPECT_EQ(vax12_get_u8(vbus_servo_at(bus, i), DXL_ADDR_TORQUE_ENABLE), 1);
    ASSERT_EQ(dxl_torque_all(&d, false), DXL_OK);
    while (!hal_bus_tx_done()) {
    }
    for (uint8_t i = 0; i < 18; i++) EXPECT_EQ(vax12_get_u8(vbus_servo_at(bus, i), DXL_ADDR_TORQUE_ENABLE), 0);
    EXPECT_EQ(vbus_servo_bytes(bus), 0u);
}

TEST_F(DxlBus, HealthReadsLoadVoltageTemperature) {
    vax12_set_load_raw(servo(9), 0x400 | 250);
    vax12_set_voltage_dv(servo(9), 111);
    vax12_set_temperature_c(servo(9), 41);
    dxl_health_t h;
    ASSERT_EQ(dxl_health(&d, 9, &h), DXL_OK);
    EXPECT_EQ(h.id, 9);
    EXPECT_EQ(h.error, 0);
    EXPECT_EQ(h.position_ticks, 512);
    EXPECT_EQ(h.load_raw, 0x400 | 250);
    EXPECT_EQ(h.voltage_dv, 111);
    EXPECT_EQ(h.temperature_c, 41);
}

// ---- faults -------------------------------------------------------------

TEST_F(DxlBus, MissingServoCostsAtMostItsTimeout) {
    d.retries = 0;
    uint64_t t0 = hal_native_now_ns();
    EXPECT_EQ(dxl_ping(&d, 99), DXL_TIMEOUT);
    EXPECT_LE(elapsed_us(t0), attempt_bound_us(d, 6, 0));
    EXPECT_GE(elapsed_us(t0), d.timeout_us);
    d.retries = 2;
    t0 = hal_native_now_ns();
    EXPECT_EQ(dxl_ping(&d, 99), DXL_TIMEOUT);
    EXPECT_EQ(d.last_attempts, 3);
    EXPECT_LE(elapsed_us(t0), 3 * attempt_bound_us(d, 6, 0));
    EXPECT_EQ(dxl_ping(&d, 1), DXL_OK);
}

TEST_F(DxlBus, NoReplyFaultThenRecovers) {
    vbus_set_fault(bus, 5, VAX12_FAULT_NO_REPLY, 0, 0);
    uint16_t pos;
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_TIMEOUT);
    EXPECT_EQ(d.last_attempts, 2);
    vbus_clear_faults(bus);
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
}

TEST_F(DxlBus, OneLostReplyIsRetried) {
    vbus_set_fault(bus, 5, VAX12_FAULT_NO_REPLY, 0, 1);
    EXPECT_EQ(dxl_ping(&d, 5), DXL_OK);
    EXPECT_EQ(d.last_attempts, 2);
    EXPECT_EQ(d.count[DXL_OK], 1u);
}

TEST_F(DxlBus, CorruptByteGivesChecksum) {
    vbus_set_fault(bus, 5, VAX12_FAULT_CORRUPT, 5, 0);  // first data byte
    uint16_t pos;
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_CHECKSUM);
    vbus_clear_faults(bus);
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
    EXPECT_EQ(pos, 512);
}

TEST_F(DxlBus, CorruptLengthGivesBadLength) {
    vbus_set_fault(bus, 5, VAX12_FAULT_CORRUPT, 3, 0);  // LEN 4 -> 5
    uint16_t pos;
    // LEN 5 claims one byte more than was sent: the checksum byte is taken
    // as data and the packet never completes.
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_TIMEOUT);
    // A LEN of 0xF0 is impossible for any status: bad length.
    const uint8_t bad_len[] = {0xFF, 0xFF, 0x05, 0xF0};
    hal_native_bus_inject(bad_len, sizeof bad_len, hal_native_now_ns() + 90000);
    vbus_set_fault(bus, 5, VAX12_FAULT_NO_REPLY, 0, 0);
    d.retries = 0;
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_BAD_LENGTH);
    d.retries = DXL_DEFAULT_RETRIES;
    vbus_clear_faults(bus);
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
}

TEST_F(DxlBus, WrongLengthFromRightServoIsBadLength) {
    // A reply of the wrong size (the servo answers a 2-byte READ with 1 byte)
    // from a stray packet injected where the status would be.
    vbus_set_fault(bus, 5, VAX12_FAULT_NO_REPLY, 0, 0);
    d.retries = 0;
    const uint8_t stray[] = {0xFF, 0xFF, 0x05, 0x03, 0x00, 0x10, 0xE7};
    hal_native_bus_inject(stray, sizeof stray, hal_native_now_ns() + 150000);
    uint16_t pos;
    EXPECT_EQ(dxl_read_u16(&d, 5, DXL_ADDR_PRESENT_POSITION, &pos), DXL_BAD_LENGTH);
}

TEST_F(DxlBus, LateReplyTimesOutButInTimeIsFine) {
    vbus_set_fault(bus, 5, VAX12_FAULT_LATE, 100, 0);  // 100 us late: still inside 400 us
    EXPECT_EQ(dxl_ping(&d, 5), DXL_OK);
    vbus_set_fault(bus, 5, VAX12_FAULT_LATE, 2000, 0);  // 2 ms late
    EXPECT_EQ(dxl_ping(&d, 5), DXL_TIMEOUT);
    // The late bytes of the failed attempts must not be mistaken for the
    // next answer: a different servo answers for itself.
    vbus_clear_faults(bus);
    hal_native_advance_ns(5000000);
    EXPECT_EQ(dxl_ping(&d, 5), DXL_OK);
    EXPECT_EQ(dxl_ping(&d, 6), DXL_OK);
}

TEST_F(DxlBus, WrongIdFaultThenRecovers) {
    vbus_set_fault(bus, 5, VAX12_FAULT_WRONG_ID, 6, 0);
    EXPECT_EQ(dxl_ping(&d, 5), DXL_WRONG_ID);
    EXPECT_EQ(d.last_id, 6);
    vbus_clear_faults(bus);
    EXPECT_EQ(dxl_ping(&d, 5), DXL_OK);
    EXPECT_EQ(d.last_id, 5);
}

TEST_F(DxlBus, OverloadAndOverheatAreServoErrorsWithBits) {
    vbus_set_fault(bus, 11, VAX12_FAULT_OVERLOAD, 0, 0);
    dxl_health_t h;
    EXPECT_EQ(dxl_health(&d, 11, &h), DXL_SERVO_ERROR);
    EXPECT_EQ(h.error, DXL_ERR_OVERLOAD);
    EXPECT_EQ(h.load_raw & 0x3FF, 0x3FF);
    char names[48];
    dxl_format_error(names, sizeof names, h.error);
    EXPECT_STREQ(names, "overload");
    // shutdown (mask 36 by default) drops the torque limit to 0
    EXPECT_EQ(vax12_get_u16(servo(11), DXL_ADDR_TORQUE_LIMIT), 0);
    vbus_set_fault(bus, 11, VAX12_FAULT_OVERHEAT, 0, 0);
    EXPECT_EQ(dxl_health(&d, 11, &h), DXL_SERVO_ERROR);
    EXPECT_EQ(h.error, DXL_ERR_OVERLOAD | DXL_ERR_OVERHEAT);
    EXPECT_GT(h.temperature_c, vax12_get_u8(servo(11), DXL_ADDR_TEMP_LIMIT));
    dxl_format_error(names, sizeof names, h.error);
    EXPECT_STREQ(names, "overheat,overload");
    vbus_clear_faults(bus);
    EXPECT_EQ(dxl_health(&d, 11, &h), DXL_OK);
    EXPECT_EQ(h.error, 0);
}

TEST_F(DxlBus, ResultAndErrorNames) {
    EXPECT_STREQ(dxl_result_name(DXL_OK), "ok");
    EXPECT_STREQ(dxl_result_name(DXL_TIMEOUT), "timeout");
    EXPECT_STREQ(dxl_result_name(DXL_CHECKSUM), "checksum");
    EXPECT_STREQ(dxl_result_name(DXL_WRONG_ID), "wrong id");
    EXPECT_STREQ(dxl_result_name(DXL_BAD_LENGTH), "bad length");
    EXPECT_STREQ(dxl_result_name(DXL_ECHO), "echo");
    EXPECT_STREQ(dxl_result_name(DXL_SERVO_ERROR), "servo error");
    char s[16];
    EXPECT_EQ(dxl_format_error(s, sizeof s, 0), 4);
    EXPECT_STREQ(s, "none");
    dxl_format_error(s, sizeof s, 0x7F);  // truncated to fit, terminated
    EXPECT_EQ(std::strlen(s), sizeof s - 1);
    EXPECT_STREQ(dxl_error_bit_name(6), "instruction");
    EXPECT_EQ(dxl_error_bit_name(7), nullptr);
}

// ---- garbage and echo ---------------------------------------------------

TEST_F(DxlBus, GarbageBeforeStatusIsSkipped) {
    // Noise lands after our packet and before the servo's status (which
    // starts ~20 us after our last byte); it contains FF FF FF and a header.
    const uint8_t noise[] = {0x00, 0xFF, 0xFF, 0xFF, 0x05};
    uint64_t t_after_tx = hal_native_now_ns() + 8 * 10000;  // 8-byte READ
    hal_native_bus_inject(noise, 2, t_after_tx - 10000);
    uint16_t pos = 0;
    EXPECT_EQ(dxl_read_u16(&d, 1, DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
    EXPECT_EQ(pos, 512);
    EXPECT_EQ(d.last_attempts, 1);
    // A broken header right before the status: FF FF 05 then the status.
    hal_native_bus_inject(noise + 2, 3, hal_native_now_ns() + 8 * 10000 - 20000);
    EXPECT_EQ(dxl_read_u16(&d, 1, DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
}

TEST_F(DxlBus, NoiseDuringOurTransmissionIsNeverHeard) {
    const uint8_t noise[] = {0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};  // a fake good status
    hal_native_bus_inject(noise, sizeof noise, hal_native_now_ns());
    vbus_set_fault(bus, 1, VAX12_FAULT_NO_REPLY, 0, 0);
    d.retries = 0;
    // The receiver is off while we send, so the fake arrives into nothing.
    EXPECT_EQ(dxl_ping(&d, 1), DXL_TIMEOUT);
    EXPECT_GE(hal_native_bus_rx_lost(), 5u);
}

TEST_F(DxlBus, EchoingWireIsHandled) {
    hal_native_bus_set_echo(true);
    uint16_t pos = 0;
    EXPECT_EQ(dxl_ping(&d, 1), DXL_OK);
    EXPECT_TRUE(d.last_echo);
    EXPECT_EQ(dxl_read_u16(&d, 1, DXL_ADDR_PRESENT_POSITION, &pos), DXL_OK);
    EXPECT_EQ(pos, 512);
    EXPECT_TRUE(d.last_echo);
    EXPECT_EQ(dxl_write_u16(&d, 1, DXL_ADDR_GOAL_POSITION, 600), DXL_OK);
    uint16_t goals[18];
    for (int i = 0; i < 18; i++) goals[i] = 500;
    EXPECT_EQ(dxl_sync_goal(&d, dxl_robot_ids, goals, nullptr, 18), DXL_OK);
    EXPECT_EQ(dxl_read_u16(&d, 1, DXL_ADDR_GOAL_POSITION, &pos), DXL_OK);
    EXPECT_EQ(pos, 500);
    EXPECT_EQ(d.last_attempts, 1);
}

TEST_F(DxlBus, EchoOnlyMeansNoServo) {
    hal_native_bus_set_echo(true);
    EXPECT_EQ(dxl_ping(&d, 77), DXL_ECHO);
    uint8_t b;
    EXPECT_EQ(dxl_read(&d, 77, DXL_ADDR_PRESENT_VOLTAGE, 1, &b), DXL_ECHO);
    hal_native_bus_set_echo(false);
    EXPECT_EQ(dxl_ping(&d, 77), DXL_TIMEOUT);
    EXPECT_FALSE(d.last_echo);
}

TEST_F(DxlBus, StatusIdenticalToInstructionIsNotLost) {
    // PING id 1 is FF FF 01 02 01 FB; a status with the voltage bit is the
    // same six bytes. Without echo, that one packet is the status; with echo,
    // the second one is.
    vax12_set_voltage_dv(servo(1), 40);  // below the 6.0 V limit
    EXPECT_EQ(dxl_ping(&d, 1), DXL_SERVO_ERROR);
    EXPECT_EQ(d.last_error, DXL_ERR_VOLTAGE);
    hal_native_bus_set_echo(true);
    EXPECT_EQ(dxl_ping(&d, 1), DXL_SERVO_ERROR);
    EXPECT_EQ(d.last_error, DXL_ERR_VOLTAGE);
    EXPECT_TRUE(d.last_echo);
}

// ---- scan and start-up --------------------------------------------------

TEST_F(DxlBus, ScanFindsEveryServoInBoundedTime) {
    uint8_t found[32];
    uint64_t t0 = hal_native_now_ns();
    uint8_t n = dxl_scan(&d, 0, 253, found, sizeof found);
    ASSERT_EQ(n, 18);
    for (uint8_t i = 0; i < n; i++) EXPECT_EQ(found[i], i + 1);  // IDs 1..18, ascending
    EXPECT_LE(elapsed_us(t0), 254 * attempt_bound_us(d, 6, 0));
    EXPECT_EQ(dxl_scan(&d, 10, 12, found, 1), 3);  // counts all, stores what fits
    EXPECT_EQ(found[0], 10);
}

TEST_F(DxlBus, StartupFromFactoryState) {
    TearDown();
    make_bus(dxl_robot_ids, dxl_robot_id_count, false);
    vax12_set_voltage_dv(servo(4), 118);
    vax12_set_temperature_c(servo(6), 44);
    dxl_startup_t rep;
    ASSERT_EQ(dxl_startup(&d, dxl_robot_ids, dxl_robot_id_count, &rep), DXL_OK);
    EXPECT_EQ(rep.n_ok, 18);
    EXPECT_EQ(rep.n_missing, 0);
    EXPECT_EQ(rep.failed_id, 0xFF);
    EXPECT_EQ(rep.min_voltage_dv, 118);
    EXPECT_EQ(rep.max_voltage_dv, VAX12_DEFAULT_VOLTAGE_DV);
    EXPECT_EQ(rep.max_temperature_c, 44);
    for (uint8_t i = 0; i < 18; i++) {
        EXPECT_EQ(vax12_get_u8(vbus_servo_at(bus, i), DXL_ADDR_RETURN_DELAY), 0);
        EXPECT_EQ(vax12_get_u8(vbus_servo_at(bus, i), DXL_ADDR_STATUS_RETURN), 2);
    }
    EXPECT_EQ(d.timeout_us, DXL_DEFAULT_TIMEOUT_US);  // restored
    EXPECT_EQ(dxl_ping(&d, 1), DXL_OK);
}

TEST_F(DxlBus, StartupReportsMissingServo) {
    uint8_t ids17[17];
    std::memcpy(ids17, dxl_robot_ids, 17);  // the last servo is not on the bus
    TearDown();
    make_bus(ids17, 17, false);
    dxl_startup_t rep;
    EXPECT_EQ(dxl_startup(&d, dxl_robot_ids, dxl_robot_id_count, &rep), DXL_TIMEOUT);
    EXPECT_EQ(rep.n_ok, 17);
    ASSERT_EQ(rep.n_missing, 1);
    EXPECT_EQ(rep.missing[0], dxl_robot_ids[17]);
    EXPECT_EQ(rep.failed_id, dxl_robot_ids[17]);
}

TEST_F(DxlBus, StartupAtStatusLevelOne) {
    TearDown();
    make_bus(dxl_robot_ids, dxl_robot_id_count, false);
    d.status_return_level = 1;
    dxl_startup_t rep;
    ASSERT_EQ(dxl_startup(&d, dxl_robot_ids, dxl_robot_id_count, &rep), DXL_OK);
    EXPECT_EQ(vax12_get_u8(servo(1), DXL_ADDR_STATUS_RETURN), 1);
    // Writes are now fire and forget; reads still answer.
    uint32_t replies = vbus_servo_bytes(bus);
    EXPECT_EQ(dxl_write_u16(&d, 1, DXL_ADDR_MOVING_SPEED, 77), DXL_OK);
    uint16_t v = 0;
    EXPECT_EQ(dxl_read_u16(&d, 1, DXL_ADDR_MOVING_SPEED, &v), DXL_OK);
    EXPECT_EQ(v, 77);
    EXPECT_EQ(vbus_servo_bytes(bus) - replies, 8u);  // only the read's status
}

}  // namespace
