#include "snake_app.h"

#define SNAKE_ALL_SEGMENTS (~(uint64_t)0 >> (64u - SNAKE_APP_SEGMENTS)) /* 1 to 64 segments */

static const char *const snake_result_names[SNAKE_RESULT_COUNT] = {
    [SNAKE_OK] = "ok",
    [SNAKE_ERR_UNKNOWN_ID] = "unknown identifier",
    [SNAKE_ERR_LENGTH] = "wrong length",
    [SNAKE_ERR_RANGE] = "value out of range",
    [SNAKE_ERR_DUPLICATE] = "duplicate segment",
    [SNAKE_ERR_STALE_FRAME] = "frame of another scan",
    [SNAKE_ERR_INCOMPLETE_SCAN] = "tick for an incomplete scan",
    [SNAKE_ERR_STALE_TICK] = "tick for a stale scan",
    [SNAKE_ERR_ESTOP] = "emergency stop",
};

const char *snake_result_name(snake_result_t result)
{
    return (unsigned)result < (unsigned)SNAKE_RESULT_COUNT ? snake_result_names[result] : "?";
}

/* CTRL_STATUS carries the low 8 bits of each 32-bit counter: rolling, so a receiver that
 * adds up the differences modulo 256 (at most one fault a tick) keeps the exact totals. */
static uint8_t snake_low8(uint32_t v)
{
    return (uint8_t)(v & 0xFFu);
}

void snake_app_init(snake_app_t *app, const snake_port_t *port)
{
    uint16_t i;
    uint8_t *bytes = (uint8_t *)app;
    for (i = 0u; i < (uint16_t)sizeof(*app); i++) {
        bytes[i] = 0u;
    }
    app->port = port;
    snake_ctrl_init(&app->ctrl);
    app->state = (uint8_t)SNAKE_STATE_RUNNING;
}

/* Send ``len`` bytes (a pack function's result: negative when it failed) as frame ``id``. */
static void snake_send(snake_app_t *app, uint32_t id, const uint8_t *data, int len)
{
    snake_frame_t f;
    uint8_t i;
    if (len < 0 || len > 8) {
        app->faults.tx_failures++;
        return;
    }
    f.id = id;
    f.len = (uint8_t)len;
    for (i = 0u; i < 8u; i++) {
        f.data[i] = i < f.len ? data[i] : 0u;
    }
    if (app->port->send(app->port->ctx, &f) != 0) {
        app->faults.tx_failures++;
    }
}

/* SERVO_CMD_A, SERVO_CMD_B, then CTRL_STATUS for scan ``seq``. */
static void snake_send_commands(snake_app_t *app, const int16_t cmd[SNAKE_JOINTS], uint8_t seq)
{
    struct snake_bus_servo_cmd_a_t a;
    struct snake_bus_servo_cmd_b_t b;
    struct snake_bus_ctrl_status_t s;
    const snake_faults_t *f = &app->faults;
    uint8_t buf[8];
    a.joint0 = cmd[0];
    a.joint1 = cmd[1];
    a.joint2 = cmd[2];
    a.joint3 = cmd[3];
    b.joint4 = cmd[4];
    b.joint5 = cmd[5];
    b.joint6 = cmd[6];
    b.joint7 = cmd[7];
    snake_send(app, SNAKE_BUS_SERVO_CMD_A_FRAME_ID, buf, snake_bus_servo_cmd_a_pack(buf, &a, sizeof(buf)));
    snake_send(app, SNAKE_BUS_SERVO_CMD_B_FRAME_ID, buf, snake_bus_servo_cmd_b_pack(buf, &b, sizeof(buf)));
    s.scan_seq = seq;
    s.state = app->state;
    s.compute_cost = app->last_cost > 65535u ? (uint16_t)65535u : (uint16_t)app->last_cost;
    s.scan_faults = snake_low8(f->incomplete_tick + f->stale_tick + f->skipped_scans);
    s.frame_faults = snake_low8(f->unknown_id + f->bad_length + f->bad_value + f->duplicate_segment + f->stale_frame
                                + f->not_classic + f->bad_record + f->bad_line);
    s.holds = snake_low8(f->holds);
    s.safe_stops = snake_low8(f->safe_stops);
    snake_send(app, SNAKE_BUS_CTRL_STATUS_FRAME_ID, buf, snake_bus_ctrl_status_pack(buf, &s, sizeof(buf)));
}

