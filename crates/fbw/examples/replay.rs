//! Back-to-back replay of a flight record on the host (`fbw::flight_record`): the
//! cascade of a parameter block flies the recorded sensors and pilot inputs, and its
//! commands are compared with the recorded ones and, optionally, with another flight
//! computer's trace (the firmware's).
//!
//! ```sh
//! tiltsim firmware-inputs assets/scenarios/evtol_transition.toml --out out/firmware
//! cargo run --release -p fbw --example replay -- \
//!     out/firmware/params.tspb out/firmware/flight.tsfr out/firmware/trace-host.bin
//! # the single-precision flight build, checked against the firmware's trace:
//! cargo run --release -p fbw --features f32 --example replay -- \
//!     out/firmware/params.tspb out/firmware/flight.tsfr out/firmware/trace-host-f32.bin \
//!     --compare out/firmware/trace-fw.bin --tolerance 1e-5
//! ```
//!
//! Differences are `|u − u_ref| / max(|u_ref|, 1)` per command (rev/s for the rotor
//! speeds, rad for tilts and surfaces), the largest over the flight printed with its step
//! and actuator. Exit status 1 when the comparison with `--compare` exceeds
//! `--tolerance` (default 1e-5), or a file is bad; the difference from the record is
//! reported, not checked (it is the double- against single-precision figure).
use fbw::cascade::Cascade;
use fbw::effectiveness::ACTUATORS;
use fbw::flight_record::{self, HEADER_BYTES};
use fbw::parameter_block;
use fbw::Real;
use std::process::ExitCode;

fn fail(msg: String) -> ExitCode {
    eprintln!("replay: error: {msg}");
    ExitCode::FAILURE
}

fn read_trace(path: &str) -> Result<Vec<[Real; ACTUATORS]>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    if bytes.len() % (8 * ACTUATORS) != 0 {
        return Err(format!(
            "{path}: {} bytes, not whole steps of {ACTUATORS} commands",
            bytes.len()
        ));
    }
    bytes
        .chunks(8 * ACTUATORS)
        .map(|c| flight_record::read_commands(c).map_err(|e| format!("{path}: {e}")))
        .collect()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut positional = Vec::new();
    let (mut compare, mut tolerance) = (None, 1e-5_f64);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--compare" => compare = it.next().cloned(),
            "--tolerance" => match it.next().and_then(|t| t.parse().ok()) {
                Some(t) => tolerance = t,
                None => return fail("--tolerance needs a number".into()),
            },
            _ => positional.push(a.clone()),
        }
    }
    let [params_path, record_path, trace_path] = positional.as_slice() else {
        return fail(
            "usage: replay PARAMS.tspb FLIGHT.tsfr TRACE_OUT [--compare TRACE] [--tolerance T]"
                .into(),
        );
    };
    let block = match std::fs::read(params_path) {
        Ok(b) => b,
        Err(e) => return fail(format!("{params_path}: {e}")),
    };
    let params = match parameter_block::read(&block) {
        Ok(p) => p,
        Err(e) => {
            return fail(format!(
                "{params_path}: parameter block refused: {e} (status {})",
                e.code()
            ))
        }
    };
    let mut cascade = match Cascade::new(params.cascade, params.dt_s) {
        Ok(c) => c,
        Err(e) => return fail(format!("{params_path}: {e}")),
    };
    let record = match std::fs::read(record_path) {
        Ok(b) => b,
        Err(e) => return fail(format!("{record_path}: {e}")),
    };
    let steps = match flight_record::read_header(&record) {
        Ok(n) => n as usize,
        Err(e) => return fail(format!("{record_path}: {e}")),
    };
    let (eb, sb) = (
        flight_record::engagement_bytes(),
        flight_record::step_bytes(),
    );
    if record.len() != HEADER_BYTES + eb + steps * sb {
        return fail(format!(
            "{record_path}: {} bytes, the header announces {steps} steps ({} bytes)",
            record.len(),
            HEADER_BYTES + eb + steps * sb
        ));
    }
    match flight_record::read_engagement(&record[HEADER_BYTES..]) {
        Ok(e) => cascade.reset(&e),
        Err(e) => return fail(format!("{record_path}: engagement: {e}")),
    }
    let mut ours = Vec::with_capacity(steps);
    let mut recorded = Vec::with_capacity(steps);
    let mut iterations = Vec::with_capacity(steps);
    let mut trace = Vec::with_capacity(steps * 8 * ACTUATORS);
    for k in 0..steps {
        let at = HEADER_BYTES + eb + k * sb;
        let step = match flight_record::read_step(&record[at..at + sb]) {
            Ok(s) => s,
            Err(e) => return fail(format!("{record_path}: step {k}: {e}")),
        };
        let out = cascade.step(&step.sensors, &step.pilot);
        let u = flight_record::commands(&out);
        iterations.push(out.inner.status.iterations);
        let mut bytes = [0u8; 8 * ACTUATORS];
        if flight_record::write_commands(&u, &mut bytes).is_err() {
            return fail("command buffer".into());
        }
        trace.extend_from_slice(&bytes);
        ours.push(u);
        recorded.push(step.commands);
    }
    if let Err(e) = std::fs::write(trace_path, &trace) {
        return fail(format!("{trace_path}: {e}"));
    }
    iterations.sort_unstable();
    println!(
        "replay: {steps} steps in {}-byte floats; allocation iterations median {}, largest {}",
        std::mem::size_of::<Real>(),
        iterations.get(steps / 2).copied().unwrap_or(0),
        iterations.last().copied().unwrap_or(0)
    );
    let d = flight_record::trace_difference(&ours, &recorded, Real::INFINITY);
    println!(
        "replay: largest difference from the record: {:e} (step {}, actuator {})",
        d.largest, d.step, d.actuator
    );
    if let Some(path) = compare {
        let theirs = match read_trace(&path) {
            Ok(t) => t,
            Err(e) => return fail(e),
        };
        if theirs.len() != ours.len() {
            return fail(format!(
                "{path}: {} steps, the record has {steps}",
                theirs.len()
            ));
        }
        let d = flight_record::trace_difference(&theirs, &ours, Real::INFINITY);
        let identical = theirs == ours;
        println!(
            "replay: largest difference from {path}: {:e} (step {}, actuator {}){}",
            d.largest,
            d.step,
            d.actuator,
            if identical { ", bit-identical" } else { "" }
        );
        #[allow(clippy::useless_conversion)] // f32 in the flight build
        let largest = f64::from(d.largest);
        if largest > tolerance || largest.is_nan() {
            return fail(format!(
                "{path} differs by {largest:e}, over the tolerance {tolerance:e}"
            ));
        }
    }
    ExitCode::SUCCESS
}
