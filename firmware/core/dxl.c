/*
 * dxl.c - protocol 1.0 transactions over the HAL bus: bounded waits, bounded
 * retries, echo recognised, named results.
 */
#include "dxl.h"

#include <stddef.h>
#include <string.h>

#include "fmt.h"
#include "hal.h"
#include "robot_config.h"

#define LEG_IDS(idx, name, mx, my, myaw, c, s, coxa_id, femur_id, tibia_id, ...) coxa_id, femur_id, tibia_id,
const uint8_t dxl_robot_ids[] = {ROBOT_LEGS(LEG_IDS)};
const uint8_t dxl_robot_id_count = (uint8_t)sizeof dxl_robot_ids;
_Static_assert(sizeof dxl_robot_ids == ROBOT_NUM_SERVOS, "one ID per servo");

/* Longest packet the bus can hold, plus slack: the bound on waiting for a
 * previous transmission to drain (it can never take longer). */
#define TX_DRAIN_LIMIT_US ((uint32_t)DXL_PACKET_MAX_BYTES * DXL_BYTE_US + 100u)

void dxl_init(dxl_t *d)
{
    memset(d, 0, sizeof *d);
    d->timeout_us = DXL_DEFAULT_TIMEOUT_US;
    d->retries = DXL_DEFAULT_RETRIES;
    d->status_return_level = 2;
    dxl_parser_reset(&d->rx);
}

static const FLASH char RESULT_NAMES[] =
    "ok\0timeout\0checksum\0wrong id\0bad length\0echo\0servo error\0bad argument\0unknown";
static const FLASH char ERROR_BIT_NAMES[] =
    "voltage\0angle limit\0overheat\0range\0checksum\0overload\0instruction\0bit7";

/* Out of line: both of its callers would carry a copy. */
__attribute__((noinline)) const FLASH char *dxl_result_name(dxl_result_t r)
{
    return fmt_nth(RESULT_NAMES, (uint8_t)(r < DXL_RESULT_COUNT ? r : DXL_RESULT_COUNT));
}

const FLASH char *dxl_error_label(uint8_t bit) { return fmt_nth(ERROR_BIT_NAMES, bit < 7u ? bit : 7u); }

const FLASH char *dxl_error_bit_name(uint8_t bit) { return bit < 7u ? dxl_error_label(bit) : NULL; }

uint8_t dxl_format_error(char *out, uint8_t cap, uint8_t error_bits)
{
    if (out == NULL || cap == 0) return 0;
    uint8_t n = 0;
    for (uint8_t bit = 0; bit < 8u; bit++) {
        if (!(error_bits & (1u << bit))) continue;
        if (n && n + 1u < cap) out[n++] = ',';
        for (const FLASH char *s = dxl_error_label(bit); *s && n + 1u < cap; s++) out[n++] = *s;
    }
    if (!error_bits)
        for (const FLASH char *s = FSTR("none"); *s && n + 1u < cap; s++) out[n++] = *s;
    out[n] = '\0';
    return n;
}

/* A previous packet (sync write, broadcast) may still be going out of d->tx
 * under interrupts: never touch the buffer before it has drained. */
static void wait_tx_idle(void)
{
    if (hal_bus_tx_done()) return;
    uint32_t t0 = hal_micros();
    while (!hal_bus_tx_done() && (uint32_t)(hal_micros() - t0) < TX_DRAIN_LIMIT_US) {
    }
}

static bool rx_is_our_packet(const dxl_t *d)
{
    const dxl_parser_t *p = &d->rx;
    if (d->tx_len < DXL_OVERHEAD_BYTES || p->id != d->tx[2] || p->len != d->tx[3] || p->err != d->tx[4]) return false;
    for (uint8_t i = 0; i < p->n_params; i++)
        if (p->params[i] != d->tx[5u + i]) return false;
    return p->checksum == d->tx[d->tx_len - 1u];
}

/* What the status packet in d->rx means for a request to id expecting
 * expect_n parameter bytes. */
static dxl_result_t judge(dxl_t *d, uint8_t id, uint8_t expect_n, uint8_t *out)
{
    const dxl_parser_t *p = &d->rx;
    d->last_id = p->id;
    if (p->id != id) return DXL_WRONG_ID;
    d->last_error = p->err;
    if (p->n_params != expect_n) return (p->err && p->n_params == 0) ? DXL_SERVO_ERROR : DXL_BAD_LENGTH;
    for (uint8_t i = 0; i < expect_n; i++) out[i] = p->params[i];
    return p->err ? DXL_SERVO_ERROR : DXL_OK;
}

