/* fmt.h - small integer formatting for reply lines (no printf on the AVR),
 * and lists of constant strings packed in one flash string. */
#ifndef FMT_H
#define FMT_H

#include <stdint.h>

#include "flashstr.h"

/* Writes v in decimal at dst, NUL-terminated; returns the characters written
 * (without the NUL). dst needs 12 bytes. */
uint8_t fmt_i32(char *dst, int32_t v);

/* Writes v / 10^decimals with exactly `decimals` digits after the point,
 * e.g. fmt_fixed(d, -1234, 2) -> "-12.34". dst needs 14 bytes. */
uint8_t fmt_fixed(char *dst, int32_t v, uint8_t decimals);

/* A list is "first\0second\0...\0last" (one array: no pointer per entry).
 * fmt_next: the entry after s; fmt_nth: entry n (0 = the first). */
const FLASH char *fmt_next(const FLASH char *s);
const FLASH char *fmt_nth(const FLASH char *list, uint8_t n);

#endif
