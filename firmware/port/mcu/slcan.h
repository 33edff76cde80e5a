/*
 * SLCAN (the Lawicel CANUSB ASCII protocol) over a byte stream: what USB-CAN adapters speak
 * and python-can's `slcan` interface drives. Portable C99, no heap, no hardware: bytes come
 * in through snake_slcan_feed, go out through the io hooks.
 *
 * Lines end in '\r'. Commands and replies ('\r' is OK, '\a' (BEL) is an error):
 *   O, C          open, close the channel            '\r'; '\a' if already open / closed
 *   Sn            bit rate code 0..8 (only closed)   '\r'; '\a' otherwise
 *   V, N, F       version, serial number, flags      "V1013\r", "NSNK0\r", "F00\r"
 *   tIIILdd..     standard frame (open only)         "z\r"; '\a' otherwise
 *   TIIIIIIIILdd.. extended frame (open only)        "Z\r"; '\a' otherwise
 *   (empty line)  nothing                            '\r'
 * Everything else, a line longer than SNAKE_SLCAN_LINE_MAX bytes, a bad hex digit, a DLC
 * over 8 or a length that does not match the DLC is malformed: dropped with '\a' and
 * counted (on_malformed). Frames to the host go out as "tIIILdd..\r" while open.
 */
#ifndef SNAKE_SLCAN_H
#define SNAKE_SLCAN_H

#include <stdint.h>

#define SNAKE_SLCAN_LINE_MAX 26u /* "T" + 8 identifier + 1 DLC + 16 data digits, without '\r' */

typedef struct {
    uint32_t id;
    uint8_t extended; /* 29-bit identifier */
    uint8_t len;
    uint8_t data[8];
} snake_slcan_frame_t;

typedef struct {
    void *ctx;
    void (*write)(void *ctx, const char *bytes, uint32_t n);
    void (*on_frame)(void *ctx, const snake_slcan_frame_t *frame);
    void (*on_malformed)(void *ctx);
} snake_slcan_io_t;

typedef struct {
    const snake_slcan_io_t *io;
    char line[SNAKE_SLCAN_LINE_MAX];
    uint32_t len;     /* bytes of the line so far */
    uint8_t overflow; /* the line outgrew the buffer: dropped at its '\r' */
    uint8_t open;
    uint8_t bitrate;  /* the last S code */
    uint32_t frames;  /* frames delivered to on_frame */
    uint32_t malformed;
    uint32_t refused; /* well-formed frames or commands refused in the channel's state */
} snake_slcan_t;

void snake_slcan_init(snake_slcan_t *s, const snake_slcan_io_t *io);

/* One received byte; a complete line is handled at once. */
void snake_slcan_feed(snake_slcan_t *s, uint8_t byte);

/* A frame to the host: 0 when written, -1 when the channel is closed or the frame is invalid. */
int snake_slcan_send(snake_slcan_t *s, const snake_slcan_frame_t *frame);

#endif /* SNAKE_SLCAN_H */
