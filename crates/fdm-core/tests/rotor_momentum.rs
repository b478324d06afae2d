//! The single tilt-rotor verification of METHODS §1.1 (Su et al. 2022 §3): one rotor on a
//! pylon of 0.5 m pivoting at the body CG; body m = 2280 kg, I = diag(6400, 4500, 9400);
//! rotor m = 75 kg, I_r = diag(2, 1, 1) kg·m² about the hub with the spin axis first (the
//! paper's diag(1, 2, 1) has the spin axis in the middle). No aerodynamics, no gravity.
//!
//! The paper drives the spin joint with 300 N·m for 0–1 s and the tilt joint with 5 N·m for
//! 1–20 s. Here the joint motions are prescribed from those torques acting on the rotor
//! alone (spin acceleration 300/2 rad/s², tilt acceleration 5/(1 + 75·0.5²) rad/s²): with
//! no external load, whatever the internal motion, total angular and linear momentum must
//! stay constant, and during spin-up the body must counter-rotate at
//! `ω_x = -I_spin Ω / (I_xx + I_spin)` (the closed form of the inertia ratio).
use fdm_core::integrator::rk4_step;
use fdm_core::rigid_body::{derivative, MassProperties, RigidBodyState, STATE_LEN};
use fdm_core::rotor_coupling::{couple, RotorBody, RotorMotion};
use fdm_core::{Matrix3, Vector3};
use nalgebra::SVector;

const I_SPIN: f64 = 2.0;
const SPIN_ACCEL: f64 = 300.0 / I_SPIN;
const TILT_ACCEL: f64 = 5.0 / (1.0 + 75.0 * 0.25);

fn airframe() -> MassProperties {
    MassProperties {
        mass_kg: 2280.0,
        cg_b_m: Vector3::zeros(),
        inertia_cg_b_kgm2: Matrix3::from_diagonal(&Vector3::new(6400.0, 4500.0, 9400.0)),
    }
}

fn rotor() -> RotorBody {
    RotorBody {
        mass_kg: 75.0,
        inertia_r_kgm2: Matrix3::from_diagonal(&Vector3::new(I_SPIN, 1.0, 1.0)),
        pivot_b_m: Vector3::zeros(),
        pylon_r_m: Vector3::new(0.5, 0.0, 0.0),
        tilt_axis_b: Vector3::y(),
        c_br0: Matrix3::identity(),
    }
}

/// The two phases of the prescribed joint motion.
#[derive(Clone, Copy, PartialEq)]
enum Phase {
    /// 0–1 s: constant spin acceleration, no tilt.
    SpinUp,
    /// 1–20 s: constant spin rate, constant tilt acceleration.
    Tilt,
}

/// The phase of the step that starts at `t` (each RK4 step stays inside one phase, so
/// its stages see one smooth motion).
fn phase(t_step: f64) -> Phase {
    if t_step < 1.0 - 1e-9 {
        Phase::SpinUp
    } else {
        Phase::Tilt
    }
}

/// Prescribed joint motion at time `t` in a phase.
fn motion(t: f64, ph: Phase) -> RotorMotion {
    match ph {
        Phase::SpinUp => RotorMotion {
            spin_radps: SPIN_ACCEL * t,
            spin_accel_radps2: SPIN_ACCEL,
            ..Default::default()
        },
        Phase::Tilt => {
            let tt = t - 1.0;
            RotorMotion {
                tilt_rad: 0.5 * TILT_ACCEL * tt * tt,
                tilt_rate_radps: TILT_ACCEL * tt,
                tilt_accel_radps2: TILT_ACCEL,
                spin_radps: SPIN_ACCEL,
                spin_accel_radps2: 0.0,
            }
        }
    }
}