/* One attempt: send d->tx and wait for the status of id.
 * Echo: a wire that loops our bytes back delivers all of them by the time
 * the last one is out, while a servo starts answering only ~20 us later. So
 * a copy of our packet found among the bytes already waiting when the
 * transmission ends is the echo; one that comes later is a real status
 * (a PING status with the voltage bit is byte-identical to the PING). */
static dxl_result_t attempt(dxl_t *d, uint8_t id, uint8_t expect_n, uint8_t *out)
{
    wait_tx_idle();
    hal_bus_flush_rx();
    dxl_parser_reset(&d->rx);
    hal_bus_send(d->tx, d->tx_len);
    uint32_t t0 = hal_micros();
    /* Our bytes, the servo's delay, then its bytes. */
    /* 16-bit product: at most (100 + 6 + 50) * 10 us. */
    uint32_t limit_us =
        (uint32_t)d->timeout_us + (uint16_t)((d->tx_len + DXL_OVERHEAD_BYTES + expect_n) * DXL_BYTE_US);
    while (!hal_bus_tx_done() && (uint32_t)(hal_micros() - t0) <= limit_us) {
    }
    bool echo_window = true;
    bool echo = false;
    /* A bad or foreign packet does not end the attempt: the real status may
     * still follow (noise before it); it is what we report if none does. */
    dxl_result_t bad = DXL_TIMEOUT;
    for (;;) {
        int16_t c = hal_bus_getc();
        if (c < 0) {
            echo_window = false;
            if ((uint32_t)(hal_micros() - t0) > limit_us) break;
            continue;
        }
        dxl_parse_event_t ev = dxl_parser_feed(&d->rx, (uint8_t)c);
        if (ev == DXL_PARSE_MORE) continue;
        if (ev == DXL_PARSE_BAD_CHECKSUM) {
            bad = DXL_CHECKSUM;
            continue;
        }
        if (ev == DXL_PARSE_BAD_LENGTH) {
            bad = DXL_BAD_LENGTH;
            continue;
        }
        if (echo_window && !echo && rx_is_our_packet(d)) {
            echo = true;
            d->last_echo = true;
            continue;
        }
        dxl_result_t r = judge(d, id, expect_n, out);
        if (r == DXL_OK || r == DXL_SERVO_ERROR) return r;
        bad = r;
    }
    if (bad != DXL_TIMEOUT) return bad;
    return echo ? DXL_ECHO : DXL_TIMEOUT;
}

/* Out of line: called from every exit of every call. */
static __attribute__((noinline)) dxl_result_t finish(dxl_t *d, dxl_result_t r, uint8_t attempts)
{
    d->last_attempts = attempts;
    d->count[r]++;
    return r;
}

/* Sends d->tx (0 bytes: refused) to id, waits d->timeout_us for its status,
 * and tries again up to `retries` times. */
static dxl_result_t transact(dxl_t *d, uint8_t id, uint8_t expect_n, uint8_t *out, uint8_t retries)
{
    if (!d->tx_len) return finish(d, DXL_BAD_ARG, 0);
    dxl_result_t r = DXL_TIMEOUT;
    uint8_t a = 0;
    d->last_echo = false;
    d->last_error = 0;
    do {
        r = attempt(d, id, expect_n, out);
        a++;
    } while (r != DXL_OK && r != DXL_SERVO_ERROR && a <= retries);
    return finish(d, r, a);
}

/* Sends d->tx without waiting for any reply (broadcast, sync write). */
static dxl_result_t send_only(dxl_t *d)
{
    hal_bus_flush_rx();
    hal_bus_send(d->tx, d->tx_len);
    return finish(d, DXL_OK, 1);
}

static bool valid_id(uint8_t id) { return id <= DXL_MAX_ID; }

dxl_result_t dxl_ping(dxl_t *d, uint8_t id)
{
    if (!valid_id(id)) return finish(d, DXL_BAD_ARG, 0);
    wait_tx_idle();
    d->tx_len = dxl_build_ping(d->tx, sizeof d->tx, id);
    return transact(d, id, 0, NULL, d->retries);
}

dxl_result_t dxl_read(dxl_t *d, uint8_t id, uint8_t addr, uint8_t n, uint8_t *out)
{
    if (!valid_id(id) || out == NULL || n > DXL_PARSER_PARAMS_MAX) return finish(d, DXL_BAD_ARG, 0);
    wait_tx_idle();
    d->tx_len = dxl_build_read(d->tx, sizeof d->tx, id, addr, n);
    return transact(d, id, n, out, d->retries);
}

dxl_result_t dxl_read_u8(dxl_t *d, uint8_t id, uint8_t addr, uint8_t *value)
{
    return dxl_read(d, id, addr, 1, value);
}

