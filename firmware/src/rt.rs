//! Minimal Cortex-M4F runtime: the vector table and the reset handler.
//!
//! Written in assembly so that nothing compiled from Rust runs before the FPU is enabled,
//! `.data` is initialised and `.bss` is zeroed. The linker script (`link.x`) provides
//! `_stack_top`, `_sdata`/`_edata`/`_sidata` and `_sbss`/`_ebss`, all 4-byte aligned.
//! Interrupts stay disabled at the NVIC (none are enabled), so only the 16 system
//! exception entries are present; SysTick counts timer periods (`instructions`), every
//! other exception ends the program with a failure status.
use core::arch::global_asm;

global_asm!(
    // Vector table, placed at 0x0000_0000 by link.x (VTOR resets to 0).
    ".section .vector_table, \"a\", %progbits",
    ".p2align 2",
    ".global __vector_table",
    "__vector_table:",
    ".word _stack_top", //     0: initial main stack pointer
    ".word Reset",      //     1: reset
    ".word {fault}",    //     2: NMI
    ".word {fault}",    //     3: HardFault
    ".word {fault}",    //     4: MemManage
    ".word {fault}",    //     5: BusFault
    ".word {fault}",    //     6: UsageFault
    ".word 0, 0, 0, 0", //  7-10: reserved
    ".word {fault}",    //    11: SVCall
    ".word {fault}",    //    12: DebugMonitor
    ".word 0",          //    13: reserved
    ".word {fault}",    //    14: PendSV
    ".word {systick}",  //    15: SysTick (counts timer periods, src/instructions.rs)
    "",
    ".section .text.Reset, \"ax\", %progbits",
    ".global Reset",
    ".type Reset, %function",
    ".thumb_func",
    "Reset:",
    // CPACR (0xE000_ED88) bits 20-23: full access to CP10/CP11, i.e. the FPU. The
    // target is hard-float, so Rust code may use s/d registers anywhere.
    "    ldr r0, =0xE000ED88",
    "    ldr r1, [r0]",
    "    orr r1, r1, #0x00F00000",
    "    str r1, [r0]",
    "    dsb",
    "    isb",
    // Copy .data from its load address in CODE to RAM.
    "    ldr r0, =_sdata",
    "    ldr r1, =_edata",
    "    ldr r2, =_sidata",
    "1:  cmp r0, r1",
    "    bhs 2f",
    "    ldr r3, [r2], #4",
    "    str r3, [r0], #4",
    "    b 1b",
    // Zero .bss.
    "2:  ldr r0, =_sbss",
    "    ldr r1, =_ebss",
    "    movs r3, #0",
    "3:  cmp r0, r1",
    "    bhs 4f",
    "    str r3, [r0], #4",
    "    b 3b",
    "4:  bl firmware_main", // defined by the binary
    "    udf #0", // main never returns
    ".ltorg",
    ".size Reset, . - Reset",
    fault = sym fault_handler,
    systick = sym crate::instructions::systick_handler,
);

/// Handler of every exception: report and exit with status 3.
extern "C" fn fault_handler() -> ! {
    crate::semihosting::write0(c"firmware: FAULT (unexpected exception)\n");
    crate::semihosting::exit(3)
}
