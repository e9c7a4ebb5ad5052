/*
 * avr_dxl.c - the per-frame SYNC_WRITE on the ATmega644P (run by
 * bench/30_dxl.sh under simrun), with the real USART1 HAL.
 *
 *   dxl_sync_write18  bytes (packet length), wire_us (bytes x 10 bits at
 *                     1 Mbps: the bus time on the real wire), cycles
 *                     (dxl_sync_goal: build the packet and start sending,
 *                     what the control frame pays), isr_cycles (the UDRE/TXC
 *                     interrupts that move the bytes out meanwhile), sim_us
 *                     (call to transmit-complete as simavr 1.6 runs it: it
 *                     counts 11 bits a byte and has no transmit double
 *                     buffer, so it is longer than the real wire)
 *   dxl_sync_write18_speed  the same with moving speeds (98 bytes)
 */
#include <stdint.h>

#include "benchlib.h"
#include "dxl.h"
#include "robot_config.h"

/* The firmware's own HAL, compiled into this program (its statics are used
 * to calibrate the wait loop below). */
#include "../firmware/avr/hal_avr.c"
#include "../firmware/avr/hal_bus_avr.c"

#define SPIN_CAL 1000u

static dxl_t bus;

/* Counts polls of hal_bus_tx_done until it says done (or cap). */
static __attribute__((noinline)) uint16_t spin(uint16_t cap)
{
    uint16_t n = 0;
    while (!hal_bus_tx_done() && n < cap) n++;
    return n;
}

/* Cycles of one spin() iteration, with interrupts off and the bus "busy". */
static uint32_t spin_cycles_x16(void)
{
    cli();
    tx_busy = true;
    uint32_t t0 = bench_cycles();
    (void)spin(SPIN_CAL);
    uint32_t e = bench_elapsed(t0);
    tx_busy = false;
    sei();
    return (e * 16u) / SPIN_CAL;
}

static void run(const char *name, const uint16_t *speed, uint32_t per_iter_x16)
{
    uint16_t ticks[ROBOT_NUM_SERVOS];
    uint32_t sum_call = 0, sum_isr = 0, sum_wire = 0, max_call = 0;
    uint8_t bytes = 0;
    const uint8_t frames = 20;
    for (uint8_t f = 0; f < frames; f++) {
        for (uint8_t i = 0; i < ROBOT_NUM_SERVOS; i++) ticks[i] = (uint16_t)(bench_rand() & 0x3FFu);
        uint32_t t0 = bench_cycles();
        dxl_result_t r = dxl_sync_goal(&bus, dxl_robot_ids, ticks, speed, ROBOT_NUM_SERVOS);
        uint32_t call = bench_elapsed(t0);
        uint32_t t1 = bench_cycles();
        uint16_t polls = spin(60000u);
        uint32_t wait = bench_elapsed(t1);
        if (r != DXL_OK) bench_exit(1);
        bytes = bus.tx_len;
        uint32_t loop = ((uint32_t)polls * per_iter_x16) / 16u;
        sum_call += call;
        if (call > max_call) max_call = call;
        sum_isr += wait > loop ? wait - loop : 0;
        sum_wire += call + wait;
    }
    bench_puts("bench ");
    bench_puts(name);
    bench_puts(" bytes=");
    bench_put_u32(bytes);
    bench_puts(" wire_us=");
    bench_put_u32((uint32_t)bytes * DXL_BYTE_US);
    bench_puts(" cycles=");
    bench_put_u32(sum_call / frames);
    bench_puts(" max_cycles=");
    bench_put_u32(max_call);
    bench_puts(" isr_cycles=");
    bench_put_u32(sum_isr / frames);
    bench_puts(" sim_us=");
    bench_put_u32((sum_wire / frames + 8u) / 16u);
    bench_puts("\n");
}

int main(void)
{
    bench_init();
    hal_init();
    hal_bus_init();
    dxl_init(&bus);
    uint32_t per_iter_x16 = spin_cycles_x16();
    run("dxl_sync_write18", 0, per_iter_x16);
    uint16_t speed[ROBOT_NUM_SERVOS];
    for (uint8_t i = 0; i < ROBOT_NUM_SERVOS; i++) speed[i] = (uint16_t)(100u + i);
    run("dxl_sync_write18_speed", speed, per_iter_x16);
    bench_exit(0);
}
