//! The aircraft model's block (`fdm_core::model_block`, what the model firmware reads) on
//! arbitrary bytes: `read` returns a model or a reason, never panics. On a block it
//! accepts: the model written again reads back, and writing that gives the same bytes
//! (the writer's form is a fixed point: the input itself need not be, as −0 counts, an
//! absent option's value and unused slots are normalized); the model evaluates at rest
//! and at a moving state without panicking.
#![no_main]
use fdm_core::model_block::{block_bytes, read, write};
use fdm_core::tiltrotor::{AircraftState, Commands, Faults};
use fdm_core::Vector3;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok((m, e)) = read(data) else {
        return;
    };
    let n = block_bytes(&m, &e);
    let mut b1 = vec![0; n];
    assert_eq!(write(&m, &e, &mut b1), Ok(n));
    let (m1, e1) = read(&b1).expect("the reader accepts what the writer wrote");
    let mut b2 = vec![0; block_bytes(&m1, &e1)];
    assert_eq!(write(&m1, &e1, &mut b2), Ok(b2.len()));
    assert_eq!(b1, b2, "not a fixed point");
    let mut s = AircraftState::default();
    let faults = Faults::default();
    let cmd = Commands::default();
    let _ = m.rate(&e, &s.to_vector(), &cmd, &faults, &Vector3::zeros());
    s.body.v_b_mps = Vector3::new(20.0, 1.0, -2.0);
    s.body.omega_b_radps = Vector3::new(0.3, -0.2, 0.1);
    s.rotor_speed_revps = [50.0; 8];
    let _ = m.rate(
        &e,
        &s.to_vector(),
        &cmd,
        &faults,
        &Vector3::new(3.0, 0.0, 0.0),
    );
});