dxl_result_t dxl_read_u16(dxl_t *d, uint8_t id, uint8_t addr, uint16_t *value)
{
    uint8_t b[2] = {0, 0};
    dxl_result_t r = dxl_read(d, id, addr, 2, b);
    if (value && (r == DXL_OK || r == DXL_SERVO_ERROR)) *value = (uint16_t)(b[0] | (uint16_t)b[1] << 8);
    return r;
}

/* WRITE-like instructions: await a status only when the servo sends one.
 * Out of line: dxl_write and dxl_torque_all would each carry a copy. */
static __attribute__((noinline)) dxl_result_t write_like(dxl_t *d, uint8_t id, bool reg, uint8_t addr,
                                                         const uint8_t *data, uint8_t n)
{
    /* The builders refuse a bad id, address or length (0 bytes). */
    wait_tx_idle();
    d->tx_len = reg ? dxl_build_reg_write(d->tx, sizeof d->tx, id, addr, data, n)
                    : dxl_build_write(d->tx, sizeof d->tx, id, addr, data, n);
    if (!d->tx_len) return finish(d, DXL_BAD_ARG, 0);
    if (id == DXL_BROADCAST_ID || d->status_return_level < 2u) return send_only(d);
    return transact(d, id, 0, NULL, d->retries);
}

dxl_result_t dxl_write(dxl_t *d, uint8_t id, uint8_t addr, const uint8_t *data, uint8_t n)
{
    return write_like(d, id, false, addr, data, n);
}

dxl_result_t dxl_write_u8(dxl_t *d, uint8_t id, uint8_t addr, uint8_t value)
{
    return dxl_write(d, id, addr, &value, 1);
}

dxl_result_t dxl_write_u16(dxl_t *d, uint8_t id, uint8_t addr, uint16_t value)
{
    const uint8_t b[2] = {(uint8_t)value, (uint8_t)(value >> 8)};
    return dxl_write(d, id, addr, b, 2);
}

dxl_result_t dxl_reg_write(dxl_t *d, uint8_t id, uint8_t addr, const uint8_t *data, uint8_t n)
{
    return write_like(d, id, true, addr, data, n);
}

/* ACTION and RESET are not repeated: a lost status after a done ACTION would
 * make the retry fail (nothing registered any more). */
static dxl_result_t no_param(dxl_t *d, uint8_t id, uint8_t inst)
{
    if (id > DXL_BROADCAST_ID) return finish(d, DXL_BAD_ARG, 0);
    wait_tx_idle();
    d->tx_len = dxl_build(d->tx, sizeof d->tx, id, inst, NULL, 0);
    if (id == DXL_BROADCAST_ID || d->status_return_level < 2u) return send_only(d);
    return transact(d, id, 0, NULL, 0);
}

dxl_result_t dxl_action(dxl_t *d, uint8_t id) { return no_param(d, id, DXL_INST_ACTION); }
dxl_result_t dxl_factory_reset(dxl_t *d, uint8_t id) { return no_param(d, id, DXL_INST_RESET); }

dxl_result_t dxl_sync_write(dxl_t *d, uint8_t addr, uint8_t data_len, const uint8_t *ids, const uint8_t *data,
                            uint8_t count)
{
    wait_tx_idle();
    d->tx_len = dxl_build_sync_write(d->tx, sizeof d->tx, addr, data_len, ids, data, count);
    if (!d->tx_len) return finish(d, DXL_BAD_ARG, 0);
    return send_only(d);
}

dxl_result_t dxl_sync_goal(dxl_t *d, const uint8_t *ids, const uint16_t *goal_ticks, const uint16_t *speed,
                           uint8_t count)
{
    wait_tx_idle();
    d->tx_len = dxl_build_sync_goal(d->tx, sizeof d->tx, ids, goal_ticks, speed, count);
    if (!d->tx_len) return finish(d, DXL_BAD_ARG, 0);
    return send_only(d);
}

/* Out of line: inlined, each of its callers would carry the write's arguments. */
__attribute__((noinline)) dxl_result_t dxl_torque_all(dxl_t *d, bool on)
{
    return dxl_write_u8(d, DXL_BROADCAST_ID, DXL_ADDR_TORQUE_ENABLE, on ? 1u : 0u);
}

