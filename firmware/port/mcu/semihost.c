/*
 * Semihosting on every target (semihost.h): text to the host's stdout, the exit code QEMU
 * passes on, and the region marker snake-bench counts instructions between. The one
 * architecture-specific part, snake_semihost_call (the trap), is in each startup file.
 */
#include <stdint.h>

#include "semihost.h"

void snake_semihost_write(const char *text)
{
    (void)snake_semihost_call(0x04u, text); /* SYS_WRITE0 */
}

void snake_semihost_write_uint(uint32_t value)
{
    char buf[12];
    int i = 11;
    buf[i] = '\0';
    do {
        buf[--i] = (char)('0' + (char)(value % 10u));
        value /= 10u;
    } while (value != 0u && i > 0);
    snake_semihost_write(&buf[i]);
}

__attribute__((noinline)) void snake_mark(uint32_t region)
{
    __asm__ volatile("" : : "r"(region) : "memory");
}

void snake_semihost_exit(int code)
{
    uint32_t args[2] = { 0x20026u, (uint32_t)code }; /* ADP_Stopped_ApplicationExit, status */
    for (;;) {
        (void)snake_semihost_call(0x20u, args); /* SYS_EXIT_EXTENDED */
    }
}
