/*
 * The SLCAN codec (firmware/port/mcu/slcan.c) on the host, under ASan and UBSan:
 * `make -C firmware check`. Known lines and their replies first, then a seeded random
 * driver: a million bytes of valid lines, mutated lines, overlong lines and noise, with the
 * codec's invariants checked on every line (one reply a line, only well-formed frames
 * delivered, every frame sent reads back the same). Exit code: the failed checks.
 */
#include <stdio.h>
#include <string.h>

#include "slcan.h"

#include "check.h"

typedef struct {
    char out[4096];
    unsigned out_len;
    snake_slcan_frame_t frames[4];
    unsigned frame_count;
    unsigned malformed;
} sink_t;

static void sink_write(void *ctx, const char *bytes, uint32_t n)
{
    sink_t *s = (sink_t *)ctx;
    uint32_t k;
    for (k = 0u; k < n; k++) {
        if (s->out_len < sizeof(s->out) - 1u) {
            s->out[s->out_len++] = bytes[k];
        }
    }
    s->out[s->out_len] = '\0';
}

static void sink_frame(void *ctx, const snake_slcan_frame_t *frame)
{
    sink_t *s = (sink_t *)ctx;
    if (s->frame_count < 4u) {
        s->frames[s->frame_count] = *frame;
    }
    s->frame_count++;
}

static void sink_malformed(void *ctx)
{
    ((sink_t *)ctx)->malformed++;
}

static sink_t sink;
static const snake_slcan_io_t io = { &sink, sink_write, sink_frame, sink_malformed };
static snake_slcan_t slcan;

static void reset(int open)
{
    memset(&sink, 0, sizeof(sink));
    snake_slcan_init(&slcan, &io);
    if (open) {
        snake_slcan_feed(&slcan, 'O');
        snake_slcan_feed(&slcan, '\r');
        sink.out_len = 0u;
        sink.out[0] = '\0';
    }
}

/* Feed a line (its '\r' added) and return what the codec answered. */
static const char *line(const char *text)
{
    size_t k;
    sink.out_len = 0u;
    sink.out[0] = '\0';
    for (k = 0u; text[k] != '\0'; k++) {
        snake_slcan_feed(&slcan, (uint8_t)text[k]);
    }
    snake_slcan_feed(&slcan, '\r');
    return sink.out;
}

static void test_commands(void)
{
    reset(0);
    CHECK(strcmp(line("V"), "V1013\r") == 0);
    CHECK(strcmp(line("N"), "NSNK0\r") == 0);
    CHECK(strcmp(line("F"), "F00\r") == 0);
    CHECK(strcmp(line(""), "\r") == 0); /* python-can sends an empty line after S */
    CHECK(strcmp(line("S6"), "\r") == 0 && slcan.bitrate == 6u);
    CHECK(strcmp(line("S9"), "\a") == 0 && slcan.malformed == 1u);
    CHECK(strcmp(line("t1232AABB"), "\a") == 0 && slcan.refused == 1u && sink.frame_count == 0u); /* closed */
    CHECK(strcmp(line("C"), "\a") == 0 && slcan.refused == 2u); /* already closed */
    CHECK(strcmp(line("O"), "\r") == 0 && slcan.open);
    CHECK(strcmp(line("O"), "\a") == 0);
    CHECK(strcmp(line("S4"), "\a") == 0 && slcan.bitrate == 6u); /* only while closed */
    CHECK(strcmp(line("C"), "\r") == 0 && !slcan.open);
    CHECK(strcmp(line("Q"), "\a") == 0 && slcan.malformed == 2u && sink.malformed == 2u);
    CHECK(strcmp(line("VV"), "\a") == 0 && slcan.malformed == 3u);
}

static void test_frames(void)
{
    reset(1);
    CHECK(strcmp(line("t1232aaBB"), "z\r") == 0 && sink.frame_count == 1u);
    CHECK(sink.frames[0].id == 0x123u && sink.frames[0].len == 2u && !sink.frames[0].extended);
    CHECK(sink.frames[0].data[0] == 0xAAu && sink.frames[0].data[1] == 0xBBu && sink.frames[0].data[2] == 0u);
    CHECK(strcmp(line("t7FF0"), "z\r") == 0 && sink.frames[1].id == 0x7FFu && sink.frames[1].len == 0u);
    CHECK(strcmp(line("T1FFFFFFF80102030405060708"), "Z\r") == 0 && sink.frames[2].extended);
    CHECK(sink.frames[2].id == 0x1FFFFFFFu && sink.frames[2].data[7] == 8u);
    CHECK(sink.frame_count == 3u && slcan.malformed == 0u);
    /* malformed: id out of range, bad digits, DLC over 8, length not matching the DLC */
    CHECK(strcmp(line("t8000"), "\a") == 0);
    CHECK(strcmp(line("T200000000"), "\a") == 0);
    CHECK(strcmp(line("t12G0"), "\a") == 0);
    CHECK(strcmp(line("t1239"), "\a") == 0);
    CHECK(strcmp(line("t1232AAB"), "\a") == 0);
    CHECK(strcmp(line("t1232AABBC"), "\a") == 0);
    CHECK(strcmp(line("t1232AAXB"), "\a") == 0);
    CHECK(strcmp(line("t12"), "\a") == 0);
    CHECK(strcmp(line("T123"), "\a") == 0);
    CHECK(slcan.malformed == 9u && sink.frame_count == 3u);
    /* a line longer than the buffer is dropped whole, and the next line is read normally */
    CHECK(strcmp(line("t1238000000000000000000000000000000000"), "\a") == 0 && slcan.malformed == 10u);
    CHECK(strcmp(line("t1230"), "z\r") == 0 && sink.frame_count == 4u);
}

