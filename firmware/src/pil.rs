//! Processor-in-the-loop firmware: the FBW cascade (`fbw::cascade`, single precision)
//! replays a flight recorded in SIL and writes its commands (QEMU `mps2-an386`).
//!
//! Command line (QEMU `-append`): `params=PATH record=PATH trace=PATH`.
//!
//! 1. Start-up: the parameter block `params` (`fbw::parameter_block`, the flash sector of
//!    a flight computer, read here over semihosting) is checked. A refused block prints
//!    `firmware-pil: parameter block refused: <reason> (status N)`, writes one step of
//!    the safe state (`SAFE_STATE`: motors stopped, tilts and surfaces at 0) to `trace`
//!    and exits with the block's status code N (2 … 9).
//! 2. Replay: every step of the flight record `record` (`fbw::flight_record`: sensors and
//!    pilot inputs of the SIL run) goes through the cascade; each step's commands are
//!    appended to `trace` (24 values, f64 LE: speeds, tilts, surfaces). Each step's
//!    instructions (SysTick under `-icount shift=0`, calibrated) and worst-case stack
//!    (painting) are measured.
//! 3. Report: the median, 90th and 99th percentile and largest instructions per FBW
//!    step and the steps over 50 000 (the per-step target), the worst-case stack,
//!    the cascade's size in RAM, and the largest difference from the recorded
//!    (double-precision SIL) commands, `|u − u_SIL| / max(|u_SIL|, 1)`, as lines
//!    `firmware-pil: figure NAME=VALUE`; the last line on success is `firmware-pil: OK`.
//!
//! Exit status: 0 success; 2 … 9 parameter block refused; 10 bad command line or flight
//! record; 11 host file error; 12 instruction counter not calibrated; 101 panic; 3 fault.
#![no_std]
#![no_main]
#![deny(unsafe_op_in_unsafe_fn)]

use core::ffi::CStr;
use core::fmt::Write;
use core::mem::MaybeUninit;
use fbw::cascade::{Cascade, CascadeMode};
use fbw::effectiveness::ACTUATORS;
use fbw::flight_record::{self, RecordedStep};
use fbw::parameter_block::{self, SAFE_STATE};
use fbw::Real;
use firmware::program;
use firmware::semihosting::{self, File, LineWriter, Mode};
use firmware::stack;

/// Largest parameter block read [bytes].
const BLOCK_CAPACITY: usize = 6144;
/// Largest flight-record step read [bytes].
const STEP_CAPACITY: usize = 1024;
/// Most steps replayed (the instruction counts are kept for the median and percentiles).
const MAX_STEPS: usize = 1024;
/// The per-step instruction target of the flight computer (a 1 kHz loop under a third of
/// a 168 MHz Cortex-M4): the steps over it are counted and reported.
const STEP_TARGET_INSTRUCTIONS: u32 = 50_000;

/// The big state lives in static RAM (.bss), not on the 32 KiB stack: the parameter
/// block, the cascade and the instruction counts of every step. Taken once, by
/// `firmware_main` (single-threaded, no interrupt touches them).
static mut BLOCK: [u8; BLOCK_CAPACITY] = [0; BLOCK_CAPACITY];
static mut INSTRUCTIONS: [u32; MAX_STEPS] = [0; MAX_STEPS];
static mut CASCADE: MaybeUninit<Cascade> = MaybeUninit::uninit();

fn fail(out: &mut LineWriter, status: u32, what: core::fmt::Arguments<'_>) -> ! {
    program::fail(out, "firmware-pil", status, what)
}

fn arg<'a>(out: &mut LineWriter, words: semihosting::Words<'a>, key: &str) -> &'a CStr {
    program::path_argument(out, "firmware-pil", words, key)
}

fn read_exact(out: &mut LineWriter, file: &mut File, buf: &mut [u8], what: &str) {
    match program::fill(file, buf) {
        Ok(n) if n == buf.len() => {}
        Ok(n) => fail(
            out,
            10,
            format_args!(
                "flight record ends inside {what} ({n} of {} bytes)",
                buf.len()
            ),
        ),
        Err(e) => fail(out, 11, format_args!("reading {what}: {e:?}")),
    }
}

