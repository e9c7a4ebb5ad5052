/*
 * main.c - ATmega644P entry point: boot, blink the user LED, answer on USART0.
 */
#include <string.h>

#include "hal.h"
#include "robot_config.h"
#include "version.h"

static void host_puts(const char *s) { (void)hal_host_write((const uint8_t *)s, (uint16_t)strlen(s)); }

int main(void)
{
    hal_init();
    hal_host_init(115200u);
    host_puts("# boot " FW_NAME " " FW_VERSION "\r\n");

    char line[64];
    uint8_t len = 0;
    uint32_t last_blink_ms = 0;
    for (;;) {
        uint32_t now = hal_millis();
        if ((uint32_t)(now - last_blink_ms) >= 500u) {
            last_blink_ms = now;
            hal_led_toggle();
        }
        int16_t c = hal_host_getc();
        if (c < 0) continue;
        if (c == '\r' || c == '\n') {
            line[len] = '\0';
            if (len == 0) continue;
            if (strcmp(line, "version") == 0)
                host_puts("ok " FW_NAME " " FW_VERSION " protocol 1 robot " ROBOT_DESC_SHA8 "\r\n");
            else
                host_puts("error 1: unknown command\r\n");
            len = 0;
        } else if (len < sizeof line - 1) {
            line[len++] = (char)c;
        }
    }
}
