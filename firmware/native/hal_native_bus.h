/*
 * hal_native_bus.h - test hooks of the PC bus HAL and its virtual clock.
 *
 * The clock is virtual: it only moves when the firmware asks for the time
 * (each hal_micros()/hal_millis() call, and each hal_bus_tx_done() that
 * says false, costs HAL_NATIVE_POLL_NS, a stand-in for the work around it)
 * or a test moves it. hal_bus_send returns at once;
 * the bytes then take 10 us each at 1 Mbps, and the receiver is off until
 * the last one is out, exactly as on the AVR. So timeouts are deterministic.
 */
#ifndef HAL_NATIVE_BUS_H
#define HAL_NATIVE_BUS_H

#include <stdbool.h>
#include <stdint.h>

#include "vbus.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HAL_NATIVE_POLL_NS 1000u

/* ---- virtual clock ---- */
uint64_t hal_native_now_ns(void);
void hal_native_advance_ns(uint64_t ns);
void hal_native_time_reset(void); /* clock only; hal_native_reset does everything */
/* Back to t = 0 with the bus detached and every hook off. */
void hal_native_reset(void);

/* ---- bus wiring ---- */
/* Connects the HAL to a bus of virtual servos (NULL: nothing on the wire).
 * The bus's clock is the HAL's; the caller keeps ownership. */
void hal_native_bus_attach(vbus_t *bus);
/* true: the wiring loops our own bytes back to the receiver, the way a
 * shared wire with the receiver left on does. */
void hal_native_bus_set_echo(bool on);
/* Bytes that arrive on the receiver starting at at_ns, one every byte time
 * (noise, a stray packet). */
void hal_native_bus_inject(const uint8_t *bytes, uint16_t n, uint64_t at_ns);
/* Counters since reset: bytes sent, bytes received into the ring, bytes
 * lost because the receiver was off or the ring was full. */
uint32_t hal_native_bus_tx_count(void);
uint32_t hal_native_bus_rx_count(void);
uint32_t hal_native_bus_rx_lost(void);

#ifdef __cplusplus
}
#endif
#endif /* HAL_NATIVE_BUS_H */
