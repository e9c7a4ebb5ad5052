/*
 * harness_dxl_txn.h - one fuzz input as the bytes a driver transaction hears
 * back (through the PC bus HAL, no servo attached), checking that the
 * driver ends in bounded time with a named result and says OK only when a
 * real status for its request is among those bytes.
 * Input: byte 0 bit 0 = retries, bit 1 = echoing wire, bits 2..7 = when the
 * bytes start (us after our packet); byte 1 picks the request (ping, 2-byte
 * read, 8-byte health read); the rest is what arrives. Plain C that also
 * compiles as C++. Returns 0 or the failed check's number.
 */
#ifndef HARNESS_DXL_TXN_H
#define HARNESS_DXL_TXN_H

#include <stddef.h>
#include <stdint.h>

#include "dxl.h"
#include "hal_native_bus.h"

/* Whether bytes hold FF FF id LEN 00 data[0..n) CK with a right checksum. */
static int harness_has_status(const uint8_t *b, size_t len, uint8_t id, const uint8_t *data, uint8_t n)
{
    for (size_t i = 0; i + 6u + n <= len; i++) {
        if (b[i] != 0xFF || b[i + 1] != 0xFF || b[i + 2] != id || b[i + 3] != n + 2u || b[i + 4] != 0) continue;
        uint8_t sum = (uint8_t)(id + n + 2u);
        int same = 1;
        for (uint8_t k = 0; k < n; k++) {
            if (b[i + 5 + k] != data[k]) same = 0;
            sum = (uint8_t)(sum + data[k]);
        }
        if (same && b[i + 5 + n] == (uint8_t)~sum) return 1;
    }
    return 0;
}

static int harness_dxl_txn(const uint8_t *data, size_t n)
{
    if (n < 2) return 0;
    static dxl_t d;
    hal_native_reset();
    hal_native_bus_set_echo((data[0] & 2u) != 0);
    dxl_init(&d);
    d.retries = data[0] & 1u;
    const uint8_t id = 1;
    uint8_t op = data[1] % 3u;
    uint8_t want_n = op == 0 ? 0 : op == 1 ? 2 : 8;
    uint8_t tx_len = op == 0 ? 6 : 8;
    uint64_t start = (uint64_t)tx_len * 10000u + (uint64_t)(data[0] >> 2) * 1000u;
    hal_native_bus_inject(data + 2, (uint16_t)(n - 2 > 500 ? 500 : n - 2), start);
    uint64_t t0 = hal_native_now_ns();
    uint8_t out[8] = {0};
    dxl_result_t r = op == 0 ? dxl_ping(&d, id) : dxl_read(&d, id, DXL_ADDR_PRESENT_POSITION, want_n, out);
    uint64_t us = (hal_native_now_ns() - t0) / 1000u;
    if ((unsigned)r >= DXL_RESULT_COUNT || r == DXL_BAD_ARG) return 1;
    if (d.last_attempts < 1 || d.last_attempts > 1u + d.retries) return 2;
    /* Per attempt: our bytes + timeout + the reply's bytes, plus the polls. */
    uint64_t bound = (uint64_t)d.last_attempts * (tx_len * 10u + d.timeout_us + (6u + want_n) * 10u + 10u);
    if (us > bound) return 3;
    if (r == DXL_OK && !harness_has_status(data + 2, n - 2, id, out, want_n)) return 4;
    if (r == DXL_SERVO_ERROR && d.last_error == 0) return 5;
    return 0;
}

#endif
