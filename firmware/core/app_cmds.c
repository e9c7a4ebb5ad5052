/* app_cmds.c - the commands of shared/protocol.md: checks, then actions. */
#include <string.h>

#include "app_internal.h"
#include "cmd.h"
#include "fixmath.h" /* posture.h uses FIX_DEG_TO_BAM */
#include "hal.h"
#include "posture.h"
#include "robot_config.h"
#include "settings.h"
#include "version.h"

/* Compares a RAM word with a flash string (literals would cost RAM on the AVR). */
static bool name_eq(const FLASH char *f, const char *s)
{
    for (; *f && *s; f++, s++)
        if (*f != *s) return false;
    return *f == '\0' && *s == '\0';
}

/* ---- unit conversions (command path only, not per frame) ----------------- */
/* Kept out of line: each is used many times and inlined 32-bit arithmetic
 * costs flash on the AVR. */
#define NOINLINE __attribute__((noinline))
/* mm with 1 decimal (x10) <-> Q4 mm (x16), rounded to nearest. */
static NOINLINE int16_t dmm_to_q4(int32_t dmm) { return (int16_t)((dmm * 8 + (dmm >= 0 ? 2 : -2)) / 5); }
static NOINLINE int32_t q4_to_dmm(int32_t q4) { return (q4 * 5 + (q4 >= 0 ? 4 : -4)) / 8; }
/* Degrees with 2 decimals (x100) <-> bam: 65536 / 36000 = 4096 / 2250. */
static NOINLINE int16_t cdeg_to_bam(int32_t cdeg) { return (int16_t)((cdeg * 4096 + (cdeg >= 0 ? 1125 : -1125)) / 2250); }
static NOINLINE int32_t bam_to_cdeg(int32_t bam) { return (bam * 1125 + (bam >= 0 ? 1024 : -1024)) / 2048; }

/* Texts used by more than one reply (one flash copy each). */
static const FLASH char s_not_whole[] = "not a whole number: ";
static const FLASH char s_present_outside[] = "present position outside joint limits";
static const FLASH char s_unknown_setting[] = "unknown setting (get lists them)";

/* ---- argument helpers: each prints its own error and returns false ------- */
static bool arg_fixed(const char *s, uint8_t decimals, int32_t lo, int32_t hi, int32_t *out)
{
    int32_t v;
    if (!cmd_parse_fixed(s, decimals, &v)) {
        out_error_begin(2);
        out_fstr(FSTR("not a number: "));
        out_str(s);
        out_end();
        return false;
    }
    if (v < lo || v > hi) {
        out_error_begin(3);
        out_str(s);
        out_fstr(FSTR(" outside "));
        out_fixed(lo, decimals);
        out_fstr(FSTR(".."));
        out_fixed(hi, decimals);
        out_end();
        return false;
    }
    *out = v;
    return true;
}

static bool arg_int(const char *s, int32_t lo, int32_t hi, int32_t *out)
{
    if (strchr(s, '.')) {
        out_error_begin(2);
        out_fstr(s_not_whole);
        out_str(s);
        out_end();
        return false;
    }
    return arg_fixed(s, 0, lo, hi, out);
}

/* One argument's kind and range: a decimal number with `decimals` places
 * (0 with whole = a whole number only), lo..hi in those units. */
typedef struct {
    int32_t lo, hi;
    uint8_t decimals;
    bool whole;
} arg_spec_t;

/* Parses argv[0..n-1] by spec into out[]; the first bad one prints its error. */
static bool parse_args(char **argv, uint8_t n, const FLASH arg_spec_t *spec, int32_t *out)
{
    for (uint8_t i = 0; i < n; i++) {
        const FLASH arg_spec_t *a = &spec[i];
        bool good = a->whole ? arg_int(argv[i], a->lo, a->hi, &out[i])
                             : arg_fixed(argv[i], a->decimals, a->lo, a->hi, &out[i]);
        if (!good) return false;
    }
    return true;
}

