/* app_cmds.c - the commands of shared/protocol.md: checks, then actions. */
#include <stddef.h>
#include <string.h>

#include "app_internal.h"
#include "cmd.h"
#include "fixmath.h" /* posture.h uses FIX_DEG_TO_BAM */
#include "fmt.h"
#include "hal.h"
#include "posture.h"
#include "robot_config.h"
#include "settings.h"
#include "version.h"

#define NOINLINE __attribute__((noinline))
#define STRINGIFY_(x) #x
#define STRINGIFY(x) STRINGIFY_(x)

/* ---- the table -------------------------------------------------------------- */
/* (name, handler, words after the command min..max, argument specs, usage).
 * The usage lines are one flash list in this order; `help` prints them, the
 * long form is shared/protocol.md. A handler shared by several commands
 * tells them apart by cur_cmd. */
#define COMMANDS(X)                                                                     \
    X(HELP, c_help, 0, 0, A_NONE, "help")                                               \
    X(VERSION, c_version, 0, 0, A_NONE, "version")                                      \
    X(STATUS, c_status, 0, 0, A_NONE, "status (also ?)")                                         \
    X(STATS, c_stats, 0, 0, A_NONE, "stats (frame timing since the last stats)")                                            \
    X(STAND, c_stand, 0, 0, A_NONE, "stand")                                            \
    X(SIT, c_stand, 0, 0, A_NONE, "sit")                                                \
    X(RELAX, c_torque, 0, 0, A_NONE, "relax (torque off)")                                        \
    X(TORQUE, c_torque, 1, 1, A_NONE, "torque on|off")                                  \
    X(GAIT, c_gait, 1, 1, A_NONE, "gait tripod|ripple|wave")                            \
    X(WALK, c_walk, 3, 6, A_WALK, "walk <length_mm> <height_mm> <period_s> [cycles] [heading_deg] [turn_deg]") \
    X(STOP, c_stop, 0, 0, A_NONE, "stop (finish the step, then stand)")                                               \
    X(POSE, c_pose, 6, 6, A_POSE, "pose <x> <y> <z> <roll> <pitch> <yaw> (mm, deg)")    \
    X(IK, c_ik, 3, 3, A_IK, "ik <x> <y> <z> (mm, nothing moves)")                                      \
    X(FK, c_ik, 3, 3, A_FK, "fk <t1> <t2> <t3> (deg, nothing moves)")                                  \
    X(SERVO, c_servo, 1, 2, A_SERVO, "servo <id> [ticks]")                              \
    X(PING, c_servo, 1, 1, A_SERVO, "ping <id>")                                         \
    X(SCAN, c_scan, 0, 0, A_NONE, "scan (ping ids 0..253)")                                               \
    X(GET, c_get, 0, 1, A_NONE, "get [name]")                                           \
    X(SET, c_set, 2, 2, A_NONE, "set <name> <value>")                                   \
    X(SAVE, c_save, 0, 0, A_NONE, "save (settings to EEPROM)")                                               \
    X(LOAD, c_save, 0, 0, A_NONE, "load (settings from EEPROM)")                                               \
    X(DEFAULTS, c_save, 0, 0, A_NONE, "defaults")                                       \
    X(SELFTEST, c_selftest, 1, 1, A_NONE, "selftest wdt (hangs: the watchdog resets)")

#define CMD_ENUM(name, fn, lo, hi, args, usage) CMD_##name,
enum { COMMANDS(CMD_ENUM) NUM_COMMANDS };
#undef CMD_ENUM

/* ---- error replies ------------------------------------------------------------ */
/* One flash list of "<code byte><message>" (app_internal.h). */
#define APP_ERR_TEXT(name, code, text) ERR_CODE_##code text "\0"
#define ERR_CODE_1 "\1"
#define ERR_CODE_2 "\2"
#define ERR_CODE_3 "\3"
#define ERR_CODE_4 "\4"
#define ERR_CODE_5 "\5"
#define ERR_CODE_6 "\6"
#define ERR_CODE_7 "\7"
#define ERR_CODE_8 "\10"
#define ERR_CODE_9 "\11"
#define ERR_CODE_10 "\12"
#define ERR_CODE_11 "\13"
#define ERR_CODE_12 "\14"
#define ERR_CODE_13 "\15"
#define ERR_CODE_14 "\16"
static const FLASH char ERRORS[] = APP_ERRORS(APP_ERR_TEXT);