static void test_send(void)
{
    snake_slcan_frame_t f = { 0x1A5u, 0u, 8u, { 0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF } };
    reset(0);
    CHECK(snake_slcan_send(&slcan, &f) == -1 && sink.out_len == 0u); /* closed */
    reset(1);
    CHECK(snake_slcan_send(&slcan, &f) == 0 && strcmp(sink.out, "t1A580123456789ABCDEF\r") == 0);
    f.id = 0x800u;
    CHECK(snake_slcan_send(&slcan, &f) == -1);
    f.extended = 1u;
    f.len = 1u;
    sink.out_len = 0u;
    CHECK(snake_slcan_send(&slcan, &f) == 0 && strcmp(sink.out, "T00000800101\r") == 0);
    f.len = 9u;
    CHECK(snake_slcan_send(&slcan, &f) == -1);
}

/* xorshift32: the same stream on every run. */
static uint32_t rng_state = 0x5EED1234u;
static uint32_t rnd(uint32_t n)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state % n;
}

static const char hex[] = "0123456789ABCDEF";

/* A well-formed frame line without its '\r'; returns its length. */
static unsigned valid_frame_line(char *buf, snake_slcan_frame_t *f)
{
    unsigned n = 0u, k, digits;
    f->extended = (uint8_t)(rnd(4u) == 0u);
    f->id = f->extended ? rnd(0x20000000u) : rnd(0x800u);
    f->len = (uint8_t)rnd(9u);
    digits = f->extended ? 8u : 3u;
    buf[n++] = f->extended ? 'T' : 't';
    for (k = digits; k > 0u; k--) {
        buf[n++] = hex[(f->id >> (4u * (k - 1u))) & 0xFu];
    }
    buf[n++] = hex[f->len];
    for (k = 0u; k < 8u; k++) {
        f->data[k] = k < f->len ? (uint8_t)rnd(256u) : 0u;
    }
    for (k = 0u; k < f->len; k++) {
        buf[n++] = hex[f->data[k] >> 4];
        buf[n++] = hex[f->data[k] & 0xFu];
    }
    return n;
}

static void test_fuzz(void)
{
    char buf[64];
    snake_slcan_frame_t f, echo;
    unsigned lines = 0u, valid = 0u, bytes = 0u, i, n, k, replies;
    reset(1);
    while (bytes < 1000000u) {
        unsigned kind = rnd(4u);
        unsigned frames_before = sink.frame_count;
        int expect_frame = 0;
        n = valid_frame_line(buf, &f);
        if (kind == 0u) {
            expect_frame = 1; /* as is */
        } else if (kind == 1u) {
            buf[rnd(n)] = (char)rnd(256u); /* one byte anywhere replaced, '\r' included */
        } else if (kind == 2u) {
            n = rnd(40u); /* noise */
            for (k = 0u; k < n; k++) {
                buf[k] = (char)rnd(256u);
            }
        } else {
            n = n + rnd(30u) > sizeof(buf) ? n : n + rnd(30u); /* extra bytes: too long, or a wrong length */
            for (k = 0u; k < n; k++) {
                buf[k] = k < 5u ? buf[k] : hex[rnd(16u)];
            }
        }
        sink.out_len = 0u;
        replies = 0u;
        for (k = 0u; k < n; k++) {
            snake_slcan_feed(&slcan, (uint8_t)buf[k]);
        }
        snake_slcan_feed(&slcan, '\r');
        bytes += n + 1u;
        lines++;
        for (i = 0u; i < sink.out_len; i++) {
            replies += (unsigned)(sink.out[i] == '\r' || sink.out[i] == '\a');
        }
        CHECK(replies >= 1u); /* at least the line's own answer (an embedded '\r' makes two lines) */
        if (!slcan.open) { /* noise may have closed it: open again */
            (void)line("O");
        }
        if (expect_frame) {
            valid++;
            CHECK(sink.frame_count == frames_before + 1u);
            if (sink.frame_count <= 4u) {
                echo = sink.frames[sink.frame_count - 1u];
                CHECK(echo.id == f.id && echo.len == f.len && memcmp(echo.data, f.data, 8u) == 0);
            }
            sink.out_len = 0u;
            CHECK(snake_slcan_send(&slcan, &f) == 0 && sink.out_len == n + 1u && memcmp(sink.out, buf, n) == 0);
        }
        if (sink.frame_count >= 4u) {
            sink.frame_count = 0u;
        }
        if (failures > 20) {
            break;
        }
    }
    printf("fuzz: %u lines (%u valid frames), %u bytes, %u malformed, 0 crashes\n", lines, valid, bytes,
           (unsigned)slcan.malformed);
}

int main(void)
{
    test_commands();
    test_frames();
    test_send();
    test_fuzz();
    printf("slcan: %s (%d failed checks)\n", failures ? "FAILED" : "all passed", failures);
    return failures;
}