/* Argument tables of the commands with numbers (shared/protocol.md ranges). */
static const FLASH arg_spec_t WALK_ARGS[6] = {
    {0, 2000, 1, false},        /* length, mm */
    {1, 1000, 1, false},        /* height, mm */
    {200, 60000, 3, false},     /* period, s */
    {0, 10000, 0, true},        /* cycles */
    {-36000, 36000, 2, false},  /* heading, deg */
    {-9000, 9000, 2, false},    /* turn, deg per cycle */
};
static const FLASH arg_spec_t POSE_ARGS[6] = {
    {-800, 800, 1, false}, {-800, 800, 1, false}, {-800, 800, 1, false},
    {-4500, 4500, 2, false}, {-4500, 4500, 2, false}, {-4500, 4500, 2, false},
};
static const FLASH arg_spec_t IK_ARGS[3] = {
    {-5000, 5000, 1, false}, {-5000, 5000, 1, false}, {-5000, 5000, 1, false},
};
static const FLASH arg_spec_t FK_ARGS[3] = {
    {-18000, 18000, 2, false}, {-18000, 18000, 2, false}, {-18000, 18000, 2, false},
};

/* ---- state guards ------------------------------------------------------------ */
static bool motion_busy(void)
{
    app_state_t s = g_app.state;
    return s == APP_WALKING || s == APP_STOPPING || s == APP_MOVING;
}

/* Motion commands are refused while halted or in a fault. */
static bool guard_motion_allowed(void)
{
    if (g_app.state == APP_HALTED) {
        out_error(12, FSTR("halted: send stand or relax first"));
        return false;
    }
    if (g_app.state == APP_FAULT) {
        out_error(12, FSTR("fault: send stand or relax first"));
        return false;
    }
    return true;
}

static bool guard_not_busy(void)
{
    if (motion_busy()) {
        out_error(8, FSTR("busy: not while moving or walking (send stop)"));
        return false;
    }
    return true;
}

static void reply_dxl_error(dxl_result_t r, uint8_t id)
{
    bool silent = r == DXL_TIMEOUT || r == DXL_ECHO;
    bool servo = r == DXL_SERVO_ERROR;
    out_error_begin(silent ? 9 : servo ? 10 : 11);
    out_fstr(silent || servo ? FSTR("servo ") : FSTR("bus error with servo "));
    out_i32(id);
    if (silent) {
        out_fstr(FSTR(" did not answer"));
    } else if (servo) {
        char bits[40];
        dxl_format_error(bits, sizeof bits, g_bus.last_error);
        out_fstr(FSTR(" reported "));
        out_str(bits);
    } else {
        out_fstr(FSTR(": "));
        out_fstr(dxl_result_name(r));
    }
    out_end();
}

/* Present joints of every servo (the robot may have been moved by hand). */
static bool read_present_joints(void)
{
    /* Servos powered after boot still have the factory return delay. */
    if (!g_app.servos_ready) app_servo_startup();
    for (uint8_t i = 0; i < ROBOT_NUM_SERVOS; i++) {
        uint16_t pos;
        dxl_result_t r = dxl_read_u16(&g_bus, dxl_robot_ids[i], 36, &pos);
        if (r != DXL_OK) {
            reply_dxl_error(r, dxl_robot_ids[i]);
            return false;
        }
        g_app.ticks[i] = pos;
    }
    app_sync_joints_from_ticks();
    return true;
}

static void reply_posture_error(posture_status_t st)
{
    if (st == POSTURE_ERR_UNREACHABLE) out_error(5, FSTR("target out of reach"));
    else if (st == POSTURE_ERR_JOINT_LIMIT) out_error(6, FSTR("target outside joint limits"));
    else out_error(3, FSTR("posture parameters out of range"));
}

/* Plans a posture move to the stance at (radius, height), moved by pose. */
static bool start_posture(int16_t radius_q4mm, int16_t height_q4mm, const kin_pose_t *pose,
                          app_state_t then, bool at_stance)
{
    kin_joints_bam_t target[KIN_NUM_LEGS];
    posture_status_t st = posture_target(radius_q4mm, height_q4mm, pose, target);
    if (st != POSTURE_OK) {
        reply_posture_error(st);
        return false;
    }
    /* Where the servos are now: ours when torque is on and the state is known. */
    bool known = g_app.torque_on && g_app.state != APP_RELAXED;
    if (known) app_sync_joints_from_ticks(); /* the goals last sent, whatever sent them */
    else if (!read_present_joints()) return false;
    st = posture_start(g_app.q, target, (uint16_t)POSTURE_DEFAULT_RATE_BAM_PER_S, g_settings.frame_hz);
    if (st != POSTURE_OK) {
        reply_posture_error(st);
        return false;
    }
    if (!g_app.torque_on) {
        /* Goal = present first, so switching torque on does not jerk. */
        if (!app_send_goal()) {
            out_error(6, s_present_outside);
            posture_cancel();
            return false;
        }
        dxl_result_t r = dxl_torque_all(&g_bus, true);
        if (r != DXL_OK) {
            posture_cancel();
            reply_dxl_error(r, 254);
            return false;
        }
        g_app.torque_on = true;
    }
    gait_halt();
    g_app.state = APP_MOVING;
    g_app.move_target = then;
    g_app.at_stance = at_stance;
    return true;
}