void app_error_begin(app_error_t e)
{
    const FLASH char *p = fmt_nth(ERRORS, (uint8_t)e);
    out_error_begin((uint8_t)*p);
    out_fstr(p + 1);
}

void app_error(app_error_t e)
{
    app_error_begin(e);
    out_end();
}

/* The error, then a word of the command line. */
static void error_word(app_error_t e, const char *word)
{
    app_error_begin(e);
    out_str(word);
    out_end();
}

/* A gait (1..5) or posture (1..3) status: BAD_PARAMS .. GAIT_BUSY in order. */
static void error_status(uint8_t st, uint8_t last)
{
    app_error(st >= 1 && st <= last ? (app_error_t)(E_BAD_PARAMS + st - 1u) : E_BAD_PARAMS);
}

static void out_range(int32_t lo, int32_t hi, uint8_t decimals)
{
    out_fixed(lo, decimals);
    out_fstr(FSTR(".."));
    out_fixed(hi, decimals);
}

/* ---- unit conversions (command path only, not per frame) ----------------- */
/* v * mul / div rounded to nearest, halves away from zero. One shared copy:
 * inlined 32-bit arithmetic costs flash on the AVR. */
typedef enum { U_MM_TO_Q4 = 0, U_DEG_TO_BAM, U_Q4_TO_MM, U_BAM_TO_DEG, U_RAW, U_WHOLE } unit_t;
/* mm with 1 decimal (x10) <-> Q4 mm (x16); degrees with 2 decimals (x100)
 * <-> bam (65536 / 36000 = 4096 / 2250). */
static const FLASH int16_t SCALE[4][2] = {{8, 5}, {4096, 2250}, {5, 8}, {1125, 2048}};

static NOINLINE int32_t convert(int32_t v, uint8_t unit)
{
    if (unit >= U_RAW) return v;
    int16_t div = SCALE[unit][1];
    return (v * SCALE[unit][0] + (v >= 0 ? div / 2 : -div / 2)) / div;
}

/* ---- arguments -------------------------------------------------------------- */
/* `count` arguments in a row of one kind: a decimal number with `decimals`
 * places (U_WHOLE: a whole number only), lo..hi in those units, stored
 * converted by `unit` (int16: Q4 mm, bam, ms, ticks...). */
typedef struct {
    int32_t lo, hi;
    uint8_t decimals, unit, count;
} arg_spec_t;

/* Ranges of shared/protocol.md. */
static const FLASH arg_spec_t ARGS[] = {
#define A_WALK 0
    {0, 2000, 1, U_MM_TO_Q4, 1},         /* length, mm */
    {1, 1000, 1, U_MM_TO_Q4, 1},         /* height, mm */
    {200, 60000, 3, U_RAW, 1},           /* period, s -> ms */
    {0, 10000, 0, U_WHOLE, 1},           /* cycles */
    {-36000, 36000, 2, U_DEG_TO_BAM, 1}, /* heading, deg (+-360 folds into the bam circle) */
    {-9000, 9000, 2, U_DEG_TO_BAM, 1},   /* turn, deg per cycle */
#define A_POSE 6
    {-800, 800, 1, U_MM_TO_Q4, 3},
    {-4500, 4500, 2, U_DEG_TO_BAM, 3},
#define A_IK 8
    {-5000, 5000, 1, U_MM_TO_Q4, 3},
#define A_FK 9
    {-18000, 18000, 2, U_DEG_TO_BAM, 3},
#define A_SERVO 10 /* also ping: the id */
    {0, 253, 0, U_WHOLE, 1},
    {0, ROBOT_SERVO_MAX_TICKS, 0, U_WHOLE, 1},
#define A_SET 12
    {-2000000000L, 2000000000L, 0, U_WHOLE, 1},
#define A_NONE 0xFF
};
_Static_assert(sizeof ARGS / sizeof ARGS[0] == A_SET + 1, "the A_* indices match the table");

/* One number by spec; prints its own error. */
static bool arg_number(const char *s, const FLASH arg_spec_t *a, int32_t *out)
{
    uint8_t decimals = a->decimals;
    int32_t v;
    if (a->unit == U_WHOLE && strchr(s, '.')) {
        error_word(E_NOT_WHOLE, s);
        return false;
    }
    if (!cmd_parse_fixed(s, decimals, &v)) {
        error_word(E_NOT_NUMBER, s);
        return false;
    }
    if (v < a->lo || v > a->hi) {
        app_error_begin(E_OUTSIDE);
        out_str(s);
        out_fstr(FSTR(" outside "));
        out_range(a->lo, a->hi, decimals);
        out_end();
        return false;
    }
    *out = v;
    return true;
}

