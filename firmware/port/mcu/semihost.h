/* Semihosting on the target (semihost.c): text to the host's stdout, and the exit code QEMU
 * passes on; and the marker whose calls snake-bench counts instructions between. */
#ifndef SNAKE_SEMIHOST_H
#define SNAKE_SEMIHOST_H

#include <stdint.h>

/* The semihosting trap of the target's architecture (its startup file): operation, argument
 * block, result. */
uint32_t snake_semihost_call(uint32_t op, const void *arg);

void snake_semihost_write(const char *text);
void snake_semihost_write_uint(uint32_t value); /* in decimal */
void snake_semihost_exit(int code) __attribute__((noreturn));

/* An empty, never-inlined function: its address in QEMU's instruction log marks region
 * edges (snake-bench mcu counts the instructions between two calls). */
void snake_mark(uint32_t region);

/* The bits of a float, to compare and print outputs exactly. */
static inline uint32_t snake_float_bits(float f)
{
    union {
        float f;
        uint32_t u;
    } b;
    b.f = f;
    return b.u;
}

/* Whether ``f`` is the float of bit pattern ``bits``, any NaN being the same as any other:
 * soft float (libgcc) and the FPUs agree on every result that is not a NaN, but not on a
 * NaN's sign and payload. */
static inline uint32_t snake_float_same(float f, uint32_t bits)
{
    uint32_t got = snake_float_bits(f);
    uint32_t nan_got = (uint32_t)((got & 0x7FFFFFFFu) > 0x7F800000u);
    uint32_t nan_want = (uint32_t)((bits & 0x7FFFFFFFu) > 0x7F800000u);
    return (uint32_t)(got == bits) | (nan_got & nan_want);
}

#endif /* SNAKE_SEMIHOST_H */
