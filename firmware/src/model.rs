//! Processor-in-the-loop firmware of the aircraft model: `fdm_core`'s tilt-rotor model
//! (double precision, in software on the M4F's single-precision FPU) evaluated at points
//! the host wrote, checked against the host's evaluation (QEMU `mps2-an386`).
//!
//! Command line (QEMU `-append`): `model=PATH points=PATH rates=PATH out=PATH`.
//!
//! 1. `model`: the [`fdm_core::model_block`] of the aircraft and its environment; a
//!    refused block prints `firmware-model: model block refused: <reason>` and exits 2.
//! 2. Every point of `points` ([`model_block::read_point`]: state, commands, wind) is
//!    evaluated by `TiltRotor::rate` (no faults), its instructions (SysTick under
//!    `-icount shift=0`) and worst-case stack (painting) measured; the derivative (f64
//!    LE) is appended to `out` and compared with the host's, read from `rates`:
//!    `max_i |ẋ_i − ẋ_host,i| / max(‖ẋ_host‖_∞, 1)`.
//! 3. Report: the points, the median and largest instructions per evaluation, the
//!    worst-case stack, the largest difference, as `firmware-model: figure NAME=VALUE`;
//!    the last line on success is `firmware-model: OK`.
//!
//! Exit status: 0 success (the differences are reported; `scripts/run-firmware-pil`
//! checks them); 2 model block refused; 10 bad command line or points; 11 host file
//! error; 12 instruction counter not calibrated; 101 panic; 3 fault.
#![no_std]
#![no_main]
#![deny(unsafe_op_in_unsafe_fn)]

use core::ffi::CStr;
use core::fmt::Write;
use fdm_core::model_block::{self, POINT_BYTES};
use fdm_core::tiltrotor::{Faults, STATE_LEN};
use firmware::program;
use firmware::semihosting::{self, File, LineWriter, Mode};
use firmware::stack;

/// The program's name, the prefix of its lines.
const NAME: &str = "firmware-model";
/// Largest model block read [bytes].
const BLOCK_CAPACITY: usize = 16384;
/// Most points evaluated (their instruction counts are kept for the median).
const MAX_POINTS: usize = 512;

/// The model block and the instruction counts live in static RAM (.bss). Taken once, by
/// `firmware_main` (single-threaded, no interrupt touches them).
static mut BLOCK: [u8; BLOCK_CAPACITY] = [0; BLOCK_CAPACITY];
static mut INSTRUCTIONS: [u32; MAX_POINTS] = [0; MAX_POINTS];

fn fail(out: &mut LineWriter, status: u32, what: core::fmt::Arguments<'_>) -> ! {
    program::fail(out, NAME, status, what)
}

fn open(out: &mut LineWriter, path: &CStr, mode: Mode) -> File {
    match File::open(path, mode) {
        Ok(f) => f,
        Err(e) => fail(out, 11, format_args!("opening {path:?}: {e:?}")),
    }
}

/// Fills `buf` from `file`; `false` at the end of the file before any byte.
fn read_record(out: &mut LineWriter, file: &mut File, buf: &mut [u8], what: &str) -> bool {
    match program::fill(file, buf) {
        Ok(0) => false,
        Ok(n) if n == buf.len() => true,
        Ok(n) => fail(
            out,
            10,
            format_args!("{what} ends inside a record ({n} of {} bytes)", buf.len()),
        ),
        Err(e) => fail(out, 11, format_args!("reading {what}: {e:?}")),
    }
}

