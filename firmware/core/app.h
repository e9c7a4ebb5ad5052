/*
 * app.h - the firmware application: states, the fixed-rate control frame,
 * events and safety (shared/protocol.md is the user-facing description).
 *
 * Main loop (firmware/avr/main.c): app_init once, then forever
 *   hal_wdt_kick(); app_loop_once(); and hal_idle() when it returns false.
 * app_loop_once runs the control frame when the tick timer says one is due
 * (one SYNC_WRITE of 18 goal ticks, then one servo's health), and between
 * frames reads host bytes and runs commands. Nothing in it waits for longer
 * than one bus transaction's timeout.
 *
 * Safety, enforced here whatever the gait, posture or a command computes:
 * every goal tick is checked against its servo's joint-limit window (from
 * robot_config.h) before any SYNC_WRITE or WRITE; a frame that fails the check
 * sends nothing and puts the robot in the fault state.
 */
#ifndef APP_H
#define APP_H

#include <stdbool.h>
#include <stdint.h>

#include "flashstr.h"
#include "kin.h"

typedef enum {
    APP_RELAXED = 0, /* torque off */
    APP_STANDING,    /* holding a posture (the stance, a pose, or a servo command) */
    APP_WALKING,
    APP_STOPPING,    /* finishing the step, then standing */
    APP_SITTING,
    APP_MOVING,      /* a posture move under way (stand, sit, pose) */
    APP_HALTED,      /* after `!` or a watchdog reset: holding, motion refused */
    APP_FAULT,       /* a servo or the supply failed: holding, motion refused */
    APP_NUM_STATES
} app_state_t;

/* Boots: prints `# boot ...`, starts the tick at the configured rate. */
void app_init(bool watchdog_reset, bool settings_ok);
/* One pass of the main loop; false when there was nothing to do (idle). */
bool app_loop_once(void);

/* ---- pieces, exposed for tests and for the command handlers ---- */
void app_frame(void);
void app_host_byte(uint8_t c);
app_state_t app_state(void);
const FLASH char *app_state_name(app_state_t s);
/* The goal ticks last sent (leg 0 coxa first). */
const uint16_t *app_goal_ticks(void);
/* true when every tick is inside its servo's joint-limit window. */
bool app_ticks_within_limits(const uint16_t ticks[3 * KIN_NUM_LEGS]);
/* Joint-limit window of servo index i (0..17) in ticks, inclusive. */
uint16_t app_tick_min(uint8_t i);
uint16_t app_tick_max(uint8_t i);

typedef struct {
    uint32_t frames;        /* control frames run */
    /* Since the last stats reset (app_stats_reset_window), in one block;
     * `stats` prints the first two straight from here. */
    uint32_t window_frames; /* frames */
    uint32_t overruns;      /* ticks missed (a frame or command ran late) */
    uint32_t busy_us_sum;   /* time spent in frames */
    uint16_t busy_us_max;
    uint16_t sync_writes_refused; /* frames the limit guard stopped (since boot) */
} app_stats_t;
const app_stats_t *app_stats(void);
void app_stats_reset_window(void);

#endif
