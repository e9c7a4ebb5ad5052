/*
 * vax12.c - one virtual AX-12A: control table, instruction receiver and
 * executor, motion toward the goal, error bits and injected faults.
 */
#include "vax12.h"

#include <math.h>
#include <string.h>

/* ---- control table description ------------------------------------------ */
enum { ACC_NONE = 0, ACC_R = 1, ACC_RW = 2 };

typedef struct {
    uint8_t size;   /* 1 or 2 at the item's first address; 0 elsewhere */
    uint8_t access;
    uint16_t initial;
    uint16_t min, max;
} item_t;

#define RO(sz, init) {(sz), ACC_R, (init), 0, 0xFFFFu}
#define RW(sz, init, lo, hi) {(sz), ACC_RW, (init), (lo), (hi)}
#define GAP {0, ACC_NONE, 0, 0, 0}

static const item_t items[VAX12_TABLE_BYTES] = {
    [0] = RO(2, VAX12_MODEL_NUMBER), [1] = GAP,
    [2] = RO(1, VAX12_FIRMWARE_VERSION),
    [3] = RW(1, 1, 0, 253),
    [4] = RW(1, 1, 0, 254),
    [5] = RW(1, 250, 0, 254),
    [6] = RW(2, 0, 0, 1023), [7] = GAP,
    [8] = RW(2, 1023, 0, 1023), [9] = GAP,
    [10] = GAP,
    [11] = RW(1, 70, 0, 150),
    [12] = RW(1, 60, 50, 250),
    [13] = RW(1, 140, 50, 250),
    [14] = RW(2, 1023, 0, 1023), [15] = GAP,
    [16] = RW(1, 2, 0, 2),
    [17] = RW(1, 36, 0, 127),
    [18] = RW(1, 36, 0, 127),
    [19] = GAP, [20] = GAP, [21] = GAP, [22] = GAP, [23] = GAP,
    [24] = RW(1, 0, 0, 1),
    [25] = RW(1, 0, 0, 1),
    [26] = RW(1, 1, 0, 255),
    [27] = RW(1, 1, 0, 255),
    [28] = RW(1, 32, 1, 254),
    [29] = RW(1, 32, 1, 254),
    [30] = RW(2, 512, 0, 1023), [31] = GAP,
    [32] = RW(2, 0, 0, 1023), [33] = GAP,
    [34] = RW(2, 1023, 0, 1023), [35] = GAP,
    [36] = RO(2, 512), [37] = GAP,
    [38] = RO(2, 0), [39] = GAP,
    [40] = RO(2, 0), [41] = GAP,
    [42] = RO(1, VAX12_DEFAULT_VOLTAGE_DV),
    [43] = RO(1, VAX12_DEFAULT_TEMPERATURE_C),
    [44] = RO(1, 0),
    [45] = GAP,
    [46] = RO(1, 0),
    [47] = RW(1, 0, 0, 1),
    [48] = RW(2, 32, 32, 1023), [49] = GAP,
};

#define EEPROM_END 24u  /* EEPROM is 0..23 */
#define A_ID 3u
#define A_RETURN_DELAY 5u
#define A_CW 6u
#define A_CCW 8u
#define A_TEMP_LIMIT 11u
#define A_VMIN 12u
#define A_VMAX 13u
#define A_MAX_TORQUE 14u
#define A_SRL 16u
#define A_SHUTDOWN 18u
#define A_TORQUE_EN 24u
#define A_GOAL 30u
#define A_SPEED 32u
#define A_TORQUE_LIMIT 34u
#define A_POS 36u
#define A_PSPEED 38u
#define A_LOAD 40u
#define A_VOLT 42u
#define A_TEMP 43u
#define A_REGISTERED 44u
#define A_MOVING 46u
#define A_LOCK 47u

#define E_VOLTAGE 0x01u
#define E_ANGLE 0x02u
#define E_OVERHEAT 0x04u
#define E_RANGE 0x08u
#define E_CHECKSUM 0x10u
#define E_OVERLOAD 0x20u
#define E_INSTRUCTION 0x40u

enum { I_PING = 1, I_READ = 2, I_WRITE = 3, I_REG_WRITE = 4, I_ACTION = 5, I_RESET = 6, I_SYNC = 0x83 };
enum { R_FF1 = 0, R_FF2, R_ID, R_LEN, R_INST, R_PARAMS, R_CK };

