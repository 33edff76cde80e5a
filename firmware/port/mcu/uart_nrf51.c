/* The UART of the nRF51822 (nRF51 Series Reference Manual v3.0, chapter 29), UART0 of QEMU's
 * microbit at 0x40002000: tasks start the receiver and the transmitter, events say a byte came
 * (RXDRDY) or went (TXDRDY). QEMU's model takes the next byte from its character backend when
 * RXD has been read. */
#include "uart.h"

#define SNAKE_UART0_BASE 0x40002000u
#define SNAKE_UART_REG(off) (*(volatile uint32_t *)(SNAKE_UART0_BASE + (off)))
#define SNAKE_UART_TASKS_STARTRX 0x000u
#define SNAKE_UART_TASKS_STARTTX 0x008u
#define SNAKE_UART_EVENTS_RXDRDY 0x108u
#define SNAKE_UART_EVENTS_TXDRDY 0x11Cu
#define SNAKE_UART_ENABLE 0x500u
#define SNAKE_UART_RXD 0x518u
#define SNAKE_UART_TXD 0x51Cu
#define SNAKE_UART_BAUDRATE 0x524u
#define SNAKE_UART_ENABLED 4u
#define SNAKE_UART_BAUD115200 0x01D7E000u

static int snake_uart_sent_one; /* TXDRDY only follows a byte: the first put waits for none */

void snake_uart_init(void)
{
    SNAKE_UART_REG(SNAKE_UART_BAUDRATE) = SNAKE_UART_BAUD115200;
    SNAKE_UART_REG(SNAKE_UART_ENABLE) = SNAKE_UART_ENABLED;
    SNAKE_UART_REG(SNAKE_UART_EVENTS_RXDRDY) = 0u;
    SNAKE_UART_REG(SNAKE_UART_EVENTS_TXDRDY) = 0u;
    SNAKE_UART_REG(SNAKE_UART_TASKS_STARTRX) = 1u;
    SNAKE_UART_REG(SNAKE_UART_TASKS_STARTTX) = 1u;
    snake_uart_sent_one = 0;
}

void snake_uart_put(uint8_t byte)
{
    if (snake_uart_sent_one) {
        while (SNAKE_UART_REG(SNAKE_UART_EVENTS_TXDRDY) == 0u) {
        }
        SNAKE_UART_REG(SNAKE_UART_EVENTS_TXDRDY) = 0u;
    }
    SNAKE_UART_REG(SNAKE_UART_TXD) = byte;
    snake_uart_sent_one = 1;
}

int snake_uart_get(uint8_t *byte)
{
    if (SNAKE_UART_REG(SNAKE_UART_EVENTS_RXDRDY) == 0u) {
        return 0;
    }
    SNAKE_UART_REG(SNAKE_UART_EVENTS_RXDRDY) = 0u; /* the manual's order: the event, then RXD */
    *byte = (uint8_t)SNAKE_UART_REG(SNAKE_UART_RXD);
    return 1;
}
