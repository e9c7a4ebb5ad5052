/*
 * cmd.h - the host link's command language, lowest layer: line assembly from
 * bytes, realtime characters, tokenising, number parsing and reply lines
 * (shared/protocol.md). What the commands do is in app_cmds.c.
 */
#ifndef CMD_H
#define CMD_H

#include <stdbool.h>
#include <stdint.h>

#include "flashstr.h"

#define CMD_LINE_MAX 63u     /* characters before the terminator */
#define CMD_MAX_ARGS 8u      /* command word included */
#define CMD_OUT_MAX 112u     /* longest line the firmware prints, CR LF included */
/* A command starts only when this much room is free in the transmit ring,
 * so its final line always fits; events leave it free for the final line. */
#define CMD_REPLY_RESERVE CMD_OUT_MAX

/* ---- line assembly ---- */
typedef enum {
    CMD_FEED_NONE = 0, /* byte taken, nothing to do yet */
    CMD_FEED_LINE,     /* a whole non-empty line is in la->buf */
    CMD_FEED_TOO_LONG, /* a line ended that was longer than CMD_LINE_MAX (discarded) */
    CMD_FEED_HALT,     /* `!`: the line being typed was discarded */
    CMD_FEED_STATUS    /* `?` */
} cmd_feed_t;

typedef struct {
    char buf[CMD_LINE_MAX + 1u];
    uint8_t len;
    bool overflow;  /* more than CMD_LINE_MAX characters since the last terminator */
    bool after_cr;  /* the last byte was CR: a following LF ends nothing */
} cmd_lineasm_t;

void cmd_lineasm_reset(cmd_lineasm_t *la);
cmd_feed_t cmd_feed(cmd_lineasm_t *la, uint8_t byte);

/* ---- words and numbers ---- */
/* Splits line in place at spaces and tabs. Returns the word count, or
 * CMD_MAX_ARGS + 1 when there are more words than fit (argv then holds the
 * first CMD_MAX_ARGS). */
uint8_t cmd_tokenize(char *line, char *argv[CMD_MAX_ARGS]);
/* Decimal number with optional sign and fraction ("-12.5", "+3", ".5", "7.").
 * *out = value * 10^decimals, rounded half away from zero on extra digits.
 * false (out unchanged) on anything else or on overflow beyond +/-2e9. */
bool cmd_parse_fixed(const char *s, uint8_t decimals, int32_t *out);
/* Whole number only (no fraction). */
bool cmd_parse_int(const char *s, int32_t *out);
/* true when s is the flash word w, which ends at NUL or at a space (so a
 * usage line "walk <length_mm> ..." matches "walk"). */
bool cmd_word_eq(const FLASH char *w, const char *s);

/* ---- output lines ---- */
void out_begin(void);
void out_str(const char *s);
void out_fstr(const FLASH char *s);
void out_char(char c);
void out_i32(int32_t v);
void out_fixed(int32_t v, uint8_t decimals);
/* Copies fmt; each OUT_V0 / OUT_V1 / OUT_V2 in it prints the next of v[]
 * with 0, 1 or 2 decimals: out_values(FSTR(" x=" OUT_V1), v). The int16_t
 * form is for values that fit (cheaper to store on the AVR). */
#define OUT_V0 "\1"
#define OUT_V1 "\2"
#define OUT_V2 "\3"
void out_values(const FLASH char *fmt, const int16_t *v);
void out_values32(const FLASH char *fmt, const int32_t *v);
/* Ends a final or information line: queued whole (the caller checked room
 * with out_room()). Returns false if it did not fit (never on the AVR path,
 * where commands start only with CMD_REPLY_RESERVE free). */
bool out_end(void);
/* Ends an event line: queued only when it fits and still leaves
 * CMD_REPLY_RESERVE free; otherwise dropped and counted. */
bool out_end_event(void);
uint16_t out_room(void);
uint32_t out_events_dropped(void);
/* Starts `error <code>: ` for a message built with out_*; end with out_end
 * (the messages are app_error's, app_internal.h). */
void out_error_begin(uint8_t code);

#endif
