/*
 * hal_avr.c - ATmega644P: time (Timer1), LED (PB0), host USART0 with
 * interrupt-driven ring buffers, EEPROM and watchdog.
 * The Dynamixel bus (USART1) lives in hal_bus_avr.c.
 */
#include "hal.h"

#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <util/atomic.h>

#define RING_DEFINE /* ring_put and ring_get live here */
#include "ring.h"

/* ---- time: Timer1 free-running at F_CPU/8 = 2 MHz (0.5 us a count) ------ */
static volatile uint16_t t1_overflows;
static uint8_t reset_flags;

ISR(TIMER1_OVF_vect) { t1_overflows++; }

/* ---- control tick: Timer1 compare A, moved on by one period each time ---- */
static volatile uint16_t tick_period_counts;
static volatile uint8_t ticks_pending;

ISR(TIMER1_COMPA_vect)
{
    OCR1A += tick_period_counts; /* no drift: the next compare is one period on */
    if (ticks_pending < 255u) ticks_pending++;
}

void hal_tick_start(uint16_t hz)
{
    if (hz == 0) hz = 50;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        tick_period_counts = (uint16_t)((F_CPU / 8u) / hz); /* 2 MHz counts */
        OCR1A = (uint16_t)(TCNT1 + tick_period_counts);
        ticks_pending = 0;
        TIFR1 = _BV(OCF1A);
        TIMSK1 |= _BV(OCIE1A);
    }
}

uint8_t hal_tick_take(void)
{
    uint8_t n;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        n = ticks_pending;
        ticks_pending = 0;
    }
    return n;
}

/* Counts of 0.5 us since start, 32 bits (wraps every 35.8 minutes). */
static uint32_t t1_counts(void)
{
    uint16_t hi, lo;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        hi = t1_overflows;
        lo = TCNT1;
        /* An overflow that happened since the ISR last ran is still pending. */
        if ((TIFR1 & _BV(TOV1)) && lo < 0x8000u)
            hi++;
    }
    return ((uint32_t)hi << 16) | lo;
}

uint32_t hal_micros(void) { return t1_counts() >> 1; }
/* Out of line: a 32-bit division, called from many cold paths. */
__attribute__((noinline)) uint32_t hal_millis(void) { return hal_micros() / 1000u; }

void hal_init(void)
{
    reset_flags = MCUSR;
    MCUSR = 0;
    wdt_disable();
    DDRB |= _BV(PB0);
    TCCR1A = 0;
    TCCR1B = _BV(CS11); /* clk/8 */
    TIMSK1 = _BV(TOIE1);
    sei();
}

bool hal_reset_was_watchdog(void)
{
    bool w = (reset_flags & _BV(WDRF)) != 0;
    reset_flags &= (uint8_t)~_BV(WDRF);
    return w;
}

void hal_led_set(bool on)
{
    if (on) PORTB |= _BV(PB0);
    else PORTB &= (uint8_t)~_BV(PB0);
}

void hal_led_toggle(void) { PINB = _BV(PB0); /* writing PINx toggles */ }

/* ---- host link: USART0 --------------------------------------------------- */
static uint8_t host_rx_mem[128];
static uint8_t host_tx_mem[256];
static ring_t host_rx = RING_INIT(host_rx_mem);
static ring_t host_tx = RING_INIT(host_tx_mem);

ISR(USART0_RX_vect)
{
    uint8_t b = UDR0;
    (void)ring_put(&host_rx, b); /* full: byte dropped, the line will be too long */
}

ISR(USART0_UDRE_vect)
{
    int16_t c = ring_get(&host_tx);
    if (c < 0) UCSR0B &= (uint8_t)~_BV(UDRIE0);
    else UDR0 = (uint8_t)c;
}

void hal_host_init(uint32_t baud)
{
    /* U2X: 115200 is 2.1% off without it, -3.5% with UBRR=8; with U2X and
     * UBRR=16 it is +2.1%, which every FTDI accepts. */
    uint16_t ubrr = (uint16_t)((F_CPU / 8u + baud / 2u) / baud - 1u);
    UBRR0H = (uint8_t)(ubrr >> 8);
    UBRR0L = (uint8_t)ubrr;
    UCSR0A = _BV(U2X0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

int16_t hal_host_getc(void)
{
    int16_t c;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { c = ring_get(&host_rx); }
    return c;
}

uint16_t hal_host_write(const uint8_t *buf, uint16_t n)
{
    uint16_t i = 0;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (; i < n; i++)
            if (!ring_put(&host_tx, buf[i])) break;
        if (i) UCSR0B |= _BV(UDRIE0);
    }
    return i;
}

uint16_t hal_host_tx_free(void)
{
    uint16_t f;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { f = ring_free(&host_tx); }
    return f;
}

/* Idle sleep: every interrupt (tick, host byte, Timer1 overflow) wakes it. */
void hal_idle(void)
{
    set_sleep_mode(SLEEP_MODE_IDLE);
    cli();
    if (ticks_pending == 0 && ring_used(&host_rx) == 0) {
        sleep_enable();
        sei(); /* the instruction after sei runs before any interrupt: no lost wake-up */
        sleep_cpu();
        sleep_disable();
    }
    sei();
}

/* ---- EEPROM and watchdog ------------------------------------------------ */
void hal_eeprom_read(uint16_t addr, void *dst, uint16_t n)
{
    eeprom_read_block(dst, (const void *)(uintptr_t)addr, n);
}

void hal_eeprom_write(uint16_t addr, const void *src, uint16_t n)
{
    eeprom_update_block(src, (void *)(uintptr_t)addr, n);
}

/* 500 ms: `walk` checks a whole gait cycle before it starts (up to ~150 ms
 * at 16 MHz); a hung loop still resets well within a second. */
void hal_wdt_enable(void) { wdt_enable(WDTO_500MS); }
void hal_wdt_kick(void) { wdt_reset(); }