static const int16_t snake_straight[SNAKE_JOINTS] = { 0 };

/* A new scan opens (an unfinished one is abandoned); the segments of the last ones are remembered. */
static void snake_open_scan(snake_app_t *app, uint8_t seq)
{
    uint8_t k;
    for (k = (uint8_t)(SNAKE_APP_MAX_SEGMENT_AGE - 1u); k > 0u; k--) {
        app->had[k] = app->had[k - 1u];
    }
    app->had[0] = app->have;
    app->open = 1u;
    app->seen_any = 1u;
    app->seq = seq;
    app->have = 0u;
    app->heading_ok = 0u;
    app->goal_ok = 0u;
}

typedef enum { SNAKE_SEQ_OPEN, SNAKE_SEQ_NEW, SNAKE_SEQ_LATE } snake_seq_t;

/* Where a frame of scan ``seq`` belongs: the scan being assembled, a new scan, or an earlier
 * scan (a late frame: up to SNAKE_APP_LATE_WINDOW behind the newest scan opened, or that
 * scan itself once it is closed). A bigger jump back is a restarted sequence: a new scan. */
static snake_seq_t snake_classify(const snake_app_t *app, uint8_t seq)
{
    uint8_t behind;
    if (!app->seen_any) {
        return SNAKE_SEQ_NEW;
    }
    behind = (uint8_t)(app->seq - seq);
    if (behind == 0u) {
        return app->open ? SNAKE_SEQ_OPEN : SNAKE_SEQ_LATE;
    }
    return behind <= SNAKE_APP_LATE_WINDOW ? SNAKE_SEQ_LATE : SNAKE_SEQ_NEW;
}

/* Whether every segment missing from the open scan came in one of the MAX_SEGMENT_AGE scans
 * before it: ``ranges`` still holds those, the newest of each. */
static int snake_scan_fillable(const snake_app_t *app)
{
    uint64_t seen = app->have;
    uint8_t k;
    for (k = 0u; k < SNAKE_APP_MAX_SEGMENT_AGE; k++) {
        seen |= app->had[k];
    }
    return seen == SNAKE_ALL_SEGMENTS;
}

static snake_result_t snake_on_segment(snake_app_t *app, const uint8_t *data)
{
    struct snake_bus_lidar_seg_t m;
    uint64_t bit;
    uint16_t base;
    (void)snake_bus_lidar_seg_unpack(&m, data, SNAKE_BUS_LIDAR_SEG_LENGTH);
    if (m.seg_idx >= SNAKE_APP_SEGMENTS) {
        app->faults.bad_value++;
        return SNAKE_ERR_RANGE;
    }
    switch (snake_classify(app, m.scan_seq)) {
    case SNAKE_SEQ_LATE:
        app->faults.stale_frame++; /* never written into the scan being assembled */
        return SNAKE_ERR_STALE_FRAME;
    case SNAKE_SEQ_NEW:
        snake_open_scan(app, m.scan_seq);
        break;
    default:
        break;
    }
    bit = ((uint64_t)1) << m.seg_idx;
    if ((app->have & bit) != 0u) {
        app->faults.duplicate_segment++;
        return SNAKE_ERR_DUPLICATE;
    }
    base = (uint16_t)(m.seg_idx * SNAKE_APP_RANGES_PER_SEGMENT);
    app->ranges[base] = m.range0;
    app->ranges[base + 1u] = m.range1;
    app->ranges[base + 2u] = m.range2;
    app->have |= bit;
    return SNAKE_OK;
}

