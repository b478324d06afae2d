//! Arm semihosting (console output and exit through the debugger / QEMU), no heap.
//!
//! A call is `bkpt 0xAB` in Thumb state with the operation number in r0 and its
//! parameter in r1; the result comes back in r0. QEMU needs
//! `-semihosting-config enable=on`; on real hardware without a debugger attached the
//! `bkpt` raises a HardFault instead.
use core::arch::asm;
use core::ffi::CStr;
use core::fmt;

const SYS_WRITE0: usize = 0x04;
const SYS_EXIT: usize = 0x18;
const SYS_EXIT_EXTENDED: usize = 0x20;
/// angel_SWIreason_ReportException reasons.
const ADP_STOPPED_APPLICATION_EXIT: usize = 0x2_0026;
const ADP_STOPPED_RUN_TIME_ERROR_UNKNOWN: usize = 0x2_0023;

/// One semihosting call.
///
/// # Safety
/// `arg` must be what operation `op` expects (for most operations, a pointer to a
/// valid parameter block or string).
unsafe fn call(op: usize, arg: usize) -> usize {
    let ret: usize;
    // SAFETY: per the caller; the host may read memory through `arg` (no `nomem`).
    unsafe {
        asm!("bkpt #0xab", inout("r0") op => ret, in("r1") arg, options(nostack));
    }
    ret
}

/// Write a NUL-terminated string to the host's console (SYS_WRITE0).
pub fn write0(s: &CStr) {
    // SAFETY: SYS_WRITE0 takes a pointer to a NUL-terminated string.
    unsafe { call(SYS_WRITE0, s.as_ptr() as usize) };
}

/// End the program with exit status `status` (QEMU exits with it).
///
/// Uses SYS_EXIT_EXTENDED (semihosting v2) to pass the status; if the host does not
/// support it, falls back to SYS_EXIT, which on A32/T32 only tells success (status 0)
/// from failure. Never returns.
pub fn exit(status: u32) -> ! {
    let block = [ADP_STOPPED_APPLICATION_EXIT, status as usize];
    // SAFETY: SYS_EXIT_EXTENDED takes a pointer to a two-word block.
    unsafe { call(SYS_EXIT_EXTENDED, block.as_ptr() as usize) };
    let reason = if status == 0 {
        ADP_STOPPED_APPLICATION_EXIT
    } else {
        ADP_STOPPED_RUN_TIME_ERROR_UNKNOWN
    };
    // SAFETY: on A32/T32 SYS_EXIT takes the reason code itself, not a pointer.
    unsafe { call(SYS_EXIT, reason) };
    loop {
        // SAFETY: waits for an interrupt; none are enabled, so this parks the core.
        unsafe { asm!("wfi", options(nomem, nostack)) };
    }
}

/// A line buffer for `write!`: text is collected on the stack and sent with SYS_WRITE0
/// at every newline, when the buffer is full, and by [`LineWriter::flush`].
pub struct LineWriter {
    buf: [u8; 128],
    len: usize,
}

impl LineWriter {
    /// An empty buffer.
    pub const fn new() -> Self {
        Self { buf: [0; 128], len: 0 }
    }

    /// Send the buffered text, if any.
    pub fn flush(&mut self) {
        if self.len == 0 {
            return;
        }
        self.buf[self.len] = 0;
        if let Ok(s) = CStr::from_bytes_until_nul(&self.buf[..=self.len]) {
            write0(s);
        }
        self.len = 0;
    }
}

impl fmt::Write for LineWriter {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for &b in s.as_bytes() {
            // Keep one byte for the terminating NUL; an embedded NUL would cut the line.
            if self.len == self.buf.len() - 1 {
                self.flush();
            }
            self.buf[self.len] = if b == 0 { b'?' } else { b };
            self.len += 1;
            if b == b'\n' {
                self.flush();
            }
        }
        Ok(())
    }
}