/* ---- handlers ---------------------------------------------------------------- */
typedef void (*handler_t)(uint8_t argc, char **argv);

/* Starts an `ok` line (one copy of the text and of the call pair). */
static void ok_begin(void)
{
    out_begin();
    out_fstr(FSTR("ok"));
}

static void ok(void)
{
    ok_begin();
    out_end();
}

static void c_help(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    g_app.job = JOB_HELP;
    g_app.job_pos = 0;
}

static void c_version(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    out_begin();
    out_fstr(FSTR("ok fw=" FW_NAME " version=" FW_VERSION " protocol="));
    out_i32(FW_PROTOCOL_VERSION);
    out_fstr(FSTR(" robot=" ROBOT_DESC_SHA8));
    out_end();
}

static const FLASH char *gait_name(uint8_t type)
{
    if (type == GAIT_RIPPLE) return FSTR("ripple");
    if (type == GAIT_WAVE) return FSTR("wave");
    return FSTR("tripod");
}

void app_print_status(const FLASH char *prefix, bool event)
{
    out_begin();
    out_fstr(prefix);
    out_key(FSTR("state"));
    out_fstr(app_state_name(g_app.state));
    out_key(FSTR("gait"));
    out_fstr(gait_name(g_app.gait.type));
    out_kv_i32(FSTR("frame_hz"), g_settings.frame_hz);
    out_kv_i32(FSTR("step"), gait_step());
    out_kv_i32(FSTR("t_ms"), (int32_t)hal_millis());
    out_kv_fixed(FSTR("vbat"), health_vbat_dv(), 1);
    out_kv_i32(FSTR("faults"), health_fault_count());
    if (event) out_end_event();
    else out_end();
}

static void c_status(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    app_print_status(FSTR("ok"), false);
}

static void c_stats(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    const app_stats_t *s = app_stats();
    uint32_t avg_us = s->window_frames ? s->busy_us_sum / s->window_frames : 0;
    ok_begin();
    out_kv_i32(FSTR("frames"), (int32_t)s->window_frames);
    out_kv_i32(FSTR("overruns"), (int32_t)s->overruns);
    out_kv_i32(FSTR("frame_us"), (int32_t)avg_us);
    out_kv_i32(FSTR("frame_max_us"), s->busy_us_max);
    out_kv_i32(FSTR("events_dropped"), (int32_t)out_events_dropped());
    out_kv_i32(FSTR("refused"), s->sync_writes_refused);
    out_end();
    app_stats_reset_window();
}

static void c_stand(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    if (!guard_not_busy()) return;
    if (start_posture(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, NULL, APP_STANDING, true)) ok();
}

static void c_sit(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    if (!guard_not_busy() || !guard_motion_allowed()) return;
    if (start_posture(KIN_SIT_RADIUS_Q4MM, KIN_SIT_HEIGHT_Q4MM, NULL, APP_SITTING, false)) ok();
}

static void relax_all(void)
{
    gait_halt();
    posture_cancel();
    dxl_result_t r = dxl_torque_all(&g_bus, false);
    g_app.torque_on = false;
    g_app.at_stance = false;
    g_app.state = APP_RELAXED;
    if (r == DXL_OK) ok();
    else reply_dxl_error(r, 254);
}

static void c_relax(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    relax_all();
}

