/*
 * main.c - ATmega644P entry point: HAL, settings, the application loop.
 * Between loop passes with nothing to do the CPU sleeps until the next
 * interrupt (control tick, host byte); the watchdog is kicked every pass.
 */
#include "app.h"
#include "hal.h"
#include "settings.h"

int main(void)
{
    hal_init();
    bool watchdog = hal_reset_was_watchdog();
    hal_host_init(115200u);
    hal_bus_init();
    bool settings_ok = settings_load();
    app_init(watchdog, settings_ok);
    hal_wdt_enable();
    for (;;) {
        hal_wdt_kick();
        if (!app_loop_once()) hal_idle();
    }
}
