/*
 * settings.h - user settings, kept in RAM and saved to EEPROM with a checksum.
 *
 * The EEPROM image is: magic (2 bytes), layout version, payload length,
 * payload, Fletcher-16 of everything before it. A bad image (fresh chip,
 * another firmware, a torn write) is never used: defaults are loaded instead.
 */
#ifndef SETTINGS_H
#define SETTINGS_H

#include <stdbool.h>
#include <stdint.h>

#include "flashstr.h"

typedef struct {
    uint16_t frame_hz;        /* control-loop rate: 50, 100 or 200 */
    uint16_t link_timeout_ms; /* 0 = off; else a silent link stops a walk */
    uint8_t vbat_min_dv;      /* low-battery threshold, 0.1 V */
    uint8_t events;           /* 1 = gait phase events on */
} settings_t;

typedef enum { SET_OK = 0, SET_UNKNOWN, SET_RANGE } set_result_t;

#define SETTINGS_EEPROM_ADDR 0u
#define SETTINGS_COUNT 4u
#define SETTING_FRAME_HZ 0 /* index of frame_hz */

extern settings_t g_settings;

void settings_defaults(settings_t *s);
/* Loads from EEPROM into g_settings; false (and defaults) when the image is bad. */
bool settings_load(void);
void settings_save(void);
/* Looks a setting up by name; SET_UNKNOWN / SET_RANGE leave it unchanged. */
set_result_t settings_set(const char *name, int32_t value);
bool settings_get(const char *name, int32_t *value);
/* The same by index (0 .. SETTINGS_COUNT-1); settings_find gives -1 for an unknown name. */
int8_t settings_find(const char *name);
set_result_t settings_set_index(int8_t i, int32_t value);
bool settings_get_index(int8_t i, int32_t *value);
/* Name of setting i, for listing. */
const FLASH char *settings_name(uint8_t i);
/* Fletcher-16 over n bytes (exposed for tests). */
uint16_t settings_checksum(const uint8_t *p, uint16_t n);

#endif
