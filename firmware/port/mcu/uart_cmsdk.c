/* CMSDK APB UART (ARM DDI 0479C, 4.3): DATA, STATE, CTRL, INTSTATUS/INTCLEAR, BAUDDIV. QEMU's
 * model holds one received byte (STATE.RXFULL) and takes the next when that one is read. */
#include "mps2.h"
#include "uart.h"

/* register byte offsets (TRM table 4-8) */
#define SNAKE_UART_REG(off) (*(volatile uint32_t *)(SNAKE_MPS2_UART0_BASE + (off)))
#define SNAKE_UART_DATA 0u
#define SNAKE_UART_STATE 4u
#define SNAKE_UART_CTRL 8u
#define SNAKE_UART_BAUDDIV 16u
#define SNAKE_UART_STATE_TX_FULL 0x1u
#define SNAKE_UART_STATE_RX_FULL 0x2u
#define SNAKE_UART_CTRL_TX_EN 0x1u
#define SNAKE_UART_CTRL_RX_EN 0x2u
#define SNAKE_UART_BAUD 115200u

void snake_uart_init(void)
{
    SNAKE_UART_REG(SNAKE_UART_CTRL) = 0u;
    SNAKE_UART_REG(SNAKE_UART_BAUDDIV) = SNAKE_MPS2_SYSCLK_HZ / SNAKE_UART_BAUD; /* PCLK / baud, at least 16 */
    SNAKE_UART_REG(SNAKE_UART_CTRL) = SNAKE_UART_CTRL_TX_EN | SNAKE_UART_CTRL_RX_EN;
}

void snake_uart_put(uint8_t byte)
{
    while ((SNAKE_UART_REG(SNAKE_UART_STATE) & SNAKE_UART_STATE_TX_FULL) != 0u) {
    }
    SNAKE_UART_REG(SNAKE_UART_DATA) = byte;
}

int snake_uart_get(uint8_t *byte)
{
    if ((SNAKE_UART_REG(SNAKE_UART_STATE) & SNAKE_UART_STATE_RX_FULL) == 0u) {
        return 0;
    }
    *byte = (uint8_t)SNAKE_UART_REG(SNAKE_UART_DATA);
    return 1;
}
