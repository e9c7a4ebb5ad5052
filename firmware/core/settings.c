/* settings.c - settings table, EEPROM image with magic, version and checksum. */
#include "settings.h"

#include <stddef.h>
#include <string.h>

#include "cmd.h"
#include "flashstr.h"
#include "fmt.h"

#include "hal.h"
#include "robot_config.h"

#define SETTINGS_MAGIC 0x4858u /* "HX" */
#define SETTINGS_LAYOUT 1u

settings_t g_settings;

/* In the order of the field table below. Kept in flash (RAM is scarce). */
static const FLASH char NAMES[] = "frame_hz\0vbat_min_dv\0link_timeout_ms\0events";

/* Where each setting lives in settings_t, and its range. */
typedef struct {
    uint8_t offset, wide; /* wide: uint16_t, else uint8_t */
    uint16_t min, max;
} setting_desc_t;

static const FLASH setting_desc_t descs[SETTINGS_COUNT] = {
    {offsetof(settings_t, frame_hz), 1, 50, ROBOT_GAIT_MAX_FRAME_RATE_HZ},
    {offsetof(settings_t, vbat_min_dv), 0, 0, 255},
    {offsetof(settings_t, link_timeout_ms), 1, 0, 60000},
    {offsetof(settings_t, events), 0, 0, 1},
};

/* Out of line, as settings_defaults: each caller would carry a copy. */
static __attribute__((noinline)) uint16_t field_get(const settings_t *s, uint8_t i)
{
    const uint8_t *p = (const uint8_t *)s + descs[i].offset;
    return descs[i].wide ? *(const uint16_t *)(const void *)p : *p;
}

static void field_set(settings_t *s, uint8_t i, uint16_t v)
{
    uint8_t *p = (uint8_t *)s + descs[i].offset;
    if (descs[i].wide) *(uint16_t *)(void *)p = v;
    else *p = (uint8_t)v;
}

__attribute__((noinline)) void settings_defaults(settings_t *s)
{
    s->frame_hz = ROBOT_GAIT_FRAME_RATE_HZ;
    s->vbat_min_dv = 95;
    s->link_timeout_ms = 0;
    s->events = 1;
}

uint16_t settings_checksum(const uint8_t *p, uint16_t n)
{
    uint16_t a = 0, b = 0;
    /* a and b stay below 255, so one subtraction is the modulo. */
    while (n--) {
        a = (uint16_t)(a + *p++);
        if (a >= 255u) a = (uint16_t)(a - 255u);
        b = (uint16_t)(b + a);
        if (b >= 255u) b = (uint16_t)(b - 255u);
    }
    return (uint16_t)((b << 8) | a);
}

/* The EEPROM image; the checksum covers everything before ck. */
typedef struct {
    uint8_t magic_lo, magic_hi, layout, len;
    settings_t s;
    uint8_t ck[2];
} image_t;
#define IMAGE_SUMMED offsetof(image_t, ck)

bool settings_load(void)
{
    image_t img;
    hal_eeprom_read(SETTINGS_EEPROM_ADDR, &img, sizeof img);
    uint16_t want = settings_checksum((const uint8_t *)&img, IMAGE_SUMMED);
    bool good = img.magic_lo == (SETTINGS_MAGIC & 0xFFu) && img.magic_hi == (SETTINGS_MAGIC >> 8) &&
                img.layout == SETTINGS_LAYOUT && img.len == sizeof(settings_t) &&
                img.ck[0] == (uint8_t)want && img.ck[1] == (uint8_t)(want >> 8);
    /* A good image is still range-checked field by field through settings_set. */
    settings_defaults(&g_settings);
    for (uint8_t i = 0; good && i < SETTINGS_COUNT; i++)
        good = settings_set_index((int8_t)i, field_get(&img.s, i)) == SET_OK;
    if (!good) settings_defaults(&g_settings);
    return good;
}

void settings_save(void)
{
    image_t img;
    memset(&img, 0, sizeof img);
    img.magic_lo = SETTINGS_MAGIC & 0xFFu;
    img.magic_hi = SETTINGS_MAGIC >> 8;
    img.layout = SETTINGS_LAYOUT;
    img.len = sizeof(settings_t);
    img.s = g_settings;
    uint16_t ck = settings_checksum((const uint8_t *)&img, IMAGE_SUMMED);
    img.ck[0] = (uint8_t)ck;
    img.ck[1] = (uint8_t)(ck >> 8);
    hal_eeprom_write(SETTINGS_EEPROM_ADDR, &img, sizeof img);
}

int8_t settings_find(const char *name)
{
    const FLASH char *f = NAMES;
    for (uint8_t i = 0; i < SETTINGS_COUNT; i++, f = fmt_next(f))
        if (cmd_word_eq(f, name)) return (int8_t)i;
    return -1;
}

set_result_t settings_set(const char *name, int32_t value) { return settings_set_index(settings_find(name), value); }

set_result_t settings_set_index(int8_t i, int32_t value)
{
    if (i < 0 || i >= (int8_t)SETTINGS_COUNT) return SET_UNKNOWN;
    if (value < descs[i].min || value > descs[i].max) return SET_RANGE;
    /* The tick timer divides evenly only at these rates. */
    if (i == SETTING_FRAME_HZ && value != 50 && value != 100 && value != 200) return SET_RANGE;
    field_set(&g_settings, (uint8_t)i, (uint16_t)value);
    return SET_OK;
}

bool settings_get(const char *name, int32_t *value) { return settings_get_index(settings_find(name), value); }

bool settings_get_index(int8_t i, int32_t *value)
{
    if (i < 0 || i >= (int8_t)SETTINGS_COUNT) return false;
    *value = field_get(&g_settings, (uint8_t)i);
    return true;
}

const FLASH char *settings_name(uint8_t i) { return i < SETTINGS_COUNT ? fmt_nth(NAMES, i) : FSTR(""); }