static snake_result_t snake_on_heading(snake_app_t *app, const uint8_t *data)
{
    struct snake_bus_body_heading_t m;
    (void)snake_bus_body_heading_unpack(&m, data, SNAKE_BUS_BODY_HEADING_LENGTH);
    if (snake_classify(app, m.scan_seq) != SNAKE_SEQ_OPEN) {
        app->faults.stale_frame++;
        return SNAKE_ERR_STALE_FRAME;
    }
    app->heading = m.heading;
    app->heading_ok = 1u;
    return SNAKE_OK;
}

static snake_result_t snake_on_goal(snake_app_t *app, const uint8_t *data)
{
    struct snake_bus_goal_vector_t m;
    (void)snake_bus_goal_vector_unpack(&m, data, SNAKE_BUS_GOAL_VECTOR_LENGTH);
    if (snake_classify(app, m.scan_seq) != SNAKE_SEQ_OPEN) {
        app->faults.stale_frame++;
        return SNAKE_ERR_STALE_FRAME;
    }
    app->goal.bearing = m.bearing;
    app->goal.distance_mm = m.distance;
    app->goal.head_yaw = m.head_yaw;
    app->goal_ok = 1u;
    return SNAKE_OK;
}

/* A tick that cannot be computed: hold the last command, then stop straight. */
static void snake_fault_tick(snake_app_t *app, uint8_t seq)
{
    app->last_seq = seq;  /* counted here: the next scan is not a skip as well */
    if (app->bad_ticks < 255u) {
        app->bad_ticks++;
    }
    if (app->bad_ticks <= SNAKE_APP_HOLD_TICKS && app->state != (uint8_t)SNAKE_STATE_SAFE_STOP) {
        app->state = (uint8_t)SNAKE_STATE_HOLDING;
        app->faults.holds++;
        snake_send_commands(app, app->last_cmd, seq);
    } else {
        if (app->state != (uint8_t)SNAKE_STATE_SAFE_STOP) {
            app->faults.safe_stops++;
        }
        app->state = (uint8_t)SNAKE_STATE_SAFE_STOP;
        snake_send_commands(app, snake_straight, seq);
    }
}

static snake_result_t snake_on_tick(snake_app_t *app, const uint8_t *data)
{
    struct snake_bus_sim_tick_t m;
    uint32_t begin;
    uint8_t i;
    (void)snake_bus_sim_tick_unpack(&m, data, SNAKE_BUS_SIM_TICK_LENGTH);
    app->faults.ticks++;
    if ((m.flags & SNAKE_BUS_SIM_TICK_FLAGS_EPISODE_START_CHOICE) != 0u) {
        snake_ctrl_init(&app->ctrl);
        app->computed_any = 0u;
        app->bad_ticks = 0u;
        for (i = 0u; i < SNAKE_JOINTS; i++) {
            app->last_cmd[i] = 0;
        }
        for (i = 0u; i < SNAKE_APP_MAX_SEGMENT_AGE; i++) {
            app->had[i] = 0u;  /* the ranges before belong to the last episode */
        }
        if (app->state != (uint8_t)SNAKE_STATE_ESTOP) {
            app->state = (uint8_t)SNAKE_STATE_RUNNING;
        }
    }
    if (app->state == (uint8_t)SNAKE_STATE_ESTOP) {
        snake_send_commands(app, snake_straight, m.scan_seq);
        return SNAKE_ERR_ESTOP;
    }
    if (!app->open || m.scan_seq != app->seq) {
        app->faults.stale_tick++;
        snake_fault_tick(app, m.scan_seq);
        return SNAKE_ERR_STALE_TICK;
    }
    if (app->have != SNAKE_ALL_SEGMENTS || !app->heading_ok || (SNAKE_NEEDS_GOAL && !app->goal_ok)) {
        app->faults.incomplete_tick++;
        if (!app->heading_ok || (SNAKE_NEEDS_GOAL && !app->goal_ok) || !snake_scan_fillable(app)) {
            app->open = 0u;
            snake_fault_tick(app, m.scan_seq);
            return SNAKE_ERR_INCOMPLETE_SCAN;
        }
    }
    if (app->computed_any && m.scan_seq != (uint8_t)(app->last_seq + 1u)) {
        app->faults.skipped_scans++;
    }
    begin = app->port->cost_begin(app->port->ctx);
    snake_ctrl_step(&app->ctrl, app->ranges, app->heading, &app->goal, app->last_cmd);
    app->last_cost = app->port->cost_end(app->port->ctx, begin);
    app->faults.computed++;
    app->computed_any = 1u;
    app->last_seq = m.scan_seq;
    app->open = 0u;  /* a scan is computed once */
    app->bad_ticks = 0u;
    app->state = (uint8_t)SNAKE_STATE_RUNNING;
    snake_send_commands(app, app->last_cmd, m.scan_seq);
    return SNAKE_OK;
}

