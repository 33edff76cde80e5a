/* The SiFive UART of the FE310 / E31 (SiFive FE310-G002 manual, chapter 18): txdata, rxdata,
 * txctrl, rxctrl, ie, ip, div. UART0 of QEMU's sifive_e is at 0x10013000; its model keeps a
 * small receive FIFO that it refills from the character backend as rxdata is read. */
#include "uart.h"

#define SNAKE_UART0_BASE 0x10013000u
#define SNAKE_UART_REG(off) (*(volatile uint32_t *)(SNAKE_UART0_BASE + (off)))
#define SNAKE_UART_TXDATA 0x00u
#define SNAKE_UART_RXDATA 0x04u
#define SNAKE_UART_TXCTRL 0x08u
#define SNAKE_UART_RXCTRL 0x0Cu
#define SNAKE_UART_DIV 0x18u
#define SNAKE_UART_FULL 0x80000000u  /* txdata: the FIFO is full */
#define SNAKE_UART_EMPTY 0x80000000u /* rxdata: no byte was received */
#define SNAKE_UART_EN 0x1u           /* txctrl.txen, rxctrl.rxen */
#define SNAKE_UART_TLCLK_HZ 16000000u /* the HiFive1 board's 16 MHz crystal; QEMU does not time the line */
#define SNAKE_UART_BAUD 115200u

void snake_uart_init(void)
{
    SNAKE_UART_REG(SNAKE_UART_DIV) = SNAKE_UART_TLCLK_HZ / SNAKE_UART_BAUD - 1u; /* baud = tlclk / (div + 1) */
    SNAKE_UART_REG(SNAKE_UART_TXCTRL) = SNAKE_UART_EN;
    SNAKE_UART_REG(SNAKE_UART_RXCTRL) = SNAKE_UART_EN;
}

void snake_uart_put(uint8_t byte)
{
    while ((SNAKE_UART_REG(SNAKE_UART_TXDATA) & SNAKE_UART_FULL) != 0u) {
    }
    SNAKE_UART_REG(SNAKE_UART_TXDATA) = byte;
}

int snake_uart_get(uint8_t *byte)
{
    const uint32_t rx = SNAKE_UART_REG(SNAKE_UART_RXDATA); /* one read: it takes the byte */
    if ((rx & SNAKE_UART_EMPTY) != 0u) {
        return 0;
    }
    *byte = (uint8_t)rx;
    return 1;
}
