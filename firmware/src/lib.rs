//! Runtime and measuring tools for tiltsim's Cortex-M4F firmware binaries (no heap, no
//! runtime crates).
//!
//! - `rt` (private): vector table and reset handler; the reset handler calls the
//!   binary's `#[no_mangle] extern "C" fn firmware_main() -> !`.
//! - [`semihosting`]: console, exit status, host files and the command line.
//! - [`instructions`]: instruction counts under QEMU's `-icount shift=0` (SysTick).
//! - [`stack`]: worst-case stack of a closure by stack painting.
//! - [`program`]: failing with a message and a status, `key=PATH` arguments, filling a
//!   buffer from a file.
//! - [`mem`]: word-aligned copy and fill routines (`__aeabi_memcpy4` …) in place of
//!   compiler-builtins' word-at-a-time ones, and their check.
//!
//! A panic prints `firmware: PANIC: <message>` and exits with status 101; an unexpected
//! exception prints `firmware: FAULT ...` and exits with status 3.
//!
//! A binary:
//!
//! ```ignore
//! #![no_std]
//! #![no_main]
//! use firmware::semihosting;
//!
//! #[no_mangle]
//! pub extern "C" fn firmware_main() -> ! {
//!     semihosting::write0(c"hello\n");
//!     semihosting::exit(0)
//! }
//! ```
#![no_std]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod instructions;
pub mod mem;
pub mod program;
mod rt;
pub mod semihosting;
pub mod stack;

use core::fmt::Write;

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let mut out = semihosting::LineWriter::new();
    let _ = writeln!(out, "firmware: PANIC: {info}");
    out.flush();
    semihosting::exit(101)
}
