/*
 * dxl.h - Dynamixel protocol 1.0 transactions over the HAL bus (AX-12).
 *
 * Every call is bounded in time: an attempt waits at most
 * (its own wire time + timeout_us + the expected reply's wire time), and a
 * call makes at most 1 + retries attempts. Broadcast and SYNC_WRITE never
 * wait for a reply. The echo of our own packet (a wire that loops TX back to
 * RX) is recognised and skipped; with the receiver off it never comes.
 *
 * Typical use by the application (one dxl_t for the bus):
 *   static dxl_t bus;  dxl_init(&bus);  dxl_startup(&bus, dxl_robot_ids, ROBOT_NUM_SERVOS, &rep);
 *   per frame: dxl_sync_goal(&bus, dxl_robot_ids, ticks, NULL, ROBOT_NUM_SERVOS);
 *   between frames: dxl_health(&bus, dxl_robot_ids[k], &h); k = (k + 1) % 18;
 */
#ifndef DXL_H
#define DXL_H

#include <stdbool.h>
#include <stdint.h>

#include "dxl_packet.h"
#include "dxl_parser.h"
#include "flashstr.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    DXL_OK = 0,
    DXL_TIMEOUT,        /* no complete status packet in time */
    DXL_CHECKSUM,       /* a status packet with a wrong checksum */
    DXL_WRONG_ID,       /* a good packet from another ID */
    DXL_BAD_LENGTH,     /* LEN impossible or not what the instruction returns */
    DXL_ECHO,           /* only our own instruction came back (echo, no servo) */
    DXL_SERVO_ERROR,    /* the servo answered with error bits set (see last_error) */
    DXL_BAD_ARG,        /* refused before sending: bad id/address/length/value */
    DXL_RESULT_COUNT
} dxl_result_t;

/* Status error bits (AX-12) */
#define DXL_ERR_VOLTAGE 0x01u
#define DXL_ERR_ANGLE_LIMIT 0x02u
#define DXL_ERR_OVERHEAT 0x04u
#define DXL_ERR_RANGE 0x08u
#define DXL_ERR_CHECKSUM 0x10u
#define DXL_ERR_OVERLOAD 0x20u
#define DXL_ERR_INSTRUCTION 0x40u

/* Defaults chosen for return delay 0 at 1 Mbps: a reply starts about 20 us
 * after our last byte; 400 us leaves room for a servo still at its factory
 * return delay of 500 us only during start-up (which widens it). */
#define DXL_DEFAULT_TIMEOUT_US 400u
#define DXL_STARTUP_TIMEOUT_US 1500u
#define DXL_DEFAULT_RETRIES 1u
#define DXL_BYTE_US 10u                 /* 10 bits a byte at 1 Mbps */
#define DXL_TX_MAX_BYTES 100u           /* sync write with speeds to 18 servos is 98 */
#define DXL_STARTUP_MAX_SERVOS 32u

typedef struct {
    /* configuration (dxl_init sets defaults; change freely between calls) */
    uint16_t timeout_us;         /* per attempt, after our last byte and before the reply's bytes */
    uint8_t retries;             /* extra attempts on timeout / bus errors (not on servo errors) */
    uint8_t status_return_level; /* what the servos are set to: 0, 1 or 2 */
    /* results of the last call */
    uint8_t last_error;          /* servo error bits of the last status packet */
    uint8_t last_id;             /* ID of the last status packet (also a wrong one) */
    uint8_t last_attempts;       /* attempts the last call made */
    bool last_echo;              /* our own packet was heard (and skipped) */
    /* counters since dxl_init, per result code */
    uint16_t count[DXL_RESULT_COUNT];
    /* work areas */
    uint8_t tx[DXL_TX_MAX_BYTES];
    uint8_t tx_len;
    dxl_parser_t rx;
} dxl_t;

void dxl_init(dxl_t *d);
/* Short, stable names: "ok", "timeout", "checksum", "wrong id", "bad length",
 * "echo", "servo error", "bad argument". In flash on the AVR (flashstr.h). */
const FLASH char *dxl_result_name(dxl_result_t r);
/* Name of one error bit (0..6): "voltage", "angle limit", "overheat", "range",
 * "checksum", "overload", "instruction"; NULL for bit 7 or more. In flash. */
const FLASH char *dxl_error_bit_name(uint8_t bit);
/* The same, and "bit7" for bit 7 (never NULL). */
const FLASH char *dxl_error_label(uint8_t bit);
/* Writes the set bits' names joined by ',' into out (cap bytes, NUL
 * terminated, truncated to fit); "none" when no bit is set. Returns length. */
uint8_t dxl_format_error(char *out, uint8_t cap, uint8_t error_bits);

/* ---- single-servo transactions ----------------------------------------- */
dxl_result_t dxl_ping(dxl_t *d, uint8_t id);
/* Reads n bytes at addr into out (n <= 50). On DXL_SERVO_ERROR the data is
 * still copied when the servo sent it. */
