/* settings.c - settings table, EEPROM image with magic, version and checksum. */
#include "settings.h"

#include <string.h>

#include "flashstr.h"

#include "hal.h"
#include "robot_config.h"

#define SETTINGS_MAGIC 0x4858u /* "HX" */
#define SETTINGS_LAYOUT 1u

settings_t g_settings;

typedef struct {
    const FLASH char *name;
    int32_t min, max;
} setting_desc_t;

static const FLASH char n_frame_hz[] = "frame_hz", n_vbat[] = "vbat_min_dv", n_link[] = "link_timeout_ms",
                        n_events[] = "events";
/* Order matches the field switches below. Kept in flash (RAM is scarce). */
static const FLASH setting_desc_t descs[SETTINGS_COUNT] = {
    {n_frame_hz, 50, ROBOT_GAIT_MAX_FRAME_RATE_HZ},
    {n_vbat, 0, 255},
    {n_link, 0, 60000},
    {n_events, 0, 1},
};

void settings_defaults(settings_t *s)
{
    s->frame_hz = ROBOT_GAIT_FRAME_RATE_HZ;
    s->vbat_min_dv = 95;
    s->link_timeout_ms = 0;
    s->events = 1;
}

uint16_t settings_checksum(const uint8_t *p, uint16_t n)
{
    uint16_t a = 0, b = 0;
    while (n--) {
        a = (uint16_t)((a + *p++) % 255u);
        b = (uint16_t)((b + a) % 255u);
    }
    return (uint16_t)((b << 8) | a);
}

typedef struct {
    uint8_t magic_lo, magic_hi, layout, len;
    settings_t s;
} image_head_t;

bool settings_load(void)
{
    image_head_t img;
    uint8_t ck[2];
    hal_eeprom_read(SETTINGS_EEPROM_ADDR, &img, sizeof img);
    hal_eeprom_read(SETTINGS_EEPROM_ADDR + sizeof img, ck, 2);
    uint16_t want = settings_checksum((const uint8_t *)&img, sizeof img);
    bool good = img.magic_lo == (SETTINGS_MAGIC & 0xFFu) && img.magic_hi == (SETTINGS_MAGIC >> 8) &&
                img.layout == SETTINGS_LAYOUT && img.len == sizeof(settings_t) &&
                ck[0] == (uint8_t)want && ck[1] == (uint8_t)(want >> 8);
    settings_t d;
    settings_defaults(&d);
    if (!good) {
        g_settings = d;
        return false;
    }
    /* A good image is still range-checked field by field through settings_set. */
    g_settings = d;
    for (uint8_t i = 0; i < SETTINGS_COUNT; i++) {
        int32_t v = 0;
        switch (i) {
        case 0: v = img.s.frame_hz; break;
        case 1: v = img.s.vbat_min_dv; break;
        case 2: v = img.s.link_timeout_ms; break;
        default: v = img.s.events; break;
        }
        if (settings_set_index(i, v) != SET_OK) {
            g_settings = d;
            return false;
        }
    }
    return true;
}

void settings_save(void)
{
    image_head_t img;
    memset(&img, 0, sizeof img);
    img.magic_lo = SETTINGS_MAGIC & 0xFFu;
    img.magic_hi = SETTINGS_MAGIC >> 8;
    img.layout = SETTINGS_LAYOUT;
    img.len = sizeof(settings_t);
    img.s = g_settings;
    uint16_t ck = settings_checksum((const uint8_t *)&img, sizeof img);
    uint8_t ckb[2] = {(uint8_t)ck, (uint8_t)(ck >> 8)};
    hal_eeprom_write(SETTINGS_EEPROM_ADDR, &img, sizeof img);
    hal_eeprom_write(SETTINGS_EEPROM_ADDR + sizeof img, ckb, 2);
}

int8_t settings_find(const char *name)
{
    for (uint8_t i = 0; i < SETTINGS_COUNT; i++) {
        const FLASH char *f = descs[i].name;
        const char *p = name;
        while (*f && *f == *p) f++, p++;
        if (*f == '\0' && *p == '\0') return (int8_t)i;
    }
    return -1;
}

set_result_t settings_set(const char *name, int32_t value) { return settings_set_index(settings_find(name), value); }

set_result_t settings_set_index(int8_t i, int32_t value)
{
    if (i < 0 || i >= (int8_t)SETTINGS_COUNT) return SET_UNKNOWN;
    if (value < descs[i].min || value > descs[i].max) return SET_RANGE;
    switch (i) {
    case 0:
        /* The tick timer divides evenly only at these rates. */
        if (value != 50 && value != 100 && value != 200) return SET_RANGE;
        g_settings.frame_hz = (uint16_t)value;
        break;
    case 1: g_settings.vbat_min_dv = (uint8_t)value; break;
    case 2: g_settings.link_timeout_ms = (uint16_t)value; break;
    default: g_settings.events = (uint8_t)value; break;
    }
    return SET_OK;
}

bool settings_get(const char *name, int32_t *value) { return settings_get_index(settings_find(name), value); }

bool settings_get_index(int8_t i, int32_t *value)
{
    switch (i) {
    case 0: *value = g_settings.frame_hz; return true;
    case 1: *value = g_settings.vbat_min_dv; return true;
    case 2: *value = g_settings.link_timeout_ms; return true;
    case 3: *value = g_settings.events; return true;
    default: return false;
    }
}

const FLASH char *settings_name(uint8_t i) { return i < SETTINGS_COUNT ? descs[i].name : FSTR(""); }