/* argv[0..n-1] by the specs from a, converted into out[]. A heading of
 * +-360 deg is +-65536 bam: the int16_t keeps it on the circle. */
static bool parse_args(char **argv, uint8_t n, const FLASH arg_spec_t *a, int16_t *out)
{
    uint8_t in_run = 0;
    for (uint8_t i = 0; i < n; i++) {
        int32_t v;
        if (!arg_number(argv[i], a, &v)) return false;
        out[i] = (int16_t)convert(v, a->unit);
        if (++in_run == a->count) {
            a++;
            in_run = 0;
        }
    }
    return true;
}

/* ---- replies ---------------------------------------------------------------- */
/* A whole line: fmt with v[] (cmd.h OUT_V*). */
static void reply(const FLASH char *fmt, const int16_t *v)
{
    out_begin();
    out_values(fmt, v);
    out_end();
}

static void ok(void) { reply(FSTR("ok"), NULL); }

static void reply_dxl_error(dxl_result_t r, uint8_t id)
{
    bool silent = r == DXL_TIMEOUT || r == DXL_ECHO;
    bool servo = r == DXL_SERVO_ERROR;
    app_error_begin(silent ? E_SILENT : servo ? E_SERVO_ERROR : E_BUS);
    out_i32(id);
    if (silent) {
        out_fstr(FSTR(" did not answer"));
    } else if (servo) {
        out_fstr(FSTR(" reported "));
        const FLASH char *sep = FSTR("");
        uint8_t bits = g_bus.last_error; /* shifted a bit a turn: no variable shifts */
        for (uint8_t bit = 0; bits; bit++, bits >>= 1) {
            if (!(bits & 1u)) continue;
            out_fstr(sep);
            out_fstr(dxl_error_label(bit));
            sep = FSTR(",");
        }
    } else {
        out_fstr(FSTR(": "));
        out_fstr(dxl_result_name(r));
    }
    out_end();
}

/* ---- state guards ------------------------------------------------------------ */
/* Motion commands are refused while halted or in a fault. */
static bool guard_motion_allowed(void)
{
    if (g_app.state != APP_HALTED && g_app.state != APP_FAULT) return true;
    app_error_begin(E_HELD);
    out_fstr(app_state_name(g_app.state));
    out_fstr(FSTR(": send stand or relax first"));
    out_end();
    return false;
}

static bool guard_not_busy(void)
{
    if (!app_motion_busy()) return true;
    app_error(E_BUSY);
    return false;
}

/* A new motion of its own: neither busy nor halted (sit, pose, servo). */
static NOINLINE bool guard_may_move(void) { return guard_not_busy() && guard_motion_allowed(); }

/* Present joints of every servo (the robot may have been moved by hand). */
static bool read_present_joints(void)
{
    /* Servos powered after boot still have the factory return delay. */
    if (!g_app.servos_ready) app_servo_startup();
    for (uint8_t i = 0; i < ROBOT_NUM_SERVOS; i++) {
        uint8_t id = dxl_robot_ids[i];
        dxl_result_t r = dxl_read_u16(&g_bus, id, DXL_ADDR_PRESENT_POSITION, &g_app.ticks[i]);
        if (r != DXL_OK) {
            reply_dxl_error(r, id);
            return false;
        }
    }
    app_sync_joints_from_ticks();
    return true;
}

/* Torque on, holding the goals in g_app.ticks (checked first); false after
 * its error reply. */
static bool torque_on(void)
{
    if (!app_ticks_within_limits(g_app.ticks)) {
        app_error(E_PRESENT);
        return false;
    }
    app_send_goal();
    dxl_result_t r = dxl_torque_all(&g_bus, true);
    if (r != DXL_OK) {
        reply_dxl_error(r, DXL_BROADCAST_ID);
        return false;
    }
    g_app.torque_on = true;
    return true;
}

/* Plans a posture move to the stance at (radius, height), moved by pose;
 * replies `ok` or the error. */
