/* The PIL counter on the micro:bit (nRF51822, Cortex-M0): the nRF51 has no SysTick, so TIMER0
 * (nRF51 Series Reference Manual v3.0, chapter 18) counts, 32 bits up at 16 MHz (prescaler 0),
 * 62.5 ns a tick; a reading is a CAPTURE task and CC[0]. At shift 7 an instruction is 2.048
 * ticks, so rounding ticks back to instructions is exact. */
#ifndef SNAKE_PIL_CLOCK_NRF51_H
#define SNAKE_PIL_CLOCK_NRF51_H

#define SNAKE_TIMER0(off) (*(volatile uint32_t *)(0x40008000u + (off)))
#define SNAKE_TIMER_TASKS_START 0x000u
#define SNAKE_TIMER_TASKS_CLEAR 0x00Cu
#define SNAKE_TIMER_TASKS_CAPTURE0 0x040u
#define SNAKE_TIMER_MODE 0x504u
#define SNAKE_TIMER_BITMODE 0x508u
#define SNAKE_TIMER_PRESCALER 0x510u
#define SNAKE_TIMER_CC0 0x540u
#define SNAKE_TIMER_BITMODE_32 3u

static inline void snake_pil_clock_init(void)
{
    SNAKE_TIMER0(SNAKE_TIMER_MODE) = 0u; /* timer, not counter */
    SNAKE_TIMER0(SNAKE_TIMER_BITMODE) = SNAKE_TIMER_BITMODE_32;
    SNAKE_TIMER0(SNAKE_TIMER_PRESCALER) = 0u; /* 16 MHz */
    SNAKE_TIMER0(SNAKE_TIMER_TASKS_CLEAR) = 1u;
    SNAKE_TIMER0(SNAKE_TIMER_TASKS_START) = 1u;
}

static inline uint32_t snake_pil_clock_now(void)
{
    SNAKE_TIMER0(SNAKE_TIMER_TASKS_CAPTURE0) = 1u;
    return SNAKE_TIMER0(SNAKE_TIMER_CC0);
}

static inline uint32_t snake_pil_clock_instructions(uint32_t begin)
{
    const uint64_t ns2 = (uint64_t)(snake_pil_clock_now() - begin) * 125u; /* twice the ns: 62.5 a tick */
    return (uint32_t)((ns2 + SNAKE_PIL_NS_PER_INSTR) / (2u * SNAKE_PIL_NS_PER_INSTR));
}

#endif /* SNAKE_PIL_CLOCK_NRF51_H */
