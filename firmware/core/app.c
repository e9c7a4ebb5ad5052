/* app.c - states, the control frame, events, host input and safety. */
#include "app.h"

#include <stddef.h>
#include <string.h>

#include "app_internal.h"
#include "cmd.h"
#include "fmt.h"
#include "hal.h"
#include "posture.h"
#include "robot_config.h"
#include "settings.h"
#include "version.h"

app_ctx_t g_app;
dxl_t g_bus;
static cmd_lineasm_t line_asm;
static bool line_pending;     /* a whole line waits for the command before it */
static bool too_long_pending; /* an error 4 waits for the job before it */
static app_stats_t stats;

/* ---- joint-limit windows in ticks, folded at compile time ---------------- */
/* ticks = centre + dir * (angle - angle_at_centre) / deg_per_tick + trim,
 * rounded to nearest as kin.c does, clamped to the servo's tick range. */
#define TICK_AT(deg, centre_deg, dir, trim) \
    ((double)ROBOT_SERVO_CENTRE_TICKS + (dir) * ((deg) - (centre_deg)) / ROBOT_SERVO_DEG_PER_TICK + (trim))
#define ROUND_T(v) ((long)((v) + 0.5))
#define CLAMP_T(v) ((v) < ROBOT_SERVO_MIN_TICKS ? ROBOT_SERVO_MIN_TICKS \
                    : (v) > ROBOT_SERVO_MAX_TICKS ? ROBOT_SERVO_MAX_TICKS : (v))
