/* health.c - round-robin servo health polling with once-per-episode reports. */
#include "health.h"

#include "fmt.h"

static uint8_t next_index;
static uint8_t vbat_dv;
static uint16_t faults;
/* Servo i is in a fault episode. A byte each, not bits of a uint32_t: a
 * 32-bit variable shift is a loop of four-byte shifts on the AVR. */
#define HEALTH_MAX_SERVOS 32u
static bool faulted[HEALTH_MAX_SERVOS];
static bool supply_low;  /* a low-supply episode has been reported */

void health_init(void)
{
    next_index = 0;
    vbat_dv = 0;
    faults = 0;
    for (uint8_t k = 0; k < HEALTH_MAX_SERVOS; k++) faulted[k] = false;
    supply_low = false;
}

static health_kind_t classify(dxl_result_t res, const dxl_health_t *h, uint8_t vbat_min_dv)
{
    switch (res) {
    case DXL_OK:
    case DXL_SERVO_ERROR:
        /* Ordered by urgency: a stalled or hot servo first. */
        if (h->error & DXL_ERR_OVERLOAD) return HEALTH_OVERLOAD;
        if (h->error & DXL_ERR_OVERHEAT) return HEALTH_OVERHEAT;
        if ((h->error & DXL_ERR_VOLTAGE) || h->voltage_dv < vbat_min_dv) return HEALTH_VOLTAGE;
        return HEALTH_OK;
    case DXL_TIMEOUT:
    case DXL_ECHO:
        return HEALTH_TIMEOUT;
    default:
        return HEALTH_BUS;
    }
}

bool health_poll_next(dxl_t *d, const uint8_t *ids, uint8_t count, uint8_t vbat_min_dv,
                      health_report_t *r)
{
    if (count == 0) return false;
    if (next_index >= count) next_index = 0;
    uint8_t i = next_index++;
    dxl_health_t h = {0};
    dxl_result_t res = dxl_health(d, ids[i], &h);
    r->id = ids[i];
    r->result = res;
    r->voltage_dv = h.voltage_dv;
    r->temperature_c = h.temperature_c;
    r->load_raw = h.load_raw;
    if (res == DXL_OK || res == DXL_SERVO_ERROR) vbat_dv = h.voltage_dv;
    r->kind = classify(res, &h, vbat_min_dv);
    bool *episode = &faulted[i % HEALTH_MAX_SERVOS];
    if (r->kind == HEALTH_VOLTAGE) {
        /* One supply for all servos: one report, not one per servo. */
        if (supply_low) return false;
        supply_low = true;
        faults++;
        return true;
    }
    if (r->kind == HEALTH_OK) {
        *episode = false;
        if (res == DXL_OK) supply_low = false;
        return false;
    }
    if (*episode) return false;
    *episode = true;
    faults++;
    return true;
}

uint8_t health_vbat_dv(void) { return vbat_dv; }
uint16_t health_fault_count(void) { return faults; }
uint32_t health_faulted_mask(void)
{
    uint32_t m = 0;
    for (uint8_t k = 0; k < HEALTH_MAX_SERVOS; k++)
        if (faulted[k]) m |= (uint32_t)1u << k;
    return m;
}

/* In health_kind_t order. */
static const FLASH char KIND_NAMES[] = "ok\0timeout\0bus\0overload\0overheat\0voltage";

const FLASH char *health_kind_name(health_kind_t k)
{
    return fmt_nth(KIND_NAMES, (uint8_t)(k <= HEALTH_VOLTAGE ? k : HEALTH_OK));
}
