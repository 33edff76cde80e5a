/* SLCAN line codec: see slcan.h. */
#include "slcan.h"

static const char snake_hex_digits[16] = { '0', '1', '2', '3', '4', '5', '6', '7',
                                           '8', '9', 'A', 'B', 'C', 'D', 'E', 'F' };

static void snake_slcan_reply(const snake_slcan_t *s, const char *text, uint32_t n)
{
    s->io->write(s->io->ctx, text, n);
}

static void snake_slcan_error(snake_slcan_t *s, uint8_t malformed)
{
    if (malformed) {
        s->malformed++;
        if (s->io->on_malformed != 0) {
            s->io->on_malformed(s->io->ctx);
        }
    } else {
        s->refused++;
    }
    snake_slcan_reply(s, "\a", 1u);
}

/* The value of `n` hex digits at `p`, or -1 when one is not a hex digit. */
static int32_t snake_slcan_hex(const char *p, uint32_t n)
{
    int32_t v = 0;
    uint32_t i;
    for (i = 0u; i < n; i++) {
        char c = p[i];
        int32_t d;
        if (c >= '0' && c <= '9') {
            d = c - '0';
        } else if (c >= 'A' && c <= 'F') {
            d = c - 'A' + 10;
        } else if (c >= 'a' && c <= 'f') {
            d = c - 'a' + 10;
        } else {
            return -1;
        }
        v = (int32_t)(((uint32_t)v << 4) | (uint32_t)d);
    }
    return v;
}

/* A 't' or 'T' line; returns 1 when well formed (and fills `f`). */
static int snake_slcan_parse_frame(const snake_slcan_t *s, snake_slcan_frame_t *f)
{
    uint32_t id_digits = s->line[0] == 'T' ? 8u : 3u;
    uint32_t k;
    int32_t v;
    if (s->len < id_digits + 2u) {
        return 0;
    }
    if (id_digits == 8u) { /* 29 bits: the first digit is at most 1 */
        int32_t hi = snake_slcan_hex(&s->line[1], 1u);
        int32_t lo = snake_slcan_hex(&s->line[2], 7u);
        if (hi < 0 || hi > 1 || lo < 0) {
            return 0;
        }
        f->id = ((uint32_t)hi << 28) | (uint32_t)lo;
    } else {
        v = snake_slcan_hex(&s->line[1], 3u);
        if (v < 0 || v > 0x7FF) {
            return 0;
        }
        f->id = (uint32_t)v;
    }
    v = snake_slcan_hex(&s->line[1u + id_digits], 1u);
    if (v < 0 || v > 8 || s->len != 2u + id_digits + 2u * (uint32_t)v) {
        return 0;
    }
    f->len = (uint8_t)v;
    f->extended = (uint8_t)(id_digits == 8u);
    for (k = 0u; k < 8u; k++) {
        f->data[k] = 0u;
    }
    for (k = 0u; k < f->len; k++) {
        v = snake_slcan_hex(&s->line[2u + id_digits + 2u * k], 2u);
        if (v < 0) {
            return 0;
        }
        f->data[k] = (uint8_t)v;
    }
    return 1;
}

static void snake_slcan_line(snake_slcan_t *s)
{
    snake_slcan_frame_t f;
    char c;
    if (s->len == 0u) {
        snake_slcan_reply(s, "\r", 1u);
        return;
    }
    c = s->line[0];
    switch (c) {
    case 't':
    case 'T':
        if (!snake_slcan_parse_frame(s, &f)) {
            snake_slcan_error(s, 1u);
        } else if (!s->open) {
            snake_slcan_error(s, 0u);
        } else {
            s->frames++;
            s->io->on_frame(s->io->ctx, &f);
            snake_slcan_reply(s, c == 't' ? "z\r" : "Z\r", 2u);
        }
        return;
    case 'O':
    case 'C':
        if (s->len != 1u) {
            snake_slcan_error(s, 1u);
        } else if ((c == 'O') == (s->open != 0u)) {
            snake_slcan_error(s, 0u);
        } else {
            s->open = (uint8_t)(c == 'O');
            snake_slcan_reply(s, "\r", 1u);
        }
        return;
    case 'S':
        if (s->len != 2u || s->line[1] < '0' || s->line[1] > '8') {
            snake_slcan_error(s, 1u);
        } else if (s->open) {
            snake_slcan_error(s, 0u);
        } else {
            s->bitrate = (uint8_t)(s->line[1] - '0');
            snake_slcan_reply(s, "\r", 1u);
        }
        return;
    case 'V':
    case 'N':
    case 'F':
        if (s->len != 1u) {
            snake_slcan_error(s, 1u);
        } else {
            snake_slcan_reply(s, c == 'V' ? "V1013\r" : c == 'N' ? "NSNK0\r" : "F00\r", c == 'F' ? 4u : 6u);
        }
        return;
    default:
        snake_slcan_error(s, 1u);
        return;
    }
}

void snake_slcan_init(snake_slcan_t *s, const snake_slcan_io_t *io)
{
    s->io = io;
    s->len = 0u;
    s->overflow = 0u;
    s->open = 0u;
    s->bitrate = 8u;
    s->frames = 0u;
    s->malformed = 0u;
    s->refused = 0u;
}

void snake_slcan_feed(snake_slcan_t *s, uint8_t byte)
{
    if (byte == (uint8_t)'\r') {
        if (s->overflow) {
            snake_slcan_error(s, 1u);
        } else {
            snake_slcan_line(s);
        }
        s->len = 0u;
        s->overflow = 0u;
        return;
    }
    if (s->len < SNAKE_SLCAN_LINE_MAX) {
        s->line[s->len++] = (char)byte;
    } else {
        s->overflow = 1u;
    }
}

int snake_slcan_send(snake_slcan_t *s, const snake_slcan_frame_t *frame)
{
    char out[SNAKE_SLCAN_LINE_MAX + 1u];
    uint32_t n = 0u, digits, k;
    if (!s->open || frame->len > 8u || frame->id > (frame->extended ? 0x1FFFFFFFu : 0x7FFu)) {
        return -1;
    }
    digits = frame->extended ? 8u : 3u;
    out[n++] = frame->extended ? 'T' : 't';
    for (k = digits; k > 0u; k--) {
        out[n++] = snake_hex_digits[(frame->id >> (4u * (k - 1u))) & 0xFu];
    }
    out[n++] = snake_hex_digits[frame->len];
    for (k = 0u; k < frame->len; k++) {
        out[n++] = snake_hex_digits[frame->data[k] >> 4];
        out[n++] = snake_hex_digits[frame->data[k] & 0xFu];
    }
    out[n++] = '\r';
    snake_slcan_reply(s, out, n);
    return 0;
}
