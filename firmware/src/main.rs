//! Cortex-M4F smoke program for tiltsim's no_std crates (QEMU `mps2-an386`).
//!
//! Round-trips Euler angles through `fdm_core::quaternion::Quaternion` and converts a
//! geodetic point to ECEF with `fdm_core::earth::Wgs84`, compares with reference values
//! computed on the host, runs fbw's 6.5 Hz notch over a sine at its centre frequency and
//! one WLS allocation (3 moments, 8 actuators, one failed), prints the results over
//! semihosting and exits with status 0 (1 if a check fails, 101 on panic, 3 on a CPU
//! fault; the runtime is the `firmware` library, src/lib.rs). The last line printed on
//! success is `firmware-smoke: OK`.
//!
//! Also measured and printed: the instruction counter's calibration (`instructions`,
//! SysTick under QEMU's `-icount shift=0`), the instructions and worst-case stack
//! (`stack`, painting) of the allocation, as
//! `firmware-smoke: wls allocation 3x8: N instructions, S bytes of stack`; and the
//! semihosting file operations are checked on the files named on the command line
//! (`files`, QEMU's `-append "in=PATH out=PATH"`).
#![no_std]
#![no_main]
#![deny(unsafe_op_in_unsafe_fn)]

mod files;

use core::fmt::Write;
use fbw::allocation::{ActuatorLimits, AllocationStatus, WlsAllocator, WlsSettings};
use fbw::filters::{Filter, Notch};
use fbw::Real;
use fdm_core::earth::{Geodetic, Wgs84};
use fdm_core::quaternion::{EulerAngles, Quaternion};
use firmware::instructions::{self, InstructionCounter};
use firmware::semihosting::{self, LineWriter};
use firmware::stack;
use nalgebra::{SMatrix, SVector};

/// Largest accepted error of the Euler round trip [rad].
const EULER_TOLERANCE_RAD: f64 = 1e-12;
/// Largest accepted residual of the notch at its centre frequency (unit input): the
/// rounding of the single-precision flight build (about 1e-9 in double precision).
const NOTCH_RESIDUAL_MAX: Real = 1e-5;
/// Largest accepted ECEF error per axis [m].
const ECEF_TOLERANCE_M: f64 = 1e-6;
/// 48° N, 11° E, 500 m.
const POINT: Geodetic = Geodetic {
    latitude_rad: 0.837_758_040_957_278_2,
    longitude_rad: 0.191_986_217_719_376_24,
    altitude_m: 500.0,
};
/// ECEF of `POINT` (WGS-84), from the closed form evaluated in double precision on the
/// host (Python `math`).
const POINT_ECEF_M: [f64; 3] = [
    4_197_489.243_355_404,
    815_909.256_725_671_2,
    4_717_247.902_528_144,
];