static void c_torque(uint8_t argc, char **argv)
{
    (void)argc;
    if (name_eq(FSTR("off"), argv[1])) {
        relax_all();
        return;
    }
    if (!name_eq(FSTR("on"), argv[1])) {
        out_error(2, FSTR("torque on|off"));
        return;
    }
    if (!guard_not_busy()) return;
    if (!g_app.torque_on) {
        /* Hold where the servos are now. */
        if (!read_present_joints()) return;
        if (!app_ticks_within_limits(g_app.ticks)) {
            out_error(6, s_present_outside);
            return;
        }
        app_send_goal();
        dxl_result_t r = dxl_torque_all(&g_bus, true);
        if (r != DXL_OK) {
            reply_dxl_error(r, 254);
            return;
        }
        g_app.torque_on = true;
        if (g_app.state == APP_RELAXED) g_app.state = APP_STANDING;
        g_app.at_stance = false;
    }
    ok();
}

static bool parse_gait(const char *s, uint8_t *type)
{
    if (name_eq(FSTR("tripod"), s)) *type = GAIT_TRIPOD;
    else if (name_eq(FSTR("ripple"), s)) *type = GAIT_RIPPLE;
    else if (name_eq(FSTR("wave"), s)) *type = GAIT_WAVE;
    else return false;
    return true;
}

/* `walk` may start or change the walk now (else prints why not). */
static bool walk_allowed(void)
{
    if (!guard_motion_allowed()) return false;
    if (g_app.state == APP_MOVING || g_app.state == APP_STOPPING) {
        out_error(8, FSTR("busy: wait for the move or the stop to finish"));
        return false;
    }
    if (g_app.state != APP_WALKING && !(g_app.state == APP_STANDING && g_app.at_stance)) {
        out_error(8, FSTR("not standing in the stance: send stand first"));
        return false;
    }
    return true;
}

static void reply_gait_error(gait_status_t st)
{
    switch (st) {
    case GAIT_ERR_UNREACHABLE: out_error(5, FSTR("a foot target is out of reach")); break;
    case GAIT_ERR_JOINT_LIMIT: out_error(6, FSTR("a foot target needs a joint outside its limits")); break;
    case GAIT_ERR_UNSTABLE: out_error(7, FSTR("unstable: stability margin would go negative")); break;
    case GAIT_ERR_STATE: out_error(8, FSTR("busy: gait cannot change now")); break;
    default: out_error(3, FSTR("gait parameters out of range")); break;
    }
}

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
        out_error(8, FSTR("busy: stopping"));
        return;
    }
    g_app.gait = *p;
    out_begin();
    out_fstr(FSTR("ok gait="));
    out_fstr(gait_name(p->type));
    out_end();
}

static void c_gait(uint8_t argc, char **argv)
{
    (void)argc;
    uint8_t type;
    if (!parse_gait(argv[1], &type)) {
        out_error(2, FSTR("gait tripod|ripple|wave"));
        return;
    }
    gait_params_t p = g_app.gait;
    p.type = type;
    if (g_app.state == APP_WALKING) {
        /* Checked in pieces between frames (job_check), then applied. */
        gait_check_begin(&p);
        g_app.job = JOB_GAIT;
        g_app.job_pos = 0;
        return;
    }
    gait_apply(&p);
}

static void c_walk(uint8_t argc, char **argv)
{
    /* length (0.1 mm), height (0.1 mm), period (ms), cycles, heading and
     * turn (0.01 deg); the optional ones default to 0. */
    int32_t v[6] = {0, 0, 0, 0, 0, 0};
    if (!parse_args(argv + 1, (uint8_t)(argc - 1u), WALK_ARGS, v)) return;
    int32_t len_dmm = v[0], height_dmm = v[1], period_ms = v[2], cycles = v[3];
    int32_t heading_cdeg = v[4], turn_cdeg = v[5];
    if (!walk_allowed()) return;
    uint8_t vbat = health_vbat_dv();
    if (vbat && vbat < g_settings.vbat_min_dv) {
        out_error_begin(13);
        out_fstr(FSTR("supply voltage low: "));
        out_fixed(vbat, 1);
        out_fstr(FSTR(" V"));
        out_end();
        return;
    }
    gait_params_t p = g_app.gait;
    p.step_length_q4mm = dmm_to_q4(len_dmm);
    p.step_height_q4mm = dmm_to_q4(height_dmm);
    p.period_ms = (uint16_t)period_ms;
    /* heading -360..360 folds into the bam circle. */
    p.heading_bam = cdeg_to_bam(heading_cdeg > 18000 ? heading_cdeg - 36000
                                : heading_cdeg < -18000 ? heading_cdeg + 36000 : heading_cdeg);
    p.turn_bam = cdeg_to_bam(turn_cdeg);
    p.frame_hz = g_settings.frame_hz;
    /* The checks (tens of ms) run in pieces between frames, then the start
     * (one swing stage a piece) or the change: job_check. */
    gait_check_begin(&p);
    g_app.job = JOB_WALK;
    g_app.job_pos = 0;
    g_app.job_cycles = (uint16_t)cycles;
}

