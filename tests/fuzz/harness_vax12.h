/*
 * harness_vax12.h - one fuzz input as bus bytes into a virtual AX-12,
 * checking its replies and its control table. Shared by the libFuzzer target
 * and the native regression test (plain C that also compiles as C++).
 * Input: byte 0 picks the timing (bit 7: long gaps sometimes), byte 1 the
 * servo's ID; the rest is the wire. Returns 0 or the failed check's number.
 */
#ifndef HARNESS_VAX12_H
#define HARNESS_VAX12_H

#include <stddef.h>
#include <stdint.h>

#include "vax12.h"

/* Every writable item stays inside its range, whatever was sent. */
static int harness_vax12_table_ok(const vax12_t *s)
{
    if (vax12_id(s) > 253) return 20;
    if (vax12_get_u8(s, 5) > 254 || vax12_get_u8(s, 16) > 2) return 21;
    if (vax12_get_u16(s, 6) > 1023 || vax12_get_u16(s, 8) > 1023) return 22;
    if (vax12_get_u16(s, 30) > 1023 || vax12_get_u16(s, 32) > 1023 || vax12_get_u16(s, 34) > 1023) return 23;
    if (vax12_get_u16(s, 36) > 1023) return 24;
    if (vax12_get_u8(s, 24) > 1 || vax12_get_u8(s, 47) > 1) return 25;
    if (vax12_get_u16(s, 0) != VAX12_MODEL_NUMBER) return 26;
    return 0;
}

static int harness_vax12(const uint8_t *data, size_t n)
{
    if (n < 2) return 0;
    static vax12_t s; /* 400 bytes: keep it off the fuzzer's stack */
    uint8_t mode = data[0];
    vax12_init(&s, (uint8_t)(data[1] % 254u), 0);
    uint64_t t = 0;
    for (size_t i = 2; i < n; i++) {
        uint8_t b = data[i];
        t += 10000u;
        if ((mode & 0x80u) && b == 0x00u) t += 150000000u; /* a >100 ms gap */
        uint8_t id_before = vax12_id(&s);
        uint8_t reply[VAX12_REPLY_MAX];
        uint64_t delay = 0;
        uint8_t len = vax12_rx_byte(&s, b, t, reply, sizeof reply, &delay);
        if (len) {
            if (len < 6 || len > VAX12_REPLY_MAX) return 10;
            if (reply[0] != 0xFF || reply[1] != 0xFF || reply[3] != len - 4) return 11;
            if (reply[2] != id_before && reply[2] != vax12_id(&s)) return 12;
            uint8_t sum = 0;
            for (uint8_t k = 2; k + 1 < len; k++) sum = (uint8_t)(sum + reply[k]);
            if ((uint8_t)~sum != reply[len - 1]) return 13;
            if (reply[4] & 0x80u) return 14;
            if (delay < VAX12_PROCESS_NS || delay > VAX12_PROCESS_NS + 254u * 2000u) return 15;
        }
        if ((mode & 0x01u) && (i & 15u) == 0) vax12_advance(&s, t);
        int bad = harness_vax12_table_ok(&s);
        if (bad) return bad;
    }
    vax12_advance(&s, t + 5000000000ull);
    return harness_vax12_table_ok(&s);
}

#endif
