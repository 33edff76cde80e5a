/* The PIL counter on the Cortex-M boards: SysTick, 24 bits down at the MPS2's 25 MHz, 40 ns a
 * tick. At shift 7 an instruction is 3.2 ticks, so rounding ticks back to instructions is
 * exact (a count is off by at most one tick). */
#ifndef SNAKE_PIL_CLOCK_CORTEX_M_H
#define SNAKE_PIL_CLOCK_CORTEX_M_H
#include "mps2.h"

#define SNAKE_SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SNAKE_SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SNAKE_SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SNAKE_SYST_MASK 0x00FFFFFFu
#define SNAKE_PIL_TICK_NS (1000000000u / SNAKE_MPS2_SYSCLK_HZ)

static inline void snake_pil_clock_init(void)
{
    SNAKE_SYST_RVR = SNAKE_SYST_MASK;
    SNAKE_SYST_CVR = 0u;
    SNAKE_SYST_CSR = 0x5u; /* processor clock, no interrupt, enabled */
}

static inline uint32_t snake_pil_clock_now(void)
{
    return SNAKE_SYST_CVR;
}

static inline uint32_t snake_pil_clock_instructions(uint32_t begin)
{
    const uint32_t ticks = (begin - SNAKE_SYST_CVR) & SNAKE_SYST_MASK; /* SysTick counts down */
    const uint64_t ns = (uint64_t)ticks * SNAKE_PIL_TICK_NS;
    return (uint32_t)((ns + SNAKE_PIL_NS_PER_INSTR / 2u) / SNAKE_PIL_NS_PER_INSTR);
}

#endif /* SNAKE_PIL_CLOCK_CORTEX_M_H */