static uint16_t get16(const uint8_t *t, uint8_t a) { return (uint16_t)(t[a] | (uint16_t)t[a + 1u] << 8); }
static void put16(uint8_t *t, uint8_t a, uint16_t v)
{
    t[a] = (uint8_t)v;
    t[a + 1u] = (uint8_t)(v >> 8);
}

uint8_t vax12_get_u8(const vax12_t *s, uint8_t addr) { return addr < VAX12_TABLE_BYTES ? s->table[addr] : 0; }
uint16_t vax12_get_u16(const vax12_t *s, uint8_t addr)
{
    return (uint16_t)(vax12_get_u8(s, addr) | (uint16_t)vax12_get_u8(s, (uint8_t)(addr + 1u)) << 8);
}
uint8_t vax12_id(const vax12_t *s) { return s->table[A_ID]; }

static void load_ram_defaults(vax12_t *s)
{
    for (uint8_t a = EEPROM_END; a < VAX12_TABLE_BYTES; a++) {
        const item_t *it = &items[a];
        if (it->size == 1) s->table[a] = (uint8_t)it->initial;
        else if (it->size == 2) put16(s->table, a, it->initial);
    }
    put16(s->table, A_TORQUE_LIMIT, get16(s->table, A_MAX_TORQUE));
    uint16_t pos = (uint16_t)lround(s->position_ticks);
    put16(s->table, A_POS, pos);
    put16(s->table, A_GOAL, pos); /* torque on does not jump */
    s->reg_n = 0;
    s->overload = s->overheat = false;
    s->load_raw = 0;
}

void vax12_init(vax12_t *s, uint8_t id, uint64_t t_ns)
{
    memset(s, 0, sizeof *s);
    for (uint8_t a = 0; a < EEPROM_END; a++) {
        const item_t *it = &items[a];
        if (it->size == 1) s->table[a] = (uint8_t)it->initial;
        else if (it->size == 2) put16(s->table, a, it->initial);
    }
    s->table[A_ID] = id > 253u ? 1u : id;
    s->position_ticks = 512.0;
    s->now_ns = t_ns;
    load_ram_defaults(s);
}

void vax12_power_cycle(vax12_t *s, uint64_t t_ns)
{
    uint8_t volt = s->table[A_VOLT], temp = s->table[A_TEMP];
    s->now_ns = t_ns;
    s->rx_state = R_FF1;
    load_ram_defaults(s);
    s->table[A_VOLT] = volt;
    s->table[A_TEMP] = temp;
}

void vax12_set_voltage_dv(vax12_t *s, uint8_t dv) { s->table[A_VOLT] = dv; }
void vax12_set_temperature_c(vax12_t *s, uint8_t c) { s->table[A_TEMP] = c; }
void vax12_set_load_raw(vax12_t *s, uint16_t load_raw)
{
    s->load_raw = load_raw & 0x7FFu;
    put16(s->table, A_LOAD, s->load_raw);
}
void vax12_set_position_ticks(vax12_t *s, uint16_t ticks)
{
    if (ticks > 1023u) ticks = 1023u;
    s->position_ticks = ticks;
    put16(s->table, A_POS, ticks);
}

void vax12_set_fault(vax12_t *s, vax12_fault_t fault, uint32_t param, uint16_t count)
{
    if (fault == VAX12_FAULT_OVERLOAD) {
        s->overload = true;
        s->load_raw = 0x3FFu;
        put16(s->table, A_LOAD, s->load_raw);
        return;
    }
    if (fault == VAX12_FAULT_OVERHEAT) {
        s->overheat = true;
        s->table[A_TEMP] = (uint8_t)(s->table[A_TEMP_LIMIT] + 5u);
        return;
    }
    if (fault >= VAX12_FAULT_COUNT) return;
    s->fault = fault;
    s->fault_param = param;
    s->fault_count = count;
}

void vax12_clear_faults(vax12_t *s)
{
    s->fault = VAX12_FAULT_NONE;
    s->fault_count = 0;
    if (s->overheat) s->table[A_TEMP] = VAX12_DEFAULT_TEMPERATURE_C;
    if (s->overload) {
        s->load_raw = 0;
        put16(s->table, A_LOAD, 0);
    }
    s->overload = s->overheat = false;
}

