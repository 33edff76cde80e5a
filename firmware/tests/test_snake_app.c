/*
 * Unit tests of the application core through a fake port: `make -C firmware check`.
 *
 * Every test feeds snake_app_on_frame the frames a bus would carry, packed with the
 * generated codec, and checks the replies the port captured against the exported
 * controller called directly on the scan the core should have assembled. No process, no
 * socket: the core alone, compiled with the same warnings as the firmware.
 */
#include <stdio.h>
#include <string.h>

#include "controller.h"
#include "snake_app.h"
#include "snake_bus.h"

#define MAX_SENT 16u

typedef struct {
    snake_frame_t sent[MAX_SENT];
    unsigned count;
    int fail_sends; /* the port reports this many failed sends from now on */
} fake_port_t;

static int fake_send(void *ctx, const snake_frame_t *frame)
{
    fake_port_t *p = (fake_port_t *)ctx;
    if (p->fail_sends > 0) {
        p->fail_sends--;
        return -1;
    }
    if (p->count < MAX_SENT) {
        p->sent[p->count] = *frame;
    }
    p->count++;
    return 0;
}

static uint32_t fake_begin(void *ctx)
{
    (void)ctx;
    return 0u;
}

static uint32_t fake_end(void *ctx, uint32_t begin)
{
    (void)ctx;
    return begin + 1u;
}

#include "check.h"

static fake_port_t port_state;
static const snake_port_t port = { &port_state, fake_send, fake_begin, fake_end };
static snake_app_t app;
static const snake_goal_t goal = { 1200, 4000, -900 };

static void reset(void)
{
    memset(&port_state, 0, sizeof(port_state));
    snake_app_init(&app, &port);
}

static void scan_of(uint16_t ranges[SNAKE_RANGES], unsigned seed)
{
    unsigned i;
    for (i = 0u; i < SNAKE_RANGES; i++) {
        ranges[i] = (uint16_t)(300u + (i * 37u + seed * 101u) % 4500u);
    }
}

static snake_result_t segment(const uint16_t ranges[SNAKE_RANGES], uint8_t k, uint8_t seq)
{
    struct snake_bus_lidar_seg_t m;
    snake_frame_t f;
    m.seg_idx = k;
    m.range0 = ranges[3u * k];
    m.range1 = ranges[3u * k + 1u];
    m.range2 = ranges[3u * k + 2u];
    m.scan_seq = seq;
    f.id = SNAKE_BUS_LIDAR_SEG_FRAME_ID;
    f.len = (uint8_t)snake_bus_lidar_seg_pack(f.data, &m, sizeof(f.data));
    return snake_app_on_frame(&app, &f);
}

static void heading_goal(int16_t heading, uint8_t seq)
{
    struct snake_bus_body_heading_t h;
    struct snake_bus_goal_vector_t g;
    snake_frame_t f;
    h.heading = heading;
    h.scan_seq = seq;
    f.id = SNAKE_BUS_BODY_HEADING_FRAME_ID;
    f.len = (uint8_t)snake_bus_body_heading_pack(f.data, &h, sizeof(f.data));
    (void)snake_app_on_frame(&app, &f);
    g.bearing = goal.bearing;
    g.distance = goal.distance_mm;
    g.head_yaw = goal.head_yaw;
    g.scan_seq = seq;
    f.id = SNAKE_BUS_GOAL_VECTOR_FRAME_ID;
    f.len = (uint8_t)snake_bus_goal_vector_pack(f.data, &g, sizeof(f.data));
    (void)snake_app_on_frame(&app, &f);
}

static snake_result_t tick(uint8_t seq, int first)
{
    struct snake_bus_sim_tick_t t;
    snake_frame_t f;
    t.sim_time_us = 0u;
    t.scan_seq = seq;
    t.flags = first ? SNAKE_BUS_SIM_TICK_FLAGS_EPISODE_START_CHOICE : SNAKE_BUS_SIM_TICK_FLAGS_NONE_CHOICE;
    f.id = SNAKE_BUS_SIM_TICK_FRAME_ID;
    f.len = (uint8_t)snake_bus_sim_tick_pack(f.data, &t, sizeof(f.data));
    port_state.count = 0u;
    return snake_app_on_frame(&app, &f);
}

static void full_scan(const uint16_t ranges[SNAKE_RANGES], uint8_t seq)
{
    uint8_t k;
    for (k = 0u; k < SNAKE_APP_SEGMENTS; k++) {
        (void)segment(ranges, k, seq);
    }
    heading_goal(0, seq);
}

