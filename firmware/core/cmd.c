/* cmd.c - line assembly, tokens, numbers and output lines of the host link. */
#include "cmd.h"

#include <string.h>

#include "fmt.h"
#include "hal.h"

/* ---- line assembly ---- */
void cmd_lineasm_reset(cmd_lineasm_t *la)
{
    la->len = 0;
    la->overflow = false;
    la->after_cr = false;
}

static bool only_blanks(const char *s, uint8_t n)
{
    for (uint8_t i = 0; i < n; i++)
        if (s[i] != ' ' && s[i] != '\t') return false;
    return true;
}

cmd_feed_t cmd_feed(cmd_lineasm_t *la, uint8_t byte)
{
    bool after_cr = la->after_cr;
    la->after_cr = byte == '\r';
    if (byte == '!') {
        la->len = 0;
        la->overflow = false;
        return CMD_FEED_HALT;
    }
    if (byte == '?') return CMD_FEED_STATUS;
    if (byte == '\n' && after_cr) return CMD_FEED_NONE; /* CR LF is one terminator */
    if (byte == '\r' || byte == '\n') {
        bool too_long = la->overflow;
        uint8_t n = la->len;
        la->len = 0;
        la->overflow = false;
        if (too_long) return CMD_FEED_TOO_LONG;
        if (n == 0 || only_blanks(la->buf, n)) return CMD_FEED_NONE;
        la->buf[n] = '\0';
        return CMD_FEED_LINE;
    }
    if (la->len < CMD_LINE_MAX) la->buf[la->len++] = (char)byte;
    else la->overflow = true;
    return CMD_FEED_NONE;
}

/* ---- words and numbers ---- */
uint8_t cmd_tokenize(char *line, char *argv[CMD_MAX_ARGS])
{
    uint8_t argc = 0;
    char *p = line;
    for (;;) {
        while (*p == ' ' || *p == '\t') *p++ = '\0';
        if (!*p) return argc;
        if (argc == CMD_MAX_ARGS) return CMD_MAX_ARGS + 1u;
        argv[argc++] = p;
        while (*p && *p != ' ' && *p != '\t') p++;
    }
}

#define PARSE_LIMIT 2000000000L

/* v * 10 + digit for v >= 0, or -1 when that could pass PARSE_LIMIT. Out
 * of line: both of its callers would carry the 32-bit arithmetic. */
static __attribute__((noinline)) int32_t push_digit(int32_t v, uint8_t digit)
{
    if (v > (PARSE_LIMIT - 9) / 10) return -1;
    return v * 10 + digit;
}

bool cmd_parse_fixed(const char *s, uint8_t decimals, int32_t *out)
{
    bool neg = *s == '-';
    if (neg || *s == '+') s++;
    int32_t v = 0;
    int8_t frac = -1; /* digits taken after the point; -1 before the point */
    bool digits = false, round_up = false;
    for (char c; (c = *s) != '\0'; s++) {
        if (c == '.') {
            if (frac >= 0) return false;
            frac = 0;
            continue;
        }
        if (c < '0' || c > '9') return false;
        digits = true;
        if (frac >= (int8_t)decimals) {
            /* The first dropped digit decides the rounding; later ones do not. */
            if (frac == (int8_t)decimals) round_up = c >= '5';
            frac = (int8_t)(decimals + 1);
            continue;
        }
        if ((v = push_digit(v, (uint8_t)(c - '0'))) < 0) return false;
        if (frac >= 0) frac++;
    }
    if (!digits) return false;
    if (frac < 0) frac = 0;
    for (; frac < (int8_t)decimals; frac++)
        if ((v = push_digit(v, 0)) < 0) return false;
    if (round_up) v++;
    *out = neg ? -v : v;
    return true;
}

bool cmd_parse_int(const char *s, int32_t *out)
{
    if (strchr(s, '.')) return false;
    return cmd_parse_fixed(s, 0, out);
}

bool cmd_word_eq(const FLASH char *w, const char *s)
{
    for (; *s; w++, s++)
        if (*w != *s) return false;
    return *w == '\0' || *w == ' ';
}

/* ---- output lines ---- */
static char out_buf[CMD_OUT_MAX];
static uint8_t out_len;
static uint32_t events_dropped;

void out_begin(void) { out_len = 0; }

void out_char(char c)
{
    if (out_len < CMD_OUT_MAX - 2u) out_buf[out_len++] = c; /* room for CR LF */
}

void out_str(const char *s)
{
    while (*s) out_char(*s++);
}

void out_fstr(const FLASH char *s)
{
    for (char c; (c = *s) != '\0'; s++) out_char(c);
}

void out_i32(int32_t v) { out_fixed(v, 0); }

void out_fixed(int32_t v, uint8_t decimals)
{
    char t[14];
    fmt_fixed(t, v, decimals);
    out_str(t);
}

/* v: int16_t values (wide false) or int32_t ones. */
static void values(const FLASH char *fmt, const void *v, bool wide)
{
    const uint8_t *p = (const uint8_t *)v;
    for (char c; (c = *fmt) != '\0'; fmt++) {
        if (c >= ' ') {
            out_char(c);
            continue;
        }
        int32_t x;
        if (wide) {
            memcpy(&x, p, sizeof x);
        } else {
            int16_t h;
            memcpy(&h, p, sizeof h);
            x = h;
        }
        p += wide ? sizeof(int32_t) : sizeof(int16_t);
        out_fixed(x, (uint8_t)(c - 1));
    }
}

void out_values(const FLASH char *fmt, const int16_t *v) { values(fmt, v, false); }
void out_values32(const FLASH char *fmt, const int32_t *v) { values(fmt, v, true); }

static bool out_flush(uint16_t need_free)
{
    out_buf[out_len++] = '\r';
    out_buf[out_len++] = '\n';
    uint8_t n = out_len;
    out_len = 0;
    if (hal_host_tx_free() < (uint16_t)(n + need_free)) return false;
    return hal_host_write((const uint8_t *)out_buf, n) == n;
}

bool out_end(void) { return out_flush(0); }

bool out_end_event(void)
{
    if (out_flush(CMD_REPLY_RESERVE)) return true;
    events_dropped++;
    return false;
}

uint16_t out_room(void) { return hal_host_tx_free(); }
uint32_t out_events_dropped(void) { return events_dropped; }

void out_error_begin(uint8_t code)
{
    out_begin();
    out_fstr(FSTR("error "));
    out_i32(code);
    out_fstr(FSTR(": "));
}
