/*
 * dxl_parser.h - byte-at-a-time protocol 1.0 packet parser (status packets).
 *
 * Feed every received byte; the parser finds FF FF in any garbage (a run of
 * FF FF FF.. is still a header: ID 0xFF does not exist), refuses a LEN that
 * is below 2 or does not fit its parameter buffer, checks the checksum, and
 * never writes past params[]. It does not judge the ID: the transaction
 * layer compares it with the one it asked.
 */
#ifndef DXL_PARSER_H
#define DXL_PARSER_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Largest parameter block kept: a READ of the whole 50-byte control table,
 * or the echo of a WRITE of up to 50 data bytes (address + data). */
#define DXL_PARSER_PARAMS_MAX 51u

typedef enum {
    DXL_PARSE_MORE = 0,     /* keep feeding */
    DXL_PARSE_PACKET,       /* a complete packet with a good checksum */
    DXL_PARSE_BAD_CHECKSUM, /* complete packet, checksum wrong; dropped */
    DXL_PARSE_BAD_LENGTH    /* LEN < 2 or too long for params[]; dropped */
} dxl_parse_event_t;

typedef struct {
    uint8_t state;          /* internal */
    uint8_t got;            /* parameter bytes received so far */
    uint8_t sum;            /* running checksum */
    /* The last packet (valid after DXL_PARSE_PACKET or BAD_CHECKSUM): */
    uint8_t id;
    uint8_t len;            /* the LEN byte: n_params + 2 */
    uint8_t err;            /* status: error bits; an echoed instruction: INST */
    uint8_t n_params;
    uint8_t checksum;       /* the checksum byte as received */
    uint8_t params[DXL_PARSER_PARAMS_MAX];
} dxl_parser_t;

void dxl_parser_reset(dxl_parser_t *p);
dxl_parse_event_t dxl_parser_feed(dxl_parser_t *p, uint8_t byte);
/* true while inside a packet (after the header), so a caller can tell a
 * reply that is still arriving from silence. */
uint8_t dxl_parser_busy(const dxl_parser_t *p);

#ifdef __cplusplus
}
#endif
#endif /* DXL_PARSER_H */
