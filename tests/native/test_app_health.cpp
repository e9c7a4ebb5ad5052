// Health polling: one servo a call, faults classified and reported once an episode.
#include <gtest/gtest.h>

extern "C" {
#include "dxl.h"
#include "hal.h"
#include "hal_native.h"
#include "hal_native_bus.h"
#include "health.h"
#include "robot_config.h"
#include "vbus.h"
}

namespace {

class Health : public ::testing::Test {
protected:
    vbus_t *bus = nullptr;
    dxl_t d;
    void SetUp() override
    {
        hal_native_reset();
        bus = vbus_create(dxl_robot_ids, dxl_robot_id_count, ROBOT_SERVO_BUS_BAUD);
        hal_native_bus_attach(bus);
        hal_bus_init();
        dxl_init(&d);
        dxl_startup_t rep;
        ASSERT_EQ(dxl_startup(&d, dxl_robot_ids, dxl_robot_id_count, &rep), DXL_OK);
        health_init();
    }
    void TearDown() override
    {
        hal_native_bus_attach(nullptr);
        vbus_destroy(bus);
    }
    // Polls every servo once; returns the new faults found.
    int round(uint8_t vbat_min_dv, health_report_t *last = nullptr)
    {
        int n = 0;
        for (uint8_t i = 0; i < dxl_robot_id_count; i++) {
            health_report_t r;
            if (health_poll_next(&d, dxl_robot_ids, dxl_robot_id_count, vbat_min_dv, &r)) {
                n++;
                if (last) *last = r;
            }
        }
        return n;
    }
};

TEST_F(Health, HealthyRobotReportsNothingAndTheSupplyVoltage)
{
    EXPECT_EQ(round(95), 0);
    EXPECT_EQ(health_vbat_dv(), VAX12_DEFAULT_VOLTAGE_DV);
    EXPECT_EQ(health_fault_count(), 0);
}

TEST_F(Health, EachKindIsClassifiedAndReportedOnce)
{
    struct Case { vax12_fault_t f; health_kind_t want; } cases[] = {
        {VAX12_FAULT_OVERLOAD, HEALTH_OVERLOAD}, {VAX12_FAULT_OVERHEAT, HEALTH_OVERHEAT},
        {VAX12_FAULT_NO_REPLY, HEALTH_TIMEOUT},  {VAX12_FAULT_WRONG_ID, HEALTH_BUS},
    };
    uint8_t id = dxl_robot_ids[7];
    for (const auto &c : cases) {
        health_init();
        vbus_clear_faults(bus);
        ASSERT_TRUE(vbus_set_fault(bus, id, c.f, c.f == VAX12_FAULT_WRONG_ID ? 200 : 0, 0));
        health_report_t r{};
        EXPECT_EQ(round(95, &r), 1) << c.f;
        EXPECT_EQ(r.kind, c.want) << c.f;
        EXPECT_EQ(r.id, id);
        EXPECT_EQ(round(95), 0) << "reported again while the fault lasts";
        EXPECT_TRUE(health_faulted_mask() & (1u << 7));
        // Healthy again, then a new episode is a new report.
        vbus_clear_faults(bus);
        if (c.f == VAX12_FAULT_OVERLOAD || c.f == VAX12_FAULT_OVERHEAT) continue;  // latched in the servo
        EXPECT_EQ(round(95), 0);
        EXPECT_EQ(health_faulted_mask(), 0u);
        ASSERT_TRUE(vbus_set_fault(bus, id, c.f, c.f == VAX12_FAULT_WRONG_ID ? 200 : 0, 0));
        EXPECT_EQ(round(95), 1);
    }
}

TEST_F(Health, LowSupplyIsAVoltageFaultAtTheThreshold)
{
    for (uint8_t i = 0; i < vbus_count(bus); i++) vax12_set_voltage_dv(vbus_servo_at(bus, i), 94);
    health_report_t r{};
    EXPECT_EQ(round(94), 0);  // at the threshold: fine
    EXPECT_EQ(round(95, &r), 1);  // one supply: one report, not one per servo
    EXPECT_EQ(r.kind, HEALTH_VOLTAGE);
    EXPECT_EQ(r.voltage_dv, 94);
    EXPECT_EQ(round(95), 0);
    for (uint8_t i = 0; i < vbus_count(bus); i++) vax12_set_voltage_dv(vbus_servo_at(bus, i), 120);
    EXPECT_EQ(round(95), 0);
    for (uint8_t i = 0; i < vbus_count(bus); i++) vax12_set_voltage_dv(vbus_servo_at(bus, i), 90);
    EXPECT_EQ(round(95), 1);  // a new episode
}

}  // namespace
