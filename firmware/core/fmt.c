#include "fmt.h"

uint8_t fmt_i32(char *dst, int32_t v)
{
    char tmp[11];
    uint8_t n = 0, len = 0;
    /* Work in unsigned so INT32_MIN has a magnitude. */
    uint32_t mag = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
    if (v < 0) dst[len++] = '-';
    do {
        tmp[n++] = (char)('0' + mag % 10u);
        mag /= 10u;
    } while (mag);
    while (n) dst[len++] = tmp[--n];
    dst[len] = '\0';
    return len;
}

uint8_t fmt_fixed(char *dst, int32_t v, uint8_t decimals)
{
    if (decimals == 0) return fmt_i32(dst, v);
    char tmp[11];
    uint8_t n = 0, len = 0;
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
