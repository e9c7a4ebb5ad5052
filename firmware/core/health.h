/*
 * health.h - servo health polling, one servo a control frame.
 *
 * Each call reads the next servo's error bits, position, load, voltage and
 * temperature (one dxl_health READ, ~150 us at return delay 0) and turns
 * what it finds into a fault kind. A servo's fault is reported once; it is
 * reported again only after that servo has been seen healthy. A low supply
 * is one fault of the robot, reported once until a servo reads it good.
 */
#ifndef HEALTH_H
#define HEALTH_H

#include <stdbool.h>
#include <stdint.h>

#include "dxl.h"
#include "flashstr.h"

typedef enum {
    HEALTH_OK = 0,
    HEALTH_TIMEOUT,   /* the servo did not answer (lost) */
    HEALTH_BUS,       /* corrupt replies after the driver's retries */
    HEALTH_OVERLOAD,  /* error bit 5 */
    HEALTH_OVERHEAT,  /* error bit 2 */
    HEALTH_VOLTAGE    /* error bit 0, or the supply below the threshold */
} health_kind_t;

typedef struct {
    health_kind_t kind;
    uint8_t id;
    uint8_t voltage_dv;
    uint8_t temperature_c;
    uint16_t load_raw;
    dxl_result_t result;
} health_report_t;

void health_init(void);
/* Polls servo ids[next] and moves on. Returns true when it found a new fault
 * (r says which); r is filled either way. vbat_min_dv: low-supply threshold. */
bool health_poll_next(dxl_t *d, const uint8_t *ids, uint8_t count, uint8_t vbat_min_dv,
                      health_report_t *r);
/* Latest supply voltage any servo reported (0 before the first answer). */
uint8_t health_vbat_dv(void);
/* Faults reported since start. */
uint16_t health_fault_count(void);
/* Servos (by index in ids) whose last poll found a fault. */
uint32_t health_faulted_mask(void);
const FLASH char *health_kind_name(health_kind_t k);

#endif
