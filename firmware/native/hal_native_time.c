/*
 * hal_native_time.c - the virtual clock of the PC HAL. It moves only when
 * asked for (each reading costs HAL_NATIVE_POLL_NS) or when a test moves it,
 * so a firmware wait loop always ends and every timeout is deterministic.
 */
#include "hal.h"
#include "hal_native_bus.h"

static uint64_t now_ns;

uint64_t hal_native_now_ns(void) { return now_ns; }
void hal_native_advance_ns(uint64_t ns) { now_ns += ns; }
void hal_native_time_reset(void) { now_ns = 0; }

uint32_t hal_micros(void)
{
    now_ns += HAL_NATIVE_POLL_NS;
    return (uint32_t)(now_ns / 1000u);
}

uint32_t hal_millis(void)
{
    now_ns += HAL_NATIVE_POLL_NS;
    return (uint32_t)(now_ns / 1000000u);
}
