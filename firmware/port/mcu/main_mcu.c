/*
 * The target's main under QEMU: the parity vectors of the exported twin, bit for bit, then
 * the marked regions that `snake-bench mcu` counts instructions in (QEMU -singlestep log).
 * Exit code: 0 when every vector matches, else the number of mismatching steps.
 */
#include <stdint.h>

#include "controller.h"
#include "semihost.h"
#include "snake_app.h"
#include "snake_bus.h"
#include "vectors.h"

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

static int snake_discard(void *ctx, const snake_frame_t *frame)
{
    (void)ctx;
    (void)frame;
    return 0;
}

#define SNAKE_SCAN_FRAMES (SNAKE_APP_SEGMENTS + 3u) /* segments, heading, goal, tick */

static void snake_frame(snake_frame_t *f, uint32_t id, int len)
{
    f->id = id;
    f->len = len < 0 ? 0u : (uint8_t)len; /* a failed pack sends an empty frame: counted as a bad length */
}

/* One scan of vector ``vi`` as the bus carries it, packed with the generated codec; its tick
 * carries ``flags`` (SIM_TICK's EPISODE_START on an episode's first scan). */
static void snake_scan_frames(snake_frame_t frames[SNAKE_SCAN_FRAMES], const snake_vector_in_t *vi, uint8_t seq,
                              uint8_t flags)
{
    struct snake_bus_lidar_seg_t seg;
    struct snake_bus_body_heading_t heading;
    struct snake_bus_goal_vector_t goal;
    struct snake_bus_sim_tick_t tick;
    uint8_t k;
    for (k = 0u; k < SNAKE_APP_SEGMENTS; k++) {
        seg.seg_idx = k;
        seg.range0 = vi->ranges[SNAKE_APP_RANGES_PER_SEGMENT * k];
        seg.range1 = vi->ranges[SNAKE_APP_RANGES_PER_SEGMENT * k + 1u];
        seg.range2 = vi->ranges[SNAKE_APP_RANGES_PER_SEGMENT * k + 2u];
        seg.scan_seq = seq;
        snake_frame(&frames[k], SNAKE_BUS_LIDAR_SEG_FRAME_ID,
                    snake_bus_lidar_seg_pack(frames[k].data, &seg, sizeof(frames[k].data)));
    }
    heading.heading = vi->heading;
    heading.scan_seq = seq;
    snake_frame(&frames[k], SNAKE_BUS_BODY_HEADING_FRAME_ID,
                snake_bus_body_heading_pack(frames[k].data, &heading, sizeof(frames[k].data)));
    k++;
    goal.bearing = vi->goal.bearing;
    goal.distance = vi->goal.distance_mm;
    goal.head_yaw = vi->goal.head_yaw;
    goal.scan_seq = seq;
    snake_frame(&frames[k], SNAKE_BUS_GOAL_VECTOR_FRAME_ID,
                snake_bus_goal_vector_pack(frames[k].data, &goal, sizeof(frames[k].data)));
    k++;
    tick.sim_time_us = 0u;
    tick.scan_seq = seq;
    tick.flags = flags;
    snake_frame(&frames[k], SNAKE_BUS_SIM_TICK_FRAME_ID, snake_bus_sim_tick_pack(frames[k].data, &tick, sizeof(frames[k].data)));
}

int main(void)
{
    static snake_ctrl_t ctrl;
    static snake_app_t app;
    snake_port_t port = { 0, snake_discard, snake_no_cost, snake_no_cost_end };
    static snake_frame_t frames[SNAKE_SCAN_FRAMES];
    snake_net_in_t in[SNAKE_NET_INPUTS];
    float out[SNAKE_NET_OUTPUTS];
    int16_t servo[SNAKE_JOINTS];
    uint32_t j, step, bad = 0u;
    snake_ctrl_init(&ctrl);
#ifndef SNAKE_MEASURE_ONLY
    for (step = 0u; step < SNAKE_VECTOR_STEPS; step++) {
        const snake_vector_in_t *vi = &snake_vector_in[step];
        const snake_vector_out_t *vo = &snake_vector_out[step];
        uint32_t ok = 1u;
        snake_ctrl_inputs(vi->ranges, &vi->goal, in);
        snake_net_eval(in, out);
        snake_ctrl_step(&ctrl, vi->ranges, vi->heading, &vi->goal, servo);
        for (j = 0u; j < SNAKE_NET_OUTPUTS; j++) {
            ok &= snake_float_same(out[j], vo->out_bits[j]);
        }
        for (j = 0u; j < SNAKE_JOINTS; j++) {
            ok &= (uint32_t)(servo[j] == vo->servo[j]);
        }
        bad += 1u - ok;
    }
    snake_semihost_write("parity: ");
    snake_semihost_write_uint(SNAKE_VECTOR_STEPS - bad);
    snake_semihost_write(" of ");
    snake_semihost_write_uint(SNAKE_VECTOR_STEPS);
    snake_semihost_write(" steps bit-exact\n");
#endif

    /* Marked regions for instruction counting: 0 empty, 1 the network, 2 one controller step,
     * 3 one whole scan through the core (40 LIDAR_SEG, BODY_HEADING, GOAL_VECTOR, SIM_TICK:
     * decode, assemble, step, pack and send the three replies), 4 and up below. */
    snake_ctrl_inputs(snake_vector_in[2].ranges, &snake_vector_in[2].goal, in);
    snake_mark(0u); /* region 0: nothing, the markers' own cost */
    snake_mark(0u);
    snake_mark(1u);
    snake_net_eval(in, out);
    snake_mark(1u);
    snake_mark(2u);
    snake_ctrl_step(&ctrl, snake_vector_in[2].ranges, snake_vector_in[2].heading, &snake_vector_in[2].goal, servo);
    snake_mark(2u);
    snake_app_init(&app, &port);
    snake_scan_frames(frames, &snake_vector_in[2], 7u, SNAKE_BUS_SIM_TICK_FLAGS_EPISODE_START_CHOICE);
    snake_mark(3u);
    for (j = 0u; j < SNAKE_SCAN_FRAMES; j++) {
        (void)snake_app_on_frame(&app, &frames[j]);
    }
    snake_mark(3u);
    snake_semihost_write_uint(snake_app_faults(&app)->computed);
    snake_semihost_write(" scan computed through the core\n");

    /* Regions 4 and up: every vector's scan in turn through one core, as an episode would
     * send them (the scan's cost varies with its data, most under soft float): the most of
     * them is the image's worst scan. */
    snake_app_init(&app, &port);
    for (step = 0u; step < SNAKE_VECTOR_STEPS; step++) {
        snake_scan_frames(frames, &snake_vector_in[step], (uint8_t)step,
                          step == 0u ? SNAKE_BUS_SIM_TICK_FLAGS_EPISODE_START_CHOICE : SNAKE_BUS_SIM_TICK_FLAGS_NONE_CHOICE);
        snake_mark(4u);
        for (j = 0u; j < SNAKE_SCAN_FRAMES; j++) {
            (void)snake_app_on_frame(&app, &frames[j]);
        }
        snake_mark(4u);
    }
    snake_semihost_write_uint(snake_app_faults(&app)->computed);
    snake_semihost_write(" scans computed in turn\n");
    return (int)bad;
}
