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

bool cmd_parse_fixed(const char *s, uint8_t decimals, int32_t *out)
{
    bool neg = false;
    if (*s == '+' || *s == '-') neg = *s++ == '-';
    int32_t v = 0;
    uint8_t digits = 0, frac = 0;
    bool point = false, round_up = false, extra = false;
    for (; *s; s++) {
        if (*s == '.') {
            if (point) return false;
            point = true;
            continue;
        }
        if (*s < '0' || *s > '9') return false;
        digits++;
        if (point && frac == decimals) {
            /* First dropped digit decides the rounding; later ones do not. */
            if (!extra) round_up = *s >= '5';
            extra = true;
            continue;
        }
        if (v > (PARSE_LIMIT - 9) / 10) return false;
        v = v * 10 + (*s - '0');
        if (point) frac++;
    }
    if (digits == 0) return false;
    for (; frac < decimals; frac++) {
        if (v > PARSE_LIMIT / 10) return false;
        v *= 10;
    }
    if (round_up) v++;
    *out = neg ? -v : v;
    return true;
}

bool cmd_parse_int(const char *s, int32_t *out)
{
    if (strchr(s, '.')) return false;
    return cmd_parse_fixed(s, 0, out);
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

void out_i32(int32_t v)
{
    char t[12];
    fmt_i32(t, v);
    out_str(t);
}

void out_fixed(int32_t v, uint8_t decimals)
{
    char t[14];
    fmt_fixed(t, v, decimals);
    out_str(t);
}

void out_key(const FLASH char *key)
{
    out_char(' ');
    out_fstr(key);
    out_char('=');
}

void out_kv_i32(const FLASH char *key, int32_t v)
{
    out_key(key);
    out_i32(v);
}

void out_kv_fixed(const FLASH char *key, int32_t v, uint8_t decimals)
{
    out_key(key);
    out_fixed(v, decimals);
}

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

void out_error(uint8_t code, const FLASH char *msg)
{
    out_error_begin(code);
    out_fstr(msg);
    out_end();
}