#define LO_T(a, b) CLAMP_T(ROUND_T((a) < (b) ? (a) : (b)))
#define HI_T(a, b) CLAMP_T(ROUND_T((a) > (b) ? (a) : (b)))
#define JOINT_WIN(j, J, dir, trim)                                                           \
    {(uint16_t)LO_T(TICK_AT(ROBOT_JOINTS_##J##_MIN_DEG, ROBOT_JOINTS_##J##_ANGLE_AT_CENTRE_DEG, dir, trim), \
                    TICK_AT(ROBOT_JOINTS_##J##_MAX_DEG, ROBOT_JOINTS_##J##_ANGLE_AT_CENTRE_DEG, dir, trim)), \
     (uint16_t)HI_T(TICK_AT(ROBOT_JOINTS_##J##_MIN_DEG, ROBOT_JOINTS_##J##_ANGLE_AT_CENTRE_DEG, dir, trim), \
                    TICK_AT(ROBOT_JOINTS_##J##_MAX_DEG, ROBOT_JOINTS_##J##_ANGLE_AT_CENTRE_DEG, dir, trim))},
#define LEG_WINS(i, name, mx, my, myaw, c, s, ic, ifm, it, dc, df, dt, tc, tf, tt) \
    JOINT_WIN(coxa, COXA, dc, tc) JOINT_WIN(femur, FEMUR, df, tf) JOINT_WIN(tibia, TIBIA, dt, tt)

static const FLASH uint16_t tick_window[3 * KIN_NUM_LEGS][2] = {ROBOT_LEGS(LEG_WINS)};

uint16_t app_tick_min(uint8_t i) { return i < 3 * KIN_NUM_LEGS ? tick_window[i][0] : 0; }
uint16_t app_tick_max(uint8_t i) { return i < 3 * KIN_NUM_LEGS ? tick_window[i][1] : 0; }

bool app_ticks_within_limits(const uint16_t ticks[3 * KIN_NUM_LEGS])
{
    for (uint8_t i = 0; i < 3 * KIN_NUM_LEGS; i++)
        if (ticks[i] < tick_window[i][0] || ticks[i] > tick_window[i][1]) return false;
    return true;
}

/* Out of line: each inlined 32-bit += costs ~40 bytes of flash on the AVR. */
static __attribute__((noinline)) void add_u32(uint32_t *counter, uint32_t v) { *counter += v; }

/* ---- states ---------------------------------------------------------------- */
app_state_t app_state(void) { return g_app.state; }
const uint16_t *app_goal_ticks(void) { return g_app.ticks; }
const app_stats_t *app_stats(void) { return &stats; }

void app_stats_reset_window(void)
{
    /* window_frames .. busy_us_max, one block (app.h) */
    size_t n = offsetof(app_stats_t, sync_writes_refused) - offsetof(app_stats_t, window_frames);
    memset(&stats.window_frames, 0, n);
}

/* In app_state_t order, then the name of anything else. */
static const FLASH char STATE_NAMES[] =
    "relaxed\0standing\0walking\0stopping\0sitting\0moving\0halted\0fault\0?";

__attribute__((noinline)) const FLASH char *app_state_name(app_state_t s)
{
    return fmt_nth(STATE_NAMES, (uint8_t)(s < APP_NUM_STATES ? s : APP_NUM_STATES));
}

void app_sync_joints_from_ticks(void)
{
    for (uint8_t leg = 0; leg < KIN_NUM_LEGS; leg++) kin_ticks_to_joints(leg, &g_app.ticks[3 * leg], &g_app.q[leg]);
}

void app_stop_motion(app_state_t then)
{
    gait_halt();
    posture_cancel();
    g_app.at_stance = false;
    g_app.state = then;
}

void app_halt(void) { app_stop_motion(g_app.state == APP_RELAXED ? APP_RELAXED : APP_HALTED); }

/* ---- events ---------------------------------------------------------------- */
static void event_simple(const FLASH char *text)
{
    out_begin();
    out_fstr(text);
    out_end_event();
}

static void event_phase(const gait_events_t *ev)
{
    if (!g_settings.events) return;
    int32_t v[2] = {ev->step, (int32_t)hal_millis()};
    out_begin();
    out_values32(FSTR("# phase step=" OUT_V0 " support="), v);
    /* Leg numbers of the mask's bits, lowest first (a shift a leg: no
     * variable shifts). */
    uint8_t mask = ev->support_mask;
    for (char leg = '1'; mask; leg++, mask >>= 1)
        if (mask & 1u) out_char(leg);
    out_values32(FSTR(" t_ms=" OUT_V0), v + 1);
    out_end_event();
}

/* What follows ` id=<id>` in a fault event, in health_kind_t order (ok,
 * timeout, bus, overload, overheat, voltage); its value is the second. */
static const FLASH char FAULT_MORE[] = "\0\0 result=\0 load=" OUT_V0 "\0 temp=" OUT_V0 "\0 vbat=" OUT_V1;

static void event_fault(const health_report_t *r)
{
    health_kind_t k = r->kind;
    int16_t v[2] = {r->id, k == HEALTH_VOLTAGE   ? r->voltage_dv
                           : k == HEALTH_OVERHEAT ? r->temperature_c
                                                  : (int16_t)(r->load_raw & 0x3FFu)};
    out_begin();
    out_fstr(FSTR("# fault "));
    out_fstr(health_kind_name(k));
    out_values(FSTR(" id=" OUT_V0), v);
    out_values(fmt_nth(FAULT_MORE, (uint8_t)k), v + 1);
    if (k == HEALTH_BUS) out_fstr(dxl_result_name(r->result));
    out_end_event();
}

/* ---- safety reactions ------------------------------------------------------ */
bool app_motion_busy(void)
{
    return g_app.state == APP_WALKING || g_app.state == APP_STOPPING || g_app.state == APP_MOVING;
}

static void on_health_fault(const health_report_t *r)
{
    event_fault(r);
    if (r->kind == HEALTH_VOLTAGE) {
        /* Low supply: a controlled stop (finish the step, stand). */
        if (g_app.state == APP_WALKING && gait_request_stop() == GAIT_OK) g_app.state = APP_STOPPING;
        return;
    }
    /* A stalled, hot or lost servo: stop at once and hold. */
    if (app_motion_busy() || g_app.state == APP_STANDING || g_app.state == APP_SITTING) app_stop_motion(APP_FAULT);
}

static void check_link_timeout(void)
{
    uint16_t timeout = g_settings.link_timeout_ms;
    if (!timeout || g_app.state != APP_WALKING) {
        g_app.link_fault_sent = false;
        return;
    }
    int32_t silent_ms = (int32_t)(hal_millis() - g_app.last_rx_ms);
    if ((uint32_t)silent_ms < timeout || g_app.link_fault_sent) return;
    g_app.link_fault_sent = true;
    out_begin();
    out_values32(FSTR("# fault link silent_ms=" OUT_V0), &silent_ms);
    out_end_event();
    if (gait_request_stop() == GAIT_OK) g_app.state = APP_STOPPING;
}

bool app_send_goal(void)
{
    if (!app_ticks_within_limits(g_app.ticks)) {
        /* Never reached through kin (it checks too); a last line of defence. */
        stats.sync_writes_refused++;
        app_stop_motion(APP_FAULT);
        event_simple(FSTR("# fault limits"));
        return false;
    }
    return dxl_sync_goal(&g_bus, dxl_robot_ids, g_app.ticks, NULL, ROBOT_NUM_SERVOS) == DXL_OK;
}

/* ---- the control frame ----------------------------------------------------- */
/* Out of line: inlined into main, its locals (and posture_frame's) push
 * main's stack frame past 63 bytes, beyond which the AVR reaches a local
 * only through extra pointer arithmetic in every function using it.
 * posture_frame and gait_frame write their ticks only on success, so they
 * write g_app.ticks directly: a failed frame leaves the last goals held. */
static __attribute__((noinline)) void frame_motion(void)
{
    if (g_app.state == APP_MOVING) {
        bool done = false;
        /* g_app.q straight away: only a cache of the ticks' joints, which
         * every reader syncs first (app_sync_joints_from_ticks). */
        if (posture_frame(g_app.q, g_app.ticks, &done) != POSTURE_OK) {
            g_app.state = APP_FAULT;
            event_simple(FSTR("# fault posture"));
            return;
        }
        if (done) g_app.state = g_app.move_target;
        return;
    }
    if (g_app.state == APP_WALKING || g_app.state == APP_STOPPING) {
        gait_events_t ev;
        gait_status_t st = gait_frame(g_app.ticks, &ev);
        if (st != GAIT_OK) {
            int16_t reason = st;
            g_app.state = APP_FAULT;
            out_begin();
            out_values(FSTR("# fault gait reason=" OUT_V0), &reason);
            out_end_event();
            return;
        }
        if (ev.phase_changed) event_phase(&ev);
        if (g_app.state == APP_WALKING && g_app.walk_steps_limit && gait_step() >= g_app.walk_steps_limit &&
            gait_request_stop() == GAIT_OK)
            g_app.state = APP_STOPPING;
        if (ev.stopped) {
            app_sync_joints_from_ticks();
            g_app.state = APP_STANDING;
            g_app.at_stance = true;
            event_simple(FSTR("# stopped"));
        }
    }
}

/* The frame first starts the SYNC_WRITE of the goals computed in the frame
 * before (so the packet leaves at the tick, whatever the computing time
 * varies: one frame of latency, no jitter), then computes the next goals.
 * The bus sends by interrupt while the CPU computes or sleeps. The health
 * READ waits for its reply, so it runs after the frame, once the bus is
 * free (health_step). */
static bool health_due;
static uint32_t frame_start_us; /* when the last frame began */

void app_frame(void)
{
    uint32_t t0 = hal_micros();
    frame_start_us = t0;
    if (g_app.torque_on) app_send_goal();
    frame_motion();
    check_link_timeout();
    health_due = true;
    uint32_t busy = hal_micros() - t0;
    add_u32(&stats.frames, 1);
    add_u32(&stats.window_frames, 1);
    add_u32(&stats.busy_us_sum, busy);
    uint16_t busy16 = busy > 0xFFFFu ? 0xFFFFu : (uint16_t)busy;
    if (busy16 > stats.busy_us_max) stats.busy_us_max = busy16;
}

/* ---- host input ------------------------------------------------------------ */
void app_host_byte(uint8_t c)
{
    g_app.last_rx_ms = hal_millis();
    switch (cmd_feed(&line_asm, c)) {
    case CMD_FEED_HALT:
        app_halt();
        event_simple(FSTR("# halt"));
        break;
    case CMD_FEED_STATUS:
        app_print_status(FSTR("# status"), true);
        break;
    case CMD_FEED_TOO_LONG:
        /* Its final line must not land among a running job's lines. */
        if (g_app.job != JOB_NONE) too_long_pending = true;
        else app_error(E_TOO_LONG);
        break;
    case CMD_FEED_LINE:
        line_pending = true;
        break;
    default:
        break;
    }
}

/* A piece of a gait check or start (JOB_WALK, JOB_GAIT) starts only when it
 * ends before the next tick, so it never delays a frame: pieces take at most
 * about 1.1 ms on the AVR (one IK, a leg's end rates, a stability margin or
 * one stage of a first swing), with room to spare. */
#define GAIT_PIECE_MAX_US 1600u

static bool job_may_run(void)
{
    if (g_app.job != JOB_WALK && g_app.job != JOB_GAIT) return true;
    uint32_t period_us = 1000000u / g_settings.frame_hz;
    return (uint32_t)(hal_micros() - frame_start_us) + GAIT_PIECE_MAX_US < period_us;
}

static bool poll_host(void)
{
    bool did = false;
    if (g_app.job != JOB_NONE) {
        /* One line of the job a pass; realtime characters are still read below. */
        if (out_room() >= CMD_REPLY_RESERVE + CMD_OUT_MAX && job_may_run()) {
            app_job_step();
            did = true;
        }
    } else if (too_long_pending) {
        if (out_room() < CMD_REPLY_RESERVE) return false;
        too_long_pending = false;
        app_error(E_TOO_LONG);
        return true;
    } else if (line_pending) {
        if (out_room() < CMD_REPLY_RESERVE) return false;
        line_pending = false;
        app_command(line_asm.buf);
        return true;
    }
    /* A bounded number of bytes a pass, and never past a complete line
     * (it waits in the assembler until the command before it is done). */
    for (uint8_t i = 0; i < 16 && !line_pending; i++) {
        /* Realtime replies and errors need room too: wait for it. */
        if (out_room() < CMD_REPLY_RESERVE) break;
        int16_t c = hal_host_getc();
        if (c < 0) break;
        app_host_byte((uint8_t)c);
        did = true;
    }
    return did;
}

/* One servo's health a frame, between frames (one bounded READ). */
static bool health_step(void)
{
    if (!health_due || !hal_bus_tx_done()) return false;
    health_due = false;
    health_report_t r;
    if (health_poll_next(&g_bus, dxl_robot_ids, ROBOT_NUM_SERVOS, g_settings.vbat_min_dv, &r)) on_health_fault(&r);
    return true;
}

bool app_loop_once(void)
{
    uint8_t due = hal_tick_take();
    if (due) {
        if (due > 1) add_u32(&stats.overruns, (uint32_t)(due - 1u));
        app_frame();
    }
    bool health = health_step();
    bool host = poll_host();
    return due || health || host;
}

/* Return delay 0 and the status return level on every servo (bounded: a
 * missing servo costs its start-up timeouts only). Returns how many passed. */
uint8_t app_servo_startup(void)
{
    dxl_startup_t rep;
    g_app.servos_ready = dxl_startup(&g_bus, dxl_robot_ids, ROBOT_NUM_SERVOS, &rep) == DXL_OK;
    return rep.n_ok;
}

/* ---- boot -------------------------------------------------------------------- */
void app_init(bool watchdog_reset, bool settings_ok)
{
    memset(&g_app, 0, sizeof g_app);
    memset(&stats, 0, sizeof stats);
    cmd_lineasm_reset(&line_asm);
    line_pending = false;
    too_long_pending = false;
    health_due = false;
    dxl_init(&g_bus);
    health_init();
    gait_defaults(&g_app.gait);
    g_app.gait.frame_hz = g_settings.frame_hz;
    g_app.reset_by_watchdog = watchdog_reset;
    /* After a watchdog reset the servos still hold their last goal: stay
     * hands-off (halted) until told to stand or relax. After power-on the
     * AX-12s start with torque off. */
    g_app.state = watchdog_reset ? APP_HALTED : APP_RELAXED;
    for (uint8_t i = 0; i < 3 * KIN_NUM_LEGS; i++) g_app.ticks[i] = ROBOT_SERVO_CENTRE_TICKS;
    g_app.last_rx_ms = hal_millis();
    hal_tick_start(g_settings.frame_hz);
    int16_t servos = app_servo_startup();
    out_begin();
    out_fstr(FSTR("# boot fw=" FW_NAME " version=" FW_VERSION " reset="));
    out_fstr(watchdog_reset ? FSTR("watchdog") : FSTR("power"));
    out_fstr(FSTR(" settings="));
    out_fstr(settings_ok ? FSTR("eeprom") : FSTR("defaults"));
    out_values(FSTR(" servos=" OUT_V0), &servos);
    out_end_event();
}
