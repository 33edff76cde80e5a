/*
 * The MPS2 AN385 (m3) and AN386 (m4f) boards as QEMU models them: one 25 MHz clock, which
 * SysTick counts and which is the UART's PCLK, and UART0's base.
 */
#ifndef SNAKE_MPS2_H
#define SNAKE_MPS2_H

#define SNAKE_MPS2_SYSCLK_HZ 25000000u
#define SNAKE_MPS2_UART0_BASE 0x40004000u

#endif /* SNAKE_MPS2_H */
