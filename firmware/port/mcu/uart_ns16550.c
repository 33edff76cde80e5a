/* The NS16550A UART of QEMU's RISC-V virt machine (UART0 at 0x10000000; the register set of
 * the National PC16550D data sheet): RBR/THR at 0, LSR at 5, byte-wide registers, polled.
 *
 * The receive FIFO's trigger level is 14 bytes, not 1: QEMU's model takes from its
 * character backend only the bytes missing to the trigger level, one batch a pass of its
 * main loop, so at level 1 a scan's 930 SLCAN bytes took 930 passes and every control step
 * missed its deadline. Turning the FIFOs on clears them (on the part and in QEMU): a byte
 * that arrives before snake_uart_init is lost, so the host opens the port only once the
 * image is up (hil_sim/pil.py waits for its "pil ready" line). */
#include "uart.h"

#define SNAKE_UART0_BASE 0x10000000u
#define SNAKE_UART_REG(off) (*(volatile uint8_t *)(SNAKE_UART0_BASE + (off)))
#define SNAKE_UART_RBR_THR 0u
#define SNAKE_UART_IER 1u
#define SNAKE_UART_FCR 2u
#define SNAKE_UART_LCR 3u
#define SNAKE_UART_LSR 5u
#define SNAKE_UART_DLL 0u /* with LCR.DLAB */
#define SNAKE_UART_DLM 1u
#define SNAKE_UART_FCR_ENABLE 0x01u   /* FIFOs on */
#define SNAKE_UART_FCR_CLEAR_RX 0x02u
#define SNAKE_UART_FCR_CLEAR_TX 0x04u
#define SNAKE_UART_FCR_TRIGGER_14 0xC0u /* receive trigger level: 14 bytes */
#define SNAKE_UART_LCR_8N1 0x03u
#define SNAKE_UART_LCR_DLAB (1u << 7) /* the divisor latch at offsets 0 and 1 */
#define SNAKE_UART_LSR_DR 0x01u   /* a received byte waits in RBR */
#define SNAKE_UART_LSR_THRE 0x20u /* THR can take a byte */
#define SNAKE_UART_CLK_HZ 3686400u /* virt's UART clock; QEMU does not time the line */
#define SNAKE_UART_BAUD 115200u

void snake_uart_init(void)
{
    const uint32_t div = SNAKE_UART_CLK_HZ / (16u * SNAKE_UART_BAUD);
    SNAKE_UART_REG(SNAKE_UART_IER) = 0u; /* polled */
    SNAKE_UART_REG(SNAKE_UART_LCR) = SNAKE_UART_LCR_DLAB;
    SNAKE_UART_REG(SNAKE_UART_DLL) = (uint8_t)(div & 0xFFu);
    SNAKE_UART_REG(SNAKE_UART_DLM) = (uint8_t)(div >> 8);
    SNAKE_UART_REG(SNAKE_UART_LCR) = SNAKE_UART_LCR_8N1;
    SNAKE_UART_REG(SNAKE_UART_FCR) = (uint8_t)(SNAKE_UART_FCR_ENABLE | SNAKE_UART_FCR_CLEAR_RX | SNAKE_UART_FCR_CLEAR_TX
                                               | SNAKE_UART_FCR_TRIGGER_14);
}

void snake_uart_put(uint8_t byte)
{
    while ((SNAKE_UART_REG(SNAKE_UART_LSR) & SNAKE_UART_LSR_THRE) == 0u) {
    }
    SNAKE_UART_REG(SNAKE_UART_RBR_THR) = byte;
}

int snake_uart_get(uint8_t *byte)
{
    if ((SNAKE_UART_REG(SNAKE_UART_LSR) & SNAKE_UART_LSR_DR) == 0u) {
        return 0;
    }
    *byte = SNAKE_UART_REG(SNAKE_UART_RBR_THR);
    return 1;
}
