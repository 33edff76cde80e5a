/*
 * Startup for the RV32 targets (rv32: SiFive E31 on QEMU sifive_e, soft float; rv32f:
 * RV32IMAFC on QEMU virt, hard float; firmware/Makefile): stack and global pointer, the FPU
 * on where there is one, .data copied, .bss zeroed, semihosting output and exit, the region
 * marker. No C library, no libm; soft float comes from libgcc.
 */
#include <stdint.h>

#include "semihost.h"

extern uint32_t _data_load, _data_start, _data_end, _bss_start, _bss_end;
int main(void);
void snake_rv32_start(void);

#if defined(__riscv_flen)
#define SNAKE_FPU_ON "    li t0, 0x2000\n    csrs mstatus, t0\n" /* mstatus.FS = initial: the FPU on */
#else
#define SNAKE_FPU_ON ""
#endif

/* The reset entry: sp and gp set (and the FPU on, where there is one) before any C runs,
 * then snake_rv32_start. */
__asm__(".section .text.start, \"ax\"\n"
        ".globl _start\n"
        "_start:\n"
        ".option push\n"
        ".option norelax\n"
        "    la gp, __global_pointer$\n"
        ".option pop\n"
        "    la sp, _stack_top\n"
        SNAKE_FPU_ON
        "    j snake_rv32_start\n");

void snake_rv32_start(void)
{
    uint32_t *src = &_data_load;
    uint32_t *dst;
    for (dst = &_data_start; dst < &_data_end;) {
        *dst++ = *src++;
    }
    for (dst = &_bss_start; dst < &_bss_end;) {
        *dst++ = 0u;
    }
    snake_semihost_exit(main());
}

/* RISC-V semihosting: a0 the operation, a1 its argument, then the three-instruction
 * sequence (uncompressed, in one page) that QEMU recognises around the ebreak. */
uint32_t snake_semihost_call(uint32_t op, const void *arg)
{
    register uint32_t a0 __asm__("a0") = op;
    register const void *a1 __asm__("a1") = arg;
    __asm__ volatile(".option push\n"
                     ".option norvc\n"
                     ".balign 16\n"
                     "slli x0, x0, 0x1f\n"
                     "ebreak\n"
                     "srai x0, x0, 7\n"
                     ".option pop\n"
                     : "+r"(a0)
                     : "r"(a1)
                     : "memory");
    return a0;
}