static void start_posture(int16_t radius_q4mm, int16_t height_q4mm, const kin_pose_t *pose,
                          app_state_t then, bool at_stance)
{
    kin_joints_bam_t target[KIN_NUM_LEGS];
    posture_status_t st = posture_target(radius_q4mm, height_q4mm, pose, target);
    if (st == POSTURE_OK) {
        /* Where the servos are now: ours when torque is on and the state is known. */
        bool known = g_app.torque_on && g_app.state != APP_RELAXED;
        if (known) app_sync_joints_from_ticks(); /* the goals last sent, whatever sent them */
        else if (!read_present_joints()) return;
        st = posture_start(g_app.q, target, (uint16_t)POSTURE_DEFAULT_RATE_BAM_PER_S, g_settings.frame_hz);
    }
    if (st != POSTURE_OK) {
        error_status(st, POSTURE_ERR_JOINT_LIMIT);
        return;
    }
    /* Goal = present first, so switching torque on does not jerk. */
    if (!g_app.torque_on && !torque_on()) {
        posture_cancel();
        return;
    }
    gait_halt();
    g_app.state = APP_MOVING;
    g_app.move_target = then;
    g_app.at_stance = at_stance;
    ok();
}

/* ---- handlers ---------------------------------------------------------------- */
/* argv[0] is the command word; v[] its numeric arguments, parsed and
 * converted by the command's specs (zero when absent). cur_cmd tells the
 * commands that share a handler apart. */
typedef void (*handler_t)(uint8_t argc, char **argv, const int16_t *v);
static uint8_t cur_cmd;
static const FLASH char *cur_usage;

static void error_usage(app_error_t e, const FLASH char *usage)
{
    app_error_begin(e);
    out_fstr(usage);
    out_end();
}

/* `usage: ` and the running command's usage line (a bad keyword). */
static NOINLINE void usage_error(void) { error_usage(E_USAGE, cur_usage); }

/* help, scan, get (all settings): lines a loop pass (app_job_step). */
static NOINLINE void start_job(job_kind_t kind)
{
    g_app.job = kind;
    g_app.job_pos = 0;
    g_app.job_found = 0;
}

static void c_help(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    start_job(JOB_HELP);
}

static void c_version(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    reply(FSTR("ok fw=" FW_NAME " version=" FW_VERSION " protocol=" STRINGIFY(FW_PROTOCOL_VERSION)
               " robot=" ROBOT_DESC_SHA8),
          NULL);
}

static const FLASH char GAIT_NAMES[] = "tripod\0ripple\0wave";

static NOINLINE const FLASH char *gait_name(uint8_t type)
{
    return fmt_nth(GAIT_NAMES, type < GAIT_NUM_TYPES ? type : 0);
}

void app_print_status(const FLASH char *prefix, bool event)
{
    int32_t v[5] = {g_settings.frame_hz, gait_step(), (int32_t)hal_millis(), health_vbat_dv(),
                    health_fault_count()};
    out_begin();
    out_fstr(prefix);
    out_fstr(FSTR(" state="));
    out_fstr(app_state_name(g_app.state));
    out_fstr(FSTR(" gait="));
    out_fstr(gait_name(g_app.gait.type));
    out_values32(FSTR(" frame_hz=" OUT_V0 " step=" OUT_V0 " t_ms=" OUT_V0 " vbat=" OUT_V1 " faults=" OUT_V0),
                 v);
    if (event) out_end_event();
    else out_end();
}

static void c_status(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    app_print_status(FSTR("ok"), false);
}

_Static_assert(offsetof(app_stats_t, overruns) == offsetof(app_stats_t, window_frames) + sizeof(uint32_t),
               "c_stats prints window_frames and overruns as two int32_t in a row");

static void c_stats(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    const app_stats_t *s = app_stats();
    int32_t o[4] = {(int32_t)(s->window_frames ? s->busy_us_sum / s->window_frames : 0), s->busy_us_max,
                    (int32_t)out_events_dropped(), s->sync_writes_refused};
    out_begin();
    out_values32(FSTR("ok frames=" OUT_V0 " overruns=" OUT_V0), (const int32_t *)(const void *)&s->window_frames);
    out_values32(FSTR(" frame_us=" OUT_V0 " frame_max_us=" OUT_V0 " events_dropped=" OUT_V0 " refused=" OUT_V0), o);
    out_end();
    app_stats_reset_window();
}

/* stand and sit: the same move to another stance. */
static void c_stand(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    bool sit = cur_cmd == CMD_SIT;
    if (sit ? !guard_may_move() : !guard_not_busy()) return;
    start_posture(sit ? KIN_SIT_RADIUS_Q4MM : KIN_STANCE_RADIUS_Q4MM, sit ? KIN_SIT_HEIGHT_Q4MM : KIN_STANCE_HEIGHT_Q4MM,
                  NULL, sit ? APP_SITTING : APP_STANDING, !sit);
}

