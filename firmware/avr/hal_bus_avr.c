/*
 * hal_bus_avr.c - the Dynamixel bus on USART1 of the ATmega644P: 1 Mbps,
 * half duplex on one wire. While sending only the transmitter is on (so our
 * own bytes are never received); the TX-complete interrupt switches back to
 * receive once the last stop bit is out. Sending is driven by the UDRE
 * interrupt, receiving by the RX interrupt into a ring: no call waits.
 *
 * hal_bus_send keeps a pointer to the caller's bytes: they must stay
 * unchanged until hal_bus_tx_done() (the dxl driver's tx buffer does).
 */
#include "hal.h"

#include <stddef.h>

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "ring.h"

static uint8_t rx_mem[64];  /* the longest status the driver reads is 56 bytes */
static ring_t rx = RING_INIT(rx_mem);
/* Written by hal_bus_send inside an atomic block (a compiler barrier) and
 * then only by the UDRE interrupt, so they need not be volatile. */
static const uint8_t *tx_ptr;
static uint8_t tx_left;
static volatile bool tx_busy;

#define RX_MODE (_BV(RXEN1) | _BV(RXCIE1))

ISR(USART1_RX_vect)
{
    uint8_t b = UDR1;
    (void)ring_put(&rx, b); /* full: dropped; the parser then sees a bad packet */
}

ISR(USART1_UDRE_vect)
{
    uint8_t left = tx_left;
    if (left) {
        UCSR1A = _BV(U2X1) | _BV(TXC1); /* clear TXC1 so it marks the true end */
        UDR1 = *tx_ptr++;
        tx_left = --left;
    }
    if (!left) UCSR1B = (uint8_t)((UCSR1B & (uint8_t)~_BV(UDRIE1)) | _BV(TXCIE1));
}

ISR(USART1_TX_vect)
{
    UCSR1B = RX_MODE; /* transmitter off releases the wire; listen */
    tx_busy = false;
}

void hal_bus_init(void)
{
    DDRD &= (uint8_t)~(_BV(PD2) | _BV(PD3)); /* both pins high-Z when not driven */
    UCSR1A = _BV(U2X1);                      /* before UBRR1L: simavr takes the rate at that write */
    UBRR1H = 0;
    UBRR1L = 1;                              /* with U2X1: 16 MHz / (8 * 2) = 1 Mbps */
    UCSR1C = _BV(UCSZ11) | _BV(UCSZ10);      /* 8N1 */
    UCSR1B = RX_MODE;
    tx_busy = false;
}

void hal_bus_send(const uint8_t *buf, uint8_t n)
{
    if (n == 0 || buf == NULL) return;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        if (tx_busy) return; /* one packet at a time; the driver waits for tx_done */
        tx_ptr = buf;
        tx_left = n;
        tx_busy = true;
        UCSR1B = _BV(TXEN1) | _BV(UDRIE1); /* receiver off while we talk */
    }
}

bool hal_bus_tx_done(void) { return !tx_busy; }

int16_t hal_bus_getc(void)
{
    int16_t c;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { c = ring_get(&rx); }
    return c;
}

void hal_bus_flush_rx(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { ring_clear(&rx); }
}