fn write_commands(out: &mut LineWriter, trace: &mut File, u: &[Real; ACTUATORS]) {
    let mut bytes = [0u8; 8 * ACTUATORS];
    if flight_record::write_commands(u, &mut bytes).is_err() {
        fail(out, 10, format_args!("command buffer too small"));
    }
    if let Err(e) = trace.write_all(&bytes) {
        fail(out, 11, format_args!("writing the trace: {e:?}"));
    }
}

/// Entry point, called by the reset handler of the `firmware` library.
#[no_mangle]
pub extern "C" fn firmware_main() -> ! {
    let mut out = LineWriter::new();
    let mut line = [0u8; 512];
    let words = program::command_line(&mut out, "firmware-pil", &mut line);
    let params_path = arg(&mut out, words.clone(), "params");
    let record_path = arg(&mut out, words.clone(), "record");
    let trace_path = arg(&mut out, words, "trace");
    let mut trace = match File::open(trace_path, Mode::Write) {
        Ok(f) => f,
        Err(e) => fail(&mut out, 11, format_args!("opening {trace_path:?}: {e:?}")),
    };

    // 1. Start-up: the parameter block.
    // SAFETY: the only reference to BLOCK, INSTRUCTIONS and CASCADE, taken once here.
    let (block, instructions, cascade_slot) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(BLOCK),
            &mut *core::ptr::addr_of_mut!(INSTRUCTIONS),
            &mut *core::ptr::addr_of_mut!(CASCADE),
        )
    };
    let len = match semihosting::read_file(params_path, block) {
        Ok(n) => n,
        Err(e) => fail(&mut out, 11, format_args!("reading {params_path:?}: {e:?}")),
    };
    let params = match parameter_block::read(&block[..len]) {
        Ok(p) => p,
        Err(e) => {
            let code = e.code();
            let _ = writeln!(
                out,
                "firmware-pil: parameter block refused: {e} (status {code})"
            );
            write_commands(&mut out, &mut trace, &SAFE_STATE);
            let _ = writeln!(
                out,
                "firmware-pil: safe state out: {} commands at 0 (motors stopped, tilts and surfaces at 0 rad)",
                SAFE_STATE.len()
            );
            out.flush();
            let _ = trace.close();
            semihosting::exit(u32::from(code))
        }
    };
    // The parameter check and the cascade's construction take the most stack of the
    // program (between 32 and 40 KiB: both build the 8-KiB cascade by value).
    let cascade: &mut Cascade = match Cascade::new(params.cascade, params.dt_s) {
        Ok(c) => cascade_slot.write(c),
        Err(e) => fail(&mut out, 8, format_args!("cascade: {e}")),
    };
    let mode = match params.cascade.mode {
        CascadeMode::Rate => "rate",
        CascadeMode::Attitude => "attitude",
        CascadeMode::Velocity => "velocity",
    };
    let _ = writeln!(
        out,
        "firmware-pil: parameter block accepted: {len} bytes, layout v{}, {mode} mode, {} engines, {} surfaces, period {} s, {}-byte floats",
        fbw::PARAMETER_LAYOUT_VERSION,
        params.cascade.inner.vehicle.engine_count,
        params.cascade.inner.vehicle.surface_count,
        params.dt_s,
        core::mem::size_of::<Real>()
    );

    let counter = program::instruction_counter(&mut out, "firmware-pil");

    // 2. Replay.
    let mut record = match File::open(record_path, Mode::Read) {
        Ok(f) => f,
        Err(e) => fail(&mut out, 11, format_args!("opening {record_path:?}: {e:?}")),
    };
    let mut head = [0u8; flight_record::HEADER_BYTES];
    read_exact(&mut out, &mut record, &mut head, "the header");
    let steps = match flight_record::read_header(&head) {
        Ok(n) => n as usize,
        Err(e) => fail(&mut out, 10, format_args!("flight record: {e}")),
    };
    let step_bytes = flight_record::step_bytes();
    let engagement_bytes = flight_record::engagement_bytes();
    if steps > MAX_STEPS || step_bytes > STEP_CAPACITY || engagement_bytes > STEP_CAPACITY {
        fail(
            &mut out,
            10,
            format_args!(
                "{steps} steps of {step_bytes} bytes: at most {MAX_STEPS} of {STEP_CAPACITY}"
            ),
        );
    }
    let mut buf = [0u8; STEP_CAPACITY];
    read_exact(
        &mut out,
        &mut record,
        &mut buf[..engagement_bytes],
        "the engagement",
    );
    match flight_record::read_engagement(&buf[..engagement_bytes]) {
        Ok(e) => cascade.reset(&e),
        Err(e) => fail(&mut out, 10, format_args!("engagement: {e}")),
    }

    let mut stack_max = 0usize;
    let mut stack_limit_reached = false;
    let mut worst = (0.0 as Real, 0usize, 0usize);
    let mut compared = 0usize;
    for (k, count) in instructions.iter_mut().enumerate().take(steps) {
        read_exact(&mut out, &mut record, &mut buf[..step_bytes], "a step");
        let step: RecordedStep = match flight_record::read_step(&buf[..step_bytes]) {
            Ok(s) => s,
            Err(e) => fail(&mut out, 10, format_args!("step {k}: {e}")),
        };
        let ((o, n), usage) =
            stack::measure(|| counter.measure(|| cascade.step(&step.sensors, &step.pilot)));
        *count = u32::try_from(n).unwrap_or(u32::MAX);
        stack_max = stack_max.max(usage.used_bytes);
        stack_limit_reached |= usage.reached_limit;
        let u = flight_record::commands(&o);
        // Recorded commands are NaN in the loop (the host waits for these).
        if let Some((d, i)) = flight_record::command_difference(&u, &step.commands) {
            compared += 1;
            if !(d <= worst.0) {
                worst = (d, k, i);
            }
        }
        write_commands(&mut out, &mut trace, &u);
    }
    if let Err(e) = trace.close() {
        fail(&mut out, 11, format_args!("closing the trace: {e:?}"));
    }

    // 3. Report.
    let counts = &mut instructions[..steps];
    counts.sort_unstable();
    let (median, p90, p99, max) = match counts.len() {
        0 => (0, 0, 0, 0),
        n => (
            counts[n / 2],
            counts[n * 9 / 10],
            counts[n * 99 / 100],
            counts[n - 1],
        ),
    };
    let over_target = counts
        .iter()
        .filter(|&&c| c > STEP_TARGET_INSTRUCTIONS)
        .count();
    let _ = writeln!(
        out,
        "firmware-pil: replayed {steps} steps; FBW step: median {median} instructions, 90th percentile {p90}, 99th {p99}, largest {max} (resolution {}), {over_target} steps over {STEP_TARGET_INSTRUCTIONS}; worst-case stack {stack_max} bytes{}",
        counter.resolution_instructions(),
        if stack_limit_reached { " (REACHED THE PAINTED LIMIT)" } else { "" }
    );
    if compared > 0 {
        let _ = writeln!(
            out,
            "firmware-pil: largest difference from the recorded double-precision commands: {:e} (step {}, actuator {})",
            worst.0, worst.1, worst.2
        );
    } else {
        let _ = writeln!(
            out,
            "firmware-pil: no recorded commands to compare with (processor in the loop)"
        );
    }
    let _ = writeln!(out, "firmware-pil: figure steps={steps}");
    let _ = writeln!(
        out,
        "firmware-pil: figure fbw_step_instructions_median={median}"
    );
    let _ = writeln!(out, "firmware-pil: figure fbw_step_instructions_p90={p90}");
    let _ = writeln!(out, "firmware-pil: figure fbw_step_instructions_p99={p99}");
    let _ = writeln!(out, "firmware-pil: figure fbw_step_instructions_max={max}");
    let _ = writeln!(
        out,
        "firmware-pil: figure fbw_steps_over_target={over_target}"
    );
    let _ = writeln!(out, "firmware-pil: figure fbw_step_stack_bytes={stack_max}");
    let _ = writeln!(
        out,
        "firmware-pil: figure cascade_bytes={}",
        core::mem::size_of::<Cascade>()
    );
    program::finish(
        &mut out,
        "firmware-pil",
        stack_limit_reached,
        "the FBW step",
    )
}