fn abs(x: f64) -> f64 {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

/// A frame of a 1024-byte local array (kept in memory by `black_box`) and little else.
#[inline(never)]
fn stack_probe_1k() -> u32 {
    let mut words = [0_u32; 256];
    core::hint::black_box(&mut words);
    words.iter().fold(0, |s, w| s ^ w)
}

/// Entry point, called by the reset handler of the `firmware` library.
#[no_mangle]
pub extern "C" fn firmware_main() -> ! {
    let mut out = LineWriter::new();
    let mut ok = true;

    // Instruction counter (SysTick under `-icount shift=0`), calibrated first.
    let counter = match InstructionCounter::calibrate() {
        Ok(c) => {
            let milli = c.milli_instructions_per_tick();
            let _ = writeln!(
                out,
                "firmware-smoke: instruction counter: {} instructions in {} SysTick ticks = {}.{:03} instructions per tick (resolution {} instructions, overhead {} ticks)",
                c.calibration_instructions,
                c.calibration_ticks,
                milli / 1000,
                milli % 1000,
                c.resolution_instructions(),
                c.overhead_ticks
            );
            // Check on a known sequence of another length than the calibration's.
            let (_, n) = c.measure(|| instructions::counted_loop(core::hint::black_box(12_345)));
            let counted_ok = n.abs_diff(123_450) <= 2 * c.resolution_instructions();
            ok &= counted_ok;
            let _ = writeln!(
                out,
                "firmware-smoke: instruction counter check: a loop of 123450 instructions measured as {n}{}",
                if counted_ok { "" } else { " (OFF BY MORE THAN 2 TICKS)" }
            );
            Some(c)
        }
        Err(e) => {
            ok = false;
            let _ = writeln!(
                out,
                "firmware-smoke: instruction counter calibration failed: {e:?}"
            );
            None
        }
    };

    let euler = EulerAngles {
        roll_rad: 0.3,
        pitch_rad: -0.4,
        yaw_rad: 2.5,
    };
    // black_box: keep the computation on the target instead of folding it at build time.
    let back = Quaternion::from_euler(core::hint::black_box(&euler)).to_euler();
    let euler_err = abs(back.roll_rad - euler.roll_rad)
        .max(abs(back.pitch_rad - euler.pitch_rad))
        .max(abs(back.yaw_rad - euler.yaw_rad));
    ok &= euler_err <= EULER_TOLERANCE_RAD;
    let _ = writeln!(
        out,
        "firmware-smoke: euler 3-2-1 round trip max error {euler_err:e} rad"
    );

    let ecef = Wgs84::default().geodetic_to_ecef(core::hint::black_box(&POINT));
    let ecef_err = abs(ecef.x - POINT_ECEF_M[0])
        .max(abs(ecef.y - POINT_ECEF_M[1]))
        .max(abs(ecef.z - POINT_ECEF_M[2]));
    ok &= ecef_err <= ECEF_TOLERANCE_M;
    let _ = writeln!(
        out,
        "firmware-smoke: wgs84 ecef of 48N 11E 500m = ({:.3}, {:.3}, {:.3}) m, error {ecef_err:e} m",
        ecef.x, ecef.y, ecef.z
    );
    let _ = writeln!(
        out,
        "firmware-smoke: fbw parameter layout v{}",
        fbw::PARAMETER_LAYOUT_VERSION
    );

    // fbw: the pre-warped notch nulls its centre frequency at 100 Hz.
    let mut peak: Real = 0.0;
    if let Ok(mut notch) = Notch::new(6.5, 0.01) {
        for k in 0..600 {
            let x = fbw::math::sin(2.0 * fbw::math::consts::PI * 6.5 * 0.01 * k as Real);
            let y = notch.update(core::hint::black_box(x));
            if k >= 300 {
                peak = peak.max(y.abs());
            }
        }
    } else {
        peak = Real::INFINITY;
    }
    ok &= peak < NOTCH_RESIDUAL_MAX;
    let _ = writeln!(
        out,
        "firmware-smoke: fbw notch 6.5 Hz at 100 Hz, residual amplitude {peak:e}"
    );

    // fbw: one allocation, actuator 7 failed, the request within reach; its instructions
    // and worst-case stack, each measured on a fresh (cold-started) allocator.
    let b =
        SMatrix::<Real, 3, 8>::from_fn(|j, i| fbw::math::cos(((i + 1) * (j + 1)) as Real * 0.7));
    let mut limits = ActuatorLimits::<8>::symmetric(1.0, 100.0);
    limits.failed[7] = true;
    limits.position[7] = 0.3;
    let request = SVector::<Real, 3>::new(0.4, -0.3, 0.2);
    match (WlsAllocator::new(WlsSettings::uniform(1e-6)), &counter) {
        (Ok(allocator), Some(counter)) => {
            let (mut first, mut second) = (allocator, allocator);
            let request = core::hint::black_box(&request);
            let (a, instructions) = counter.measure(|| first.allocate(&b, request, &limits, 0.01));
            let (again, stack) = stack::measure(|| second.allocate(&b, request, &limits, 0.01));
            let residual = a.unachieved.norm();
            ok &= a.status == AllocationStatus::Converged && residual < 1e-4 && a.command[7] == 0.3;
            ok &= again == a && !stack.reached_limit && stack.used_bytes > 0;
            let _ = writeln!(
                out,
                "firmware-smoke: fbw allocation 3 x 8, {:?} in {} iterations, |v - B u| = {residual:e}",
                a.status, a.iterations
            );
            let _ = writeln!(
                out,
                "firmware-smoke: wls allocation 3x8: {instructions} instructions, {} bytes of stack (of {} painted){}",
                stack.used_bytes,
                stack.painted_bytes,
                if stack.reached_limit { " (REACHED THE PAINTED LIMIT)" } else { "" }
            );
        }
        _ => ok = false,
    }

    // Stack painting, checked on a frame of known size: at least the 1024-byte local, at
    // most 1 KiB more for the frames' saved registers and spills (release: 40 bytes;
    // an unoptimized build: about 540).
    let (_, probe) = stack::measure(stack_probe_1k);
    let probe_ok = (1024..=2048).contains(&probe.used_bytes) && !probe.reached_limit;
    ok &= probe_ok;
    let _ =
        writeln!(
        out,
        "firmware-smoke: stack painting check: a function with a 1024-byte local uses {} bytes{}",
        probe.used_bytes,
        if probe_ok { "" } else { " (EXPECTED 1024 TO 2048)" }
    );

    // The word-aligned copy and fill routines of the runtime (src/mem.rs).
    match firmware::mem::check() {
        Ok(()) => {
            let _ = writeln!(
                out,
                "firmware-smoke: memory routines: copies and fills of 0 to 100 bytes match"
            );
        }
        Err((routine, n)) => {
            ok = false;
            let _ = writeln!(
                out,
                "firmware-smoke: memory routines: {routine} of {n} bytes WRONG"
            );
        }
    }

    ok &= files::check(&mut out);

    if ok {
        let _ = writeln!(out, "firmware-smoke: OK");
        semihosting::exit(0)
    } else {
        let _ = writeln!(out, "firmware-smoke: FAILED (see the lines above)");
        semihosting::exit(1)
    }
}
