//! Arm semihosting: console output, exit status, host files and the command line; no heap.
//!
//! A call is `bkpt 0xAB` in Thumb state with the operation number in r0 and its
//! parameter in r1 (for most operations a pointer to a block of words); the result comes
//! back in r0 ("Semihosting for AArch32 and AArch64", Arm, version 3.0, §5). QEMU needs
//! `-semihosting-config enable=on`; on real hardware without a debugger attached the
//! `bkpt` raises a HardFault instead.
//!
//! Operations used here (numbers from §5 of the specification):
//!
//! | op | number | block | result |
//! |---|---|---|---|
//! | SYS_OPEN | 0x01 | name (NUL-terminated), mode, name length | handle, or −1 |
//! | SYS_CLOSE | 0x02 | handle | 0, or −1 |
//! | SYS_WRITE0 | 0x04 | (r1 is the string itself) | — |
//! | SYS_WRITE | 0x05 | handle, buffer, length | bytes *not* written |
//! | SYS_READ | 0x06 | handle, buffer, length | bytes *not* read (= length at end of file) |
//! | SYS_FLEN | 0x0C | handle | file length, or −1 |
//! | SYS_ERRNO | 0x13 | — | the host's errno of the last failed call |
//! | SYS_GET_CMDLINE | 0x15 | buffer, size (in/out) | 0, or −1 if it does not fit |
//! | SYS_EXIT | 0x18 | (r1 is the reason code) | — |
//! | SYS_EXIT_EXTENDED | 0x20 | reason, status | — |
//!
//! Every file operation returns `Result<_, Error>`; a failed host call carries the
//! operation and the host's errno (from SYS_ERRNO). Buffers are the caller's.
//!
//! QEMU builds the command line of SYS_GET_CMDLINE from `-semihosting-config arg=…`, or,
//! when there is none, from the `-kernel` file name followed by the words of `-append`,
//! joined by single spaces (so a word cannot contain a space).
use core::arch::asm;
use core::ffi::CStr;
use core::fmt;

const SYS_OPEN: usize = 0x01;
const SYS_CLOSE: usize = 0x02;
const SYS_WRITE0: usize = 0x04;
const SYS_WRITE: usize = 0x05;
const SYS_READ: usize = 0x06;
const SYS_FLEN: usize = 0x0C;
const SYS_ERRNO: usize = 0x13;
const SYS_GET_CMDLINE: usize = 0x15;
const SYS_EXIT: usize = 0x18;
const SYS_EXIT_EXTENDED: usize = 0x20;
/// angel_SWIreason_ReportException reasons.
const ADP_STOPPED_APPLICATION_EXIT: usize = 0x2_0026;
const ADP_STOPPED_RUN_TIME_ERROR_UNKNOWN: usize = 0x2_0023;
/// The −1 that failed calls return in r0.
const FAILED: usize = usize::MAX;

/// One semihosting call.
///
/// # Safety
/// `arg` must be what operation `op` expects (for most operations, a pointer to a
/// valid parameter block or string; buffers named in a block must be valid for the
/// host's reads or writes of the given length).
unsafe fn call(op: usize, arg: usize) -> usize {
    let ret: usize;
    // SAFETY: per the caller; the host may read and write memory through `arg` (no
    // `nomem`, no `readonly`).
    unsafe {
        asm!("bkpt #0xab", inout("r0") op => ret, in("r1") arg, options(nostack));
    }
    ret
}

/// A semihosting operation, named in errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    Open,
    Close,
    Write,
    Read,
    Flen,
    GetCmdline,
}

/// Why a semihosting file operation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The host refused operation `op`; `errno` is the host's error number (SYS_ERRNO,
    /// e.g. 2 = ENOENT on Linux).
    Host { op: Op, errno: usize },
    /// The host wrote or read only `done` of `requested` bytes.
    Short {
        op: Op,
        done: usize,
        requested: usize,
    },
    /// A file of `len` bytes does not fit the caller's buffer of `capacity` bytes.
    TooLarge { len: usize, capacity: usize },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Host { op, errno } => write!(f, "{op:?} failed on the host (errno {errno})"),
            Error::Short {
                op,
                done,
                requested,
            } => {
                write!(f, "{op:?} transferred {done} of {requested} bytes")
            }
            Error::TooLarge { len, capacity } => {
                write!(
                    f,
                    "file of {len} bytes does not fit a buffer of {capacity} bytes"
                )
            }
        }
    }
}

