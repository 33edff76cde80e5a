/*
 * The PIL image's UART0, polled, one byte at a time: uart_cmsdk.c drives the MPS2's CMSDK
 * APB UART (m4f, m3), uart_nrf51.c the nRF51's UART (m0), uart_sifive.c the SiFive E's UART
 * (rv32), uart_ns16550.c virt's NS16550A (rv32f). QEMU's models take the next byte from their
 * character backend only when there is room for it, so polling loses nothing once the UART
 * is set up; what arrives before snake_uart_init may be lost (a 16550 clears its FIFOs when
 * they are turned on), so main_pil.c logs "pil ready" after it and the host connects then.
 * QEMU does not time the line: the baud rate is what a board would need, nothing more.
 */
#ifndef SNAKE_UART_H
#define SNAKE_UART_H

#include <stdint.h>

/* UART0 on, transmit and receive. */
void snake_uart_init(void);

/* Wait until the transmitter has room, then send one byte. */
void snake_uart_put(uint8_t byte);

/* 1 and the byte when one has been received, else 0 at once. */
int snake_uart_get(uint8_t *byte);

#endif /* SNAKE_UART_H */
