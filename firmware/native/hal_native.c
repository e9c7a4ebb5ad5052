/*
 * hal_native.c - PC HAL for native tests: host link queues, EEPROM array,
 * LED, watchdog flags, and the control tick on the virtual clock.
 */
#include "hal.h"
#include "hal_native.h"

#include <string.h>

static char host_in[4096];
static uint16_t host_in_head, host_in_tail;
static char host_out[HAL_NATIVE_HOST_TX_BYTES];
static uint16_t host_out_len;
static uint8_t eeprom[HAL_NATIVE_EEPROM_BYTES];
static bool eeprom_init_done, led, wdt_on, wdt_reset_flag;
static uint32_t wdt_kicks;
static uint16_t tick_hz;
static uint32_t tick_period_us, tick_last_us;

void hal_native_host_reset(void)
{
    host_in_head = host_in_tail = 0;
    host_out_len = 0;
    memset(eeprom, 0xFF, sizeof eeprom);
    eeprom_init_done = true;
    led = wdt_on = wdt_reset_flag = false;
    wdt_kicks = 0;
    tick_hz = 0;
}

static void ensure_init(void)
{
    if (!eeprom_init_done) hal_native_host_reset();
}

void hal_init(void) { ensure_init(); }

void hal_led_set(bool on) { led = on; }
void hal_led_toggle(void) { led = !led; }
bool hal_native_led(void) { return led; }

/* ---- host link ---- */
void hal_host_init(uint32_t baud) { (void)baud; ensure_init(); }

void hal_native_host_type(const char *bytes, uint16_t n)
{
    for (uint16_t i = 0; i < n; i++) {
        uint16_t next = (uint16_t)((host_in_head + 1u) % sizeof host_in);
        if (next == host_in_tail) return; /* full: dropped, like a full RX ring */
        host_in[host_in_head] = bytes[i];
        host_in_head = next;
    }
}

int16_t hal_host_getc(void)
{
    if (host_in_tail == host_in_head) return -1;
    uint8_t c = (uint8_t)host_in[host_in_tail];
    host_in_tail = (uint16_t)((host_in_tail + 1u) % sizeof host_in);
    return c;
}

uint16_t hal_host_write(const uint8_t *buf, uint16_t n)
{
    uint16_t room = (uint16_t)(sizeof host_out - host_out_len);
    if (n > room) n = room;
    memcpy(host_out + host_out_len, buf, n);
    host_out_len = (uint16_t)(host_out_len + n);
    return n;
}

uint16_t hal_host_tx_free(void) { return (uint16_t)(sizeof host_out - host_out_len); }

uint16_t hal_native_host_take(char *out, uint16_t cap)
{
    uint16_t n = host_out_len < cap ? host_out_len : cap;
    memcpy(out, host_out, n);
    memmove(host_out, host_out + n, host_out_len - n);
    host_out_len = (uint16_t)(host_out_len - n);
    return n;
}

/* ---- EEPROM ---- */
uint8_t *hal_native_eeprom(void)
{
    ensure_init();
    return eeprom;
}

void hal_eeprom_read(uint16_t addr, void *dst, uint16_t n)
{
    ensure_init();
    for (uint16_t i = 0; i < n; i++)
        ((uint8_t *)dst)[i] = (uint16_t)(addr + i) < sizeof eeprom ? eeprom[addr + i] : 0xFF;
}

void hal_eeprom_write(uint16_t addr, const void *src, uint16_t n)
{
    ensure_init();
    for (uint16_t i = 0; i < n && (uint16_t)(addr + i) < sizeof eeprom; i++)
        eeprom[addr + i] = ((const uint8_t *)src)[i];
}

/* ---- watchdog ---- */
void hal_wdt_enable(void) { wdt_on = true; }
void hal_wdt_kick(void) { wdt_kicks++; }
bool hal_native_wdt_enabled(void) { return wdt_on; }
uint32_t hal_native_wdt_kicks(void) { return wdt_kicks; }
void hal_native_set_watchdog_reset(bool yes) { wdt_reset_flag = yes; }

bool hal_reset_was_watchdog(void)
{
    bool w = wdt_reset_flag;
    wdt_reset_flag = false;
    return w;
}

/* ---- control tick on the virtual clock ---- */
void hal_tick_start(uint16_t hz)
{
    tick_hz = hz ? hz : 50u;
    tick_period_us = 1000000u / tick_hz;
    tick_last_us = hal_micros();
}

uint16_t hal_native_tick_hz(void) { return tick_hz; }

uint8_t hal_tick_take(void)
{
    if (!tick_hz) return 0;
    uint32_t n = (uint32_t)(hal_micros() - tick_last_us) / tick_period_us;
    tick_last_us += n * tick_period_us;
    return n > 255u ? 255u : (uint8_t)n;
}

void hal_idle(void)
{
    /* Nothing to wait for on the PC: the test drives the clock. */
}
