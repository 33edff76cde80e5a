/* CMSDK APB UART (ARM DDI 0479C, 4.3): DATA, STATE, CTRL, INTSTATUS/INTCLEAR, BAUDDIV. */
#include "uart_cmsdk.h"

/* register byte offsets (TRM table 4-8) */
#define SNAKE_UART_REG(base, off) (*(volatile uint32_t *)((base) + (off)))
#define SNAKE_UART_DATA 0u
#define SNAKE_UART_STATE 4u
#define SNAKE_UART_CTRL 8u
#define SNAKE_UART_BAUDDIV 16u
#define SNAKE_UART_STATE_TX_FULL 0x1u
#define SNAKE_UART_STATE_RX_FULL 0x2u
#define SNAKE_UART_CTRL_TX_EN 0x1u
#define SNAKE_UART_CTRL_RX_EN 0x2u

void snake_uart_init(uint32_t base, uint32_t bauddiv)
{
    SNAKE_UART_REG(base, SNAKE_UART_CTRL) = 0u;
    SNAKE_UART_REG(base, SNAKE_UART_BAUDDIV) = bauddiv < 16u ? 16u : bauddiv;
    SNAKE_UART_REG(base, SNAKE_UART_CTRL) = SNAKE_UART_CTRL_TX_EN | SNAKE_UART_CTRL_RX_EN;
}

void snake_uart_put(uint32_t base, uint8_t byte)
{
    while ((SNAKE_UART_REG(base, SNAKE_UART_STATE) & SNAKE_UART_STATE_TX_FULL) != 0u) {
    }
    SNAKE_UART_REG(base, SNAKE_UART_DATA) = byte;
}

int snake_uart_get(uint32_t base, uint8_t *byte)
{
    if ((SNAKE_UART_REG(base, SNAKE_UART_STATE) & SNAKE_UART_STATE_RX_FULL) == 0u) {
        return 0;
    }
    *byte = (uint8_t)SNAKE_UART_REG(base, SNAKE_UART_DATA);
    return 1;
}
