/*
 * The target's main under QEMU: the parity vectors of the exported twin, bit for bit, then
 * the marked regions that `snake-bench mcu` counts instructions in (QEMU -singlestep log).
 * Exit code: 0 when every vector matches, else the number of mismatching steps.
 */
#include <stdint.h>

#include "controller.h"
#include "semihost.h"
#include "snake_app.h"
#include "vectors.h"

/* An empty, never-inlined function: its address in the instruction log marks region edges. */
__attribute__((noinline)) void snake_mark(uint32_t region)
{
    __asm__ volatile("" : : "r"(region) : "memory");
}

static uint32_t snake_bits(float f)
{
    union {
        float f;
        uint32_t u;
    } b;
    b.f = f;
    return b.u;
}

static void snake_write_uint(uint32_t v)
{
    char buf[12];
    int i = 11;
    buf[i] = '\0';
    do {
        buf[--i] = (char)('0' + (char)(v % 10u));
        v /= 10u;
    } while (v != 0u && i > 0);
    snake_semihost_write(&buf[i]);
}

static uint32_t snake_no_cost(void *ctx)
{
    (void)ctx;
    return 0u;
}

static uint32_t snake_no_cost_end(void *ctx, uint32_t begin)
{
    (void)ctx;
    return begin;
}

static void snake_discard(void *ctx, const snake_frame_t *frame)
{
    (void)ctx;
    (void)frame;
}

int main(void)
{
    static snake_ctrl_t ctrl;
    static snake_app_t app;
    snake_port_t port = { 0, snake_discard, snake_no_cost, snake_no_cost_end };
    static snake_frame_t frames[42];
    float in[SNAKE_NET_INPUTS];
    float out[SNAKE_NET_OUTPUTS];
    int16_t servo[SNAKE_JOINTS];
    uint32_t step, j, bad = 0u;
    snake_ctrl_init(&ctrl);
#ifndef SNAKE_MEASURE_ONLY
    for (step = 0u; step < SNAKE_VECTOR_STEPS; step++) {
        const snake_vector_in_t *vi = &snake_vector_in[step];
        const snake_vector_out_t *vo = &snake_vector_out[step];
        uint32_t ok = 1u;
        snake_ctrl_inputs(vi->ranges, in);
        snake_net_eval(in, out);
        snake_ctrl_step(&ctrl, vi->ranges, vi->heading, servo);
        for (j = 0u; j < SNAKE_NET_OUTPUTS; j++) {
            ok &= (uint32_t)(snake_bits(out[j]) == vo->out_bits[j]);
        }
        for (j = 0u; j < SNAKE_JOINTS; j++) {
            ok &= (uint32_t)(servo[j] == vo->servo[j]);
        }
        bad += 1u - ok;
    }
    snake_semihost_write("parity: ");
    snake_write_uint(SNAKE_VECTOR_STEPS - bad);
    snake_semihost_write(" of ");
    snake_write_uint(SNAKE_VECTOR_STEPS);
    snake_semihost_write(" steps bit-exact\n");
#else
    (void)step;
    (void)j;
    (void)snake_bits;
    (void)snake_write_uint;
#endif

    /* Marked regions for instruction counting: 0 empty, 1 the network, 2 one controller step,
     * 3 one whole scan through the core (40 LIDAR_SEG, BODY_HEADING, SIM_TICK: decode,
     * assemble, step, pack and send the three replies). */
    snake_ctrl_inputs(snake_vector_in[2].ranges, in);
    snake_mark(0u); /* region 0: nothing, the markers' own cost */
    snake_mark(0u);
    snake_mark(1u);
    snake_net_eval(in, out);
    snake_mark(1u);
    snake_mark(2u);
    snake_ctrl_step(&ctrl, snake_vector_in[2].ranges, snake_vector_in[2].heading, servo);
    snake_mark(2u);
    snake_app_init(&app, &port);
    for (j = 0u; j < 42u; j++) {
        snake_frame_t *f = &frames[j];
        f->id = j < 40u ? 0x200u : (j == 40u ? 0x090u : 0x080u);
        f->len = j < 40u ? 8u : (j == 40u ? 3u : 6u);
        f->data[0] = (uint8_t)(j < 40u ? j : 0u); /* segment index; heading low byte; time */
        f->data[1] = 0x10u;
        f->data[2] = j == 40u ? 7u : 0x20u;       /* the heading's scan_seq is 7 */
        f->data[3] = 0u;
        f->data[4] = j == 41u ? 7u : 0x30u;       /* the tick's scan_seq is 7 */
        f->data[5] = j == 41u ? 1u : 0u;          /* first tick of an episode */
        f->data[6] = 0u;
        f->data[7] = 7u;                          /* the segments' scan_seq */
    }
    snake_mark(3u);
    for (j = 0u; j < 42u; j++) {
        (void)snake_app_on_frame(&app, &frames[j]);
    }
    snake_mark(3u);
    snake_write_uint(app.faults.computed);
    snake_semihost_write(" scan computed through the core\n");
    return (int)bad;
}