double vax12_speed_ticks_per_s(uint16_t moving_speed)
{
    /* 0.111 rpm a unit; 1 rpm = 6 deg/s = 6 / (300/1024) ticks/s. 0 = max. */
    const double ticks_per_rpm_s = 6.0 * 1024.0 / 300.0;
    double rpm = moving_speed == 0 ? 114.0 : 0.111 * (moving_speed & 0x3FFu);
    return rpm * ticks_per_rpm_s;
}

/* Conditions that persist (voltage, overheat, overload) as error bits. */
static uint8_t condition_bits(const vax12_t *s)
{
    uint8_t e = 0;
    uint8_t v = s->table[A_VOLT];
    if (v < s->table[A_VMIN] || v > s->table[A_VMAX]) e |= E_VOLTAGE;
    if (s->overheat || s->table[A_TEMP] > s->table[A_TEMP_LIMIT]) e |= E_OVERHEAT;
    if (s->overload) e |= E_OVERLOAD;
    return e;
}

/* A shutdown condition sets the torque limit to 0 (the e-Manual's rule). */
static void apply_shutdown(vax12_t *s)
{
    if (condition_bits(s) & s->table[A_SHUTDOWN]) put16(s->table, A_TORQUE_LIMIT, 0);
}

void vax12_advance(vax12_t *s, uint64_t t_ns)
{
    if (t_ns <= s->now_ns) return;
    double dt_s = (double)(t_ns - s->now_ns) * 1e-9;
    s->now_ns = t_ns;
    apply_shutdown(s);
    bool wheel = get16(s->table, A_CW) == 0 && get16(s->table, A_CCW) == 0;
    bool driven = s->table[A_TORQUE_EN] && get16(s->table, A_TORQUE_LIMIT) > 0 && !wheel;
    double goal = get16(s->table, A_GOAL);
    double err = goal - s->position_ticks;
    uint16_t speed_raw = 0;
    if (driven && err != 0.0) {
        uint16_t ms = get16(s->table, A_SPEED);
        double step = vax12_speed_ticks_per_s(ms) * dt_s;
        if (fabs(err) <= step) {
            s->position_ticks = goal;
        } else {
            s->position_ticks += err > 0 ? step : -step;
            speed_raw = (uint16_t)(ms == 0 ? 1023u : ms);
            if (err < 0) speed_raw |= 0x400u; /* bit 10: CW (decreasing) */
        }
    }
    long p = lround(s->position_ticks);
    put16(s->table, A_POS, (uint16_t)(p < 0 ? 0 : p > 1023 ? 1023 : p));
    put16(s->table, A_PSPEED, speed_raw);
    s->table[A_MOVING] = (uint8_t)(get16(s->table, A_POS) != get16(s->table, A_GOAL));
}

/* Validates writing n bytes at addr; 0 when allowed, else error bits. */
static uint8_t check_write(const vax12_t *s, uint8_t addr, const uint8_t *data, uint8_t n)
{
    if (n == 0 || (uint16_t)addr + n > VAX12_TABLE_BYTES) return E_RANGE;
    uint8_t t[VAX12_TABLE_BYTES];
    memcpy(t, s->table, sizeof t);
    memcpy(t + addr, data, n);
    uint8_t e = 0;
    for (uint8_t a = addr; a < addr + n; a++) {
        /* The item that owns address a. */
        uint8_t first = (a > 0 && items[a].size == 0 && items[a - 1u].size == 2) ? (uint8_t)(a - 1u) : a;
        const item_t *it = &items[first];
        if (it->access != ACC_RW) return E_RANGE; /* read-only or reserved */
        if (first < EEPROM_END && s->table[A_LOCK]) return E_RANGE;
        uint16_t v = it->size == 2 ? get16(t, first) : t[first];
        if (v < it->min || v > it->max) return E_RANGE;
        if (first == A_LOCK && s->table[A_LOCK] && v == 0) return E_RANGE; /* until power cycle */
    }
    /* A goal outside the angle limits is refused (joint mode). */
    if (addr <= A_GOAL + 1u && addr + n > A_GOAL) {
        uint16_t cw = get16(t, A_CW), ccw = get16(t, A_CCW), g = get16(t, A_GOAL);
        if (!(cw == 0 && ccw == 0) && (g < cw || g > ccw)) e |= E_ANGLE;
    }
    return e;
}

static void commit_write(vax12_t *s, uint8_t addr, const uint8_t *data, uint8_t n)
{
    memcpy(s->table + addr, data, n);
}