static void relax_all(void)
{
    app_stop_motion(APP_RELAXED);
    dxl_result_t r = dxl_torque_all(&g_bus, false);
    g_app.torque_on = false;
    if (r == DXL_OK) ok();
    else reply_dxl_error(r, DXL_BROADCAST_ID);
}

/* torque on|off, and relax (= torque off). */
static void c_torque(uint8_t argc, char **argv, const int16_t *v)
{
    (void)v;
    if (argc == 1 || cmd_word_eq(FSTR("off"), argv[1])) {
        relax_all();
        return;
    }
    if (!cmd_word_eq(FSTR("on"), argv[1])) {
        usage_error();
        return;
    }
    if (!guard_not_busy()) return;
    if (!g_app.torque_on) {
        /* Hold where the servos are now. */
        if (!read_present_joints() || !torque_on()) return;
        if (g_app.state == APP_RELAXED) g_app.state = APP_STANDING;
        g_app.at_stance = false;
    }
    ok();
}

/* `walk` may start or change the walk now (else prints why not). */
static bool walk_allowed(void)
{
    if (!guard_motion_allowed()) return false;
    if (g_app.state == APP_MOVING || g_app.state == APP_STOPPING) {
        app_error(E_BUSY_WAIT);
        return false;
    }
    if (g_app.state != APP_WALKING && !(g_app.state == APP_STANDING && g_app.at_stance)) {
        app_error(E_NOT_STANCE);
        return false;
    }
    return true;
}

static void reply_gait_error(gait_status_t st) { error_status((uint8_t)st, GAIT_ERR_STATE); }

/* The end of `gait`: new parameters while walking (checked), or for the next walk. */
static void gait_apply(const gait_params_t *p)
{
    if (g_app.state == APP_WALKING) {
        gait_status_t st = gait_set_params(p);
        if (st != GAIT_OK) {
            reply_gait_error(st);
            return;
        }
    } else if (g_app.state == APP_STOPPING) {
        app_error(E_BUSY_WAIT);
        return;
    }
    g_app.gait = *p;
    out_begin();
    out_fstr(FSTR("ok gait="));
    out_fstr(gait_name(p->type));
    out_end();
}

static void c_gait(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)v;
    uint8_t type = 0;
    while (!cmd_word_eq(gait_name(type), argv[1]))
        if (++type == GAIT_NUM_TYPES) {
            usage_error();
            return;
        }
    gait_params_t p = g_app.gait;
    p.type = type;
    if (g_app.state == APP_WALKING) {
        /* Checked in pieces between frames (job_check), then applied. */
        gait_check_begin(&p);
        start_job(JOB_GAIT);
        return;
    }
    gait_apply(&p);
}

static void c_walk(uint8_t argc, char **argv, const int16_t *v)
{
    /* length and height (Q4 mm), period (ms), cycles, heading and turn
     * (bam); the optional ones are 0. */
    (void)argc; (void)argv;
    if (!walk_allowed()) return;
    uint8_t vbat = health_vbat_dv();
    if (vbat && vbat < g_settings.vbat_min_dv) {
        app_error_begin(E_VBAT);
        out_fixed(vbat, 1);
        out_fstr(FSTR(" V"));
        out_end();
        return;
    }
    gait_params_t p = g_app.gait;
    p.step_length_q4mm = v[0];
    p.step_height_q4mm = v[1];
    p.period_ms = (uint16_t)v[2];
    p.heading_bam = v[4];
    p.turn_bam = v[5];
    p.frame_hz = g_settings.frame_hz;
    /* The checks (tens of ms) run in pieces between frames, then the start
     * (one swing stage a piece) or the change: job_check. */
    gait_check_begin(&p);
    start_job(JOB_WALK);
    g_app.job_cycles = (uint16_t)v[3];
}

/* The end of `walk`: bookkeeping and the final line, or the error (also
 * the error of a `gait` check). Ends the job. */