/* The end of `walk`: bookkeeping and the final line, or the error. */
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
    ok_begin();
    out_kv_i32(FSTR("frames_per_step"), gait_frames_per_step());
    out_kv_fixed(FSTR("margin"), q4_to_dmm(gait_check_margin_q4mm()), 1);
    out_end();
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
            g_app.job = JOB_NONE;
            reply_gait_error(st);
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

static void c_stop(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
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

static void c_pose(uint8_t argc, char **argv)
{
    (void)argc;
    int32_t v[6];
    if (!parse_args(argv + 1, 6, POSE_ARGS, v)) return;
    if (!guard_not_busy() || !guard_motion_allowed()) return;
    if (g_app.state != APP_STANDING) {
        out_error(8, FSTR("not standing: send stand first"));
        return;
    }
    kin_vec_q4mm_t t = {dmm_to_q4(v[0]), dmm_to_q4(v[1]), dmm_to_q4(v[2])};
    kin_pose_t pose;
    kin_pose_prepare(&pose, &t, cdeg_to_bam(v[3]), cdeg_to_bam(v[4]), cdeg_to_bam(v[5]));
    /* Stability: the feet stay where they are; the CoM (body centre) moves by t. */
    kin_vec_q4mm_t feet[KIN_NUM_LEGS];
    for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++) {
        kin_stance_foot_body(leg, KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &feet[leg]);
        feet[leg].x = (int16_t)(feet[leg].x - t.x);
        feet[leg].y = (int16_t)(feet[leg].y - t.y);
    }
    if (gait_support_margin_q4mm(feet, (uint8_t)((1u << KIN_NUM_LEGS) - 1u)) < 0) {
        out_error(7, FSTR("unstable: the body centre would leave the support polygon"));
        return;
    }
    bool zero = !v[0] && !v[1] && !v[2] && !v[3] && !v[4] && !v[5];
    if (start_posture(KIN_STANCE_RADIUS_Q4MM, KIN_STANCE_HEIGHT_Q4MM, &pose, APP_STANDING, zero)) ok();
}

static void c_ik(uint8_t argc, char **argv)
{
    (void)argc;
    int32_t v[3];
    if (!parse_args(argv + 1, 3, IK_ARGS, v)) return;
    kin_vec_q4mm_t p = {dmm_to_q4(v[0]), dmm_to_q4(v[1]), dmm_to_q4(v[2])};
    kin_joints_bam_t q;
    kin_status_t st = kin_leg_ik(&p, &q);
    if (st != KIN_OK) {
        reply_posture_error(st == KIN_OUT_OF_REACH ? POSTURE_ERR_UNREACHABLE : POSTURE_ERR_JOINT_LIMIT);
        return;
    }
    ok_begin();
    out_kv_fixed(FSTR("t1"), bam_to_cdeg(q.t1), 2);
    out_kv_fixed(FSTR("t2"), bam_to_cdeg(q.t2), 2);
    out_kv_fixed(FSTR("t3"), bam_to_cdeg(q.t3), 2);
    out_end();
}

static void c_fk(uint8_t argc, char **argv)
{
    (void)argc;
    int32_t v[3];
    if (!parse_args(argv + 1, 3, FK_ARGS, v)) return;
    kin_joints_bam_t q = {cdeg_to_bam(v[0]), cdeg_to_bam(v[1]), cdeg_to_bam(v[2])};
    kin_vec_q4mm_t p;
    kin_leg_fk(&q, &p);
    ok_begin();
    out_kv_fixed(FSTR("x"), q4_to_dmm(p.x), 1);
    out_kv_fixed(FSTR("y"), q4_to_dmm(p.y), 1);
    out_kv_fixed(FSTR("z"), q4_to_dmm(p.z), 1);
    out_end();
}

/* Index of a robot servo by ID, or -1. */
static int8_t servo_index(uint8_t id)
{
    for (uint8_t i = 0; i < ROBOT_NUM_SERVOS; i++)
        if (dxl_robot_ids[i] == id) return (int8_t)i;
    return -1;
}

