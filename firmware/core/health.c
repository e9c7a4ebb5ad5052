/* health.c - round-robin servo health polling with once-per-episode reports. */
#include "health.h"

static uint8_t next_index;
static uint8_t vbat_dv;
static uint16_t faults;
static uint32_t faulted; /* bit i: servo i is in a fault episode */
static bool supply_low;  /* a low-supply episode has been reported */

void health_init(void)
{
    next_index = 0;
    vbat_dv = 0;
    faults = 0;
    faulted = 0;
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
    uint32_t bit = (uint32_t)1u << i;
    if (r->kind == HEALTH_VOLTAGE) {
        /* One supply for all servos: one report, not one per servo. */
        if (supply_low) return false;
        supply_low = true;
        faults++;
        return true;
    }
    if (r->kind == HEALTH_OK) {
        faulted &= ~bit;
        if (res == DXL_OK) supply_low = false;
        return false;
    }
    if (faulted & bit) return false;
    faulted |= bit;
    faults++;
    return true;
}

uint8_t health_vbat_dv(void) { return vbat_dv; }
uint16_t health_fault_count(void) { return faults; }
uint32_t health_faulted_mask(void) { return faulted; }

const FLASH char *health_kind_name(health_kind_t k)
{
    switch (k) {
    case HEALTH_TIMEOUT: return FSTR("timeout");
    case HEALTH_BUS: return FSTR("bus");
    case HEALTH_OVERLOAD: return FSTR("overload");
    case HEALTH_OVERHEAT: return FSTR("overheat");
    case HEALTH_VOLTAGE: return FSTR("voltage");
    default: return FSTR("ok");
    }
}