static void walk_done(gait_status_t st)
{
    g_app.job = JOB_NONE;
    if (st != GAIT_OK) {
        reply_gait_error(st);
        return;
    }
    const gait_params_t *p = gait_check_params();
    g_app.gait = *p;
    g_app.state = APP_WALKING;
    g_app.at_stance = false;
    g_app.link_fault_sent = false;
    uint16_t steps = (uint16_t)(g_app.job_cycles * gait_steps_per_cycle(p->type));
    g_app.walk_steps_limit = g_app.job_cycles ? (uint16_t)(gait_step() + steps) : 0;
    int16_t o[2] = {(int16_t)gait_frames_per_step(), (int16_t)convert(gait_check_margin_q4mm(), U_Q4_TO_MM)};
    reply(FSTR("ok frames_per_step=" OUT_V0 " margin=" OUT_V1), o);
}

/* One piece of a `walk` or `gait` check, start or change (JOB_WALK,
 * JOB_GAIT); the state is checked again every piece (a halt, a fault or the
 * end of the walk may come between). false when finished. */
static bool job_check(void)
{
    gait_status_t st;
    bool walk = g_app.job == JOB_WALK;
    if (walk && !walk_allowed()) {
        /* A start under way was abandoned by the halt or fault (gait_halt). */
        g_app.job = JOB_NONE;
        return false;
    }
    if (g_app.job_pos == 0) { /* checking */
        if (gait_check_step(&st)) return true;
        if (st != GAIT_OK) {
            walk_done(st); /* ends the job with the error, walk or gait */
            return false;
        }
        if (!walk) {
            g_app.job = JOB_NONE;
            gait_apply(gait_check_params());
            return false;
        }
        if (g_app.state == APP_WALKING) {
            walk_done(gait_set_params(gait_check_params()));
            return false;
        }
        st = gait_start_begin(gait_check_params());
        if (st != GAIT_OK) {
            walk_done(st);
            return false;
        }
        g_app.job_pos = 1; /* starting */
        return true;
    }
    if (gait_start_step(&st)) return true;
    walk_done(st);
    return false;
}

static void c_stop(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    if (g_app.state == APP_WALKING) {
        gait_status_t st = gait_request_stop();
        if (st != GAIT_OK) {
            reply_gait_error(st);
            return;
        }
        g_app.state = APP_STOPPING;
    }
    ok();
}

/* Stability of a body moved by (x, y): the feet stay where they are, the
 * CoM (body centre) moves. Its own stack frame: with c_pose's locals it
 * would pass the 63 bytes the AVR addresses directly. */
static NOINLINE bool pose_stable(int16_t x_q4mm, int16_t y_q4mm)
{
    kin_vec_q4mm_t feet[KIN_NUM_LEGS];
    for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++) {
        kin_stance_foot_body(leg, KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &feet[leg]);
        feet[leg].x = (int16_t)(feet[leg].x - x_q4mm);
        feet[leg].y = (int16_t)(feet[leg].y - y_q4mm);
    }
    return gait_support_margin_q4mm(feet, (uint8_t)((1u << KIN_NUM_LEGS) - 1u)) >= 0;
}

static void c_pose(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv;
    if (!guard_may_move()) return;
    if (g_app.state != APP_STANDING) {
        app_error(E_NOT_STANCE);
        return;
    }
    if (!pose_stable(v[0], v[1])) {
        app_error(E_UNSTABLE);
        return;
    }
    kin_vec_q4mm_t t;
    memcpy(&t, v, sizeof t);
    kin_pose_t pose;
    kin_pose_prepare(&pose, &t, v[3], v[4], v[5]);
    /* Nonzero arguments stay nonzero converted (the scales are > 1). */
    bool zero = true;
    for (uint8_t i = 0; i < 6; i++)
        if (v[i]) zero = false;
    start_posture(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &pose, APP_STANDING, zero);
}

/* ik and fk: leg-frame kinematics, nothing moves. */
static void c_ik(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv;
    union {
        kin_vec_q4mm_t p;
        kin_joints_bam_t q;
        int16_t a[3];
    } in, res;
    int16_t o[3];
    memcpy(in.a, v, sizeof in.a);
    bool fk = cur_cmd == CMD_FK;
    if (fk) {
        kin_leg_fk(&in.q, &res.p);
    } else {
        kin_status_t st = kin_leg_ik(&in.p, &res.q);
        if (st != KIN_OK) {
            app_error(st == KIN_OUT_OF_REACH ? E_REACH : E_LIMITS);
            return;
        }
    }
    for (uint8_t i = 0; i < 3; i++) o[i] = (int16_t)convert(res.a[i], fk ? U_Q4_TO_MM : U_BAM_TO_DEG);
    reply(fk ? FSTR("ok x=" OUT_V1 " y=" OUT_V1 " z=" OUT_V1) : FSTR("ok t1=" OUT_V2 " t2=" OUT_V2 " t3=" OUT_V2),
          o);
}