/// Entry point, called by the reset handler of the `firmware` library.
#[no_mangle]
pub extern "C" fn firmware_main() -> ! {
    let mut out = LineWriter::new();
    let mut line = [0u8; 512];
    let words = program::command_line(&mut out, NAME, &mut line);
    let model_path = program::path_argument(&mut out, NAME, words.clone(), "model");
    let points_path = program::path_argument(&mut out, NAME, words.clone(), "points");
    let rates_path = program::path_argument(&mut out, NAME, words.clone(), "rates");
    let out_path = program::path_argument(&mut out, NAME, words, "out");

    // SAFETY: the only references to BLOCK and INSTRUCTIONS, taken once here.
    let (block, instructions) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(BLOCK),
            &mut *core::ptr::addr_of_mut!(INSTRUCTIONS),
        )
    };
    let len = match semihosting::read_file(model_path, block) {
        Ok(n) => n,
        Err(e) => fail(&mut out, 11, format_args!("reading {model_path:?}: {e:?}")),
    };
    let (model, env) = match model_block::read(&block[..len]) {
        Ok(m) => m,
        Err(e) => {
            let _ = writeln!(out, "firmware-model: model block refused: {e}");
            out.flush();
            semihosting::exit(2)
        }
    };
    let _ = writeln!(
        out,
        "firmware-model: model block accepted: {len} bytes, layout v{}, {} rotors, {} surfaces",
        model_block::MODEL_LAYOUT_VERSION,
        model.rotors_used(),
        model.surface_count()
    );
    let counter = program::instruction_counter(&mut out, NAME);

    let mut points = open(&mut out, points_path, Mode::Read);
    let mut rates = open(&mut out, rates_path, Mode::Read);
    let mut derivatives = open(&mut out, out_path, Mode::Write);
    let faults = Faults::default();
    let mut n = 0usize;
    let mut stack_max = 0usize;
    let mut stack_limit_reached = false;
    let mut worst = (0.0_f64, 0usize, 0usize);
    let mut point = [0u8; POINT_BYTES];
    let mut host = [0u8; 8 * STATE_LEN];
    while read_record(&mut out, &mut points, &mut point, "the points") {
        if n == MAX_POINTS {
            fail(&mut out, 10, format_args!("more than {MAX_POINTS} points"));
        }
        let Some((x, cmd, wind)) = model_block::read_point(&point) else {
            fail(&mut out, 10, format_args!("point {n}: short"));
        };
        let ((rate, count), usage) =
            stack::measure(|| counter.measure(|| model.rate(&env, &x, &cmd, &faults, &wind)));
        instructions[n] = u32::try_from(count).unwrap_or(u32::MAX);
        stack_max = stack_max.max(usage.used_bytes);
        stack_limit_reached |= usage.reached_limit;
        let mut bytes = [0u8; 8 * STATE_LEN];
        for (b, v) in bytes.chunks_exact_mut(8).zip(rate.iter()) {
            b.copy_from_slice(&v.to_le_bytes());
        }
        if let Err(e) = derivatives.write_all(&bytes) {
            fail(&mut out, 11, format_args!("writing {out_path:?}: {e:?}"));
        }
        if !read_record(&mut out, &mut rates, &mut host, "the host's derivatives") {
            fail(
                &mut out,
                10,
                format_args!("no host derivative for point {n}"),
            );
        }
        let mut expected = [0.0_f64; STATE_LEN];
        for (e, b) in expected.iter_mut().zip(host.chunks_exact(8)) {
            let mut le = [0; 8];
            le.copy_from_slice(b);
            *e = f64::from_le_bytes(le);
        }
        let scale = expected.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        for (i, (got, want)) in rate.iter().zip(expected.iter()).enumerate() {
            let d = (got - want).abs() / scale;
            // A NaN on either side counts as the largest difference.
            if !(d <= worst.0) {
                worst = (if d.is_nan() { f64::INFINITY } else { d }, n, i);
            }
        }
        n += 1;
    }
    if let Err(e) = derivatives.close() {
        fail(&mut out, 11, format_args!("closing {out_path:?}: {e:?}"));
    }

    let counts = &mut instructions[..n];
    counts.sort_unstable();
    let (median, max) = match counts.len() {
        0 => (0, 0),
        k => (counts[k / 2], counts[k - 1]),
    };
    let _ = writeln!(
        out,
        "firmware-model: evaluated {n} points; TiltRotor::rate: median {median} instructions, largest {max} (resolution {}); worst-case stack {stack_max} bytes{}",
        counter.resolution_instructions(),
        if stack_limit_reached { " (REACHED THE PAINTED LIMIT)" } else { "" }
    );
    let _ = writeln!(
        out,
        "firmware-model: largest difference from the host's derivatives: {:e} (point {}, state {})",
        worst.0, worst.1, worst.2
    );
    let _ = writeln!(out, "firmware-model: figure points={n}");
    let _ = writeln!(
        out,
        "firmware-model: figure rate_instructions_median={median}"
    );
    let _ = writeln!(out, "firmware-model: figure rate_instructions_max={max}");
    let _ = writeln!(out, "firmware-model: figure rate_stack_bytes={stack_max}");
    let _ = writeln!(out, "firmware-model: figure rate_difference={:e}", worst.0);
    program::finish(&mut out, NAME, stack_limit_reached, "the evaluation")
}
