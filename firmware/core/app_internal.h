/*
 * app_internal.h - state shared by app.c (frame, events, input) and
 * app_cmds.c (command handlers). Not for other modules.
 */
#ifndef APP_INTERNAL_H
#define APP_INTERNAL_H

#include "app.h"
#include "dxl.h"
#include "gait.h"
#include "health.h"

/* Multi-line commands run as jobs: one step a loop pass, when the transmit
 * ring has room, so no command ever waits for the link. `walk` and `gait`
 * (while walking) run their gait checks as jobs too, a piece a pass, so the
 * control frames keep their period (JOB_WALK: job_pos 0 checking, 1 starting). */
typedef enum { JOB_NONE = 0, JOB_HELP, JOB_GET, JOB_SCAN, JOB_WALK, JOB_GAIT } job_kind_t;

typedef struct {
    app_state_t state;
    app_state_t move_target;   /* state after the posture move */
    bool torque_on;
    bool at_stance;            /* holding the default stance: walks start from here */
    bool reset_by_watchdog;
    bool servos_ready;         /* the last start-up sequence passed on every servo */
    uint16_t ticks[3 * KIN_NUM_LEGS];   /* goal ticks last sent */
    kin_joints_bam_t q[KIN_NUM_LEGS];   /* joints of those ticks */
    gait_params_t gait;                 /* parameters of the walk (or the next one) */
    uint16_t walk_steps_limit;          /* stop after this many steps (0 = no limit) */
    uint32_t last_rx_ms;                /* last byte from the host */
    bool link_fault_sent;
    job_kind_t job;
    uint8_t job_pos;                    /* line, id or stage of the job (scan: up to 254) */
    uint8_t job_found;
    uint16_t job_cycles;                /* JOB_WALK: the walk's cycles (0 = endless) */
} app_ctx_t;

/* Error replies: (name, code of shared/protocol.md, message). All messages
 * live in one flash list (app_cmds.c); an error is a one-byte index. Some
 * are the start of a longer message (a number, a word or a usage follows).
 * BAD_PARAMS .. GAIT_BUSY follow gait_status_t (1..5); posture_status_t
 * (1..3) uses the first three. */
#define APP_ERRORS(X)                                                       \
    X(BAD_PARAMS, 3, "parameters out of range")                             \
    X(REACH, 5, "target out of reach")                                      \
    X(LIMITS, 6, "target outside joint limits")                             \
    X(UNSTABLE, 7, "unstable: negative stability margin")                   \
    X(GAIT_BUSY, 8, "busy: gait cannot change now")                         \
    X(UNKNOWN_CMD, 1, "unknown command (see help): ")                       \
    X(TOO_MANY, 2, "too many arguments: ")                                  \
    X(MISSING, 2, "missing argument: ")                                     \
    X(USAGE, 2, "usage: ")                                                  \
    X(NOT_NUMBER, 2, "not a number: ")                                      \
    X(NOT_WHOLE, 2, "not a whole number: ")                                 \
    X(UNKNOWN_SETTING, 2, "unknown setting (see get)")                      \
    X(OUTSIDE, 3, "")                                                       \
    X(NOT_SERVO, 3, "no such servo in robot.toml")                          \
    X(RATE, 3, "frame_hz must be 50, 100 or 200")                           \
    X(VALUE, 3, "value out of range")                                       \
    X(TOO_LONG, 4, "line over 63 characters")                               \
    X(PRESENT, 6, "present position outside joint limits")                  \
    X(SERVO_LIMITS, 6, "outside joint limits ")                             \
    X(BUSY, 8, "busy: moving or walking (send stop)")                       \
    X(BUSY_WAIT, 8, "busy: wait for the move or stop to end")               \
    X(NOT_STANCE, 8, "not in the stance: send stand first")                 \
    X(NOT_RELAXED, 8, "busy: relax first")                                  \
    X(SILENT, 9, "servo ")                                                  \
    X(SERVO_ERROR, 10, "servo ")                                            \
    X(BUS, 11, "bus error with servo ")                                     \
    X(HELD, 12, "")                                                         \
    X(VBAT, 13, "supply voltage low: ")                                     \
    X(EEPROM, 14, "settings: EEPROM checksum bad, defaults in use")

#define APP_ERR_ENUM(name, code, text) E_##name,
typedef enum { APP_ERRORS(APP_ERR_ENUM) E_COUNT } app_error_t;
#undef APP_ERR_ENUM

/* `error <code>: <message>` as a whole line; app_error_begin leaves the
 * line open for more (end it with out_end). */
void app_error(app_error_t e);
void app_error_begin(app_error_t e);

extern app_ctx_t g_app;
extern dxl_t g_bus;

/* Runs one command line (tokenised inside); prints its final line or starts a job. */
void app_command(char *line);
/* Advances the running job by one line; returns false when it has finished. */
bool app_job_step(void);
/* Prints the `status` fields after `prefix` ("ok" or "# status"). */
void app_print_status(const FLASH char *prefix, bool event);
/* Runs the servo start-up sequence (dxl_startup); returns servos that passed. */
uint8_t app_servo_startup(void);
/* Motion (gait, posture move) stops at once, the servos hold their last
 * goals, and the state becomes `then`. */
void app_stop_motion(app_state_t then);
/* Halt: app_stop_motion into halted (or relaxed, when relaxed). */
void app_halt(void);
/* Walking, stopping or in a posture move. */
bool app_motion_busy(void);
/* Converts goal ticks to joints for every leg (after gait frames, servo writes). */
void app_sync_joints_from_ticks(void);
/* Sends g_app.ticks after the limit guard; false (fault) when refused. */
bool app_send_goal(void);

#endif
