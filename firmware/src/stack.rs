//! Worst-case stack use of a closure, measured by stack painting.
//!
//! The free part of the main stack, from [`_stack_bottom`] + [`MARGIN_BYTES`] up to the
//! current stack pointer `sp`, is filled with [`PAINT`]; the closure runs; the lowest
//! word that no longer holds the pattern, at address `a`, bounds how deep the stack went:
//!
//! ```text
//! used bytes = sp − a        (the call's own frame included)
//! ```
//!
//! The stack is full-descending (Cortex-M), so everything the closure pushes lies below
//! `sp`. The margin of [`MARGIN_BYTES`] at the bottom is never painted: if the closure
//! overwrote the lowest painted word it may have gone further, and the result says so
//! ([`StackUsage::reached_limit`]). A word the closure wrote with exactly the pattern's
//! value and never touched below is missed (the pattern is chosen to be unlikely as data
//! or address). An exception taken while the closure runs is counted with it (its frame
//! is pushed on the same stack).
//!
//! The painting is one `asm!` loop inside [`measure`] that reads `sp` itself, so no
//! compiled code runs below `sp` between painting and the call; the closure is called
//! through a function that is never inlined, so its frame lies below `sp`.
use core::arch::asm;
use core::ptr::{addr_of, read_volatile};

extern "C" {
    /// Lowest address of the main stack (link.x).
    static _stack_bottom: u32;
}

/// The paint pattern.
pub const PAINT: u32 = 0xC5AC_CE55;
/// Bytes at the bottom of the stack left unpainted (a guard against painting over
/// anything that might live there, and the limit of what can be measured).
pub const MARGIN_BYTES: usize = 64;

/// What [`measure`] found.
#[derive(Clone, Copy, Debug)]
pub struct StackUsage {
    /// Deepest stack use below the caller's stack pointer [bytes].
    pub used_bytes: usize,
    /// Bytes that were painted: the free stack below the caller's stack pointer, less
    /// the margin (the most that can be measured).
    pub painted_bytes: usize,
    /// True if the lowest painted word was overwritten: the closure reached the margin,
    /// and may have gone further.
    pub reached_limit: bool,
}

/// Run `f`, returning its result and its worst-case stack use.
#[inline(never)]
pub fn measure<R>(f: impl FnOnce() -> R) -> (R, StackUsage) {
    // Only the address of the linker symbol is taken (no read).
    let low = addr_of!(_stack_bottom) as usize + MARGIN_BYTES;
    let sp: usize;
    // SAFETY: writes only words in [low, sp): the free part of the stack below this
    // function's frame, which nothing else owns. `low` is 8-byte aligned (link.x aligns
    // the stack to 8, MARGIN_BYTES is a multiple of 8) and so is `sp`.
    unsafe {
        asm!(
            "mov {sp}, sp",
            "2:",
            "cmp {p}, {sp}",
            "bhs 3f",
            "str {pattern}, [{p}], #4",
            "b 2b",
            "3:",
            sp = out(reg) sp,
            p = inout(reg) low => _,
            pattern = in(reg) PAINT,
            options(nostack),
        );
    }
    let r = call(f);
    let mut lowest = sp;
    let mut a = low;
    while a < sp {
        // SAFETY: `a` is a word of the stack in [low, sp), below this function's frame.
        if unsafe { read_volatile(a as *const u32) } != PAINT {
            lowest = a;
            break;
        }
        a += 4;
    }
    let usage = StackUsage {
        used_bytes: sp - lowest,
        painted_bytes: sp.saturating_sub(low),
        reached_limit: lowest == low,
    };
    (r, usage)
}

/// A call that is never inlined, so `f`'s locals are in a frame below the painted `sp`.
#[inline(never)]
fn call<R>(f: impl FnOnce() -> R) -> R {
    f()
}