/* The servo commands the core sent for the last tick, and its status. */
static void sent_commands(int16_t cmd[SNAKE_JOINTS], struct snake_bus_ctrl_status_t *status)
{
    struct snake_bus_servo_cmd_a_t a;
    struct snake_bus_servo_cmd_b_t b;
    CHECK(port_state.count == 3u);
    CHECK(port_state.sent[0].id == SNAKE_BUS_SERVO_CMD_A_FRAME_ID && port_state.sent[1].id == SNAKE_BUS_SERVO_CMD_B_FRAME_ID);
    (void)snake_bus_servo_cmd_a_unpack(&a, port_state.sent[0].data, port_state.sent[0].len);
    (void)snake_bus_servo_cmd_b_unpack(&b, port_state.sent[1].data, port_state.sent[1].len);
    (void)snake_bus_ctrl_status_unpack(status, port_state.sent[2].data, port_state.sent[2].len);
    cmd[0] = a.joint0; cmd[1] = a.joint1; cmd[2] = a.joint2; cmd[3] = a.joint3;
    cmd[4] = b.joint4; cmd[5] = b.joint5; cmd[6] = b.joint6; cmd[7] = b.joint7;
}

/* The exported controller on ``ranges`` after the steps before: what the core must send. */
static void expected(snake_ctrl_t *ctrl, const uint16_t ranges[SNAKE_RANGES], int16_t cmd[SNAKE_JOINTS])
{
    snake_ctrl_step(ctrl, ranges, 0, &goal, cmd);
}

static int same(const int16_t a[SNAKE_JOINTS], const int16_t b[SNAKE_JOINTS])
{
    return memcmp(a, b, sizeof(int16_t) * SNAKE_JOINTS) == 0;
}

static void test_in_order(void)
{
    uint16_t r[SNAKE_RANGES];
    int16_t got[SNAKE_JOINTS], want[SNAKE_JOINTS];
    struct snake_bus_ctrl_status_t st;
    snake_ctrl_t ref;
    uint8_t seq;
    reset();
    snake_ctrl_init(&ref);
    for (seq = 0u; seq < 20u; seq++) {
        scan_of(r, seq);
        full_scan(r, seq);
        CHECK(tick(seq, seq == 0u) == SNAKE_OK);
        sent_commands(got, &st);
        expected(&ref, r, want);
        CHECK(same(got, want));
        CHECK(st.scan_seq == seq && st.state == SNAKE_STATE_RUNNING && st.scan_faults == 0u && st.frame_faults == 0u);
    }
}

/* A segment of the scan before, arriving inside this one: ignored and counted, the scan
 * being assembled keeps its own ranges (it used to be dropped and refilled from stale ones). */
static void test_late_segment_of_the_last_scan(void)
{
    uint16_t r0[SNAKE_RANGES], r1[SNAKE_RANGES];
    int16_t got[SNAKE_JOINTS], want[SNAKE_JOINTS];
    struct snake_bus_ctrl_status_t st;
    snake_ctrl_t ref;
    uint8_t k;
    reset();
    snake_ctrl_init(&ref);
    scan_of(r0, 1u);
    scan_of(r1, 2u);
    full_scan(r0, 0u);
    (void)tick(0u, 1);
    expected(&ref, r0, want);
    for (k = 0u; k < SNAKE_APP_SEGMENTS; k++) {
        (void)segment(r1, k, 1u);
        if (k == 19u) {
            CHECK(segment(r0, 7u, 0u) == SNAKE_ERR_STALE_FRAME); /* late, of scan 0 */
        }
    }
    CHECK(segment(r0, 30u, 255u) == SNAKE_ERR_STALE_FRAME); /* two scans behind: late too */
    heading_goal(0, 1u);
    CHECK(tick(1u, 0) == SNAKE_OK);
    sent_commands(got, &st);
    expected(&ref, r1, want);
    CHECK(same(got, want));
    CHECK(st.frame_faults == 2u && st.scan_faults == 0u && st.state == SNAKE_STATE_RUNNING);
    CHECK(segment(r1, 3u, 1u) == SNAKE_ERR_STALE_FRAME); /* a straggler of the computed scan */
}

