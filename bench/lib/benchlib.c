/* benchlib.c - see benchlib.h. Runs only under bench/simrun. */
#include "benchlib.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

static uint32_t g_overhead;
static uint32_t g_rand_state = 2463534242ul;

uint32_t bench_cycles(void) {
  GPIOR0 = 0; /* latch */
  uint32_t b0 = GPIOR1, b1 = GPIOR1, b2 = GPIOR1, b3 = GPIOR1;
  return b0 | (b1 << 8) | (b2 << 16) | (b3 << 24);
}

uint32_t bench_elapsed(uint32_t start) {
  uint32_t now = bench_cycles();
  return now - start - g_overhead;
}

void bench_init(void) {
  /* 500 kbaud (U2X, UBRR = 3): output time stays out of every measurement. */
  UCSR0A = _BV(U2X0);
  UBRR0 = 3;
  UCSR0B = _BV(TXEN0);
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
  /* The overhead is what an empty region measures. */
  g_overhead = 0;
  uint32_t a = bench_cycles();
  g_overhead = bench_elapsed(a);
}

static uint8_t g_sent;

static void put_byte(char c) {
  while (!(UCSR0A & _BV(UDRE0))) {
  }
  UCSR0A = _BV(U2X0) | _BV(TXC0); /* writing 1 clears TXC0 */
  UDR0 = (uint8_t)c;
  g_sent = 1;
}

void bench_puts(const char *s) {
  while (*s) put_byte(*s++);
}

void bench_put_u32(uint32_t v) {
  char buf[11];
  uint8_t n = 0;
  do {
    buf[n++] = (char)('0' + v % 10u);
    v /= 10u;
  } while (v);
  while (n) put_byte(buf[--n]);
}

void bench_report(const char *name, const char *key, uint32_t value) {
  bench_puts("bench ");
  bench_puts(name);
  bench_puts(" ");
  bench_puts(key);
  bench_puts("=");
  bench_put_u32(value);
  bench_puts("\n");
}

void bench_report_ratio(const char *name, const char *key, uint32_t num, uint32_t den) {
  uint32_t hundredths = den ? (uint32_t)(((uint64_t)num * 100u + den / 2u) / den) : 0;
  bench_puts("bench ");
  bench_puts(name);
  bench_puts(" ");
  bench_puts(key);
  bench_puts("=");
  bench_put_u32(hundredths / 100u);
  bench_puts(".");
  put_byte((char)('0' + (hundredths / 10u) % 10u));
  put_byte((char)('0' + hundredths % 10u));
  bench_puts("\n");
}

void bench_exit(uint8_t status) {
  /* Let the last byte leave the shift register before stopping. */
  if (g_sent)
    while (!(UCSR0A & _BV(TXC0))) {
    }
  GPIOR2 = status;
  /* Under simrun we never get here; elsewhere, sleep with interrupts off. */
  cli();
  sleep_enable();
  for (;;) sleep_cpu();
}

uint32_t bench_rand(void) {
  uint32_t x = g_rand_state;
  x ^= x << 13;
  x ^= x >> 17;
  x ^= x << 5;
  g_rand_state = x;
  return x;
}
