// Settings: defaults, ranges, and the EEPROM image with its checksum.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

extern "C" {
#include "hal_native.h"
#include "robot_config.h"
#include "settings.h"
}

namespace {

class Settings : public ::testing::Test {
protected:
    void SetUp() override
    {
        hal_native_host_reset();
        settings_defaults(&g_settings);
    }
};

TEST_F(Settings, FreshEepromGivesDefaultsAndSaysSo)
{
    g_settings.vbat_min_dv = 1;
    EXPECT_FALSE(settings_load());
    settings_t d;
    settings_defaults(&d);
    EXPECT_EQ(g_settings.frame_hz, ROBOT_GAIT_FRAME_RATE_HZ);
    EXPECT_EQ(g_settings.vbat_min_dv, d.vbat_min_dv);
    EXPECT_EQ(g_settings.link_timeout_ms, 0);
    EXPECT_EQ(g_settings.events, 1);
}

TEST_F(Settings, SaveThenLoadRoundTrips)
{
    ASSERT_EQ(settings_set("frame_hz", 200), SET_OK);
    ASSERT_EQ(settings_set("vbat_min_dv", 101), SET_OK);
    ASSERT_EQ(settings_set("link_timeout_ms", 750), SET_OK);
    ASSERT_EQ(settings_set("events", 0), SET_OK);
    settings_save();
    settings_defaults(&g_settings);
    ASSERT_TRUE(settings_load());
    EXPECT_EQ(g_settings.frame_hz, 200);
    EXPECT_EQ(g_settings.vbat_min_dv, 101);
    EXPECT_EQ(g_settings.link_timeout_ms, 750);
    EXPECT_EQ(g_settings.events, 0);
}

TEST_F(Settings, EveryCorruptedByteIsDetected)
{
    ASSERT_EQ(settings_set("vbat_min_dv", 99), SET_OK);
    settings_save();
    uint8_t *ee = hal_native_eeprom();
    // magic, layout, length, payload and checksum: flip each byte in turn.
    size_t image = 4 + sizeof(settings_t) + 2;
    for (size_t i = 0; i < image; i++) {
        ee[i] ^= 0x5A;
        settings_defaults(&g_settings);
        g_settings.vbat_min_dv = 42;
        EXPECT_FALSE(settings_load()) << "byte " << i;
        EXPECT_EQ(g_settings.vbat_min_dv, 95) << "defaults after a bad image, byte " << i;
        ee[i] ^= 0x5A;
    }
    EXPECT_TRUE(settings_load());
    EXPECT_EQ(g_settings.vbat_min_dv, 99);
}

TEST_F(Settings, BadValuesChangeNothing)
{
    EXPECT_EQ(settings_set("frame_hz", 75), SET_RANGE);
    EXPECT_EQ(settings_set("frame_hz", 400), SET_RANGE);
    EXPECT_EQ(settings_set("events", 2), SET_RANGE);
    EXPECT_EQ(settings_set("link_timeout_ms", -1), SET_RANGE);
    EXPECT_EQ(settings_set("nonsense", 1), SET_UNKNOWN);
    settings_t d;
    settings_defaults(&d);
    EXPECT_EQ(std::memcmp(&g_settings, &d, sizeof d), 0);
    for (int hz : {50, 100, 200}) EXPECT_EQ(settings_set("frame_hz", hz), SET_OK);
}

TEST_F(Settings, NamesListAndGetAgree)
{
    for (uint8_t i = 0; i < SETTINGS_COUNT; i++) {
        int32_t v = -1;
        std::string name = settings_name(i);
        EXPECT_EQ(settings_find(name.c_str()), (int8_t)i) << name;
        EXPECT_TRUE(settings_get(name.c_str(), &v)) << name;
        EXPECT_GE(v, 0);
    }
    int32_t v;
    EXPECT_FALSE(settings_get("frame", &v));
}

TEST(SettingsChecksum, Fletcher16KnownValue)
{
    // Fletcher-16 of "abcde" is 0xC8F0 (textbook example).
    const uint8_t s[] = {'a', 'b', 'c', 'd', 'e'};
    EXPECT_EQ(settings_checksum(s, sizeof s), 0xC8F0);
}

}  // namespace