/// The host's errno of the last failed call.
fn errno() -> usize {
    // SAFETY: SYS_ERRNO takes no parameter (r1 must be 0).
    unsafe { call(SYS_ERRNO, 0) }
}

fn host_error(op: Op) -> Error {
    Error::Host { op, errno: errno() }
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

/// How a host file is opened (the binary modes of SYS_OPEN: no newline translation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `"rb"` (mode 1): read an existing file.
    Read,
    /// `"wb"` (mode 5): create or truncate, then write.
    Write,
}

impl Mode {
    const fn number(self) -> usize {
        match self {
            Mode::Read => 1,
            Mode::Write => 5,
        }
    }
}

/// An open host file; closed when dropped (a close error is then ignored; call
/// [`File::close`] to see it).
pub struct File {
    handle: usize,
}

impl File {
    /// Open host file `path` (SYS_OPEN). With QEMU's `target=native`, a relative path is
    /// relative to QEMU's working directory.
    pub fn open(path: &CStr, mode: Mode) -> Result<Self, Error> {
        let block = [path.as_ptr() as usize, mode.number(), path.count_bytes()];
        // SAFETY: SYS_OPEN takes [NUL-terminated name, mode, length without the NUL].
        let handle = unsafe { call(SYS_OPEN, block.as_ptr() as usize) };
        if handle == FAILED {
            Err(host_error(Op::Open))
        } else {
            Ok(Self { handle })
        }
    }

    /// The file's length in bytes (SYS_FLEN).
    pub fn len(&self) -> Result<usize, Error> {
        let block = [self.handle];
        // SAFETY: SYS_FLEN takes [handle].
        let len = unsafe { call(SYS_FLEN, block.as_ptr() as usize) };
        if len == FAILED {
            Err(host_error(Op::Flen))
        } else {
            Ok(len)
        }
    }

    /// Read up to `buf.len()` bytes (SYS_READ); returns how many were read (fewer at the
    /// end of the file, 0 at its end).
    pub fn read(&mut self, buf: &mut [u8]) -> Result<usize, Error> {
        let block = [self.handle, buf.as_mut_ptr() as usize, buf.len()];
        // SAFETY: SYS_READ takes [handle, buffer, length]; `buf` is writable for its length.
        let not_read = unsafe { call(SYS_READ, block.as_ptr() as usize) };
        if not_read > buf.len() {
            // −1, or a count the specification does not allow.
            Err(host_error(Op::Read))
        } else {
            Ok(buf.len() - not_read)
        }
    }

    /// Write all of `bytes` (SYS_WRITE).
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let block = [self.handle, bytes.as_ptr() as usize, bytes.len()];
        // SAFETY: SYS_WRITE takes [handle, buffer, length]; `bytes` is readable.
        let not_written = unsafe { call(SYS_WRITE, block.as_ptr() as usize) };
        match not_written {
            0 => Ok(()),
            n if n <= bytes.len() => Err(Error::Short {
                op: Op::Write,
                done: bytes.len() - n,
                requested: bytes.len(),
            }),
            _ => Err(host_error(Op::Write)),
        }
    }

    /// Close the file (SYS_CLOSE), reporting a failure.
    pub fn close(self) -> Result<(), Error> {
        let handle = self.handle;
        core::mem::forget(self);
        close_handle(handle)
    }
}

impl Drop for File {
    fn drop(&mut self) {
        let _ = close_handle(self.handle);
    }
}

fn close_handle(handle: usize) -> Result<(), Error> {
    let block = [handle];
    // SAFETY: SYS_CLOSE takes [handle].
    if unsafe { call(SYS_CLOSE, block.as_ptr() as usize) } == 0 {
        Ok(())
    } else {
        Err(host_error(Op::Close))
    }
}

