/*
 * hal_bus_native.c - the Dynamixel bus HAL on the PC, wired to a vbus of
 * virtual AX-12 servos on the virtual clock. Bytes move in time order:
 * ours leave one byte time apart after hal_bus_send, replies arrive when the
 * bus says, injected noise when the test says. The receiver is off while we
 * send, unless the echo hook models a wire that loops our bytes back.
 */
#include <stddef.h>

#include "hal.h"
#include "hal_native_bus.h"
#include "ring.h"
#include "robot_config.h"

#define TXQ 512u
#define INJ 512u

static vbus_t *bus;
static bool echo_on;
static uint8_t rx_mem[256];
static ring_t rx = RING_INIT(rx_mem);
/* our bytes not yet on the wire, each with the time its stop bit ends */
static uint8_t txq_b[TXQ];
static uint64_t txq_t[TXQ];
static uint16_t txq_head, txq_used;
static uint64_t tx_start_ns, tx_end_ns;
/* injected bytes */
static uint8_t inj_b[INJ];
static uint64_t inj_t[INJ];
static uint16_t inj_head, inj_used;
static uint32_t n_tx, n_rx, n_lost;

static uint64_t byte_ns(void)
{
    return bus ? vbus_byte_ns(bus) : 10000000000ull / (uint64_t)ROBOT_SERVO_BUS_BAUD;
}

void hal_native_reset(void)
{
    hal_native_time_reset();
    bus = NULL;
    echo_on = false;
    ring_clear(&rx);
    txq_head = txq_used = 0;
    inj_head = inj_used = 0;
    tx_start_ns = tx_end_ns = 0;
    n_tx = n_rx = n_lost = 0;
}

void hal_native_bus_attach(vbus_t *b) { bus = b; }
void hal_native_bus_set_echo(bool on) { echo_on = on; }
uint32_t hal_native_bus_tx_count(void) { return n_tx; }
uint32_t hal_native_bus_rx_count(void) { return n_rx; }
uint32_t hal_native_bus_rx_lost(void) { return n_lost; }

void hal_native_bus_inject(const uint8_t *bytes, uint16_t n, uint64_t at_ns)
{
    uint64_t t = at_ns;
    for (uint16_t i = 0; i < n && inj_used < INJ; i++) {
        t += byte_ns();
        uint16_t k = (uint16_t)((inj_head + inj_used) % INJ);
        inj_b[k] = bytes[i];
        inj_t[k] = t;
        inj_used++;
    }
}

/* A byte reaches the receiver at t: kept unless the receiver was off. */
static void receive(uint8_t b, uint64_t t, bool own)
{
    if (own && !echo_on) return; /* our own bytes reach the receiver only on an echoing wire */
    bool receiver_off = !echo_on && t > tx_start_ns && t <= tx_end_ns;
    if (receiver_off || !ring_put(&rx, b)) {
        n_lost++;
        return;
    }
    n_rx++;
}

/* Delivers, in time order, every event due by now. */
static void service(void)
{
    uint64_t now = hal_native_now_ns();
    for (;;) {
        uint64_t t_tx = UINT64_MAX, t_bus = UINT64_MAX, t_inj = UINT64_MAX;
        if (txq_used) t_tx = txq_t[txq_head];
        if (bus) (void)vbus_peek_due(bus, &t_bus);
        if (inj_used) t_inj = inj_t[inj_head];
        uint64_t t = t_tx < t_bus ? t_tx : t_bus;
        if (t_inj < t) t = t_inj;
        if (t == UINT64_MAX || t > now) break;
        if (t == t_tx) {
            uint8_t b = txq_b[txq_head];
            txq_head = (uint16_t)((txq_head + 1u) % TXQ);
            txq_used--;
            if (bus) vbus_master_byte(bus, b, t);
            receive(b, t, true);
        } else if (t == t_bus) {
            receive((uint8_t)vbus_pop(bus), t, false);
        } else {
            receive(inj_b[inj_head], t, false);
            inj_head = (uint16_t)((inj_head + 1u) % INJ);
            inj_used--;
        }
    }
    if (bus) vbus_advance(bus, now);
}

void hal_bus_init(void) { ring_clear(&rx); }

void hal_bus_send(const uint8_t *buf, uint8_t n)
{
    service();
    uint64_t now = hal_native_now_ns();
    uint64_t t = tx_end_ns > now ? tx_end_ns : now;
    if (!txq_used) tx_start_ns = t;
    for (uint8_t i = 0; i < n && txq_used < TXQ; i++) {
        t += byte_ns();
        uint16_t k = (uint16_t)((txq_head + txq_used) % TXQ);
        txq_b[k] = buf[i];
        txq_t[k] = t;
        txq_used++;
        n_tx++;
    }
    tx_end_ns = t;
}

bool hal_bus_tx_done(void)
{
    service();
    if (txq_used == 0) return true;
    /* Asking again and again must let the bytes go out, as on the AVR. */
    hal_native_advance_ns(HAL_NATIVE_POLL_NS);
    return false;
}

int16_t hal_bus_getc(void)
{
    service();
    return ring_get(&rx);
}

void hal_bus_flush_rx(void)
{
    service();
    ring_clear(&rx);
}
