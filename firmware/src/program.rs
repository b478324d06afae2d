//! What the firmware binaries share around their work: ending with a message and a
//! status, the `key=PATH` words of the command line, filling a buffer from a file, the
//! calibrated instruction counter and the end of a run.
use crate::instructions::InstructionCounter;
use crate::semihosting::{self, Error, File, LineWriter, Words};
use core::ffi::CStr;
use core::fmt::Write;

/// Prints `<program>: FAILED: <what>` and exits with `status`.
pub fn fail(out: &mut LineWriter, program: &str, status: u32, what: core::fmt::Arguments<'_>) -> ! {
    let _ = writeln!(out, "{program}: FAILED: {what}");
    out.flush();
    semihosting::exit(status)
}

/// The value of `key=PATH` on the command line, or [`fail`] with status 10.
pub fn path_argument<'a>(
    out: &mut LineWriter,
    program: &str,
    words: Words<'a>,
    key: &str,
) -> &'a CStr {
    match semihosting::argument(words, key) {
        Some(v) => v,
        None => fail(
            out,
            program,
            10,
            format_args!("no {key}=PATH on the command line (QEMU -append)"),
        ),
    }
}

/// Reads from `file` until `buf` is full or the file ends; the bytes read.
pub fn fill(file: &mut File, buf: &mut [u8]) -> Result<usize, Error> {
    let mut done = 0;
    while done < buf.len() {
        match file.read(&mut buf[done..])? {
            0 => break,
            n => done += n,
        }
    }
    Ok(done)
}

/// The instruction counter, calibrated, or [`fail`] with status 12.
pub fn instruction_counter(out: &mut LineWriter, program: &str) -> InstructionCounter {
    match InstructionCounter::calibrate() {
        Ok(c) => c,
        Err(e) => fail(
            out,
            program,
            12,
            format_args!("instruction counter: {e:?} (QEMU needs -icount shift=0)"),
        ),
    }
}

/// Ends a run: [`fail`] with status 1 if the measured code reached the painted stack
/// limit (`what`: the code measured), else `<program>: OK` and exit status 0.
pub fn finish(out: &mut LineWriter, program: &str, stack_limit_reached: bool, what: &str) -> ! {
    if stack_limit_reached {
        fail(
            out,
            program,
            1,
            format_args!("{what} reached the painted stack limit"),
        );
    }
    let _ = writeln!(out, "{program}: OK");
    out.flush();
    semihosting::exit(0)
}

/// The command line's words (QEMU `-append`), read into `line`, or [`fail`] with
/// status 10.
pub fn command_line<'a>(out: &mut LineWriter, program: &str, line: &'a mut [u8]) -> Words<'a> {
    match semihosting::command_line_words(line) {
        Ok(w) => w,
        Err(e) => fail(out, program, 10, format_args!("command line: {e:?}")),
    }
}
