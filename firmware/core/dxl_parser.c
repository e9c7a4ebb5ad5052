/* dxl_parser.c - byte-at-a-time protocol 1.0 packet parser. */
#include "dxl_parser.h"

enum { S_FF1 = 0, S_FF2, S_ID, S_LEN, S_ERR, S_PARAMS, S_CK };

void dxl_parser_reset(dxl_parser_t *p)
{
    p->state = S_FF1;
    p->got = 0;
    p->sum = 0;
    p->n_params = 0;
}

uint8_t dxl_parser_busy(const dxl_parser_t *p) { return p->state >= S_LEN; }

dxl_parse_event_t dxl_parser_feed(dxl_parser_t *p, uint8_t b)
{
    switch (p->state) {
    case S_FF1:
        if (b == 0xFFu) p->state = S_FF2;
        return DXL_PARSE_MORE;
    case S_FF2:
        p->state = (b == 0xFFu) ? S_ID : S_FF1;
        return DXL_PARSE_MORE;
    case S_ID:
        if (b == 0xFFu) return DXL_PARSE_MORE; /* FF FF FF..: still the header */
        p->id = b;
        p->sum = b;
        p->state = S_LEN;
        return DXL_PARSE_MORE;
    case S_LEN:
        if (b < 2u || (uint8_t)(b - 2u) > DXL_PARSER_PARAMS_MAX) {
            p->len = b;
            /* An FF here may be the first byte of the real header. */
            p->state = (b == 0xFFu) ? S_FF2 : S_FF1;
            return DXL_PARSE_BAD_LENGTH;
        }
        p->len = b;
        p->n_params = (uint8_t)(b - 2u);
        p->sum = (uint8_t)(p->sum + b);
        p->state = S_ERR;
        return DXL_PARSE_MORE;
    case S_ERR:
        p->err = b;
        p->sum = (uint8_t)(p->sum + b);
        p->got = 0;
        p->state = p->n_params ? S_PARAMS : S_CK;
        return DXL_PARSE_MORE;
    case S_PARAMS:
        p->params[p->got++] = b; /* got < n_params <= DXL_PARSER_PARAMS_MAX */
        p->sum = (uint8_t)(p->sum + b);
        if (p->got >= p->n_params) p->state = S_CK;
        return DXL_PARSE_MORE;
    default: /* S_CK */
        p->checksum = b;
        p->state = S_FF1;
        return ((uint8_t)(p->sum + b) == 0xFFu) ? DXL_PARSE_PACKET : DXL_PARSE_BAD_CHECKSUM;
    }
}
