/*
 * The two C library functions a freestanding image must provide: the cantools codec calls
 * memset, and gcc may emit memcpy for struct copies. Built with
 * -fno-tree-loop-distribute-patterns so these loops are not turned back into calls.
 */
#include <stddef.h>
#include <stdint.h>

void *memset(void *dst, int value, size_t n)
{
    uint8_t *d = (uint8_t *)dst;
    while (n-- > 0u) {
        *d++ = (uint8_t)value;
    }
    return dst;
}

void *memcpy(void *dst, const void *src, size_t n)
{
    uint8_t *d = (uint8_t *)dst;
    const uint8_t *s = (const uint8_t *)src;
    while (n-- > 0u) {
        *d++ = *s++;
    }
    return dst;
}