/* Executes a complete, checksummed packet; returns the error bits and fills
 * *out / *out_n with read data. */
static uint8_t execute(vax12_t *s, uint8_t inst, const uint8_t *p, uint8_t n, uint8_t *out, uint8_t *out_n,
                       bool broadcast)
{
    *out_n = 0;
    uint8_t e;
    switch (inst) {
    case I_PING:
        return 0;
    case I_READ:
        if (n != 2) return E_INSTRUCTION;
        if (p[1] == 0 || (uint16_t)p[0] + p[1] > VAX12_TABLE_BYTES) return E_RANGE;
        if (p[1] > VAX12_REPLY_MAX - 6u) return E_RANGE;
        memcpy(out, s->table + p[0], p[1]);
        *out_n = p[1];
        return 0;
    case I_WRITE:
        if (n < 2) return E_INSTRUCTION;
        e = check_write(s, p[0], p + 1, (uint8_t)(n - 1u));
        if (!e) commit_write(s, p[0], p + 1, (uint8_t)(n - 1u));
        return e;
    case I_REG_WRITE:
        if (n < 2) return E_INSTRUCTION;
        e = check_write(s, p[0], p + 1, (uint8_t)(n - 1u));
        if (!e) {
            s->reg_addr = p[0];
            s->reg_n = (uint8_t)(n - 1u);
            memcpy(s->reg_data, p + 1, s->reg_n);
            s->table[A_REGISTERED] = 1;
        }
        return e;
    case I_ACTION:
        if (!s->table[A_REGISTERED]) return E_INSTRUCTION;
        e = check_write(s, s->reg_addr, s->reg_data, s->reg_n); /* the table may have changed */
        if (!e) commit_write(s, s->reg_addr, s->reg_data, s->reg_n);
        s->table[A_REGISTERED] = 0;
        s->reg_n = 0;
        return e;
    case I_RESET:
        return 0; /* done after the reply is built */
    case I_SYNC: {
        if (!broadcast || n < 2 || p[1] == 0) return E_INSTRUCTION;
        uint8_t addr = p[0], len = p[1];
        uint16_t group = (uint16_t)len + 1u;
        if ((uint16_t)(n - 2u) % group != 0) return E_INSTRUCTION;
        for (uint16_t off = 2; off + group <= n; off = (uint16_t)(off + group)) {
            if (p[off] != s->table[A_ID]) continue;
            e = check_write(s, addr, p + off + 1, len);
            if (!e) commit_write(s, addr, p + off + 1, len);
            return e;
        }
        return 0;
    }
    default:
        return E_INSTRUCTION;
    }
}

/* Whether this servo sends a status for inst at its status return level. */
static bool wants_reply(const vax12_t *s, uint8_t inst)
{
    uint8_t level = s->table[A_SRL];
    if (inst == I_PING) return true;
    if (inst == I_READ) return level >= 1u;
    return level >= 2u;
}

static uint8_t build_status(uint8_t *out, uint8_t id, uint8_t err, const uint8_t *data, uint8_t n)
{
    out[0] = 0xFFu;
    out[1] = 0xFFu;
    out[2] = id;
    out[3] = (uint8_t)(n + 2u);
    out[4] = err;
    uint8_t sum = (uint8_t)(id + n + 2u + err);
    for (uint8_t i = 0; i < n; i++) {
        out[5u + i] = data[i];
        sum = (uint8_t)(sum + data[i]);
    }
    out[5u + n] = (uint8_t)~sum;
    return (uint8_t)(n + 6u);
}

/* Applies a pending reply fault; returns false when no reply is to be sent. */
static bool apply_reply_fault(vax12_t *s, uint8_t *reply, uint8_t len, uint64_t *delay_ns)
{
    if (s->fault == VAX12_FAULT_NONE) return true;
    bool send = true;
    switch (s->fault) {
    case VAX12_FAULT_NO_REPLY: send = false; break;
    case VAX12_FAULT_CORRUPT: {
        uint8_t i = (s->fault_param >= 2u && s->fault_param < len) ? (uint8_t)s->fault_param : (uint8_t)(len - 1u);
        reply[i] ^= 0x01u;
        break;
    }
    case VAX12_FAULT_LATE: *delay_ns += (uint64_t)s->fault_param * 1000u; break;
    case VAX12_FAULT_WRONG_ID: {
        reply[2] = (uint8_t)s->fault_param;
        uint8_t sum = 0;
        for (uint8_t i = 2; i + 1u < len; i++) sum = (uint8_t)(sum + reply[i]);
        reply[len - 1u] = (uint8_t)~sum;
        break;
    }
    default: break;
    }
    if (s->fault_count && --s->fault_count == 0) s->fault = VAX12_FAULT_NONE;
    return send;
}