static void c_servo(uint8_t argc, char **argv)
{
    int32_t id, goal;
    if (!arg_int(argv[1], 0, 253, &id)) return;
    if (argc == 2) {
        dxl_health_t h;
        dxl_result_t r = dxl_health(&g_bus, (uint8_t)id, &h);
        if (r != DXL_OK) {
            reply_dxl_error(r, (uint8_t)id);
            return;
        }
        ok_begin();
        out_kv_i32(FSTR("id"), id);
        out_kv_i32(FSTR("pos"), h.position_ticks);
        out_kv_fixed(FSTR("volt"), h.voltage_dv, 1);
        out_kv_i32(FSTR("temp"), h.temperature_c);
        out_kv_i32(FSTR("load"), h.load_raw);
        out_end();
        return;
    }
    if (!arg_int(argv[2], 0, ROBOT_SERVO_MAX_TICKS, &goal)) return;
    int8_t i = servo_index((uint8_t)id);
    if (i < 0) {
        out_error(3, FSTR("not a servo of this robot (see robot.toml)"));
        return;
    }
    if (!guard_not_busy() || !guard_motion_allowed()) return;
    if ((uint16_t)goal < app_tick_min((uint8_t)i) || (uint16_t)goal > app_tick_max((uint8_t)i)) {
        out_error_begin(6);
        out_fstr(FSTR("outside joint limits "));
        out_i32(app_tick_min((uint8_t)i));
        out_fstr(FSTR(".."));
        out_i32(app_tick_max((uint8_t)i));
        out_end();
        return;
    }
    dxl_result_t r = dxl_write_u16(&g_bus, (uint8_t)id, 30, (uint16_t)goal);
    if (r != DXL_OK) {
        reply_dxl_error(r, (uint8_t)id);
        return;
    }
    /* The frame's hold keeps this goal. */
    g_app.ticks[i] = (uint16_t)goal;
    app_sync_joints_from_ticks();
    g_app.at_stance = false;
    ok_begin();
    out_kv_i32(FSTR("id"), id);
    out_kv_i32(FSTR("goal"), goal);
    out_end();
}

static void c_ping(uint8_t argc, char **argv)
{
    (void)argc;
    int32_t id;
    if (!arg_int(argv[1], 0, 253, &id)) return;
    dxl_result_t r = dxl_ping(&g_bus, (uint8_t)id);
    if (r != DXL_OK) {
        reply_dxl_error(r, (uint8_t)id);
        return;
    }
    ok_begin();
    out_kv_i32(FSTR("id"), id);
    out_end();
}

static void c_scan(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    if (!guard_not_busy()) return;
    g_app.job = JOB_SCAN;
    g_app.job_pos = 0;
    g_app.job_found = 0;
}

static void c_get(uint8_t argc, char **argv)
{
    if (argc == 2) {
        int32_t v;
        if (!settings_get(argv[1], &v)) {
            out_error(2, s_unknown_setting);
            return;
        }
        out_begin();
        out_fstr(FSTR("  "));
        out_str(argv[1]);
        out_char('=');
        out_i32(v);
        out_end();
        ok();
        return;
    }
    g_app.job = JOB_GET;
    g_app.job_pos = 0;
}

static void c_set(uint8_t argc, char **argv)
{
    (void)argc;
    int32_t v, old;
    if (!settings_get(argv[1], &old)) {
        out_error(2, s_unknown_setting);
        return;
    }
    if (!cmd_parse_int(argv[2], &v)) {
        out_error_begin(2);
        out_fstr(s_not_whole);
        out_str(argv[2]);
        out_end();
        return;
    }
    bool rate = name_eq(FSTR("frame_hz"), argv[1]);
    if (rate && motion_busy()) {
        out_error(8, FSTR("busy: frame_hz changes only while not moving"));
        return;
    }
    if (settings_set(argv[1], v) != SET_OK) {
        out_error(3, rate ? FSTR("frame_hz must be 50, 100 or 200") : FSTR("value out of range"));
        return;
    }
    if (rate && v != old) {
        g_app.gait.frame_hz = (uint16_t)v;
        hal_tick_start((uint16_t)v);
    }
    out_begin();
    out_fstr(FSTR("ok "));
    out_str(argv[1]);
    out_char('=');
    out_i32(v);
    out_end();
}

