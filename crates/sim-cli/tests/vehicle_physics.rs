//! The two shipped vehicles in open loop: hover at the speeds of the thrust-equals-weight
//! distribution holds position (no controller, frozen inputs), free fall with the rotors
//! stopped follows ½ g t², and no flight condition gives a non-finite derivative.
use fdm_core::atmosphere::Us1976;
use fdm_core::earth::{EarthModel, FlatEarth};
use fdm_core::flight_condition::Environment;
use fdm_core::hover::hover;
use fdm_core::integrator::rk4_step;
use fdm_core::motor::MotorHealth;
use fdm_core::quaternion::Quaternion;
use fdm_core::tiltrotor::{AircraftState, Commands, Faults, StateVector};
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use std::path::Path;

const G: f64 = 9.80665;

fn load(name: &str) -> Aircraft {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/aircraft")
        .join(name);
    Aircraft::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

fn env() -> Environment {
    Environment {
        earth: EarthModel::Flat(FlatEarth::default()),
        atmosphere: Us1976::default(),
        ground_altitude_m: -1_000.0,
    }
}

/// The hover point: rotors at their hover tilts and distribution speeds.
fn hover_point(a: &Aircraft) -> (AircraftState, Commands) {
    let m = &a.model;
    let tilts = a.hover_tilts_rad();
    let h = hover(
        m,
        &tilts,
        G,
        Us1976::default().at_geometric(0.0).density_kgpm3,
    );
    assert!(h.status.balanced(), "{}: {:?}", a.name(), h.status);
    let mut s = AircraftState::default();
    let mut c = Commands::default();
    let n = m.rotors_used();
    s.rotor_speed_revps[..n].copy_from_slice(&h.speed_revps[..n]);
    c.rotor_speed_revps[..n].copy_from_slice(&h.speed_revps[..n]);
    s.tilt_rad[..n].copy_from_slice(&tilts[..n]);
    c.tilt_rad[..n].copy_from_slice(&tilts[..n]);
    (s, c)
}

fn fly(a: &Aircraft, s0: &AircraftState, cmd: &Commands, seconds: f64) -> AircraftState {
    fly_with(a, s0, cmd, &Faults::default(), seconds)
}

fn fly_with(
    a: &Aircraft,
    s0: &AircraftState,
    cmd: &Commands,
    f0: &Faults,
    seconds: f64,
) -> AircraftState {
    let env = env();
    let mut f = |_t: f64, x: &StateVector| a.model.rate(&env, x, cmd, f0, &Vector3::zeros());
    let h = 1e-3;
    let mut x = s0.to_vector();
    for k in 0..(seconds / h).round() as usize {
        x = rk4_step(&mut f, k as f64 * h, &x, h);
        let q = Quaternion::new(x[3], x[4], x[5], x[6]).normalized();
        x.fixed_rows_mut::<4>(3).copy_from_slice(&q.to_array());
    }
    AircraftState::from_vector(&x)
}

fn hover_holds(name: &str) {
    let a = load(name);
    let (s, c) = hover_point(&a);
    let end = fly(&a, &s, &c, 10.0);
    let drift = end.body.pos_e_m.norm();
    let rate = end.body.omega_b_radps.norm();
    assert!(drift < 1e-3, "{name}: hover drift {drift} m after 10 s");
    assert!(rate < 1e-6, "{name}: body rate {rate} rad/s after 10 s");
    // 2 % less speed on one rotor upsets it measurably (the test can fail).
    let (mut s2, mut c2) = (s, c);
    s2.rotor_speed_revps[0] *= 0.98;
    c2.rotor_speed_revps[0] *= 0.98;
    let end = fly(&a, &s2, &c2, 2.0);
    assert!(
        end.body.omega_b_radps.norm() > 1e-3,
        "{name}: {}",
        end.body.omega_b_radps
    );
}

#[test]
fn evtol_hover_holds_position_within_a_millimetre_for_10_s() {
    hover_holds("evtol_8prop.toml");
}

#[test]
fn uam_hover_holds_position_within_a_millimetre_for_10_s() {
    hover_holds("uam_6rotor.toml");
}

#[test]
fn free_fall_with_rotors_stopped_follows_half_g_t_squared() {
    for name in ["evtol_8prop.toml", "uam_6rotor.toml"] {
        let a = load(name);
        let (mut s, mut c) = hover_point(&a);
        s.rotor_speed_revps = [0.0; 8];
        c.rotor_speed_revps = [0.0; 8];
        // A wing falling flat meets its full flat-plate drag: keep the fall short (0.2 s,
        // under 2 m/s) so drag changes the distance by well under 0.5 %.
        // Motors failed, so their speed controllers do not spin up to idle.
        let faults = Faults {
            motor: [MotorHealth::Failed; 8],
            ..Faults::default()
        };
        let t = 0.2;
        let end = fly_with(&a, &s, &c, &faults, t);
        let z = end.body.pos_e_m.z;
        let free = 0.5 * G * t * t;
        assert!(
            (z - free).abs() < 0.005 * free,
            "{name}: fell {z} m in {t} s, vacuum {free} m"
        );
        assert!(z <= free + 1e-12, "{name}: drag can only slow the fall");
    }
}

#[test]
fn no_flight_condition_gives_a_non_finite_derivative() {
    let env = env();
    for name in ["evtol_8prop.toml", "uam_6rotor.toml"] {
        let a = load(name);
        let nr = a.model.rotors_used();
        let (hover_s, _) = hover_point(&a);
        for &speed in &[0.0, 1e-9, 3.0, 19.0, 68.0, 400.0] {
            for alpha_deg in (-180..=180).step_by(45) {
                for beta_deg in [-90.0f64, 0.0, 30.0] {
                    for n_scale in [0.0, 1.0, 3.0] {
                        for tilt_deg in [0.0, 45.0, 90.0, 100.0] {
                            let (al, be) = ((alpha_deg as f64).to_radians(), beta_deg.to_radians());
                            let mut s = hover_s;
                            s.body.v_b_mps =
                                Vector3::new(al.cos() * be.cos(), be.sin(), al.sin() * be.cos())
                                    * speed;
                            s.body.omega_b_radps = Vector3::new(0.5, -1.0, 2.0);
                            let mut c = Commands::default();
                            for i in 0..nr {
                                s.rotor_speed_revps[i] *= n_scale;
                                s.tilt_rad[i] = f64::to_radians(tilt_deg);
                                c.rotor_speed_revps[i] = 1e3;
                            }
                            let (dx, out) = a.model.derivative(
                                &env,
                                &s.to_vector(),
                                &c,
                                &Faults::default(),
                                &Vector3::new(3.0, -2.0, 1.0),
                            );
                            assert!(
                                dx.iter().all(|v| v.is_finite()) && out.external.moment_b_nm.iter().all(|v| v.is_finite()),
                                "{name}: V {speed} α {alpha_deg} β {beta_deg} n×{n_scale} tilt {tilt_deg}"
                            );
                        }
                    }
                }
            }
        }
    }
}