/// Total linear and angular momentum (inertial = Earth frame here, about its origin).
fn momenta(t: f64, ph: Phase, x: &SVector<f64, STATE_LEN>) -> (Vector3<f64>, Vector3<f64>) {
    let s = RigidBodyState::from_vector(x);
    let rb = rotor();
    let mo = motion(t, ph);
    let ps = rb.pose(&mo);
    let c = couple(&airframe(), &[rb], &[mo], &[ps], &s.omega_b_radps);
    let m = c.mass.mass_kg;
    let mc = c.mass.cg_b_m * m;
    let w = s.omega_b_radps;
    let v = s.v_b_mps;
    let p_b = v * m + w.cross(&mc) + c.internal_momentum_b;
    let i_o = c.mass.inertia_ref_b();
    let h_b = i_o * w + c.internal_angular_momentum_b + mc.cross(&v);
    let p_e = s.q_eb.rotate(&p_b);
    let h_e = s.pos_e_m.cross(&p_e) + s.q_eb.rotate(&h_b);
    (p_e, h_e)
}

fn f(t: f64, ph: Phase, x: &SVector<f64, STATE_LEN>) -> SVector<f64, STATE_LEN> {
    let s = RigidBodyState::from_vector(x);
    let rb = rotor();
    let mo = motion(t, ph);
    let ps = rb.pose(&mo);
    let c = couple(&airframe(), &[rb], &[mo], &[ps], &s.omega_b_radps);
    derivative(
        &s,
        &c.mass,
        &c.internal_loads,
        &Vector3::zeros(),
        &Vector3::zeros(),
    )
    .to_vector()
}

#[test]
fn angular_and_linear_momentum_are_conserved_and_spin_up_counter_rotates_the_body() {
    let h = 1e-3;
    let mut x = RigidBodyState::default().to_vector();
    let (p0, h0) = momenta(0.0, Phase::SpinUp, &x);
    let scale_h = I_SPIN * SPIN_ACCEL; // the rotor's spin momentum after 1 s [N·m·s]
    let scale_p = 75.0 * TILT_ACCEL * 19.0 * 0.5; // hub momentum scale at the end [kg·m/s]
    let (mut worst_h, mut worst_p) = (0.0f64, 0.0f64);
    for k in 0..20_000 {
        let t = k as f64 * h;
        let ph = phase(t);
        x = rk4_step(&mut |t, x: &SVector<f64, STATE_LEN>| f(t, ph, x), t, &x, h);
        let q = fdm_core::quaternion::Quaternion::new(x[3], x[4], x[5], x[6]).normalized();
        x.fixed_rows_mut::<4>(3).copy_from_slice(&q.to_array());
        let (p, hh) = momenta(t + h, ph, &x);
        worst_h = worst_h.max((hh - h0).norm() / scale_h);
        worst_p = worst_p.max((p - p0).norm() / scale_p);
        if k + 1 == 1000 {
            // End of spin-up: body roll rate from the inertia ratio.
            let s = RigidBodyState::from_vector(&x);
            let omega_spin = SPIN_ACCEL * 1.0;
            let expect = -I_SPIN * omega_spin / (6400.0 + I_SPIN);
            assert!(
                (s.omega_b_radps.x - expect).abs() < 1e-9 * expect.abs(),
                "roll rate {} vs closed form {expect}",
                s.omega_b_radps.x
            );
            assert!(s.omega_b_radps.y.abs() < 1e-12 && s.omega_b_radps.z.abs() < 1e-12);
        }
    }
    eprintln!(
        "worst relative drift over 20 s: angular momentum {worst_h:.2e}, linear {worst_p:.2e}"
    );
    assert!(
        worst_h < 1e-11,
        "angular momentum drift {worst_h:e} (relative)"
    );
    assert!(
        worst_p < 1e-11,
        "linear momentum drift {worst_p:e} (relative)"
    );
    // The tilt motion must really have coupled into the body (the test can fail).
    let s = RigidBodyState::from_vector(&x);
    assert!(s.omega_b_radps.norm() > 1e-3 && s.pos_e_m.norm() > 1e-3);
}