/* Index of a robot servo by ID, or -1. */
static int8_t servo_index(uint8_t id)
{
    for (uint8_t i = 0; i < ROBOT_NUM_SERVOS; i++)
        if (dxl_robot_ids[i] == id) return (int8_t)i;
    return -1;
}

/* servo <id> reads it, servo <id> <ticks> moves it; ping <id>. */
static void c_servo(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argv;
    uint8_t id = (uint8_t)v[0];
    uint16_t goal = (uint16_t)v[1];
    dxl_result_t r;
    if (cur_cmd == CMD_PING) {
        r = dxl_ping(&g_bus, id);
        if (r == DXL_OK) {
            reply(FSTR("ok id=" OUT_V0), v);
            return;
        }
    } else if (argc == 2) {
        dxl_health_t h;
        r = dxl_health(&g_bus, id, &h);
        if (r == DXL_OK) {
            int16_t o[5] = {id, (int16_t)h.position_ticks, h.voltage_dv, h.temperature_c,
                            (int16_t)h.load_raw};
            reply(FSTR("ok id=" OUT_V0 " pos=" OUT_V0 " volt=" OUT_V1 " temp=" OUT_V0 " load=" OUT_V0), o);
            return;
        }
    } else {
        int8_t i = servo_index(id);
        if (i < 0) {
            app_error(E_NOT_SERVO);
            return;
        }
        if (!guard_may_move()) return;
        uint16_t lo = app_tick_min((uint8_t)i), hi = app_tick_max((uint8_t)i);
        if (goal < lo || goal > hi) {
            app_error_begin(E_SERVO_LIMITS);
            out_range(lo, hi, 0);
            out_end();
            return;
        }
        r = dxl_write_u16(&g_bus, id, DXL_ADDR_GOAL_POSITION, goal);
        if (r == DXL_OK) {
            /* The frame's hold keeps this goal. */
            g_app.ticks[i] = goal;
            app_sync_joints_from_ticks();
            g_app.at_stance = false;
            int16_t o[2] = {id, (int16_t)goal};
            reply(FSTR("ok id=" OUT_V0 " goal=" OUT_V0), o);
            return;
        }
    }
    reply_dxl_error(r, id);
}

static void c_scan(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    if (guard_not_busy()) start_job(JOB_SCAN);
}

/* prefix, then `name=value` of setting i. */
static void reply_setting(const FLASH char *prefix, uint8_t i)
{
    int32_t v = 0;
    settings_get_index((int8_t)i, &v);
    out_begin();
    out_fstr(prefix);
    out_fstr(settings_name(i));
    out_values32(FSTR("=" OUT_V0), &v);
    out_end();
}

/* The named setting, or (-1) its error reply. */
static int8_t find_setting(const char *name)
{
    int8_t i = settings_find(name);
    if (i < 0) app_error(E_UNKNOWN_SETTING);
    return i;
}

static void c_get(uint8_t argc, char **argv, const int16_t *v)
{
    (void)v;
    if (argc == 1) {
        start_job(JOB_GET);
        return;
    }
    int8_t i = find_setting(argv[1]);
    if (i < 0) return;
    reply_setting(FSTR("  "), (uint8_t)i);
    ok();
}

/* After a settings change: a new frame rate applies at once, or (while
 * moving) not at all. The walk's parameters follow the setting. */
static void apply_frame_rate(uint16_t old_hz)
{
    uint16_t hz = g_settings.frame_hz;
    if (hz != old_hz) {
        if (app_motion_busy()) g_settings.frame_hz = hz = old_hz;
        else hal_tick_start(hz);
    }
    g_app.gait.frame_hz = hz;
}

static void c_set(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)v;
    int32_t value;
    int8_t i = find_setting(argv[1]);
    if (i < 0 || !arg_number(argv[2], &ARGS[A_SET], &value)) return;
    bool rate = i == SETTING_FRAME_HZ;
    uint16_t old = g_settings.frame_hz;
    if (rate && app_motion_busy()) {
        app_error(E_BUSY);
        return;
    }
    if (settings_set_index(i, value) != SET_OK) {
        app_error(rate ? E_RATE : E_VALUE);
        return;
    }
    apply_frame_rate(old);
    reply_setting(FSTR("ok "), (uint8_t)i);
}

