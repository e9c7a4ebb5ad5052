// The application on the PC HAL: commands in, replies and events out, the
// control frame against 18 virtual servos on the virtual clock.
#include <gtest/gtest.h>

#include <string>
#include <vector>

extern "C" {
#include "app.h"
#include "cmd.h"
#include "dxl.h"
#include "fixmath.h"
#include "hal.h"
#include "hal_native.h"
#include "hal_native_bus.h"
#include "kin.h"
#include "robot_config.h"
#include "settings.h"
#include "vbus.h"
}

namespace {

struct Sync {
    uint64_t t_ns;
    std::vector<uint8_t> bytes;
};
std::vector<Sync> g_syncs;

void log_packet(void *, uint64_t t_ns, vbus_dir_t dir, const uint8_t *b, uint16_t n)
{
    if (dir == VBUS_TO_SERVOS && n > 7 && b[2] == 0xFE && b[4] == 0x83) g_syncs.push_back({t_ns, {b, b + n}});
}

class App : public ::testing::Test {
protected:
    vbus_t *bus = nullptr;
    std::string out;

    void SetUp() override { boot(false); }
    void TearDown() override
    {
        hal_native_bus_attach(nullptr);
        vbus_destroy(bus);
    }

    void boot(bool watchdog)
    {
        if (bus) vbus_destroy(bus);
        hal_native_reset();
        hal_native_host_reset();
        bus = vbus_create(dxl_robot_ids, dxl_robot_id_count, ROBOT_SERVO_BUS_BAUD);
        vbus_set_logger(bus, log_packet, nullptr);
        hal_native_bus_attach(bus);
        g_syncs.clear();
        hal_init();
        hal_bus_init();
        settings_load();
        app_init(watchdog, false);
        out.clear();
        drain();
    }

    void drain()
    {
        char b[256];
        uint16_t n;
        while ((n = hal_native_host_take(b, sizeof b)) > 0) out.append(b, n);
    }

    // Runs the main loop for ms of virtual time, draining the link like a host.
    void run_ms(uint32_t ms)
    {
        uint64_t end = hal_native_now_ns() + (uint64_t)ms * 1000000u;
        while (hal_native_now_ns() < end) {
            if (!app_loop_once()) hal_native_advance_ns(50000);
            drain();
        }
    }

    // Sends one line and returns its final line (info and events stay in out).
    std::string cmd(const std::string &line, uint32_t max_ms = 2000)
    {
        out.clear();
        std::string l = line + "\r\n";
        hal_native_host_type(l.data(), (uint16_t)l.size());
        for (uint32_t t = 0; t < max_ms; t++) {
            run_ms(1);
            std::string f = final_line();
            if (!f.empty()) return f;
        }
        return "";
    }

    std::string final_line() const
    {
        size_t pos = 0;
        while (pos < out.size()) {
            size_t e = out.find("\r\n", pos);
            if (e == std::string::npos) break;
            std::string l = out.substr(pos, e - pos);
            if (l.rfind("ok", 0) == 0 || l.rfind("error ", 0) == 0) return l;
            pos = e + 2;
        }
        return "";
    }

    int count_lines(const std::string &prefix) const
    {
        int n = 0;
        size_t pos = 0;
        while ((pos = out.find("\r\n", pos)) != std::string::npos) {
            pos += 2;
            if (out.compare(pos, prefix.size(), prefix) == 0) n++;
        }
        if (out.compare(0, prefix.size(), prefix) == 0) n++;
        return n;
    }

