/*
 * benchlib.h - helpers for AVR bench programs run by bench/simrun.
 *
 * Cycle counts are exact: bench_cycles() asks simrun to latch avr->cycle
 * (write GPIOR0) and reads the 32 low bits back (4 reads of GPIOR1). The
 * cost of one bench_cycles() pair is measured once by bench_init() and
 * removed by bench_elapsed(), so an empty region measures 0.
 * Output lines are `bench <name> <key>=<value>` on USART0.
 */
#ifndef BENCHLIB_H
#define BENCHLIB_H

#include <stdint.h>

void bench_init(void);               /* USART0 for output; calibrate the overhead */
uint32_t bench_cycles(void);         /* current cycle count (low 32 bits) */
/* Cycles since start (a bench_cycles() value), measurement overhead removed. */
uint32_t bench_elapsed(uint32_t start);
void bench_puts(const char *s);
void bench_put_u32(uint32_t v);
/* `bench <name> <key>=<value>` */
void bench_report(const char *name, const char *key, uint32_t value);
/* `bench <name> <key>=<num/den with two decimals>` */
void bench_report_ratio(const char *name, const char *key, uint32_t num, uint32_t den);
/* Ask simrun to stop with this exit status (0 = success). Does not return. */
void bench_exit(uint8_t status) __attribute__((noreturn));

/* Small deterministic generator for bench inputs (xorshift32). */
uint32_t bench_rand(void);

#endif /* BENCHLIB_H */
