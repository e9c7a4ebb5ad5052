/*
 * vbus.c - N virtual AX-12 on one half-duplex wire: master bytes in, timed
 * reply bytes out, whole packets to an optional logger.
 */
#include "vbus.h"

#include <stdlib.h>
#include <string.h>

struct vbus {
    vax12_t servo[VBUS_MAX_SERVOS];
    uint8_t count;
    uint64_t byte_ns;
    /* reply bytes in flight, in time order */
    uint8_t out_byte[VBUS_OUT_QUEUE];
    uint64_t out_t[VBUS_OUT_QUEUE];
    uint16_t out_head, out_used;
    uint64_t wire_free_ns;      /* when the last queued reply byte ends */
    /* master packet framing, for the logger only */
    uint8_t frame[260];
    uint16_t frame_n;
    uint64_t frame_t;
    vbus_log_fn log;
    void *log_ctx;
    uint32_t master_bytes, servo_bytes, collisions;
};

vbus_t *vbus_create(const uint8_t *ids, uint8_t count, uint32_t baud)
{
    if (ids == NULL || count == 0 || count > VBUS_MAX_SERVOS || baud == 0) return NULL;
    vbus_t *bus = calloc(1, sizeof *bus);
    if (bus == NULL) return NULL;
    bus->count = count;
    bus->byte_ns = 10000000000ull / baud;
    for (uint8_t i = 0; i < count; i++) vax12_init(&bus->servo[i], ids[i], 0);
    return bus;
}

void vbus_destroy(vbus_t *bus) { free(bus); }
uint8_t vbus_count(const vbus_t *bus) { return bus->count; }
uint64_t vbus_byte_ns(const vbus_t *bus) { return bus->byte_ns; }

vax12_t *vbus_servo_at(vbus_t *bus, uint8_t index) { return index < bus->count ? &bus->servo[index] : NULL; }

vax12_t *vbus_servo(vbus_t *bus, uint8_t id)
{
    for (uint8_t i = 0; i < bus->count; i++)
        if (vax12_id(&bus->servo[i]) == id) return &bus->servo[i];
    return NULL;
}

void vbus_advance(vbus_t *bus, uint64_t t_ns)
{
    for (uint8_t i = 0; i < bus->count; i++) vax12_advance(&bus->servo[i], t_ns);
}

static void log_frame(vbus_t *bus)
{
    if (bus->frame_n && bus->log) bus->log(bus->log_ctx, bus->frame_t, VBUS_TO_SERVOS, bus->frame, bus->frame_n);
    bus->frame_n = 0;
}

/* Groups master bytes into packets (FF FF ID LEN ... CK) for the log; bytes
 * that cannot start a packet are logged as they come. */
static void frame_master_byte(vbus_t *bus, uint8_t b, uint64_t t_ns)
{
    if (!bus->log) return;
    if (bus->frame_n && t_ns - bus->frame_t > 100000000ull) log_frame(bus); /* 100 ms gap */
    if (bus->frame_n >= sizeof bus->frame) log_frame(bus);
    bus->frame[bus->frame_n++] = b;
    bus->frame_t = t_ns;
    uint16_t n = bus->frame_n;
    if ((n == 1 && b != 0xFFu) || (n == 2 && b != 0xFFu)) log_frame(bus);
    else if (n >= 4 && bus->frame[2] == 0xFFu) {
        /* FF FF FF..: keep the header, drop the extra FF */
        bus->frame_n--;
    } else if (n >= 4 && n == (uint16_t)bus->frame[3] + 4u) {
        log_frame(bus);
    }
}

static void queue_reply(vbus_t *bus, const uint8_t *r, uint8_t n, uint64_t start_ns)
{
    if (bus->out_used && start_ns < bus->wire_free_ns) {
        /* Two servos talking at once; the wire would garble both. Keep them in
         * order and count it so tests can insist on zero. */
        bus->collisions++;
        start_ns = bus->wire_free_ns;
    }
    uint64_t t = start_ns;
    for (uint8_t i = 0; i < n && bus->out_used < VBUS_OUT_QUEUE; i++) {
        t += bus->byte_ns;
        uint16_t k = (uint16_t)((bus->out_head + bus->out_used) % VBUS_OUT_QUEUE);
        bus->out_byte[k] = r[i];
        bus->out_t[k] = t;
        bus->out_used++;
    }
    bus->wire_free_ns = t;
    if (bus->log) bus->log(bus->log_ctx, t, VBUS_FROM_SERVOS, r, n);
}

void vbus_master_byte(vbus_t *bus, uint8_t byte, uint64_t t_ns)
{
    bus->master_bytes++;
    frame_master_byte(bus, byte, t_ns);
    for (uint8_t i = 0; i < bus->count; i++) {
        uint8_t reply[VAX12_REPLY_MAX];
        uint64_t delay = 0;
        uint8_t n = vax12_rx_byte(&bus->servo[i], byte, t_ns, reply, sizeof reply, &delay);
        if (n) queue_reply(bus, reply, n, t_ns + delay);
    }
}

bool vbus_peek_due(const vbus_t *bus, uint64_t *t_ns)
{
    if (!bus->out_used) return false;
    if (t_ns) *t_ns = bus->out_t[bus->out_head];
    return true;
}

int16_t vbus_pop(vbus_t *bus)
{
    if (!bus->out_used) return -1;
    uint8_t b = bus->out_byte[bus->out_head];
    vbus_advance(bus, bus->out_t[bus->out_head]);
    bus->out_head = (uint16_t)((bus->out_head + 1u) % VBUS_OUT_QUEUE);
    bus->out_used--;
    bus->servo_bytes++;
    return b;
}

uint16_t vbus_pull(vbus_t *bus, uint64_t t_ns, uint8_t *out, uint16_t cap)
{
    uint16_t n = 0;
    uint64_t t;
    while (n < cap && vbus_peek_due(bus, &t) && t <= t_ns) out[n++] = (uint8_t)vbus_pop(bus);
    vbus_advance(bus, t_ns);
    return n;
}

bool vbus_set_fault(vbus_t *bus, uint8_t id, vax12_fault_t fault, uint32_t param, uint16_t count)
{
    vax12_t *s = vbus_servo(bus, id);
    if (s == NULL) return false;
    vax12_set_fault(s, fault, param, count);
    return true;
}

void vbus_clear_faults(vbus_t *bus)
{
    for (uint8_t i = 0; i < bus->count; i++) vax12_clear_faults(&bus->servo[i]);
}

void vbus_set_logger(vbus_t *bus, vbus_log_fn fn, void *ctx)
{
    bus->log = fn;
    bus->log_ctx = ctx;
    bus->frame_n = 0;
}

uint32_t vbus_master_bytes(const vbus_t *bus) { return bus->master_bytes; }
uint32_t vbus_servo_bytes(const vbus_t *bus) { return bus->servo_bytes; }
uint32_t vbus_collisions(const vbus_t *bus) { return bus->collisions; }