static void c_save(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    settings_save();
    ok();
}

static void c_load(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    uint16_t rate = g_settings.frame_hz;
    bool good = settings_load();
    if (motion_busy() && g_settings.frame_hz != rate) g_settings.frame_hz = rate; /* applies when idle */
    else if (g_settings.frame_hz != rate) hal_tick_start(g_settings.frame_hz);
    g_app.gait.frame_hz = g_settings.frame_hz;
    if (good) ok();
    else out_error(14, FSTR("settings: EEPROM checksum bad, defaults in use"));
}

static void c_defaults(uint8_t argc, char **argv)
{
    (void)argc; (void)argv;
    uint16_t rate = g_settings.frame_hz;
    settings_defaults(&g_settings);
    if (motion_busy()) g_settings.frame_hz = rate;
    else if (g_settings.frame_hz != rate) hal_tick_start(g_settings.frame_hz);
    g_app.gait.frame_hz = g_settings.frame_hz;
    ok();
}

static void c_selftest(uint8_t argc, char **argv)
{
    (void)argc;
    if (!name_eq(FSTR("wdt"), argv[1])) {
        out_error(2, FSTR("selftest wdt"));
        return;
    }
    if (g_app.state != APP_RELAXED && g_app.state != APP_HALTED) {
        out_error(8, FSTR("busy: relax first"));
        return;
    }
    ok();
    /* Hangs on purpose: the watchdog must reset into the halted state. The
     * reply is still sent by the transmit interrupt while this spins. */
    for (;;) {
    }
}

/* ---- the table -------------------------------------------------------------- */
typedef struct {
    const FLASH char *name;
    handler_t fn;
    uint8_t min_args, max_args; /* words after the command */
    const FLASH char *usage;
} command_t;

static const FLASH char n_help[] = "help", u_help[] = "help: this list";
static const FLASH char n_version[] = "version", u_version[] = "version: firmware identity";
static const FLASH char n_status[] = "status", u_status[] = "status: state and health (also `?`)";
static const FLASH char n_stats[] = "stats", u_stats[] = "stats: frame timing since the last stats";
static const FLASH char n_stand[] = "stand", u_stand[] = "stand: move to the default stance";
static const FLASH char n_sit[] = "sit", u_sit[] = "sit: lower the body to sit";
static const FLASH char n_relax[] = "relax", u_relax[] = "relax: torque off";
static const FLASH char n_torque[] = "torque", u_torque[] = "torque on|off";
static const FLASH char n_gait[] = "gait", u_gait[] = "gait tripod|ripple|wave";
static const FLASH char n_walk[] = "walk",
                        u_walk[] = "walk <length_mm> <height_mm> <period_s> [cycles] [heading_deg] [turn_deg]";
static const FLASH char n_stop[] = "stop", u_stop[] = "stop: finish the step, then stand";
static const FLASH char n_pose[] = "pose", u_pose[] = "pose <x> <y> <z> <roll> <pitch> <yaw> (mm, deg)";
static const FLASH char n_ik[] = "ik", u_ik[] = "ik <x> <y> <z>: leg-frame IK (mm), nothing moves";
static const FLASH char n_fk[] = "fk", u_fk[] = "fk <t1> <t2> <t3>: leg-frame FK (deg), nothing moves";
static const FLASH char n_servo[] = "servo", u_servo[] = "servo <id> [ticks]: read, or move one servo";
static const FLASH char n_ping[] = "ping", u_ping[] = "ping <id>";
static const FLASH char n_scan[] = "scan", u_scan[] = "scan: ping ids 0..253";
static const FLASH char n_get[] = "get", u_get[] = "get [name]: settings";
static const FLASH char n_set[] = "set", u_set[] = "set <name> <value>";
static const FLASH char n_save[] = "save", u_save[] = "save: settings to EEPROM";
static const FLASH char n_load[] = "load", u_load[] = "load: settings from EEPROM";
static const FLASH char n_defaults[] = "defaults", u_defaults[] = "defaults: default settings";
static const FLASH char n_selftest[] = "selftest", u_selftest[] = "selftest wdt: hang, watchdog resets";

