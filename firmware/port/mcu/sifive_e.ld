/* QEMU sifive_e (SiFive E31, RV32IMAC): the mask ROM jumps to 0x20400000 in the XIP flash;
 * 16 KB DTIM RAM at 0x80000000. */
ENTRY(_start)
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x20400000, LENGTH = 12M
    RAM   (rwx) : ORIGIN = 0x80000000, LENGTH = 16K
}
_stack_top = ORIGIN(RAM) + LENGTH(RAM);
SECTIONS
{
    .text : {
        KEEP(*(.text.start))
        *(.text*)
        *(.rodata*)
        *(.srodata*)
        . = ALIGN(4);
    } > FLASH
    _data_load = LOADADDR(.data);
    .data : {
        _data_start = .;
        *(.data*)
        *(.sdata*)
        . = ALIGN(4);
        _data_end = .;
    } > RAM AT > FLASH
    .bss (NOLOAD) : {
        _bss_start = .;
        *(.bss*)
        *(.sbss*)
        *(COMMON)
        . = ALIGN(4);
        _bss_end = .;
    } > RAM
    __global_pointer$ = _data_start + 0x800;
}
