//! The evaluator that remembers rotor poses (and the mass sums while every pose holds)
//! gives the model's derivatives and outputs bit for bit, over a flight whose tilts move
//! (rate-limited and first-order), hold at their commands and stick.
mod common;

use common::{env, hover_state_and_commands, quad};
use fdm_core::actuator::ActuatorMode;
use fdm_core::evaluator::Evaluator;
use fdm_core::tiltrotor::{Faults, StateVector};
use fdm_core::Vector3;

fn same_bits(a: &StateVector, b: &StateVector) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn remembered_poses_give_the_models_derivatives_bit_for_bit() {
    let model = quad(true);
    let env = env();
    let (s0, mut cmd) = hover_state_and_commands();
    let mut faults = Faults::default();
    let wind = Vector3::new(3.0, -1.0, 0.5);
    let mut ev = Evaluator::new(&model);
    let h = 0.001;
    let mut x = s0.to_vector();
    let (mut moved, mut held, mut all_held) = (0, 0, 0);
    for k in 0..3000 {
        let t = k as f64 * h;
        // 0.5 s hover, then the front pair converts (rate-limited, then first-order),
        // rotor 2's tilt sticks at 1.5 s, rotor 3 never moves.
        if k == 500 {
            cmd.tilt_rad[0] = 0.3;
            cmd.tilt_rad[1] = 0.3;
            cmd.tilt_rad[2] = 0.8;
        }
        if k == 1500 {
            faults.tilt[2] = ActuatorMode::Stuck;
        }
        let stages = [0.0, 0.5 * h, 0.5 * h, h];
        let mut k_prev = StateVector::zeros();
        let mut sum = StateVector::zeros();
        for (j, dt) in stages.iter().enumerate() {
            let y = x + k_prev * *dt;
            let plain = model.rate(&env, &y, &cmd, &faults, &wind);
            let remembered = ev.rate(&env, &y, &cmd, &faults, &wind);
            assert!(same_bits(&plain, &remembered), "t = {t} s, stage {j}");
            sum += plain * if j == 0 || j == 3 { 1.0 } else { 2.0 };
            k_prev = plain;
        }
        if k % 100 == 0 {
            let (d0, o0) = model.derivative(&env, &x, &cmd, &faults, &wind);
            let (d1, o1) = ev.derivative(&env, &x, &cmd, &faults, &wind);
            assert!(same_bits(&d0, &d1), "t = {t} s, derivative");
            assert_eq!(o0, o1, "t = {t} s, outputs");
        }
        let still = (0..4)
            .filter(|i| k_prev[fdm_core::tiltrotor::TILT_OFFSET + i] == 0.0)
            .count();
        held += still;
        moved += 4 - still;
        if still == 4 {
            all_held += 1;
        }
        x += sum * (h / 6.0);
    }
    // Both paths were exercised (rotor steps): tilts moving (new poses) and holding
    // (remembered ones: rotor 3 throughout, every rotor in the first 0.5 s, rotor 2 once
    // stuck).
    assert!(
        moved > 5000 && held > 4000,
        "moved {moved}, held {held} rotor steps"
    );
    // Steps with every tilt still, where the remembered mass sums are used (the first
    // 0.5 s).
    assert!(all_held >= 400, "{all_held} steps with every tilt still");
    // The front tilts reached their command region.
    assert!((x[fdm_core::tiltrotor::TILT_OFFSET] - 0.3).abs() < 0.05);
}