static void test_duplicates_and_bad_lengths(void)
{
    uint16_t r[SNAKE_RANGES];
    int16_t got[SNAKE_JOINTS], want[SNAKE_JOINTS];
    struct snake_bus_ctrl_status_t st;
    snake_ctrl_t ref;
    snake_frame_t bad;
    uint16_t other[SNAKE_RANGES];
    reset();
    snake_ctrl_init(&ref);
    scan_of(r, 3u);
    scan_of(other, 4u);
    (void)segment(r, 5u, 0u);
    CHECK(segment(other, 5u, 0u) == SNAKE_ERR_DUPLICATE); /* the first one is kept */
    memset(&bad, 0, sizeof(bad));
    bad.id = SNAKE_BUS_GOAL_VECTOR_FRAME_ID;
    bad.len = 3u;
    CHECK(snake_app_on_frame(&app, &bad) == SNAKE_ERR_LENGTH);
    bad.id = SNAKE_BUS_LIDAR_SEG_FRAME_ID;
    bad.len = 7u;
    CHECK(snake_app_on_frame(&app, &bad) == SNAKE_ERR_LENGTH);
    bad.id = 0x333u;
    CHECK(snake_app_on_frame(&app, &bad) == SNAKE_ERR_UNKNOWN_ID);
    full_scan(r, 0u); /* segment 5 again: a second duplicate */
    CHECK(tick(0u, 1) == SNAKE_OK);
    sent_commands(got, &st);
    expected(&ref, r, want);
    CHECK(same(got, want));
    CHECK(st.frame_faults == 5u);
}

/* Lost segments come from the two scans before; a lost GOAL_VECTOR or one older holds. */
static void test_lost_frames(void)
{
    uint16_t r0[SNAKE_RANGES], r1[SNAKE_RANGES], seen[SNAKE_RANGES];
    int16_t got[SNAKE_JOINTS], want[SNAKE_JOINTS], held[SNAKE_JOINTS];
    struct snake_bus_ctrl_status_t st;
    snake_ctrl_t ref;
    uint8_t k;
    reset();
    snake_ctrl_init(&ref);
    scan_of(r0, 5u);
    scan_of(r1, 6u);
    full_scan(r0, 0u);
    (void)tick(0u, 1);
    expected(&ref, r0, want);
    for (k = 0u; k < SNAKE_APP_SEGMENTS; k++) {
        if (k != 11u) {
            (void)segment(r1, k, 1u);
        }
    }
    heading_goal(0, 1u);
    CHECK(tick(1u, 0) == SNAKE_OK);
    sent_commands(got, &st);
    memcpy(seen, r1, sizeof(seen));
    seen[33] = r0[33];
    seen[34] = r0[34];
    seen[35] = r0[35];
    expected(&ref, seen, want);
    CHECK(same(got, want) && st.scan_faults == 1u && st.state == SNAKE_STATE_RUNNING);
    memcpy(held, got, sizeof(held));
    for (k = 0u; k < SNAKE_APP_SEGMENTS; k++) {
        (void)segment(r1, k, 2u);
    }
    CHECK(tick(2u, 0) == SNAKE_ERR_INCOMPLETE_SCAN); /* no heading, no goal */
    sent_commands(got, &st);
    CHECK(same(got, held) && st.state == SNAKE_STATE_HOLDING && st.holds == 1u);
#if SNAKE_NEEDS_GOAL
    for (k = 0u; k < SNAKE_APP_SEGMENTS; k++) {
        (void)segment(r1, k, 3u);
    }
    {
        struct snake_bus_body_heading_t h = { 0, 3u };
        snake_frame_t f;
        f.id = SNAKE_BUS_BODY_HEADING_FRAME_ID;
        f.len = (uint8_t)snake_bus_body_heading_pack(f.data, &h, sizeof(f.data));
        (void)snake_app_on_frame(&app, &f);
    }
    CHECK(tick(3u, 0) == SNAKE_ERR_INCOMPLETE_SCAN); /* the heading came, the goal vector did not */
    sent_commands(got, &st);
    CHECK(st.state == SNAKE_STATE_SAFE_STOP && st.safe_stops == 1u);
#endif
}

/* A tick that comes after the next scan has begun (a scan late past the deadline): stale,
 * the last command held; the next scan is computed as usual. */
static void test_late_tick(void)
{
    uint16_t r0[SNAKE_RANGES], r1[SNAKE_RANGES];
    int16_t got[SNAKE_JOINTS], first[SNAKE_JOINTS], want[SNAKE_JOINTS];
    struct snake_bus_ctrl_status_t st;
    snake_ctrl_t ref;
    uint8_t k;
    reset();
    snake_ctrl_init(&ref);
    scan_of(r0, 7u);
    scan_of(r1, 8u);
    full_scan(r0, 0u);
    (void)tick(0u, 1);
    sent_commands(first, &st);
    expected(&ref, r0, want);
    full_scan(r0, 1u);           /* scan 1, whose tick is late ... */
    for (k = 0u; k < SNAKE_APP_SEGMENTS; k++) {
        (void)segment(r1, k, 2u); /* ... arrives after scan 2's segments */
    }
    CHECK(tick(1u, 0) == SNAKE_ERR_STALE_TICK);
    sent_commands(got, &st);
    CHECK(same(got, first) && st.scan_seq == 1u && st.state == SNAKE_STATE_HOLDING && st.scan_faults == 1u);
    heading_goal(0, 2u);
    CHECK(tick(2u, 0) == SNAKE_OK);
    sent_commands(got, &st);
    expected(&ref, r1, want);
    CHECK(same(got, want) && st.state == SNAKE_STATE_RUNNING && st.scan_faults == 1u); /* the late scan, once */
}

