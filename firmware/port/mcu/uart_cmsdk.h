/*
 * The CMSDK APB UART of the MPS2 AN386 (UART0 at 0x40004000): polled, one byte at a time.
 * QEMU's model holds one received byte (STATE.RXFULL) and takes the next from its character
 * backend only when that one has been read, so polling loses nothing.
 */
#ifndef SNAKE_UART_CMSDK_H
#define SNAKE_UART_CMSDK_H

#include <stdint.h>

#define SNAKE_UART0_BASE 0x40004000u

/* Enable TX and RX; bauddiv: PCLK / baud rate (at least 16; QEMU does not time the line). */
void snake_uart_init(uint32_t base, uint32_t bauddiv);

/* Wait until the transmit buffer has room, then send one byte. */
void snake_uart_put(uint32_t base, uint8_t byte);

/* 1 and the byte when one has been received, else 0 at once. */
int snake_uart_get(uint32_t base, uint8_t *byte);

#endif /* SNAKE_UART_CMSDK_H */