/* save, load and defaults. */
static void c_save(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)argv; (void)v;
    uint16_t old = g_settings.frame_hz;
    bool good = true;
    if (cur_cmd == CMD_SAVE) settings_save();
    else if (cur_cmd == CMD_LOAD) good = settings_load();
    else settings_defaults(&g_settings);
    apply_frame_rate(old);
    if (good) ok();
    else app_error(E_EEPROM);
}

static void c_selftest(uint8_t argc, char **argv, const int16_t *v)
{
    (void)argc; (void)v;
    if (!cmd_word_eq(FSTR("wdt"), argv[1])) {
        usage_error();
        return;
    }
    if (g_app.state != APP_RELAXED && g_app.state != APP_HALTED) {
        app_error(E_NOT_RELAXED);
        return;
    }
    ok();
    /* Hangs on purpose: the watchdog must reset into the halted state. The
     * reply is still sent by the transmit interrupt while this spins. */
    for (;;) {
    }
}

typedef struct {
    handler_t fn;
    uint8_t min_args, max_args; /* words after the command */
    uint8_t args;               /* first spec in ARGS, A_NONE: none */
} command_t;

#define CMD_ENTRY(name, fn, lo, hi, args, usage) {fn, lo, hi, args},
#define CMD_USAGE(name, fn, lo, hi, args, usage) usage "\0"
static const FLASH command_t commands[] = {COMMANDS(CMD_ENTRY)};
/* The usage lines, then help's last line. */
static const FLASH char USAGES[] = COMMANDS(CMD_USAGE) "(details: shared/protocol.md)";

void app_command(char *line)
{
    char *argv[CMD_MAX_ARGS];
    uint8_t argc = cmd_tokenize(line, argv);
    if (argc == 0) return;
    const FLASH char *usage = USAGES;
    for (uint8_t i = 0; i < NUM_COMMANDS; i++, usage = fmt_next(usage)) {
        if (!cmd_word_eq(usage, argv[0])) continue;
        const FLASH command_t *c = &commands[i];
        uint8_t n = (uint8_t)(argc - 1u);
        if (argc > CMD_MAX_ARGS || n > c->max_args) {
            error_usage(E_TOO_MANY, usage);
            return;
        }
        if (n < c->min_args) {
            error_usage(E_MISSING, usage);
            return;
        }
        int16_t v[CMD_MAX_ARGS] = {0};
        if (c->args != A_NONE && !parse_args(argv + 1, n, &ARGS[c->args], v)) return;
        cur_cmd = i;
        cur_usage = usage;
        c->fn(argc, argv, v);
        return;
    }
    error_word(E_UNKNOWN_CMD, argv[0]);
}

/* ---- jobs --------------------------------------------------------------------- */
/* One `  ...` information line: text, then fmt with v[]. */
static void info(const FLASH char *text, const FLASH char *fmt, const int16_t *v)
{
    out_begin();
    out_fstr(FSTR("  "));
    out_fstr(text);
    out_values(fmt, v);
    out_end();
}

bool app_job_step(void)
{
    switch (g_app.job) {
    case JOB_WALK:
    case JOB_GAIT:
        return job_check();
    case JOB_HELP:
        if (g_app.job_pos <= NUM_COMMANDS) {
            info(fmt_nth(USAGES, g_app.job_pos), FSTR(""), NULL);
            g_app.job_pos++;
            return true;
        }
        break;
    case JOB_GET:
        if (g_app.job_pos < SETTINGS_COUNT) {
            reply_setting(FSTR("  "), g_app.job_pos);
            g_app.job_pos++;
            return true;
        }
        break;
    case JOB_SCAN:
        if (g_app.job_pos <= DXL_MAX_ID) {
            /* One ID a pass: one ping (~1 ms when nobody answers) delays a frame little. */
            int16_t id = g_app.job_pos++;
            if (dxl_scan(&g_bus, (uint8_t)id, (uint8_t)id, NULL, 0)) {
                g_app.job_found++;
                info(FSTR("id="), FSTR(OUT_V0), &id);
            }
            return true;
        }
        {
            int16_t n = g_app.job_found;
            reply(FSTR("ok found=" OUT_V0), &n);
        }
        g_app.job = JOB_NONE;
        return false;
    default:
        return false;
    }
    g_app.job = JOB_NONE;
    ok();
    return false;
}