static uint8_t packet_done(vax12_t *s, bool checksum_ok, uint8_t *reply, uint8_t cap, uint64_t *delay_ns)
{
    uint8_t id = s->rx_id, inst = s->rx_inst;
    bool broadcast = id == 0xFEu;
    if (id != s->table[A_ID] && !broadcast) return 0;
    /* Decided before executing: a write of the level or delay takes effect after its own status. */
    bool reply_wanted = !broadcast && wants_reply(s, inst);
    uint64_t delay = VAX12_PROCESS_NS + (uint64_t)s->table[A_RETURN_DELAY] * 2000u;
    uint8_t data[VAX12_REPLY_MAX];
    uint8_t n = 0, err;
    if (!checksum_ok) {
        s->packets_bad++;
        err = E_CHECKSUM;
    } else {
        s->packets_ok++;
        err = execute(s, inst, s->rx_params, (uint8_t)(s->rx_len - 2u), data, &n, broadcast);
    }
    if (inst == I_RESET && checksum_ok && !err) {
        uint8_t reply_id = s->table[A_ID];
        double pos = s->position_ticks;
        uint8_t volt = s->table[A_VOLT], temp = s->table[A_TEMP];
        uint64_t now = s->now_ns;
        vax12_fault_t f = s->fault;
        uint32_t fp = s->fault_param;
        uint16_t fc = s->fault_count;
        vax12_init(s, 1, now);
        s->position_ticks = pos;
        load_ram_defaults(s);
        s->table[A_VOLT] = volt;
        s->table[A_TEMP] = temp;
        s->fault = f;
        s->fault_param = fp;
        s->fault_count = fc;
        id = reply_id;
    } else {
        id = s->table[A_ID]; /* a new ID answers with itself */
    }
    apply_shutdown(s);
    if (!reply_wanted || cap < VAX12_REPLY_MAX) return 0;
    uint8_t len = build_status(reply, id, (uint8_t)(err | condition_bits(s)), data, n);
    *delay_ns = delay;
    if (!apply_reply_fault(s, reply, len, delay_ns)) return 0;
    s->replies++;
    return len;
}

uint8_t vax12_rx_byte(vax12_t *s, uint8_t b, uint64_t t_ns, uint8_t *reply, uint8_t cap, uint64_t *delay_ns)
{
    if (s->rx_any && t_ns > s->rx_last_ns && t_ns - s->rx_last_ns > VAX12_GAP_RESET_NS) s->rx_state = R_FF1;
    s->rx_any = true;
    s->rx_last_ns = t_ns;
    vax12_advance(s, t_ns);
    switch (s->rx_state) {
    case R_FF1:
        if (b == 0xFFu) s->rx_state = R_FF2;
        return 0;
    case R_FF2:
        s->rx_state = b == 0xFFu ? R_ID : R_FF1;
        return 0;
    case R_ID:
        if (b == 0xFFu) return 0;
        s->rx_id = b;
        s->rx_sum = b;
        s->rx_state = R_LEN;
        return 0;
    case R_LEN:
        if (b < 2u) {
            s->rx_state = R_FF1;
            return 0;
        }
        s->rx_len = b;
        s->rx_sum = (uint8_t)(s->rx_sum + b);
        s->rx_state = R_INST;
        return 0;
    case R_INST:
        s->rx_inst = b;
        s->rx_sum = (uint8_t)(s->rx_sum + b);
        s->rx_got = 0;
        s->rx_state = s->rx_len > 2u ? R_PARAMS : R_CK;
        return 0;
    case R_PARAMS:
        s->rx_params[s->rx_got++] = b; /* rx_got < rx_len - 2 <= 253 */
        s->rx_sum = (uint8_t)(s->rx_sum + b);
        if (s->rx_got >= (uint8_t)(s->rx_len - 2u)) s->rx_state = R_CK;
        return 0;
    default:
        s->rx_state = R_FF1;
        return packet_done(s, (uint8_t)(s->rx_sum + b) == 0xFFu, reply, cap, delay_ns);
    }
}
