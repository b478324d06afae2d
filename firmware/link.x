/* Linker script of the firmware programs (ld.lld). The memory regions CODE and
 * RAM come from memory.x. Symbols used by src/rt.rs and src/stack.rs:
 *   _stack_bottom     lowest address of the main stack (start of RAM)
 *   _stack_top        initial main stack pointer (full-descending stack, 8-byte aligned)
 *   _sdata, _edata    .data in RAM, copied from _sidata (its load address in CODE)
 *   _sbss, _ebss      .bss in RAM, zeroed
 * All section boundaries are 4-byte aligned, the reset handler copies words.
 *
 * RAM layout: the stack reservation (.stack, _stack_size bytes) comes first, then .data
 * and .bss, so a stack overflow runs off the start of RAM instead of overwriting the
 * statics (on an STM32F4 below 0x2000_0000 there is no RAM; on mps2-an386 writes there
 * are ignored). Static RAM of the program = .stack + .data + .bss (see
 * scripts/lib/firmware.sh). */
INCLUDE memory.x

/* Main stack reservation. The processor-in-the-loop firmware's start-up (the parameter
 * check and the cascade's construction, which build the 8-KiB FBW cascade by value)
 * needs between 32 and 40 KiB; its FBW step about 5 KiB (printed); the smoke program
 * far less. */
_stack_size = 40K;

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

    .stack (NOLOAD) : ALIGN(8)
    {
        _stack_bottom = .;
        . += _stack_size;
        . = ALIGN(8);
        _stack_top = .;
    } > RAM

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
}

ASSERT(_stack_bottom == ORIGIN(RAM), "link.x: .stack must be first in RAM")
