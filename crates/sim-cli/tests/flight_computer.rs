//! The flight computer's data: the FBW parameter block (`fbw::parameter_block`) of the
//! real aircraft files, its refusals, and the flight record (`fbw::flight_record`) that a
//! flight computer replays (`tiltsim firmware-inputs`, scripts/run-firmware-pil).
use fbw::cascade::Cascade;
use fbw::flight_record;
use fbw::parameter_block::{self, FlightParameters, ParameterBlockError, HEADER_BYTES};
use sim_cli::fbw_controller::{cascade_params, FbwMode};
use sim_cli::scenario_file::Scenario;
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenarios")
        .join(name);
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn block_of(s: &Scenario, mode: FbwMode) -> (FlightParameters, Vec<u8>) {
    let params = FlightParameters {
        cascade: cascade_params(&s.aircraft, mode).unwrap_or_else(|e| panic!("{e}")),
        dt_s: 0.01,
    };
    let mut block = vec![0; parameter_block::block_bytes()];
    let n = parameter_block::write(&params, &mut block).expect("block written");
    assert_eq!(n, block.len());
    (params, block)
}

/// Rewrites the header's checksum after a change of the payload, so that the check
/// after it is reached.
fn reseal(block: &mut [u8]) {
    let crc = parameter_block::crc32(&block[HEADER_BYTES..]);
    block[12..16].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn the_crc_is_the_standard_one() {
    // The check value of CRC-32/ISO-HDLC (zip, PNG, Ethernet) for "123456789".
    assert_eq!(parameter_block::crc32(b"123456789"), 0xCBF4_3926);
    assert_eq!(parameter_block::crc32(b""), 0);
}

#[test]
fn both_vehicles_fbw_round_trip_through_the_block() {
    for (file, mode) in [
        ("evtol_transition.toml", FbwMode::Velocity),
        ("evtol_fbw_hover_attitude.toml", FbwMode::Attitude),
        ("uam_transition.toml", FbwMode::Velocity),
    ] {
        let s = scenario(file);
        let (params, block) = block_of(&s, mode);
        let back = parameter_block::read(&block).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(back, params, "{file}: the block changed the parameters");
        assert_eq!(
            block.len(),
            HEADER_BYTES + 8 * parameter_block::payload_values()
        );
    }
}

#[test]
fn a_corrupted_block_is_refused_with_its_status_code() {
    let s = scenario("evtol_transition.toml");
    let (_, good) = block_of(&s, FbwMode::Velocity);
    let code = |b: &[u8]| parameter_block::read(b).map(|_| ()).map_err(|e| e.code());

    let mut b = good.clone();
    b[0] = b'X';
    assert!(matches!(
        parameter_block::read(&b),
        Err(ParameterBlockError::BadMagic { .. })
    ));
    assert_eq!(code(&b), Err(3));

    let mut b = good.clone();
    b[4] = 9;
    assert_eq!(code(&b), Err(4));

    // A value more than the layout, declared and present.
    let mut b = good.clone();
    b.extend_from_slice(&0.0_f64.to_le_bytes());
    let declared = (b.len() - HEADER_BYTES) as u32;
    b[8..12].copy_from_slice(&declared.to_le_bytes());
    reseal(&mut b);
    assert_eq!(code(&b), Err(5));
    assert_eq!(code(&good[..good.len() - 8]), Err(5));
    assert_eq!(code(&good[..10]), Err(2));

    let mut b = good.clone();
    b[HEADER_BYTES + 123] ^= 0x10;
    assert!(matches!(
        parameter_block::read(&b),
        Err(ParameterBlockError::ChecksumMismatch { .. })
    ));

    // The mode (the first value) 2.5, and then 7: not one of its values, even sealed.
    for bad in [2.5_f64, 7.0, f64::NAN] {
        let mut b = good.clone();
        b[HEADER_BYTES..HEADER_BYTES + 8].copy_from_slice(&bad.to_le_bytes());
        reseal(&mut b);
        assert_eq!(code(&b), Err(7), "mode {bad}");
    }
    // A time step the cascade refuses (the last value), sealed: rejected by the FBW.
    let mut b = good.clone();
    let at = b.len() - 8;
    b[at..].copy_from_slice(&(-0.01_f64).to_le_bytes());
    reseal(&mut b);
    assert_eq!(code(&b), Err(8));
    assert!(parameter_block::read(&good).is_ok());
}

#[test]
fn replaying_a_recorded_sil_flight_gives_its_commands_exactly() {
    // The record must hold every input of the flight computer: replayed through a
    // cascade built from the block (the firmware's start-up), the SIL's commands come
    // back bit for bit (both in double precision here).
    let s = scenario("evtol_transition.toml");
    let inputs = sim_cli::firmware_inputs::record(&s, 3.0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(inputs.steps, 300);
    let params = parameter_block::read(&inputs.block).expect("the block");
    let mut cascade = Cascade::new(params.cascade, params.dt_s).expect("cascade");
    let r = &inputs.record;
    let steps = flight_record::read_header(r).expect("header") as usize;
    assert_eq!(steps, 300);
    let (eb, sb) = (
        flight_record::engagement_bytes(),
        flight_record::step_bytes(),
    );
    assert_eq!(r.len(), HEADER_BYTES + eb + steps * sb);
    cascade.reset(&flight_record::read_engagement(&r[HEADER_BYTES..]).expect("engagement"));
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..steps {
        let at = HEADER_BYTES + eb + k * sb;
        let step = flight_record::read_step(&r[at..at + sb]).expect("step");
        let u = flight_record::commands(&cascade.step(&step.sensors, &step.pilot));
        assert_eq!(u, step.commands, "step {k}");
        (lo, hi) = (lo.min(u[0]), hi.max(u[0]));
    }
    // Not a hover held still: the first rotor's speed command moves over the flight.
    assert!(hi - lo > 0.5, "rotor 1 commands within [{lo}, {hi}] rev/s");
}
