/*
 * ring.h - byte ring buffer for ISR <-> main loop queues.
 * Capacity must be a power of two up to 256 (8-bit indices wrap for free).
 * Single producer, single consumer; callers on AVR guard with ATOMIC_BLOCK
 * when the other side is an ISR and the index is read-modify-written.
 */
#ifndef RING_H
#define RING_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    uint8_t *buf;
    uint8_t mask;            /* capacity - 1 */
    volatile uint8_t head;   /* next write */
    volatile uint8_t tail;   /* next read */
    volatile uint16_t count; /* up to capacity (256 fits) */
} ring_t;

#define RING_INIT(mem) { (mem), (uint8_t)(sizeof(mem) - 1u), 0, 0, 0 }

/* On the AVR, put and get are out of line (the compiler keeps them so
 * anyway) and defined once, in hal_avr.c (RING_DEFINE): a static copy in
 * each HAL file would cost flash twice. Elsewhere they are static inline. */
#if defined(__AVR__) && !defined(RING_DEFINE)
bool ring_put(ring_t *r, uint8_t b);
int16_t ring_get(ring_t *r);
#else
#if defined(__AVR__)
#define RING_FN
#else
#define RING_FN static inline
#endif

RING_FN bool ring_put(ring_t *r, uint8_t b)
{
    if ((uint16_t)r->count > r->mask) return false;
    r->buf[r->head] = b;
    r->head = (uint8_t)((r->head + 1u) & r->mask);
    r->count++;
    return true;
}

RING_FN int16_t ring_get(ring_t *r)
{
    if (r->count == 0) return -1;
    uint8_t b = r->buf[r->tail];
    r->tail = (uint8_t)((r->tail + 1u) & r->mask);
    r->count--;
    return b;
}
#endif

static inline uint16_t ring_free(const ring_t *r) { return (uint16_t)(r->mask + 1u - r->count); }
static inline uint16_t ring_used(const ring_t *r) { return r->count; }
static inline void ring_clear(ring_t *r) { r->head = r->tail = 0; r->count = 0; }

#endif /* RING_H */
