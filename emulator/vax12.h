/*
 * vax12.h - one virtual AX-12A servo (Dynamixel protocol 1.0), for the PC.
 *
 * The whole 50-byte control table (EEPROM 0..23, RAM 24..49) with access
 * rights and ranges; PING, READ, WRITE, REG_WRITE, ACTION, RESET,
 * SYNC_WRITE, broadcast; status return level and return delay; present
 * position moving toward the goal at the moving speed as time advances;
 * voltage, temperature and load; error bits; injected faults.
 *
 * Time is in nanoseconds (uint64_t) so any baud rate is exact.
 */
#ifndef VAX12_H
#define VAX12_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VAX12_TABLE_BYTES 50u
#define VAX12_MODEL_NUMBER 12u
#define VAX12_FIRMWARE_VERSION 24u
#define VAX12_REPLY_MAX 64u                    /* 6 + 50 bytes of data fits */
#define VAX12_PROCESS_NS 20000u                /* ~20 us from last byte in to reply start */
#define VAX12_GAP_RESET_NS 100000000ull        /* >100 ms between bytes drops the packet */
#define VAX12_DEFAULT_VOLTAGE_DV 120u          /* 12.0 V supply */
#define VAX12_DEFAULT_TEMPERATURE_C 32u

typedef enum {
    VAX12_FAULT_NONE = 0,
    VAX12_FAULT_NO_REPLY,   /* status packets are not sent */
    VAX12_FAULT_CORRUPT,    /* one byte of the reply is flipped (param = byte index, 0xFF = checksum) */
    VAX12_FAULT_LATE,       /* reply delayed by param microseconds more */
    VAX12_FAULT_WRONG_ID,   /* reply carries ID param instead of its own */
    VAX12_FAULT_OVERLOAD,   /* overload error: bit 5, load 1023, shutdown as the table says */
    VAX12_FAULT_OVERHEAT,   /* temperature above its limit: bit 2, shutdown as the table says */
    VAX12_FAULT_COUNT
} vax12_fault_t;

typedef struct {
    uint8_t table[VAX12_TABLE_BYTES];
    /* instruction receiver */
    uint8_t rx_state;
    uint8_t rx_id, rx_len, rx_inst, rx_got, rx_sum;
    uint8_t rx_params[256];
    uint64_t rx_last_ns;
    bool rx_any;
    /* REG_WRITE buffer */
    uint8_t reg_addr, reg_n;
    uint8_t reg_data[VAX12_TABLE_BYTES];
    /* physics */
    double position_ticks;       /* continuous; table holds the rounded value */
    uint64_t now_ns;
    bool overload, overheat;     /* latched conditions (cleared by a power cycle) */
    uint16_t load_raw;           /* as the test sets it (bits 0..9, bit 10 = CW) */
    /* faults */
    vax12_fault_t fault;
    uint32_t fault_param;
    uint16_t fault_count;        /* replies still affected; 0 = until cleared */
    /* counters */
    uint32_t packets_ok;         /* instructions for this servo or broadcast, good checksum */
    uint32_t packets_bad;        /* addressed to it, checksum wrong */
    uint32_t replies;
} vax12_t;

/* Factory state with the given ID (the rest as the e-Manual's initial
 * values), powered on at time t_ns with position at centre. */
void vax12_init(vax12_t *s, uint8_t id, uint64_t t_ns);
/* Power cycle: RAM back to its initial values (torque off, limit from max
 * torque, lock off), EEPROM kept; latched overload/overheat cleared. */
void vax12_power_cycle(vax12_t *s, uint64_t t_ns);

/* One byte from the bus, fully received at t_ns. When it completes a packet
 * that asks this servo for a status, the reply is written to reply (cap >=
 * VAX12_REPLY_MAX) and its length returned, with *delay_ns the time from t_ns
 * to the start of the reply's first byte (processing + return delay +
 * injected lateness). Returns 0 when there is nothing to send. */
uint8_t vax12_rx_byte(vax12_t *s, uint8_t byte, uint64_t t_ns, uint8_t *reply, uint8_t cap,
                      uint64_t *delay_ns);

/* Moves time forward to t_ns: position toward goal at the moving speed
 * (torque on and not in shutdown), the moving flag, present speed. */
void vax12_advance(vax12_t *s, uint64_t t_ns);

/* Control table access (no checks; addresses beyond the table read 0). */
uint8_t vax12_get_u8(const vax12_t *s, uint8_t addr);
uint16_t vax12_get_u16(const vax12_t *s, uint8_t addr);
uint8_t vax12_id(const vax12_t *s);
/* The world sets these (read-only to the bus): */
void vax12_set_voltage_dv(vax12_t *s, uint8_t dv);
void vax12_set_temperature_c(vax12_t *s, uint8_t c);
void vax12_set_load_raw(vax12_t *s, uint16_t load_raw);
void vax12_set_position_ticks(vax12_t *s, uint16_t ticks); /* e.g. limp servo moved by hand */

/* Fault injection: fault applies to the next `count` replies (0 = until
 * cleared). Overload and overheat latch a condition instead (count ignored). */
void vax12_set_fault(vax12_t *s, vax12_fault_t fault, uint32_t param, uint16_t count);
void vax12_clear_faults(vax12_t *s);

/* Rotation rates: moving speed unit is about 0.111 rpm; 0 means the servo's
 * maximum (about 114 rpm). Returns ticks per second. */
double vax12_speed_ticks_per_s(uint16_t moving_speed);

#ifdef __cplusplus
}
#endif
#endif /* VAX12_H */