    void stand()
    {
        ASSERT_EQ(cmd("stand"), "ok");
        for (int i = 0; i < 500 && app_state() != APP_STANDING; i++) run_ms(10);
        ASSERT_EQ(app_state(), APP_STANDING);
    }
};

TEST_F(App, BootsRelaxedAndSaysWhy)
{
    hal_native_reset();
    hal_native_host_reset();
    app_init(false, false);
    char b[200];
    std::string boot(b, hal_native_host_take(b, sizeof b));
    EXPECT_EQ(boot.rfind("# boot fw=hexapod-fw version=", 0), 0u) << boot;
    EXPECT_NE(boot.find("reset=power"), std::string::npos);
    EXPECT_NE(boot.find("settings=defaults"), std::string::npos);
    EXPECT_EQ(app_state(), APP_RELAXED);
}

TEST_F(App, WatchdogResetBootsHalted)
{
    boot(true);
    EXPECT_EQ(app_state(), APP_HALTED);
    EXPECT_EQ(cmd("walk 40 20 1").substr(0, 8), "error 12");
}

TEST_F(App, VersionAndUnknown)
{
    EXPECT_EQ(cmd("version"), std::string("ok fw=hexapod-fw version=0.1.0 protocol=1 robot=") + ROBOT_DESC_SHA8);
    EXPECT_EQ(cmd("jump").substr(0, 9), "error 1: ");
}

TEST_F(App, OneFinalLinePerCommandEvenWhenStreamed)
{
    std::string batch = "version\nstatus\nnope\nik 130 0 -90\r\nfk 0 0 90\rget events\n";
    hal_native_host_type(batch.data(), (uint16_t)batch.size());
    out.clear();
    run_ms(200);
    EXPECT_EQ(count_lines("ok") + count_lines("error "), 6) << out;
}

TEST_F(App, FinalLinesSurviveAFullTransmitRing)
{
    // The host stops reading; `?` floods status events; then a command.
    std::string flood(40, '?');
    flood += "version\n";
    hal_native_host_type(flood.data(), (uint16_t)flood.size());
    for (int i = 0; i < 2000; i++)
        if (!app_loop_once()) hal_native_advance_ns(50000);
    // Nothing drained so far: the ring is nearly full, the reply is in it.
    EXPECT_LT(hal_host_tx_free(), HAL_NATIVE_HOST_TX_BYTES / 2);
    out.clear();
    run_ms(100);  // the host reads again
    EXPECT_EQ(final_line(), std::string("ok fw=hexapod-fw version=0.1.0 protocol=1 robot=") + ROBOT_DESC_SHA8);
    EXPECT_LT(count_lines("# status"), 40);  // some events were dropped, and counted:
    EXPECT_NE(cmd("stats").find("events_dropped="), std::string::npos);
    EXPECT_EQ(cmd("stats").find("events_dropped=0"), std::string::npos);
}

TEST_F(App, LimitWindowsContainEveryLegalJointAndNothingElse)
{
    for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++) {
        // Joints at their limits map to ticks inside the window.
        kin_joints_bam_t lim[2] = {
            {FIX_DEG_TO_BAM(ROBOT_JOINTS_COXA_MIN_DEG), FIX_DEG_TO_BAM(ROBOT_JOINTS_FEMUR_MIN_DEG),
             FIX_DEG_TO_BAM(ROBOT_JOINTS_TIBIA_MIN_DEG)},
            {FIX_DEG_TO_BAM(ROBOT_JOINTS_COXA_MAX_DEG), FIX_DEG_TO_BAM(ROBOT_JOINTS_FEMUR_MAX_DEG),
             FIX_DEG_TO_BAM(ROBOT_JOINTS_TIBIA_MAX_DEG)}};
        for (auto &q : lim) {
            uint16_t t[3];
            if (kin_joints_to_ticks(leg, &q, t) != KIN_OK) continue;
            for (int j = 0; j < 3; j++) {
                EXPECT_GE(t[j], app_tick_min(3 * leg + j));
                EXPECT_LE(t[j], app_tick_max(3 * leg + j));
            }
        }
    }
    uint16_t ticks[18];
    for (int i = 0; i < 18; i++) ticks[i] = (uint16_t)((app_tick_min(i) + app_tick_max(i)) / 2);
    EXPECT_TRUE(app_ticks_within_limits(ticks));
    for (int i = 0; i < 18; i++) {
        uint16_t save = ticks[i];
        if (app_tick_min(i) > 0) {
            ticks[i] = (uint16_t)(app_tick_min(i) - 1);
            EXPECT_FALSE(app_ticks_within_limits(ticks)) << i;
        }
        if (app_tick_max(i) < 1023) {
            ticks[i] = (uint16_t)(app_tick_max(i) + 1);
            EXPECT_FALSE(app_ticks_within_limits(ticks)) << i;
        }
        ticks[i] = save;
    }
}