static void test_failed_sends_are_counted(void)
{
    uint16_t r[SNAKE_RANGES];
    reset();
    scan_of(r, 9u);
    full_scan(r, 0u);
    port_state.fail_sends = 2;
    port_state.count = 0u;
    (void)tick(0u, 1);
    CHECK(snake_app_faults(&app)->tx_failures == 2u);
}

/* ESTOP: a straight body at once and latched; ticks after it keep it straight. */
static void test_estop_is_latched(void)
{
    uint16_t r[SNAKE_RANGES];
    struct snake_bus_ctrl_status_t st;
    int16_t got[SNAKE_JOINTS];
    static const int16_t straight[SNAKE_JOINTS] = { 0 };
    snake_frame_t f = { SNAKE_BUS_ESTOP_FRAME_ID, SNAKE_BUS_ESTOP_LENGTH, { 0 } };
    reset();
    scan_of(r, 4u);
    full_scan(r, 0u);
    CHECK(tick(0u, 1) == SNAKE_OK);
    port_state.count = 0u;
    CHECK(snake_app_on_frame(&app, &f) == SNAKE_ERR_ESTOP);
    sent_commands(got, &st);
    CHECK(same(got, straight) && st.state == SNAKE_STATE_ESTOP && snake_app_faults(&app)->estops == 1u);
    full_scan(r, 1u);
    CHECK(tick(1u, 0) == SNAKE_ERR_ESTOP);
    sent_commands(got, &st);
    CHECK(same(got, straight) && st.state == SNAKE_STATE_ESTOP);
    CHECK(snake_app_faults(&app)->unknown_id == 0u);
}

/* What the port finds wrong before a frame reaches the core has counters of its own, which
 * the core counts as frame faults; none of them is a bad length. */
static void test_port_faults_have_their_own_counters(void)
{
    uint16_t r[SNAKE_RANGES];
    struct snake_bus_ctrl_status_t st;
    int16_t got[SNAKE_JOINTS];
    const snake_faults_t *faults;
    reset();
    snake_app_count_port_fault(&app, SNAKE_PORT_NOT_CLASSIC, 2u);
    snake_app_count_port_fault(&app, SNAKE_PORT_BAD_RECORD, 1u);
    snake_app_count_port_fault(&app, SNAKE_PORT_BAD_LINE, 3u);
    snake_app_count_port_fault(&app, SNAKE_PORT_TX_FAILURE, 4u);
    faults = snake_app_faults(&app);
    CHECK(faults->not_classic == 2u && faults->bad_record == 1u && faults->bad_line == 3u);
    CHECK(faults->tx_failures == 4u && faults->bad_length == 0u);
    scan_of(r, 5u);
    full_scan(r, 0u);
    CHECK(tick(0u, 1) == SNAKE_OK);
    sent_commands(got, &st);
    CHECK(st.frame_faults == 6u);
    CHECK(snake_app_last_seq(&app) == 0u && snake_app_last_cost(&app) == 1u);
}

/* The inputs of the step just computed, for a port that measures the step's parts. */
static void test_inputs_of_the_last_step(void)
{
    uint16_t r[SNAKE_RANGES];
    float got[SNAKE_NET_INPUTS], want[SNAKE_NET_INPUTS];
    reset();
    scan_of(r, 6u);
    full_scan(r, 0u);
    CHECK(tick(0u, 1) == SNAKE_OK);
    snake_app_inputs(&app, got);
    snake_ctrl_inputs(r, &goal, want);
    CHECK(memcmp(got, want, sizeof(got)) == 0);
}

int main(void)
{
    test_in_order();
    test_late_segment_of_the_last_scan();
    test_duplicates_and_bad_lengths();
    test_lost_frames();
    test_late_tick();
    test_failed_sends_are_counted();
    test_estop_is_latched();
    test_port_faults_have_their_own_counters();
    test_inputs_of_the_last_step();
    printf("snake_app core: %s (%d failed checks)\n", failures ? "FAILED" : "all passed", failures);
    return failures ? 1 : 0;
}
