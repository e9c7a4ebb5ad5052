/*
 * emutest_txc.c - a test program for the emulator, not firmware: checks that
 * a transmit-complete flag already set when TXCIEn is enabled interrupts at
 * once, as on the chip (hexapod_emu.c raises it; simavr alone does not, and
 * the bus driver would then hang in transmit mode).
 *
 * For each USART n: send one byte with TXCIEn off, wait for TXCn, enable
 * TXCIEn with interrupts on, and count the interrupts that follow. Starts
 * on any byte received on USART0 (the test has opened the pty by then),
 * prints `txc1 isr=<n>` and `txc0 isr=<n>` on USART0, then `done`.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <stdint.h>

static volatile uint8_t txc_isr_count[2];

ISR(USART0_TX_vect)
{
    txc_isr_count[0]++;
    UCSR0B &= (uint8_t)~_BV(TXCIE0); /* once: the flag is cleared by the vector */
}

ISR(USART1_TX_vect)
{
    txc_isr_count[1]++;
    UCSR1B &= (uint8_t)~_BV(TXCIE1);
}

static void put0(char c)
{
    while (!(UCSR0A & _BV(UDRE0))) {
    }
    UDR0 = (uint8_t)c;
}

static void puts0(const char *s)
{
    while (*s) put0(*s++);
}

/* Waits (bounded) for TXCn in *ucsra; false if it never came. */
static uint8_t wait_flag(volatile uint8_t *ucsra, uint8_t bit)
{
    for (uint32_t i = 0; i < 200000ul; i++)
        if (*ucsra & _BV(bit)) return 1;
    return 0;
}

static void spin(void)
{
    for (volatile uint16_t i = 0; i < 2000u; i++) {
    }
}

static void report(char n, uint8_t count, uint8_t flag_seen)
{
    puts0("txc");
    put0(n);
    puts0(flag_seen ? " isr=" : " noflag isr=");
    put0((char)('0' + (count > 9 ? 9 : count)));
    puts0("\r\n");
}

int main(void)
{
    /* USART0 115200 8N1 (U2X: 16 MHz / 8 / 17), USART1 1 Mbps. */
    UCSR0A = _BV(U2X0);
    UBRR0 = 16;
    UCSR0B = _BV(TXEN0) | _BV(RXEN0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    UCSR1A = 0;
    UBRR1 = 0;
    UCSR1B = _BV(TXEN1);
    UCSR1C = _BV(UCSZ11) | _BV(UCSZ10);
    while (!(UCSR0A & _BV(RXC0))) {
    }
    (void)UDR0;
    sei();

    /* USART1 first: it is the bus, where the hang mattered. */
    UCSR1A |= _BV(TXC1); /* clear a stale flag */
    UDR1 = 0x55;
    uint8_t seen1 = wait_flag(&UCSR1A, TXC1);
    UCSR1B |= _BV(TXCIE1);
    spin();

    puts0("sync\r\n");
    while (!(UCSR0A & _BV(TXC0))) {
    }
    spin();
    /* USART0: TXC0 is set now, after the sync line. */
    UCSR0B |= _BV(TXCIE0);
    spin();
    report('1', txc_isr_count[1], seen1);
    report('0', txc_isr_count[0], 1);
    puts0("done\r\n");
    for (;;) {
    }
}
