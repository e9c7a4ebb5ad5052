/*
 * harness_dxl_parser.h - one fuzz input through the status parser, checking
 * what must always hold. Shared by the libFuzzer target and the native
 * regression test (plain C that also compiles as C++).
 * Returns 0 when every check held, else the number of the failed check.
 */
#ifndef HARNESS_DXL_PARSER_H
#define HARNESS_DXL_PARSER_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "dxl_parser.h"

static int harness_dxl_parser(const uint8_t *data, size_t n)
{
    /* A canary right after the parser: params[] is its last member, so a
     * write past it lands here. */
    struct {
        dxl_parser_t p;
        uint8_t canary[32];
    } w;
    memset(w.canary, 0xA5, sizeof w.canary);
    dxl_parser_reset(&w.p);
    for (size_t i = 0; i < n; i++) {
        dxl_parse_event_t ev = dxl_parser_feed(&w.p, data[i]);
        if (w.p.n_params > DXL_PARSER_PARAMS_MAX || w.p.got > DXL_PARSER_PARAMS_MAX) return 1;
        if (ev == DXL_PARSE_PACKET || ev == DXL_PARSE_BAD_CHECKSUM) {
            if (w.p.len < 2 || w.p.n_params != w.p.len - 2) return 2;
            if (w.p.id == 0xFF) return 3;
            uint8_t sum = (uint8_t)(w.p.id + w.p.len + w.p.err);
            for (uint8_t k = 0; k < w.p.n_params; k++) sum = (uint8_t)(sum + w.p.params[k]);
            int good = (uint8_t)~sum == w.p.checksum;
            if (good != (ev == DXL_PARSE_PACKET)) return 4;
        }
        if (ev == DXL_PARSE_BAD_LENGTH && w.p.len >= 2 && w.p.len - 2 <= (int)DXL_PARSER_PARAMS_MAX) return 5;
    }
    for (size_t k = 0; k < sizeof w.canary; k++)
        if (w.canary[k] != 0xA5) return 6;
    return 0;
}

#endif
