/* dxl_packet.c - protocol 1.0 instruction packet builders. */
#include "dxl_packet.h"

#include <stddef.h>

uint8_t dxl_checksum(const uint8_t *from_id, uint8_t n)
{
    uint8_t sum = 0;
    for (uint8_t i = 0; i < n; i++) sum = (uint8_t)(sum + from_id[i]);
    return (uint8_t)~sum;
}

/* Header and instruction; the caller writes n parameter bytes at out + 5 and
 * then calls finish(). Returns 0 when it does not fit or the id is invalid.
 * Out of line: inlined, each builder would carry a copy (~120 bytes). */
static __attribute__((noinline)) uint8_t start(uint8_t *out, uint8_t cap, uint8_t id, uint8_t inst, uint16_t n)
{
    uint16_t total = (uint16_t)(DXL_OVERHEAD_BYTES + n);
    if (out == NULL || id > DXL_BROADCAST_ID || total > cap || total > DXL_PACKET_MAX_BYTES) return 0;
    out[0] = 0xFFu;
    out[1] = 0xFFu;
    out[2] = id;
    out[3] = (uint8_t)(n + 2u);
    out[4] = inst;
    return (uint8_t)total;
}

static uint8_t finish(uint8_t *out, uint8_t total)
{
    out[total - 1u] = dxl_checksum(out + 2, (uint8_t)(total - 3u));
    return total;
}

uint8_t dxl_build(uint8_t *out, uint8_t cap, uint8_t id, uint8_t inst, const uint8_t *params, uint8_t n)
{
    if (n > 0 && params == NULL) return 0;
    uint8_t total = start(out, cap, id, inst, n);
    if (!total) return 0;
    for (uint8_t i = 0; i < n; i++) out[5u + i] = params[i];
    return finish(out, total);
}

uint8_t dxl_build_ping(uint8_t *out, uint8_t cap, uint8_t id)
{
    return dxl_build(out, cap, id, DXL_INST_PING, NULL, 0);
}

uint8_t dxl_build_read(uint8_t *out, uint8_t cap, uint8_t id, uint8_t addr, uint8_t n)
{
    if (n == 0 || (uint16_t)addr + n > DXL_TABLE_BYTES) return 0;
    const uint8_t p[2] = {addr, n};
    return dxl_build(out, cap, id, DXL_INST_READ, p, 2);
}

static uint8_t build_write(uint8_t *out, uint8_t cap, uint8_t id, uint8_t inst, uint8_t addr,
                           const uint8_t *data, uint8_t n)
{
    if (n == 0 || data == NULL || (uint16_t)addr + n > DXL_TABLE_BYTES) return 0;
    uint8_t total = start(out, cap, id, inst, (uint16_t)(n + 1u));
    if (!total) return 0;
    out[5] = addr;
    for (uint8_t i = 0; i < n; i++) out[6u + i] = data[i];
    return finish(out, total);
}

uint8_t dxl_build_write(uint8_t *out, uint8_t cap, uint8_t id, uint8_t addr, const uint8_t *data, uint8_t n)
{
    return build_write(out, cap, id, DXL_INST_WRITE, addr, data, n);
}

uint8_t dxl_build_reg_write(uint8_t *out, uint8_t cap, uint8_t id, uint8_t addr, const uint8_t *data,
                            uint8_t n)
{
    return build_write(out, cap, id, DXL_INST_REG_WRITE, addr, data, n);
}

uint8_t dxl_build_action(uint8_t *out, uint8_t cap, uint8_t id)
{
    return dxl_build(out, cap, id, DXL_INST_ACTION, NULL, 0);
}

uint8_t dxl_build_reset(uint8_t *out, uint8_t cap, uint8_t id)
{
    return dxl_build(out, cap, id, DXL_INST_RESET, NULL, 0);
}

uint8_t dxl_build_sync_write(uint8_t *out, uint8_t cap, uint8_t addr, uint8_t data_len, const uint8_t *ids,
                             const uint8_t *data, uint8_t count)
{
    if (count == 0 || data_len == 0 || ids == NULL || data == NULL) return 0;
    if ((uint16_t)addr + data_len > DXL_TABLE_BYTES) return 0;
    uint16_t n = (uint16_t)(2u + (uint16_t)(data_len + 1u) * count);
    uint8_t total = start(out, cap, DXL_BROADCAST_ID, DXL_INST_SYNC_WRITE, n);
    if (!total) return 0;
    uint8_t *p = out + 5;
    *p++ = addr;
    *p++ = data_len;
    for (uint8_t i = 0; i < count; i++) {
        if (ids[i] > DXL_MAX_ID) return 0;
        *p++ = ids[i];
        const uint8_t *src = data + (uint16_t)i * data_len;
        for (uint8_t k = 0; k < data_len; k++) *p++ = src[k];
    }
    return finish(out, total);
}

uint8_t dxl_build_sync_goal(uint8_t *out, uint8_t cap, const uint8_t *ids, const uint16_t *goal_ticks,
                            const uint16_t *speed, uint8_t count)
{
    if (count == 0 || ids == NULL || goal_ticks == NULL) return 0;
    uint8_t data_len = speed ? 4u : 2u;
    uint16_t n = (uint16_t)(2u + (uint16_t)(data_len + 1u) * count);
    uint8_t total = start(out, cap, DXL_BROADCAST_ID, DXL_INST_SYNC_WRITE, n);
    if (!total) return 0;
    /* Written straight into the packet, checksum summed on the way: this
     * runs every control frame. */
    uint8_t *p = out + 5;
    uint8_t sum = (uint8_t)(DXL_BROADCAST_ID + out[3] + DXL_INST_SYNC_WRITE + DXL_ADDR_GOAL_POSITION + data_len);
    *p++ = DXL_ADDR_GOAL_POSITION;
    *p++ = data_len;
    for (uint8_t i = 0; i < count; i++) {
        uint8_t id = ids[i];
        uint16_t g = goal_ticks[i];
        if (id > DXL_MAX_ID || g > 1023u) return 0;
        uint8_t lo = (uint8_t)g, hi = (uint8_t)(g >> 8);
        p[0] = id;
        p[1] = lo;
        p[2] = hi;
        sum = (uint8_t)(sum + id + lo + hi);
        p += 3;
        if (speed) {
            uint16_t v = speed[i];
            if (v > 1023u) return 0;
            lo = (uint8_t)v;
            hi = (uint8_t)(v >> 8);
            p[0] = lo;
            p[1] = hi;
            sum = (uint8_t)(sum + lo + hi);
            p += 2;
        }
    }
    *p = (uint8_t)~sum;
    return total;
}
