/*
 * The PIL image's instruction counter. QEMU runs the image with -icount shift=S
 * (SNAKE_PIL_ICOUNT_SHIFT, firmware/Makefile), so its virtual clock advances 2^S ns an
 * instruction; each board counts that clock (pil_clock_cortex_m.h: SysTick at the MPS2's
 * 25 MHz; pil_clock_rv32.h: mcycle, which QEMU's RISC-V CPUs count in virtual nanoseconds
 * under -icount), and the instructions between two readings are their time over 2^S ns.
 */
#ifndef SNAKE_PIL_CLOCK_H
#define SNAKE_PIL_CLOCK_H

#include <stdint.h>

#ifndef SNAKE_PIL_ICOUNT_SHIFT
#error "build with -DSNAKE_PIL_ICOUNT_SHIFT=N, the -icount shift QEMU runs the image with (make -C firmware mcu-pil)"
#endif

#define SNAKE_PIL_NS_PER_INSTR (1u << SNAKE_PIL_ICOUNT_SHIFT)

/* Each board's file gives, inline so that a reading costs the fewest instructions:
 *   void snake_pil_clock_init(void)                    start the counter;
 *   uint32_t snake_pil_clock_now(void)                 its reading now;
 *   uint32_t snake_pil_clock_instructions(uint32_t b)  instructions since the reading b
 *                                                      (spans under a few hundred million). */
#if defined(__riscv)
#include "pil_clock_rv32.h"
#elif defined(__ARM_ARCH_6M__) /* the one v6-M board here: the micro:bit's nRF51822 */
#include "pil_clock_nrf51.h"
#elif defined(__ARM_ARCH)
#include "pil_clock_cortex_m.h"
#else
#error "pil_clock.h: no PIL clock for this architecture (firmware/port/mcu/pil_clock_*.h)"
#endif

#endif /* SNAKE_PIL_CLOCK_H */