uint8_t dxl_scan(dxl_t *d, uint8_t first, uint8_t last, uint8_t *found, uint8_t cap)
{
    uint8_t n = 0;
    if (last > DXL_MAX_ID) last = DXL_MAX_ID;
    for (uint16_t id = first; id <= last; id++) {
        wait_tx_idle();
        d->tx_len = dxl_build_ping(d->tx, sizeof d->tx, (uint8_t)id);
        dxl_result_t r = transact(d, (uint8_t)id, 0, NULL, 0);
        if (r == DXL_OK || r == DXL_SERVO_ERROR) {
            if (found && n < cap) found[n] = (uint8_t)id;
            n++;
        }
    }
    return n;
}

dxl_result_t dxl_health(dxl_t *d, uint8_t id, dxl_health_t *h)
{
    uint8_t b[8];
    if (h == NULL) return finish(d, DXL_BAD_ARG, 0);
    dxl_result_t r = dxl_read(d, id, DXL_ADDR_PRESENT_POSITION, sizeof b, b);
    h->id = id;
    h->error = d->last_error;
    if (r == DXL_OK || r == DXL_SERVO_ERROR) {
        h->position_ticks = (uint16_t)(b[0] | (uint16_t)b[1] << 8);
        h->speed_raw = (uint16_t)(b[2] | (uint16_t)b[3] << 8);
        h->load_raw = (uint16_t)(b[4] | (uint16_t)b[5] << 8);
        h->voltage_dv = b[6];
        h->temperature_c = b[7];
    }
    return r;
}

/* One byte written, its status awaited whatever the status return level.
 * Out of line: startup_one calls it twice. */
static __attribute__((noinline)) dxl_result_t startup_write(dxl_t *d, uint8_t id, uint8_t addr, uint8_t value,
                                                            uint8_t retries)
{
    wait_tx_idle();
    d->tx_len = dxl_build_write(d->tx, sizeof d->tx, id, addr, &value, 1);
    return transact(d, id, 0, NULL, retries);
}

/* Start-up step on one servo; the result of the first step that failed. */
static dxl_result_t startup_one(dxl_t *d, uint8_t id, dxl_startup_t *rep, bool *missing)
{
    dxl_result_t r = dxl_ping(d, id);
    *missing = (r != DXL_OK && r != DXL_SERVO_ERROR);
    if (*missing) return r;
    /* Return delay 0: the status of this write still comes after the old delay. */
    r = startup_write(d, id, DXL_ADDR_RETURN_DELAY, 0, d->retries);
    if (r != DXL_OK) return r;
    /* The servo may or may not answer this write depending on the level it
     * switches to; either is fine, so wait out the timeout and let it be. */
    uint8_t level = d->status_return_level;
    r = startup_write(d, id, DXL_ADDR_STATUS_RETURN, level, 0);
    if (r != DXL_OK && !(r == DXL_TIMEOUT && level < 2u)) return r;
    if (level == 0) return DXL_OK; /* only PING answers: nothing to read */
    uint8_t vt[2];
    r = dxl_read(d, id, DXL_ADDR_PRESENT_VOLTAGE, 2, vt);
    if (r != DXL_OK) return r;
    if (vt[0] < rep->min_voltage_dv) rep->min_voltage_dv = vt[0];
    if (vt[0] > rep->max_voltage_dv) rep->max_voltage_dv = vt[0];
    if (vt[1] > rep->max_temperature_c) rep->max_temperature_c = vt[1];
    return DXL_OK;
}

dxl_result_t dxl_startup(dxl_t *d, const uint8_t *ids, uint8_t count, dxl_startup_t *rep)
{
    if (rep == NULL || ids == NULL || count > DXL_STARTUP_MAX_SERVOS || d->status_return_level > 2u)
        return finish(d, DXL_BAD_ARG, 0);
    rep->n_ok = 0;
    rep->n_missing = 0;
    rep->failed_id = 0xFFu;
    rep->failed_result = DXL_OK;
    rep->min_voltage_dv = 0xFFu;
    rep->max_voltage_dv = 0;
    rep->max_temperature_c = 0;
    uint16_t saved_timeout = d->timeout_us;
    if (d->timeout_us < DXL_STARTUP_TIMEOUT_US) d->timeout_us = DXL_STARTUP_TIMEOUT_US;
    for (uint8_t i = 0; i < count; i++) {
        bool missing = false;
        dxl_result_t r = startup_one(d, ids[i], rep, &missing);
        if (missing) rep->missing[rep->n_missing++] = ids[i];
        if (r == DXL_OK) {
            rep->n_ok++;
        } else if (rep->failed_id == 0xFFu) {
            rep->failed_id = ids[i];
            rep->failed_result = r;
        }
    }
    d->timeout_us = saved_timeout;
    if (rep->min_voltage_dv == 0xFFu) rep->min_voltage_dv = 0;
    return rep->failed_id == 0xFFu ? DXL_OK : rep->failed_result;
}
