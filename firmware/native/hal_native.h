/*
 * hal_native.h - test hooks of the PC HAL: host link, EEPROM, LED, watchdog,
 * control tick. (Time and the bus: hal_native_bus.h.)
 *
 * The host link is two byte queues: tests push what "the host" types and
 * take what the firmware printed. The control tick follows the virtual
 * clock (hal_micros): hal_tick_take() counts whole periods since the last.
 */
#ifndef HAL_NATIVE_H
#define HAL_NATIVE_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HAL_NATIVE_HOST_TX_BYTES 256u /* same as the AVR's transmit ring */
#define HAL_NATIVE_EEPROM_BYTES 2048u

/* Host -> firmware: queues n bytes for hal_host_getc. */
void hal_native_host_type(const char *bytes, uint16_t n);
/* Firmware -> host: moves up to cap bytes printed so far into out. */
uint16_t hal_native_host_take(char *out, uint16_t cap);
/* EEPROM contents (erased = 0xFF after hal_native_host_reset). */
uint8_t *hal_native_eeprom(void);
/* Forgets the host queues, erases the EEPROM, LED off, watchdog off. */
void hal_native_host_reset(void);
bool hal_native_led(void);
bool hal_native_wdt_enabled(void);
uint32_t hal_native_wdt_kicks(void);
/* Makes the next hal_reset_was_watchdog() say true. */
void hal_native_set_watchdog_reset(bool yes);
uint16_t hal_native_tick_hz(void);

#ifdef __cplusplus
}
#endif
#endif /* HAL_NATIVE_H */
