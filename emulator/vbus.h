/*
 * vbus.h - a half-duplex Dynamixel bus of N virtual AX-12 servos.
 *
 * The master (the native HAL, or simavr's USART1) hands in every byte it
 * transmits with the time its stop bit ends; the bus returns the bytes the
 * servos send, each with the time its stop bit ends. Time is nanoseconds on
 * the caller's clock and must not go backwards.
 *
 *   vbus_t *bus = vbus_create(ids, 18, 1000000);
 *   on each master byte:   vbus_master_byte(bus, b, t_ns);
 *   to feed the receiver:  while (vbus_peek_due(bus, &t) && t <= now) b = vbus_pop(bus);
 *   physics:               vbus_advance(bus, now)   (pop/master_byte do it too)
 */
#ifndef VBUS_H
#define VBUS_H

#include <stdbool.h>
#include <stdint.h>

#include "vax12.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VBUS_MAX_SERVOS 32u
#define VBUS_OUT_QUEUE 512u   /* bytes of replies in flight */

typedef enum { VBUS_TO_SERVOS = 0, VBUS_FROM_SERVOS = 1 } vbus_dir_t;
/* Called for every whole packet seen on the wire (master packets are framed
 * by header and LEN; replies whole), with the time of its last byte. */
typedef void (*vbus_log_fn)(void *ctx, uint64_t t_ns, vbus_dir_t dir, const uint8_t *bytes, uint16_t n);

typedef struct vbus vbus_t;

/* A bus of count servos with the given IDs (e.g. the robot description's
 * 18) at baud bits per second (10 bits a byte). NULL when count is 0, above
 * VBUS_MAX_SERVOS, or baud is 0. Servos start at factory settings except
 * their ID, at time 0. */
vbus_t *vbus_create(const uint8_t *ids, uint8_t count, uint32_t baud);
void vbus_destroy(vbus_t *bus);

uint8_t vbus_count(const vbus_t *bus);
/* Servo by position in the creation list (NULL past the end) or by its
 * current ID (NULL when none has it). */
vax12_t *vbus_servo_at(vbus_t *bus, uint8_t index);
vax12_t *vbus_servo(vbus_t *bus, uint8_t id);
/* Nanoseconds one byte occupies the wire. */
uint64_t vbus_byte_ns(const vbus_t *bus);

/* A byte from the master whose stop bit ended at t_ns. */
void vbus_master_byte(vbus_t *bus, uint8_t byte, uint64_t t_ns);
/* Time at which the next servo byte has fully arrived; false when none is
 * queued. */
bool vbus_peek_due(const vbus_t *bus, uint64_t *t_ns);
/* Removes and returns the next servo byte (-1 when none is queued),
 * regardless of its time: call after vbus_peek_due says it is due. */
int16_t vbus_pop(vbus_t *bus);
/* Convenience: moves up to cap bytes due by t_ns into out; returns count. */
uint16_t vbus_pull(vbus_t *bus, uint64_t t_ns, uint8_t *out, uint16_t cap);
/* Advances every servo's physics to t_ns. */
void vbus_advance(vbus_t *bus, uint64_t t_ns);

/* Fault injection on one servo (see vax12_set_fault); false when no servo
 * has that ID. */
bool vbus_set_fault(vbus_t *bus, uint8_t id, vax12_fault_t fault, uint32_t param, uint16_t count);
void vbus_clear_faults(vbus_t *bus);

void vbus_set_logger(vbus_t *bus, vbus_log_fn fn, void *ctx);

/* Counters: bytes from the master / from servos since creation, and replies
 * that overlapped another reply on the wire (a collision: both garbled). */
uint32_t vbus_master_bytes(const vbus_t *bus);
uint32_t vbus_servo_bytes(const vbus_t *bus);
uint32_t vbus_collisions(const vbus_t *bus);

#ifdef __cplusplus
}
#endif
#endif /* VBUS_H */