dxl_result_t dxl_read(dxl_t *d, uint8_t id, uint8_t addr, uint8_t n, uint8_t *out);
dxl_result_t dxl_read_u8(dxl_t *d, uint8_t id, uint8_t addr, uint8_t *value);
dxl_result_t dxl_read_u16(dxl_t *d, uint8_t id, uint8_t addr, uint16_t *value);
/* WRITE n bytes at addr (n <= 50). To the broadcast ID, or with status
 * return level below 2, nothing is awaited: DXL_OK once the bytes are handed
 * to the HAL (as for dxl_sync_write). */
dxl_result_t dxl_write(dxl_t *d, uint8_t id, uint8_t addr, const uint8_t *data, uint8_t n);
dxl_result_t dxl_write_u8(dxl_t *d, uint8_t id, uint8_t addr, uint8_t value);
dxl_result_t dxl_write_u16(dxl_t *d, uint8_t id, uint8_t addr, uint16_t value);
dxl_result_t dxl_reg_write(dxl_t *d, uint8_t id, uint8_t addr, const uint8_t *data, uint8_t n);
dxl_result_t dxl_action(dxl_t *d, uint8_t id);
/* Factory reset (the servo's ID becomes 1 and its baud 1 Mbps). */
dxl_result_t dxl_factory_reset(dxl_t *d, uint8_t id);

/* ---- many servos -------------------------------------------------------- */
/* One SYNC_WRITE of data_len bytes at addr to count servos (data as in
 * dxl_build_sync_write). Returns as soon as the bytes are handed to the HAL
 * (on the AVR they go out under interrupts while the caller works on); the
 * next dxl_* call waits for them first. hal_bus_tx_done() says when. */
dxl_result_t dxl_sync_write(dxl_t *d, uint8_t addr, uint8_t data_len, const uint8_t *ids,
                            const uint8_t *data, uint8_t count);
/* Goal positions (and moving speeds when speed != NULL) to count servos:
 * ids[i] gets goal_ticks[i]. Values above 1023 give DXL_BAD_ARG and send
 * nothing. The control-frame call. */
dxl_result_t dxl_sync_goal(dxl_t *d, const uint8_t *ids, const uint16_t *goal_ticks,
                           const uint16_t *speed, uint8_t count);
/* Torque enable (address 24) on every servo, one broadcast WRITE. */
dxl_result_t dxl_torque_all(dxl_t *d, bool on);

/* Pings IDs first..last (inclusive, clamped to 0..253) with no retries;
 * stores up to cap IDs found in found[] and returns how many answered.
 * Costs at most (last - first + 1) * (120 us + timeout_us): 6 bytes out,
 * the timeout, 6 bytes back; about 132 ms for all 254 IDs at the default. */
uint8_t dxl_scan(dxl_t *d, uint8_t first, uint8_t last, uint8_t *found, uint8_t cap);

/* ---- health polling (one servo per frame) ------------------------------- */
typedef struct {
    uint8_t id;
    uint8_t error;          /* status error bits */
    uint16_t position_ticks;
    uint16_t speed_raw;     /* bit 10 = CW */
    uint16_t load_raw;      /* bits 0..9 ~0.1 %, bit 10 = CW */
    uint8_t voltage_dv;     /* 0.1 V */
    uint8_t temperature_c;
} dxl_health_t;
/* One READ of addresses 36..43 (8 bytes out, 14 back: about 240 us at return delay
 * 0). DXL_SERVO_ERROR still fills h. */
dxl_result_t dxl_health(dxl_t *d, uint8_t id, dxl_health_t *h);

/* ---- start-up ----------------------------------------------------------- */
typedef struct {
    uint8_t n_ok;                   /* servos that passed every step */
    uint8_t n_missing;
    uint8_t missing[DXL_STARTUP_MAX_SERVOS]; /* IDs that did not answer */
    uint8_t failed_id;              /* first ID that failed any step, 0xFF if none */
    dxl_result_t failed_result;     /* what went wrong with it */
    uint8_t min_voltage_dv;         /* over the servos that answered */
    uint8_t max_voltage_dv;
    uint8_t max_temperature_c;
} dxl_startup_t;
/* For each of ids[0..count): ping, set return delay 0, set the status return
 * level to d->status_return_level, read voltage and temperature. Uses
 * DXL_STARTUP_TIMEOUT_US while servos may still have the factory delay.
 * Returns DXL_OK only when every servo passed; otherwise the first failure
 * (rep says which). count <= DXL_STARTUP_MAX_SERVOS. */
dxl_result_t dxl_startup(dxl_t *d, const uint8_t *ids, uint8_t count, dxl_startup_t *rep);

/* Servo IDs in robot-description order: leg 1 coxa, femur, tibia, leg 2 ...
 * (from robot_config.h). */
extern const uint8_t dxl_robot_ids[];
extern const uint8_t dxl_robot_id_count;

#ifdef __cplusplus
}
#endif
#endif /* DXL_H */
