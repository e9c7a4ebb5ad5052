#include "fmt.h"

/* Digits of v / 10^decimals; decimals 0 is a plain integer. */
uint8_t fmt_fixed(char *dst, int32_t v, uint8_t decimals)
{
    char tmp[11];
    uint8_t n = 0, len = 0;
    /* Work in unsigned so INT32_MIN has a magnitude. */
    uint32_t mag = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
    if (v < 0) dst[len++] = '-';
    do {
        tmp[n++] = (char)('0' + mag % 10u);
        mag /= 10u;
    } while (mag || n <= decimals);
    while (n) {
        if (n == decimals) dst[len++] = '.';
        dst[len++] = tmp[--n];
    }
    dst[len] = '\0';
    return len;
}

uint8_t fmt_i32(char *dst, int32_t v) { return fmt_fixed(dst, v, 0); }

/* Out of line: three list walkers would each carry a copy. */
__attribute__((noinline)) const FLASH char *fmt_next(const FLASH char *s)
{
    while (*s++) {
    }
    return s;
}

const FLASH char *fmt_nth(const FLASH char *list, uint8_t n)
{
    while (n--) list = fmt_next(list);
    return list;
}
