//! Check of the semihosting file operations on host files named on the command line.
//!
//! The host (scripts/run-firmware-smoke) starts QEMU with `-append "in=IN out=OUT"` and
//! writes [`EXPECTED_INPUT`] to IN. The firmware reads its command line
//! (SYS_GET_CMDLINE), reads IN whole into a fixed buffer (SYS_OPEN, SYS_FLEN, SYS_READ,
//! SYS_CLOSE) and compares it byte for byte with [`EXPECTED_INPUT`], checks that the
//! same file is refused for a buffer one byte too small and that a missing file gives a
//! host error, then writes OUT (SYS_OPEN in "wb", SYS_WRITE, SYS_CLOSE) as
//!
//! ```text
//! firmware-smoke: copy of <N> bytes\n      followed by the N bytes read from IN
//! ```
//!
//! which the script compares with what it expects.
use core::fmt::Write;
use firmware::semihosting::{self, BufWriter, Error, File, LineWriter, Mode, Op};

/// Content of the input file, as written by scripts/run-firmware-smoke (keep the two
/// equal): a text line, then bytes that a text-mode transfer would alter or cut.
pub const EXPECTED_INPUT: &[u8] = b"tiltsim semihosting file check\n\x00\x01\r\n\xfe\xff\n";
/// A host path that does not exist.
const MISSING: &core::ffi::CStr = c"/nonexistent-tiltsim-dir/missing-file";

/// Run the check, printing one line per step to `out`; true if every step passed.
pub fn check(out: &mut LineWriter) -> bool {
    match run(out) {
        Ok(()) => true,
        Err(reason) => {
            let _ = writeln!(
                out,
                "firmware-smoke: semihosting file check FAILED: {reason}"
            );
            false
        }
    }
}

fn run(out: &mut LineWriter) -> Result<(), &'static str> {
    let mut line = [0_u8; 512];
    let words = semihosting::command_line_words(&mut line).map_err(|e| {
        let _ = writeln!(out, "firmware-smoke: SYS_GET_CMDLINE: {e}");
        "no command line"
    })?;
    let (Some(input), Some(output)) = (
        semihosting::argument(words.clone(), "in"),
        semihosting::argument(words, "out"),
    ) else {
        return Err("no `in=PATH out=PATH` on the command line (QEMU -append)");
    };

    let mut data = [0_u8; 64];
    let len = semihosting::read_file(input, &mut data).map_err(|e| {
        let _ = writeln!(out, "firmware-smoke: reading {input:?}: {e}");
        "cannot read the input file"
    })?;
    if &data[..len] != EXPECTED_INPUT {
        return Err("the input file's content differs from the expected bytes");
    }
    let mut small = [0_u8; EXPECTED_INPUT.len() - 1];
    match semihosting::read_file(input, &mut small) {
        Err(Error::TooLarge { len: l, capacity }) if l == len && capacity == small.len() => {}
        _ => return Err("a file larger than the buffer was not refused"),
    }
    let errno = match File::open(MISSING, Mode::Read) {
        Err(Error::Host {
            op: Op::Open,
            errno,
        }) if errno != 0 => errno,
        _ => return Err("opening a missing file did not fail with a host errno"),
    };

    let mut copy = [0_u8; 128];
    let mut w = BufWriter::new(&mut copy);
    write!(w, "firmware-smoke: copy of {len} bytes\n")
        .and_then(|()| w.write_bytes(&data[..len]))
        .map_err(|_| "output buffer too small")?;
    semihosting::write_file(output, w.bytes()).map_err(|e| {
        let _ = writeln!(out, "firmware-smoke: writing {output:?}: {e}");
        "cannot write the output file"
    })?;

    let _ = writeln!(
        out,
        "firmware-smoke: semihosting files: read {len} bytes as expected, refused for a {}-byte buffer, missing file errno {errno}, wrote {} bytes",
        small.len(),
        w.bytes().len()
    );
    Ok(())
}
