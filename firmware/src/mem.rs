//! Word-aligned copy and fill: the AEABI entry points (`__aeabi_memcpy4`/`8`,
//! `__aeabi_memset4`/`8`, `__aeabi_memclr4`/`8`) that the compiler calls for the moves
//! and zeroing of arrays and structs whose alignment it knows.
//!
//! compiler-builtins defines them as weak symbols, a loop over one word at a time (five
//! instructions a word); these strong definitions replace them at link time. Eight words
//! move per `ldmia`/`stmia` pair, then single words, then bytes. In the FBW step of the
//! eVTOL (about 4 000 bytes moved or zeroed a step: arrays of the allocator, the step's
//! outputs) that took the copies from about 4 000 instructions a step to a few hundred
//! (`scripts/run-firmware-pil`). Under QEMU's `-icount` an `ldm`/`stm` counts as one
//! instruction; on a Cortex-M4 it takes 1 + n cycles, so the cycles saved are about half
//! the word loop's, not nine tenths. A flight computer's C library (newlib's, for
//! example) provides routines of the same kind.
//!
//! The smoke program (`src/main.rs`) checks copies and fills of 0 to 100 bytes against
//! byte-wise references.
use core::arch::global_asm;

global_asm!(
    // __aeabi_memcpy4(dst r0, src r1, n r2), both 4-byte aligned; n any size.
    ".section .text.__aeabi_memcpy4, \"ax\", %progbits",
    ".global __aeabi_memcpy4",
    ".global __aeabi_memcpy8",
    ".type __aeabi_memcpy4, %function",
    ".type __aeabi_memcpy8, %function",
    ".thumb_func",
    "__aeabi_memcpy4:",
    ".thumb_func",
    "__aeabi_memcpy8:",
    "    push {{r4-r10, lr}}",
    "    subs r2, r2, #32",
    "    blo 2f",
    "1:  ldmia r1!, {{r3-r10}}",
    "    stmia r0!, {{r3-r10}}",
    "    subs r2, r2, #32",
    "    bhs 1b",
    "2:  adds r2, r2, #28", // n - 4 (the words left: 0 to 7)
    "    blo 4f",
    "3:  ldr r3, [r1], #4",
    "    str r3, [r0], #4",
    "    subs r2, r2, #4",
    "    bhs 3b",
    "4:  adds r2, r2, #4", // bytes left: 0 to 3
    "    beq 6f",
    "5:  ldrb r3, [r1], #1",
    "    strb r3, [r0], #1",
    "    subs r2, r2, #1",
    "    bne 5b",
    "6:  pop {{r4-r10, pc}}",
    ".size __aeabi_memcpy4, . - __aeabi_memcpy4",
    "",
    // __aeabi_memclr4(dst r0, n r1) and __aeabi_memset4(dst r0, n r1, c r2), dst 4-byte
    // aligned; the fill value is the low byte of c.
    ".section .text.__aeabi_memset4, \"ax\", %progbits",
    ".global __aeabi_memclr4",
    ".global __aeabi_memclr8",
    ".global __aeabi_memset4",
    ".global __aeabi_memset8",
    ".type __aeabi_memclr4, %function",
    ".type __aeabi_memclr8, %function",
    ".type __aeabi_memset4, %function",
    ".type __aeabi_memset8, %function",
    ".thumb_func",
    "__aeabi_memclr4:",
    ".thumb_func",
    "__aeabi_memclr8:",
    "    movs r2, #0",
    "    b 7f",
    ".thumb_func",
    "__aeabi_memset4:",
    ".thumb_func",
    "__aeabi_memset8:",
    "    and r2, r2, #255",
    "    orr r2, r2, r2, lsl #8",
    "    orr r2, r2, r2, lsl #16",
    "7:  push {{r4-r8, lr}}",
    "    mov r3, r2",
    "    mov r4, r2",
    "    mov r5, r2",
    "    mov r6, r2",
    "    mov r7, r2",
    "    mov r8, r2",
    "    mov r12, r2",
    "    subs r1, r1, #32",
    "    blo 2f",
    "1:  stmia r0!, {{r2-r8, r12}}",
    "    subs r1, r1, #32",
    "    bhs 1b",
    "2:  adds r1, r1, #28", // n - 4 (the words left: 0 to 7)
    "    blo 4f",
    "3:  str r2, [r0], #4",
    "    subs r1, r1, #4",
    "    bhs 3b",
    "4:  adds r1, r1, #4", // bytes left: 0 to 3
    "    beq 6f",
    "5:  strb r2, [r0], #1",
    "    subs r1, r1, #1",
    "    bne 5b",
    "6:  pop {{r4-r8, pc}}",
    ".size __aeabi_memclr4, . - __aeabi_memclr4",
);

unsafe extern "aapcs" {
    fn __aeabi_memcpy4(dst: *mut u8, src: *const u8, n: usize);
    fn __aeabi_memset4(dst: *mut u8, n: usize, c: i32);
    fn __aeabi_memclr4(dst: *mut u8, n: usize);
}

/// Checks the three routines on every length from 0 to 100 bytes, from and to 4-byte
/// aligned buffers, against byte-wise references: the bytes in range copied or filled,
/// the guard bytes around them untouched. The first failure: `(routine, length)`.
pub fn check() -> Result<(), (&'static str, usize)> {
    const LEN: usize = 100;
    const GUARD: usize = 8;
    #[repr(align(8))]
    struct Buffer([u8; LEN + 2 * GUARD]);
    let mut src = Buffer([0; LEN + 2 * GUARD]);
    for (k, b) in src.0.iter_mut().enumerate() {
        *b = (k as u8).wrapping_mul(37).wrapping_add(11);
    }
    for n in 0..=LEN {
        for routine in ["__aeabi_memcpy4", "__aeabi_memset4", "__aeabi_memclr4"] {
            let mut dst = Buffer([0xA5; LEN + 2 * GUARD]);
            let d = dst.0[GUARD..].as_mut_ptr();
            let n_in = core::hint::black_box(n);
            let expected = |k: usize| -> u8 {
                match routine {
                    "__aeabi_memcpy4" => src.0[GUARD + k],
                    "__aeabi_memset4" => 0x3C,
                    _ => 0,
                }
            };
            // SAFETY: `d` and the source are 4-byte aligned (GUARD is a multiple of 8 in
            // 8-aligned buffers), do not overlap and are valid for LEN >= n bytes.
            unsafe {
                match routine {
                    "__aeabi_memcpy4" => __aeabi_memcpy4(d, src.0[GUARD..].as_ptr(), n_in),
                    "__aeabi_memset4" => __aeabi_memset4(d, n_in, 0x1_3C),
                    _ => __aeabi_memclr4(d, n_in),
                }
            }
            let dst = core::hint::black_box(&dst);
            for (k, &b) in dst.0.iter().enumerate() {
                let want = if (GUARD..GUARD + n).contains(&k) {
                    expected(k - GUARD)
                } else {
                    0xA5
                };
                if b != want {
                    return Err((routine, n));
                }
            }
        }
    }
    Ok(())
}
