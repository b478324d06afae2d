//! The LPV prediction model (sim_cli::lpv_model) against the nonlinear model it comes
//! from: at every grid point of the 6-rotor UAM vehicle's transition corridor the
//! equilibrium is a trim of the nonlinear model, and 20 steps of the discrete reduced
//! model from a small symmetric perturbation (rotor pairs, ruddervators and rigid body
//! together) agree with 20 RK4 steps of the nonlinear model to second order; the
//! interpolation reproduces the grid models at the grid tilts and mixes them linearly
//! between.
use fdm_core::integrator::rk4_step;
use fdm_core::linearize::{commands_of, input_of, Frame};
use fdm_core::tiltrotor::Faults;
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use sim_cli::lpv_model::{LpvModel, LpvSpec, X_H};
use sim_cli::trim_presets::environment_at;
use std::path::PathBuf;

fn uam() -> Aircraft {
    Aircraft::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/aircraft/uam_6rotor.toml"),
    )
    .unwrap()
}

#[test]
fn grid_models_predict_the_nonlinear_model() {
    let a = uam();
    let spec = LpvSpec {
        models: 4,
        cruise_speed_mps: 68.0,
        altitude_m: 304.8,
        step_s: 0.001,
    };
    let lpv = LpvModel::build(&a, &spec).unwrap();
    assert_eq!(lpv.models.len(), 4);
    assert_eq!(
        lpv.state_len(),
        9,
        "u w q θ h, three rotor pairs, ruddervators"
    );
    assert_eq!(lpv.input_len(), 4);
    let tilts: Vec<f64> = lpv.models.iter().map(|m| m.tilt_rad.to_degrees()).collect();
    for (t, want) in tilts.iter().zip([0.0, 30.0, 60.0, 90.0]) {
        assert!((t - want).abs() < 1e-9, "grid tilts {tilts:?}");
    }
    let env = environment_at(spec.altitude_m);
    let steps = 20;
    for g in &lpv.models {
        // The grid point is an equilibrium of the nonlinear model, and the reduced
        // equilibrium is its coordinates.
        let faults = Faults::default();
        let x_dot = a.model.rate(
            &env,
            &g.trim_state.to_vector(),
            &g.trim_commands,
            &faults,
            &Vector3::zeros(),
        );
        // v̇ and ω̇ (state-vector entries 7..13) vanish: below 1e-6 m/s² and rad/s².
        for i in 7..13 {
            assert!(
                x_dot[i].abs() < 1e-6,
                "tilt {:.0}°: ẋ[{i}] = {}",
                g.tilt_rad.to_degrees(),
                x_dot[i]
            );
        }
        let speed = g.trim_state.body.v_b_mps.norm();
        assert!((speed - g.speed_mps).abs() < 1e-6, "trim speed {speed}");
        let frame = Frame::at(&env, &g.trim_state);
        let x_full0 = frame.to_lin(&g.trim_state);
        let u_full0 = input_of(&g.trim_commands);
        for (i, s) in lpv.states.iter().enumerate() {
            let (k, sign) = s.members[0];
            let want = if i == X_H { 304.8 } else { sign * x_full0[k] };
            assert!(
                (g.x0[i] - want).abs() < 1e-12,
                "{}: {} vs {want}",
                s.name,
                g.x0[i]
            );
        }
        // Relative error of the linear prediction at two perturbation sizes: below 0.5 % at
        // the small one, and falling at least 3× when the perturbation is quartered
        // (second order: 4×; a first-order model error would not fall).
        let e1 = prediction_error(&a, &env, g, &lpv, &frame, &x_full0, &u_full0, 1.0, steps);
        let e4 = prediction_error(&a, &env, g, &lpv, &frame, &x_full0, &u_full0, 0.25, steps);
        println!(
            "tilt {:.0}°: relative prediction error {e1:.2e} (δ), {e4:.2e} (δ/4)",
            g.tilt_rad.to_degrees()
        );
        assert!(
            e4 < 0.005 && e1 > 3.0 * e4,
            "tilt {:.0}°: {e1} → {e4}",
            g.tilt_rad.to_degrees()
        );
    }
    // Interpolation: the grid models at the grid tilts, the mean halfway.
    let mut sch = lpv.scheduled();
    lpv.interpolate(lpv.models[1].tilt_rad, &mut sch);
    assert_eq!(sch.a, lpv.models[1].a);
    assert_eq!(sch.x0, lpv.models[1].x0);
    lpv.interpolate(
        0.5 * (lpv.models[1].tilt_rad + lpv.models[2].tilt_rad),
        &mut sch,
    );
    for i in 0..sch.b.data.len() {
        let mean = 0.5 * (lpv.models[1].b.data[i] + lpv.models[2].b.data[i]);
        assert!((sch.b.data[i] - mean).abs() <= 1e-12 * (1.0 + mean.abs()));
    }
    // Outside the grid the end models hold.
    lpv.interpolate(-0.3, &mut sch);
    assert_eq!(sch.u0, lpv.models[0].u0);
    lpv.interpolate(2.0, &mut sch);
    assert_eq!(sch.u0, lpv.models[3].u0);
}

