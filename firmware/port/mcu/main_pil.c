/*
 * Processor-in-the-loop: the target's image that steers the simulated snake (m4f, m3, rv32).
 * CAN frames arrive and leave as SLCAN lines on UART0 (QEMU puts it on a TCP socket;
 * python-can's slcan interface is the other end); the application core handles them exactly
 * as on the host. The core's cost of each control step (snake_ctrl_step: inputs, network,
 * gait) is counted in instructions by the board's clock under QEMU's -icount (pil_clock.h);
 * it goes out in CTRL_STATUS. Per scan, a semihosting line "pil SEQ ASSEMBLY STEP INPUTS
 * NETWORK" gives the core's instructions on the scan's other frames (decode and assembly),
 * the step's, and, measured apart right after the step on the same scan, those of its two
 * pure parts: the network's inputs (snake_ctrl_inputs) and the network (snake_net_eval). The
 * rest of the step is the gait (output mapping, slew limit, serpenoid, servo counts).
 */
#include <stdint.h>

#include "pil_clock.h"
#include "semihost.h"
#include "slcan.h"
#include "snake_app.h"
#include "snake_bus.h"
#include "uart.h"

static uint32_t snake_pil_now(void *ctx)
{
    (void)ctx;
    return snake_pil_clock_now();
}

static uint32_t snake_pil_cost(void *ctx, uint32_t begin)
{
    (void)ctx;
    return snake_pil_clock_instructions(begin);
}

typedef struct {
    snake_app_t app;
    snake_slcan_t slcan;
    uint32_t assembly; /* instructions of the core on this scan's frames before its tick */
} snake_pil_t;

static snake_pil_t snake_pil;

static void snake_pil_write(void *ctx, const char *bytes, uint32_t n)
{
    uint32_t k;
    (void)ctx;
    for (k = 0u; k < n; k++) {
        snake_uart_put((uint8_t)bytes[k]);
    }
}

static int snake_pil_send(void *ctx, const snake_frame_t *frame)
{
    snake_slcan_frame_t f;
    uint8_t k;
    (void)ctx;
    f.id = frame->id;
    f.extended = 0u;
    f.len = frame->len;
    for (k = 0u; k < 8u; k++) {
        f.data[k] = frame->data[k];
    }
    return snake_slcan_send(&snake_pil.slcan, &f);
}

static void snake_pil_report(uint32_t seq, uint32_t assembly, uint32_t step, uint32_t inputs, uint32_t network)
{
    const uint32_t values[5] = { seq, assembly, step, inputs, network };
    uint32_t k;
    snake_semihost_write("pil");
    for (k = 0u; k < 5u; k++) {
        snake_semihost_write(" ");
        snake_semihost_write_uint(values[k]);
    }
    snake_semihost_write("\n");
}

static void snake_pil_on_frame(void *ctx, const snake_slcan_frame_t *frame)
{
    snake_pil_t *pil = (snake_pil_t *)ctx;
    snake_frame_t f;
    uint32_t computed = snake_app_faults(&pil->app)->computed;
    uint32_t begin;
    uint8_t k;
    if (frame->extended) {
        snake_app_count_port_fault(&pil->app, SNAKE_PORT_NOT_CLASSIC, 1u); /* not a frame of this bus */
        return;
    }
    f.id = frame->id;
    f.len = frame->len;
    for (k = 0u; k < 8u; k++) {
        f.data[k] = frame->data[k];
    }
    if (f.id == SNAKE_BUS_SIM_TICK_FRAME_ID) {
        (void)snake_app_on_frame(&pil->app, &f); /* sends the replies: not counted */
        if (snake_app_faults(&pil->app)->computed != computed) {
            snake_net_in_t in[SNAKE_NET_INPUTS];
            float out[SNAKE_NET_OUTPUTS];
            uint32_t inputs, network;
            begin = snake_pil_now(0); /* the step's pure parts again, on the scan it computed */
            snake_app_inputs(&pil->app, in);
            inputs = snake_pil_cost(0, begin);
            begin = snake_pil_now(0);
            snake_net_eval(in, out);
            network = snake_pil_cost(0, begin);
            snake_pil_report(snake_app_last_seq(&pil->app), pil->assembly, snake_app_last_cost(&pil->app), inputs, network);
        }
        pil->assembly = 0u;
        return;
    }
    begin = snake_pil_now(0);
    (void)snake_app_on_frame(&pil->app, &f);
    pil->assembly += snake_pil_cost(0, begin);
}

static void snake_pil_on_malformed(void *ctx)
{
    snake_pil_t *pil = (snake_pil_t *)ctx;
    snake_app_count_port_fault(&pil->app, SNAKE_PORT_BAD_LINE, 1u); /* a malformed SLCAN line */
}

/* 1,000 nops in a function of their own: the compiler cannot size an asm block, and inline
 * the nops would push the literals of the reads around them out of the Cortex-M0's reach. */
__attribute__((noinline)) static void snake_pil_nops(void)
{
    __asm__ volatile(".rept 1000\n\tnop\n\t.endr");
}

/* 1,000 nops measured the way a control step is (with their call and return): the image's
 * self-check of its unit. */
static uint32_t snake_pil_calibrate(void)
{
    uint32_t begin = snake_pil_now(0);
    snake_pil_nops();
    return snake_pil_cost(0, begin);
}

int main(void)
{
    static const snake_port_t port = { &snake_pil, snake_pil_send, snake_pil_now, snake_pil_cost };
    static const snake_slcan_io_t io = { &snake_pil, snake_pil_write, snake_pil_on_frame, snake_pil_on_malformed };
    uint8_t byte;
    snake_pil_clock_init();
    snake_uart_init();
    snake_app_init(&snake_pil.app, &port);
    snake_slcan_init(&snake_pil.slcan, &io);
    snake_semihost_write("pil ready: 1000 nops measure ");
    snake_semihost_write_uint(snake_pil_calibrate());
    snake_semihost_write("\n");
    for (;;) {
        if (snake_uart_get(&byte)) {
            snake_slcan_feed(&snake_pil.slcan, byte);
        }
    }
}
