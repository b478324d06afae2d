/* Linker script of the firmware smoke program (ld.lld). The memory regions CODE and
 * RAM come from memory.x. Symbols used by the reset handler in src/rt.rs:
 *   _stack_top        initial main stack pointer (end of RAM, full-descending stack)
 *   _sdata, _edata    .data in RAM, copied from _sidata (its load address in CODE)
 *   _sbss, _ebss      .bss in RAM, zeroed
 * All section boundaries are 4-byte aligned, the reset handler copies words. */
INCLUDE memory.x

ENTRY(Reset)

SECTIONS
{
    .vector_table ORIGIN(CODE) :
    {
        KEEP(*(.vector_table))
    } > CODE

    .text :
    {
        *(.text .text.*)
        . = ALIGN(4);
    } > CODE

    .rodata :
    {
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > CODE

    /* Unwind tables: unused (panic = "abort"), kept only so they have a home. */
    .ARM.extab :
    {
        *(.ARM.extab .ARM.extab.*)
    } > CODE

    .ARM.exidx :
    {
        *(.ARM.exidx .ARM.exidx.*)
        . = ALIGN(4);
    } > CODE

    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > CODE
    _sidata = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    _stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
