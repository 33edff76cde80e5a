/*
 * Startup for the Cortex-M targets (m4f, m3, m0; firmware/Makefile): vector table, reset
 * handler (the FPU on where there is one, .data copied, .bss zeroed), semihosting output and
 * exit, the region marker. No newlib, no libm. Thumb-1 only, so the Cortex-M0 runs it too.
 */
#include <stdint.h>

#include "semihost.h"

extern uint32_t _stack_top, _data_load, _data_start, _data_end, _bss_start, _bss_end;
int main(void);
void Reset_Handler(void);
void Fault_Handler(void);

typedef void (*snake_vector_t)(void);

__attribute__((section(".vectors"), used)) static const snake_vector_t snake_vectors[16] = {
    (snake_vector_t)(uintptr_t)&_stack_top, Reset_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, 0, 0, 0, 0, Fault_Handler, Fault_Handler, 0, Fault_Handler, Fault_Handler,
};

#define SNAKE_CPACR (*(volatile uint32_t *)0xE000ED88u)

void Reset_Handler(void)
{
    uint32_t *src = &_data_load;
    uint32_t *dst;
#if defined(__ARM_FP)
    SNAKE_CPACR |= (0xFu << 20); /* CP10, CP11: full access to the FPU */
    __asm__ volatile("dsb\n\tisb");
#endif
    for (dst = &_data_start; dst < &_data_end;) {
        *dst++ = *src++;
    }
    for (dst = &_bss_start; dst < &_bss_end;) {
        *dst++ = 0u;
    }
    snake_semihost_exit(main());
}

void Fault_Handler(void)
{
    snake_semihost_write("snake_mcu: fault\n");
    snake_semihost_exit(99);
}

uint32_t snake_semihost_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