static const FLASH command_t commands[] = {
    {n_help, c_help, 0, 0, u_help},
    {n_version, c_version, 0, 0, u_version},
    {n_status, c_status, 0, 0, u_status},
    {n_stats, c_stats, 0, 0, u_stats},
    {n_stand, c_stand, 0, 0, u_stand},
    {n_sit, c_sit, 0, 0, u_sit},
    {n_relax, c_relax, 0, 0, u_relax},
    {n_torque, c_torque, 1, 1, u_torque},
    {n_gait, c_gait, 1, 1, u_gait},
    {n_walk, c_walk, 3, 6, u_walk},
    {n_stop, c_stop, 0, 0, u_stop},
    {n_pose, c_pose, 6, 6, u_pose},
    {n_ik, c_ik, 3, 3, u_ik},
    {n_fk, c_fk, 3, 3, u_fk},
    {n_servo, c_servo, 1, 2, u_servo},
    {n_ping, c_ping, 1, 1, u_ping},
    {n_scan, c_scan, 0, 0, u_scan},
    {n_get, c_get, 0, 1, u_get},
    {n_set, c_set, 2, 2, u_set},
    {n_save, c_save, 0, 0, u_save},
    {n_load, c_load, 0, 0, u_load},
    {n_defaults, c_defaults, 0, 0, u_defaults},
    {n_selftest, c_selftest, 1, 1, u_selftest},
};
#define NUM_COMMANDS (sizeof commands / sizeof commands[0])


void app_command(char *line)
{
    char *argv[CMD_MAX_ARGS];
    uint8_t argc = cmd_tokenize(line, argv);
    if (argc == 0) return;
    for (uint8_t i = 0; i < NUM_COMMANDS; i++) {
        if (!name_eq(commands[i].name, argv[0])) continue;
        if (argc > CMD_MAX_ARGS || argc - 1u > commands[i].max_args) {
            out_error_begin(2);
            out_fstr(FSTR("too many arguments: "));
            out_fstr(commands[i].usage);
            out_end();
            return;
        }
        if (argc - 1u < commands[i].min_args) {
            out_error_begin(2);
            out_fstr(FSTR("missing argument: "));
            out_fstr(commands[i].usage);
            out_end();
            return;
        }
        commands[i].fn(argc, argv);
        return;
    }
    out_error_begin(1);
    out_fstr(FSTR("unknown command: "));
    out_str(argv[0]);
    out_fstr(FSTR(" (help lists them)"));
    out_end();
}

/* ---- jobs --------------------------------------------------------------------- */
#define SCAN_IDS_PER_STEP 4u

bool app_job_step(void)
{
    switch (g_app.job) {
    case JOB_WALK:
    case JOB_GAIT:
        return job_check();
    case JOB_HELP:
        if (g_app.job_pos < NUM_COMMANDS) {
            out_begin();
            out_fstr(FSTR("  "));
            out_fstr(commands[g_app.job_pos].usage);
            out_end();
            g_app.job_pos++;
            return true;
        }
        break;
    case JOB_GET:
        if (g_app.job_pos < SETTINGS_COUNT) {
            int32_t v = 0;
            settings_get_index((int8_t)g_app.job_pos, &v);
            out_begin();
            out_fstr(FSTR("  "));
            out_fstr(settings_name((uint8_t)g_app.job_pos));
            out_char('=');
            out_i32(v);
            out_end();
            g_app.job_pos++;
            return true;
        }
        break;
    case JOB_SCAN:
        if (g_app.job_pos <= 253u) {
            uint8_t found[SCAN_IDS_PER_STEP];
            uint8_t first = (uint8_t)g_app.job_pos;
            uint8_t last = (uint8_t)(first + SCAN_IDS_PER_STEP - 1u > 253u ? 253u : first + SCAN_IDS_PER_STEP - 1u);
            uint8_t n = dxl_scan(&g_bus, first, last, found, sizeof found);
            for (uint8_t i = 0; i < n; i++) {
                out_begin();
                out_fstr(FSTR("  id="));
                out_i32(found[i]);
                out_end();
            }
            g_app.job_found = (uint8_t)(g_app.job_found + n);
            g_app.job_pos = (uint16_t)(last + 1u);
            return true;
        }
        ok_begin();
        out_kv_i32(FSTR("found"), g_app.job_found);
        out_end();
        g_app.job = JOB_NONE;
        return false;
    default:
        return false;
    }
    g_app.job = JOB_NONE;
    ok();
    return false;
}
