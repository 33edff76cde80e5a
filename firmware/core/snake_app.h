/*
 * snake_app: the application core of the snake controller, the same C on host and target.
 *
 * It turns bus frames into control steps: assembles a scan from the 40 LIDAR_SEG frames of
 * one scan_seq and the BODY_HEADING of the same scan, and on SIM_TICK runs the exported
 * controller and sends SERVO_CMD_A, SERVO_CMD_B and CTRL_STATUS. No OS calls, no heap, no
 * stdio: the port (host or mcu) injects how frames are sent and how cost is measured.
 *
 * Bad traffic never crashes it and never commands garbage. Each fault has a reaction and a
 * counter:
 *   unknown identifier, wrong length, segment index > 39     ignored, frame fault
 *   duplicate segment                                         first one kept, frame fault
 *   heading or segment of another scan than the one open      ignored, frame fault
 *   tick for a scan missing segments, each of them            computed, the missing segments
 *     received in one of the last SNAKE_APP_MAX_SEGMENT_AGE   keep their last ranges (the
 *     scans of this episode                                   body moves under 5 cm in two
 *                                                             scans), scan fault
 *   tick for an incomplete scan otherwise, or a stale scan    hold the last command for
 *                                                             SNAKE_APP_HOLD_TICKS ticks, then
 *                                                             a safe stop (all joints 0: a
 *                                                             straight body), scan fault
 *   tick whose scan_seq skips one or more scans               computed, scan fault
 *   ESTOP                                                     straight body, latched
 * Every command sent is inside +-SNAKE_SERVO_LIMIT_COUNTS.
 */
#ifndef SNAKE_APP_H
#define SNAKE_APP_H

#include <stdint.h>

#include "controller.h"

#define SNAKE_APP_SEGMENTS 40u
#define SNAKE_APP_RANGES_PER_SEGMENT 3u
#define SNAKE_APP_HOLD_TICKS 1u
#define SNAKE_APP_MAX_SEGMENT_AGE 2u   /* scans a missing segment's last ranges stay usable */

#if SNAKE_APP_SEGMENTS * SNAKE_APP_RANGES_PER_SEGMENT != SNAKE_RANGES
#error "40 LIDAR_SEG frames of 3 ranges must carry exactly the controller's inputs"
#endif

typedef struct {
    uint32_t id;     /* 11-bit identifier */
    uint8_t len;     /* data length code, 0..8 */
    uint8_t data[8];
} snake_frame_t;

/* What a port provides. cost_begin/cost_end measure one control step in the port's unit
 * (microseconds on the host, instructions on the target). */
typedef struct {
    void *ctx;
    void (*send)(void *ctx, const snake_frame_t *frame);
    uint32_t (*cost_begin)(void *ctx);
    uint32_t (*cost_end)(void *ctx, uint32_t begin);
} snake_port_t;

typedef enum {
    SNAKE_OK = 0,
    SNAKE_ERR_UNKNOWN_ID,
    SNAKE_ERR_LENGTH,
    SNAKE_ERR_RANGE,
    SNAKE_ERR_DUPLICATE,
    SNAKE_ERR_STALE_FRAME,
    SNAKE_ERR_INCOMPLETE_SCAN,
    SNAKE_ERR_STALE_TICK,
    SNAKE_ERR_ESTOP,
    SNAKE_RESULT_COUNT
} snake_result_t;

typedef enum {
    SNAKE_STATE_RUNNING = 0,
    SNAKE_STATE_HOLDING = 1,
    SNAKE_STATE_SAFE_STOP = 2,
    SNAKE_STATE_ESTOP = 3
} snake_state_t;

typedef struct {
    uint32_t unknown_id;
    uint32_t bad_length;
    uint32_t bad_value;
    uint32_t duplicate_segment;
    uint32_t stale_frame;
    uint32_t incomplete_tick;  /* ticks of scans missing a segment or the heading */
    uint32_t stale_tick;
    uint32_t skipped_scans;
    uint32_t holds;
    uint32_t safe_stops;
    uint32_t estops;
    uint32_t ticks;
    uint32_t computed;
} snake_faults_t;

typedef struct {
    const snake_port_t *port;
    snake_ctrl_t ctrl;
    uint16_t ranges[SNAKE_RANGES];
    uint64_t have;           /* bit k: segment k of the open scan received */
    uint64_t had[SNAKE_APP_MAX_SEGMENT_AGE]; /* `have` of the scans before, newest first */
    uint8_t open;            /* a scan is being assembled */
    uint8_t seq;             /* its scan_seq */
    uint8_t heading_ok;
    int16_t heading;
    uint8_t computed_any;
    uint8_t last_seq;        /* scan_seq of the last tick */
    uint8_t bad_ticks;       /* consecutive faulty ticks */
    uint8_t state;           /* snake_state_t */
    int16_t last_cmd[SNAKE_JOINTS];
    uint32_t last_cost;
    snake_faults_t faults;
} snake_app_t;

/* Set up the core; the port must outlive it. */
void snake_app_init(snake_app_t *app, const snake_port_t *port);

/* Handle one received frame. Returns SNAKE_OK or what was wrong with it (also counted). */
snake_result_t snake_app_on_frame(snake_app_t *app, const snake_frame_t *frame);

/* A fixed name for each result, for logs and tests. */
const char *snake_result_name(snake_result_t result);

#endif /* SNAKE_APP_H */
