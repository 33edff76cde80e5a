/* The PIL counter on the RISC-V boards: the low word of mcycle, which QEMU's RISC-V CPUs
 * count in virtual nanoseconds under -icount (without it, in host ticks), so an instruction
 * is exactly 2^shift of it. It wraps every 4.3 s of virtual time, far above a control step. */
#ifndef SNAKE_PIL_CLOCK_RV32_H
#define SNAKE_PIL_CLOCK_RV32_H

static inline uint32_t snake_mcycle(void)
{
    uint32_t v;
    __asm__ volatile(".option push\n"
                     ".option arch, +zicsr\n" /* rv32imac names no CSR extension; the read needs it */
                     "csrr %0, mcycle\n"
                     ".option pop\n"
                     : "=r"(v));
    return v;
}

static inline void snake_pil_clock_init(void)
{
}

static inline uint32_t snake_pil_clock_now(void)
{
    return snake_mcycle();
}

static inline uint32_t snake_pil_clock_instructions(uint32_t begin)
{
    return (snake_mcycle() - begin + SNAKE_PIL_NS_PER_INSTR / 2u) / SNAKE_PIL_NS_PER_INSTR;
}

#endif /* SNAKE_PIL_CLOCK_RV32_H */
