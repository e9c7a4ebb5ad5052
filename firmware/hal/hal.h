/*
 * hal.h - the thin hardware layer under the portable firmware.
 *
 * Everything above this header compiles on the PC. firmware/avr/ implements
 * it for the ATmega644P on the ArbotiX-M; firmware/native/ implements it for
 * native tests (bus wired to the virtual AX-12 servos in emulator/).
 *
 * Rules for implementations: no call blocks for longer than the bytes it
 * moves take on the wire; receive paths never block at all.
 */
#ifndef HAL_H
#define HAL_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- time --------------------------------------------------------------- */
void hal_init(void);            /* clocks, timers, LED pin, interrupts on */
uint32_t hal_micros(void);      /* monotonic microseconds, wraps at 2^32 */
uint32_t hal_millis(void);      /* monotonic milliseconds, wraps at 2^32 */

/* ---- control tick (Timer1 compare on the AVR) --------------------------- */
/* Starts a periodic tick at hz (50, 100 or 200); restarting changes the rate. */
void hal_tick_start(uint16_t hz);
/* Ticks that fell due since the last call (0 = none yet); clears them. */
uint8_t hal_tick_take(void);
/* Sleeps until the next interrupt (tick, host byte, ...); returns at once
 * when a tick is already pending. Never sleeps longer than one tick. */
void hal_idle(void);

/* ---- user LED (PB0) ----------------------------------------------------- */
void hal_led_set(bool on);
void hal_led_toggle(void);

/* ---- host link (USART0; 115200 8N1 by default) -------------------------- */
void hal_host_init(uint32_t baud);
/* Next received byte, or -1 when none is waiting. Never blocks. */
int16_t hal_host_getc(void);
/* Queue up to n bytes for transmission; returns how many were queued (less
 * than n when the transmit ring is full). Never blocks. */
uint16_t hal_host_write(const uint8_t *buf, uint16_t n);
/* Bytes free in the transmit ring. */
uint16_t hal_host_tx_free(void);

/* ---- Dynamixel bus (USART1, half duplex, 1 Mbps) ------------------------ */
void hal_bus_init(void);
/* Start sending n bytes (n <= 255). The receiver is off while sending and is
 * switched back on when the last byte has left the shift register. Returns
 * at once when the hardware is interrupt driven; implementations may also
 * return only once the bytes are out (1 us a byte at 1 Mbps). */
void hal_bus_send(const uint8_t *buf, uint8_t n);
/* true once every byte given to hal_bus_send has left the wire. */
bool hal_bus_tx_done(void);
/* Next received bus byte, or -1 when none is waiting. Never blocks. */
int16_t hal_bus_getc(void);
/* Drop every byte received so far. */
void hal_bus_flush_rx(void);

/* ---- EEPROM (settings) -------------------------------------------------- */
void hal_eeprom_read(uint16_t addr, void *dst, uint16_t n);
void hal_eeprom_write(uint16_t addr, const void *src, uint16_t n);

/* ---- watchdog ----------------------------------------------------------- */
void hal_wdt_enable(void);      /* about 0.5 s; a hung loop resets */
void hal_wdt_kick(void);
/* true once after a reset caused by the watchdog. */
bool hal_reset_was_watchdog(void);

#ifdef __cplusplus
}
#endif
#endif /* HAL_H */