/// Read the whole host file `path` into the start of `buf`; returns its length.
///
/// Fails with [`Error::TooLarge`] (before reading) if the file is longer than `buf`, and
/// with [`Error::Short`] if the host delivers fewer bytes than SYS_FLEN announced.
pub fn read_file(path: &CStr, buf: &mut [u8]) -> Result<usize, Error> {
    let mut file = File::open(path, Mode::Read)?;
    let len = file.len()?;
    if len > buf.len() {
        return Err(Error::TooLarge {
            len,
            capacity: buf.len(),
        });
    }
    let mut done = 0;
    while done < len {
        let n = file.read(&mut buf[done..len])?;
        if n == 0 {
            return Err(Error::Short {
                op: Op::Read,
                done,
                requested: len,
            });
        }
        done += n;
    }
    file.close()?;
    Ok(len)
}

/// Create (or truncate) host file `path` and write `bytes` to it.
pub fn write_file(path: &CStr, bytes: &[u8]) -> Result<(), Error> {
    let mut file = File::open(path, Mode::Write)?;
    file.write_all(bytes)?;
    file.close()
}

/// The program's command line (SYS_GET_CMDLINE), read into `buf` and split into words
/// in place: every space becomes a NUL, so each word is a `&CStr` that can be passed to
/// [`File::open`] as it is. The first word is the program (for QEMU, the `-kernel` file).
///
/// Fails with [`Error::Host`] if the line (with its NUL) does not fit `buf` (QEMU then
/// returns −1).
pub fn command_line_words(buf: &mut [u8]) -> Result<Words<'_>, Error> {
    let mut block = [buf.as_mut_ptr() as usize, buf.len()];
    // SAFETY: SYS_GET_CMDLINE takes [buffer, size]; the host writes at most `size` bytes
    // (the line and its NUL) into `buf` and the line's length into the second word.
    let ret = unsafe { call(SYS_GET_CMDLINE, block.as_mut_ptr() as usize) };
    if ret != 0 {
        return Err(host_error(Op::GetCmdline));
    }
    let len = block[1];
    if len >= buf.len() {
        return Err(Error::TooLarge {
            len: len + 1,
            capacity: buf.len(),
        });
    }
    buf[len] = 0;
    for b in &mut buf[..len] {
        if *b == b' ' {
            *b = 0;
        }
    }
    Ok(Words { rest: &buf[..=len] })
}

/// Iterator over the words of [`command_line_words`]; empty words (double spaces) are
/// skipped.
#[derive(Clone)]
pub struct Words<'a> {
    rest: &'a [u8],
}

impl<'a> Iterator for Words<'a> {
    type Item = &'a CStr;

    fn next(&mut self) -> Option<&'a CStr> {
        loop {
            let word = CStr::from_bytes_until_nul(self.rest).ok()?;
            self.rest = &self.rest[word.count_bytes() + 1..];
            if !word.is_empty() {
                return Some(word);
            }
        }
    }
}

/// The value of the first word `key=value` (value not empty) among `words`, if any.
pub fn argument<'a>(words: Words<'a>, key: &str) -> Option<&'a CStr> {
    for word in words {
        let bytes = word.to_bytes_with_nul();
        if bytes.len() > key.len() + 2
            && bytes.starts_with(key.as_bytes())
            && bytes[key.len()] == b'='
        {
            return CStr::from_bytes_with_nul(&bytes[key.len() + 1..]).ok();
        }
    }
    None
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
        Self {
            buf: [0; 128],
            len: 0,
        }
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

/// A `fmt::Write` sink into a caller's byte buffer (no heap); fails when full.
pub struct BufWriter<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl<'a> BufWriter<'a> {
    /// An empty writer over `buf`.
    pub fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, len: 0 }
    }

    /// The bytes written so far.
    pub fn bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    /// Append raw bytes; fails (appending nothing) if they do not fit.
    pub fn write_bytes(&mut self, bytes: &[u8]) -> fmt::Result {
        let end = self.len.checked_add(bytes.len()).ok_or(fmt::Error)?;
        self.buf
            .get_mut(self.len..end)
            .ok_or(fmt::Error)?
            .copy_from_slice(bytes);
        self.len = end;
        Ok(())
    }
}

impl fmt::Write for BufWriter<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.write_bytes(s.as_bytes())
    }
}