/// ‖linear − nonlinear‖ / ‖nonlinear‖ of the 20-step increments from a symmetric
/// perturbation scaled by `scale` (each state divided by a typical amplitude).
#[allow(clippy::too_many_arguments)]
fn prediction_error(
    a: &Aircraft,
    env: &fdm_core::flight_condition::Environment,
    g: &sim_cli::lpv_model::GridModel,
    lpv: &LpvModel,
    frame: &Frame,
    x_full0: &fdm_core::linearize::LinState,
    u_full0: &fdm_core::linearize::LinInput,
    scale: f64,
    steps: usize,
) -> f64 {
    // Speeds only upward: stopped rotors stay ≥ 0.
    let dx: Vec<f64> = [0.2, -0.1, 0.01, 0.004, 0.5, 0.1, 0.1, 0.1, 0.003]
        .iter()
        .map(|d| d * scale)
        .collect();
    let du: Vec<f64> = [0.15, 0.1, 0.12, 0.004].iter().map(|d| d * scale).collect();
    let typical = [1.0, 1.0, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0, 0.1];
    let mut x_full = *x_full0;
    for (s, d) in lpv.states.iter().zip(&dx) {
        for &(k, sign) in &s.members {
            x_full[k] += sign * d;
        }
    }
    let mut u_full = *u_full0;
    for (c, d) in lpv.inputs.iter().zip(&du) {
        for &(k, sign) in &c.members {
            u_full[k] += sign * d;
        }
    }
    let cmd = commands_of(&u_full, &g.trim_commands);
    let faults = Faults::default();
    let mut x = frame.from_lin(&x_full).to_vector();
    for _ in 0..steps {
        x = rk4_step(
            &mut |_, y| a.model.rate(env, y, &cmd, &faults, &Vector3::zeros()),
            0.0,
            &x,
            0.001,
        );
    }
    let x_end = frame.to_lin(&fdm_core::tiltrotor::AircraftState::from_vector(&x));
    let nl: Vec<f64> = lpv
        .states
        .iter()
        .zip(&dx)
        .map(|(s, d)| {
            let (k, sign) = s.members[0];
            sign * (x_end[k] - x_full0[k]) - d
        })
        .collect();
    let mut xt = dx.clone();
    let bu = g.b.mul_vec(&du);
    for _ in 0..steps {
        xt =
            g.a.mul_vec(&xt)
                .iter()
                .zip(&bu)
                .map(|(p, q)| p + q)
                .collect();
    }
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..dx.len() {
        let lin = xt[i] - dx[i];
        num += ((lin - nl[i]) / typical[i]).powi(2);
        den += (nl[i] / typical[i]).powi(2);
    }
    (num / den.max(1e-300)).sqrt()
}