snake_result_t snake_app_on_frame(snake_app_t *app, const snake_frame_t *frame)
{
    uint8_t expected;
    switch (frame->id) {
    case SNAKE_BUS_LIDAR_SEG_FRAME_ID:
        expected = SNAKE_BUS_LIDAR_SEG_LENGTH;
        break;
    case SNAKE_BUS_BODY_HEADING_FRAME_ID:
        expected = SNAKE_BUS_BODY_HEADING_LENGTH;
        break;
    case SNAKE_BUS_GOAL_VECTOR_FRAME_ID:
        expected = SNAKE_BUS_GOAL_VECTOR_LENGTH;
        break;
    case SNAKE_BUS_SIM_TICK_FRAME_ID:
        expected = SNAKE_BUS_SIM_TICK_LENGTH;
        break;
    case SNAKE_BUS_ESTOP_FRAME_ID:
        expected = SNAKE_BUS_ESTOP_LENGTH;
        break;
    default:
        app->faults.unknown_id++;
        return SNAKE_ERR_UNKNOWN_ID;
    }
    if (frame->len != expected) {
        app->faults.bad_length++;
        return SNAKE_ERR_LENGTH;
    }
    switch (frame->id) {
    case SNAKE_BUS_LIDAR_SEG_FRAME_ID:
        return snake_on_segment(app, frame->data);
    case SNAKE_BUS_BODY_HEADING_FRAME_ID:
        return snake_on_heading(app, frame->data);
    case SNAKE_BUS_GOAL_VECTOR_FRAME_ID:
        return snake_on_goal(app, frame->data);
    case SNAKE_BUS_SIM_TICK_FRAME_ID:
        return snake_on_tick(app, frame->data);
    case SNAKE_BUS_ESTOP_FRAME_ID:
        app->faults.estops++;
        app->state = (uint8_t)SNAKE_STATE_ESTOP;
        snake_send_commands(app, snake_straight, app->seq);
        return SNAKE_ERR_ESTOP;
    default: /* not reached: the first switch returned for every other identifier */
        app->faults.unknown_id++;
        return SNAKE_ERR_UNKNOWN_ID;
    }
}

void snake_app_count_port_fault(snake_app_t *app, snake_port_fault_t fault, uint32_t n)
{
    switch (fault) {
    case SNAKE_PORT_NOT_CLASSIC:
        app->faults.not_classic += n;
        break;
    case SNAKE_PORT_BAD_RECORD:
        app->faults.bad_record += n;
        break;
    case SNAKE_PORT_BAD_LINE:
        app->faults.bad_line += n;
        break;
    case SNAKE_PORT_TX_FAILURE:
        app->faults.tx_failures += n;
        break;
    default:
        app->faults.unknown_id += n; /* a port fault this core does not know: still a frame fault */
        break;
    }
}

const snake_faults_t *snake_app_faults(const snake_app_t *app)
{
    return &app->faults;
}

uint8_t snake_app_last_seq(const snake_app_t *app)
{
    return app->last_seq;
}

uint32_t snake_app_last_cost(const snake_app_t *app)
{
    return app->last_cost;
}

void snake_app_inputs(const snake_app_t *app, snake_net_in_t in[SNAKE_NET_INPUTS])
{
    snake_ctrl_inputs(app->ranges, &app->goal, in);
}