TEST_F(App, StandSendsOneSyncWriteAFrameAndEndsInTheStance)
{
    stand();
    g_syncs.clear();
    run_ms(1000);
    // 50 Hz default: one SYNC_WRITE per 20 ms frame.
    ASSERT_NEAR((double)g_syncs.size(), ROBOT_GAIT_FRAME_RATE_HZ, 1.0);
    for (size_t i = 1; i < g_syncs.size(); i++)
        EXPECT_NEAR((double)(g_syncs[i].t_ns - g_syncs[i - 1].t_ns), 1e9 / ROBOT_GAIT_FRAME_RATE_HZ, 2e5);
    kin_joints_bam_t q;
    kin_vec_q4mm_t foot;
    kin_stance_foot_leg(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &foot);
    ASSERT_EQ(kin_leg_ik(&foot, &q), KIN_OK);
    for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++) {
        uint16_t want[3];
        ASSERT_EQ(kin_joints_to_ticks(leg, &q, want), KIN_OK);
        for (int j = 0; j < 3; j++) EXPECT_EQ(app_goal_ticks()[3 * leg + j], want[j]) << int(leg) << j;
    }
}

TEST_F(App, WalkEmitsPhasesAndStopsAfterItsCycles)
{
    stand();
    out.clear();
    std::string r = cmd("walk 40 25 1 2");
    ASSERT_EQ(r.substr(0, 2), "ok") << r;
    for (int i = 0; i < 1000 && app_state() != APP_STANDING; i++) run_ms(10);
    EXPECT_EQ(app_state(), APP_STANDING);
    EXPECT_GE(count_lines("# phase step="), 4) << out;
    EXPECT_EQ(count_lines("# stopped"), 1);
}

TEST_F(App, BangHaltsAWalkAtOnce)
{
    stand();
    ASSERT_EQ(cmd("walk 40 25 1").substr(0, 2), "ok");
    run_ms(300);
    hal_native_host_type("!", 1);
    run_ms(5);
    EXPECT_EQ(app_state(), APP_HALTED);
    EXPECT_NE(out.find("# halt"), std::string::npos);
    // Holding: the goal ticks do not change any more.
    std::vector<uint16_t> before(app_goal_ticks(), app_goal_ticks() + 18);
    run_ms(200);
    EXPECT_EQ(std::vector<uint16_t>(app_goal_ticks(), app_goal_ticks() + 18), before);
}

TEST_F(App, BangActsWhileAMultiLineReplyIsStillGoingOut)
{
    stand();
    ASSERT_EQ(cmd("walk 40 25 1").substr(0, 2), "ok");
    out.clear();
    std::string in = "help\n!" + std::string(70, 'x') + "\nversion\n";
    hal_native_host_type(in.data(), (uint16_t)in.size());
    // The host reads slowly: only a few bytes a millisecond leave the ring.
    for (int i = 0; i < 20 && app_state() != APP_HALTED; i++) {
        app_loop_once();
        hal_native_advance_ns(100000);
    }
    EXPECT_EQ(app_state(), APP_HALTED);  // before help has finished
    run_ms(500);
    // Final lines in command order: help's ok, then the too-long error, then version.
    size_t ok_help = out.find("\r\nok\r\n"), err4 = out.find("error 4:"), ver = out.find("ok fw=");
    ASSERT_NE(ok_help, std::string::npos) << out;
    ASSERT_NE(err4, std::string::npos);
    ASSERT_NE(ver, std::string::npos);
    EXPECT_LT(ok_help, err4);
    EXPECT_LT(err4, ver);
    EXPECT_NE(out.find("# halt"), std::string::npos);
}

TEST_F(App, SilentLinkStopsAStreamedWalk)
{
    ASSERT_EQ(cmd("set link_timeout_ms 200"), "ok link_timeout_ms=200");
    stand();
    ASSERT_EQ(cmd("walk 40 25 1").substr(0, 2), "ok");
    for (int i = 0; i < 10; i++) {
        run_ms(100);
        hal_native_host_type("?", 1);
    }
    EXPECT_EQ(app_state(), APP_WALKING);
    run_ms(300);
    EXPECT_NE(out.find("# fault link"), std::string::npos);
    EXPECT_TRUE(app_state() == APP_STOPPING || app_state() == APP_STANDING);
}

TEST_F(App, OverloadedServoStopsTheGait)
{
    stand();
    ASSERT_EQ(cmd("walk 40 25 1").substr(0, 2), "ok");
    run_ms(100);
    ASSERT_TRUE(vbus_set_fault(bus, dxl_robot_ids[4], VAX12_FAULT_OVERLOAD, 0, 0));
    run_ms(18 * 20 + 100);  // every servo polled once
    EXPECT_EQ(app_state(), APP_FAULT);
    EXPECT_NE(out.find("# fault overload id=" + std::to_string(dxl_robot_ids[4])), std::string::npos) << out;
}

}  // namespace
