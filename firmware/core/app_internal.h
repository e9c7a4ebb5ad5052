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
    uint16_t job_pos;
    uint8_t job_found;
    uint16_t job_cycles;                /* JOB_WALK: the walk's cycles (0 = endless) */
} app_ctx_t;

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
/* Halt: motion stops at once, servos hold. */
void app_halt(void);
/* Converts goal ticks to joints for every leg (after gait frames, servo writes). */
void app_sync_joints_from_ticks(void);
/* Sends g_app.ticks after the limit guard; false (fault) when refused. */
bool app_send_goal(void);

#endif
