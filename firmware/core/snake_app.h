/*
 * snake_app: the application core of the snake controller, the same C on host and target.
 *
 * It turns bus frames into control steps: assembles a scan from the 40 LIDAR_SEG frames of
 * one scan_seq, the BODY_HEADING and (for a controller of the nav input set) the GOAL_VECTOR
 * of the same scan, and on SIM_TICK runs the exported controller and sends SERVO_CMD_A,
 * SERVO_CMD_B and CTRL_STATUS. No OS calls, no heap, no stdio: the port (host or mcu)
 * injects how frames are sent and how cost is measured.
 *
 * Bad traffic never crashes it and never commands garbage. Each fault has a reaction and a
 * counter:
 *   unknown identifier, wrong length, segment index > 39     ignored, frame fault
 *   duplicate segment                                         first one kept, frame fault
 *   segment, heading or goal of an earlier scan (scan_seq      ignored, frame fault: a late
 *     1..SNAKE_APP_LATE_WINDOW behind the newest opened, or     frame never changes the scan
 *     the newest once computed)                                 being assembled
 *   heading or goal of a scan that is not open                ignored, frame fault
 *   tick for a scan missing segments, each of them            computed, the missing segments
 *     received in one of the last SNAKE_APP_MAX_SEGMENT_AGE   keep their last ranges (the
 *     scans of this episode                                   body moves under 5 cm in two
 *                                                             scans), scan fault
 *   tick for an incomplete scan otherwise (or without its     hold the last command for
 *     heading, or its goal vector where the controller needs   SNAKE_APP_HOLD_TICKS ticks, then
 *     it), or a stale scan                                      a safe stop (all joints 0: a
 *                                                             straight body), scan fault
 *   tick whose scan_seq skips one or more scans               computed, scan fault
 *   ESTOP                                                     straight body, latched
 *   a frame the port fails to send, or one that cannot be     counted (tx_failures)
 *     packed
 *   what the port finds wrong before a frame reaches the      counted by the port's call
 *     core: an extended, remote or error frame, a transport     snake_app_count_port_fault
 *     record that is not whole frames, a malformed line of      (not_classic, bad_record,
 *     a serial transport such as SLCAN                          bad_line), frame faults
 * Every command sent is inside +-SNAKE_SERVO_LIMIT_COUNTS.
 *
 * A port feeds the core with snake_app_on_frame, reports its own faults with
 * snake_app_count_port_fault and reads the core through snake_app_faults and the other
 * snake_app_* accessors; it never writes the core's fields.
 */
#ifndef SNAKE_APP_H
#define SNAKE_APP_H

#include <stdint.h>

#include "controller.h"
#include "snake_bus.h"
#include "snake_bus_layout.h"

#define SNAKE_APP_SEGMENTS SNAKE_BUS_LIDAR_SEGMENTS
#define SNAKE_APP_RANGES_PER_SEGMENT SNAKE_BUS_LIDAR_RANGES_PER_SEGMENT
#define SNAKE_APP_HOLD_TICKS 1u
#define SNAKE_APP_MAX_SEGMENT_AGE 2u   /* scans a missing segment's last ranges stay usable */
#define SNAKE_APP_LATE_WINDOW 2u       /* a frame this many scans behind is late, not a new scan */

#if SNAKE_APP_SEGMENTS * SNAKE_APP_RANGES_PER_SEGMENT != SNAKE_RANGES
#error "the DBC's LIDAR_SEG frames must carry exactly the controller's ranges"
#endif
#if SNAKE_APP_SEGMENTS > 64
#error "a scan's segments are tracked in a uint64_t mask: at most 64 LIDAR_SEG frames a scan"
#endif

typedef struct {
    uint32_t id;     /* 11-bit identifier */
    uint8_t len;     /* data length code, 0..8 */
    uint8_t data[8];
} snake_frame_t;

/* What a port provides. send returns 0 when the frame went out; cost_begin/cost_end measure
 * one control step in the port's unit (microseconds on the host, instructions on the target). */
typedef struct {
    void *ctx;
    int (*send)(void *ctx, const snake_frame_t *frame);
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

/* CTRL_STATUS state values: the DBC's VAL_ table, through the generated codec. */
typedef enum {
    SNAKE_STATE_RUNNING = SNAKE_BUS_CTRL_STATUS_STATE_RUNNING_CHOICE,
    SNAKE_STATE_HOLDING = SNAKE_BUS_CTRL_STATUS_STATE_HOLDING_CHOICE,
    SNAKE_STATE_SAFE_STOP = SNAKE_BUS_CTRL_STATUS_STATE_SAFE_STOP_CHOICE,
    SNAKE_STATE_ESTOP = SNAKE_BUS_CTRL_STATUS_STATE_ESTOP_CHOICE
} snake_state_t;

typedef struct {
    uint32_t unknown_id;
    uint32_t bad_length;
    uint32_t bad_value;
    uint32_t duplicate_segment;
    uint32_t stale_frame;
    uint32_t incomplete_tick;  /* ticks of scans missing a segment, the heading or the goal */
    uint32_t stale_tick;
    uint32_t skipped_scans;
    uint32_t holds;
    uint32_t safe_stops;
    uint32_t estops;
    uint32_t ticks;
    uint32_t computed;
    uint32_t tx_failures;      /* frames the port could not send, or that could not be packed */
    uint32_t not_classic;      /* extended, remote or error frames: not frames of this bus */
    uint32_t bad_record;       /* transport records that were not whole frames */
    uint32_t bad_line;         /* malformed lines of a serial transport (SLCAN) */
} snake_faults_t;

/* The faults a port finds before a frame reaches the core (snake_app_count_port_fault). */
typedef enum {
    SNAKE_PORT_NOT_CLASSIC = 0,
    SNAKE_PORT_BAD_RECORD,
    SNAKE_PORT_BAD_LINE,
    SNAKE_PORT_TX_FAILURE
} snake_port_fault_t;

typedef struct {
    const snake_port_t *port;
    snake_ctrl_t ctrl;
    uint16_t ranges[SNAKE_RANGES];
    uint64_t have;           /* bit k: segment k of the open scan received */
    uint64_t had[SNAKE_APP_MAX_SEGMENT_AGE]; /* `have` of the scans before, newest first */
    uint8_t open;            /* a scan is being assembled */
    uint8_t seq;             /* its scan_seq */
    uint8_t seen_any;        /* a scan has been opened since init */
    uint8_t heading_ok;
    int16_t heading;
    uint8_t goal_ok;
    snake_goal_t goal;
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

/* Count n faults the port found (frame faults in CTRL_STATUS; SNAKE_PORT_TX_FAILURE: tx_failures). */
void snake_app_count_port_fault(snake_app_t *app, snake_port_fault_t fault, uint32_t n);

/* The core's counters, read-only. */
const snake_faults_t *snake_app_faults(const snake_app_t *app);

/* scan_seq and cost (the port's unit) of the last control step computed. */
uint8_t snake_app_last_seq(const snake_app_t *app);
uint32_t snake_app_last_cost(const snake_app_t *app);

/* The network inputs of the scan the last control step computed on. */
void snake_app_inputs(const snake_app_t *app, snake_net_in_t in[SNAKE_NET_INPUTS]);

/* A fixed name for each result, for logs and tests. */
const char *snake_result_name(snake_result_t result);

#endif /* SNAKE_APP_H */
