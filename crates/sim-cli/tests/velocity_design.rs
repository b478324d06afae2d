//! `tiltsim design`: the designed gains go into the aircraft file in place (comments and
//! other keys kept, the file still loads and flies the gains), and an aircraft without a
//! `[fbw.velocity]` section is refused naming the key. The margins of the loops through
//! observers: the level's accelerometer-aided observers leave the state-feedback loop at
//! the plant input (state space against the chain's transfer function), the model-based
//! compensator against its transfer function written by hand, and loop-transfer recovery
//! approaching the state-feedback margins.
use sim_cli::aircraft_file::Aircraft;
use sim_cli::design_cli::{run_design, write_into, DesignArgs};
use sim_cli::input_loop::{input_disk_margin, StateSpace};
use sim_cli::riccati::from_rows;
use sim_cli::velocity_design::{
    chain_disk_margin, design, flown_compensator, model_based_compensator, model_based_lqg,
    DesignWeights, ObserverNoise,
};
use std::path::Path;

fn assets() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets"))
}

#[test]
fn the_design_is_written_into_the_aircraft_file_in_place() {
    let dir = std::env::temp_dir().join(format!("tiltsim-design-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("evtol_8prop.toml");
    let original = std::fs::read_to_string(assets().join("aircraft/evtol_8prop.toml")).unwrap();
    std::fs::write(&file, &original).unwrap();
    let weights = DesignWeights {
        airspeed_q: [0.04, 1.0],
        ..DesignWeights::default()
    };
    let d = design(&weights, &ObserverNoise::default()).unwrap();
    write_into(&file, &d).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(
        text.contains("# Velocity level of the FBW"),
        "comments lost"
    );
    assert!(text.contains("schedule_tilt_deg"), "other keys lost");
    let a = Aircraft::load(&file).unwrap();
    let v = a.file.fbw.as_ref().unwrap().velocity.as_ref().unwrap();
    // Double-integrator closed form: k_iV = √0.04 = 0.2, k_V = √(1 + 2·0.2).
    assert!(
        (v.airspeed_gains[1] - 0.2).abs() < 1e-4,
        "{:?}",
        v.airspeed_gains
    );
    assert!(
        (v.airspeed_gains[0] - 1.4_f64.sqrt()).abs() < 1e-4,
        "{:?}",
        v.airspeed_gains
    );
    assert!((v.climb_gains[0] - d.climb_gains[0]).abs() < 1e-4);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_aircraft_without_a_velocity_section_is_refused() {
    // The eVTOL file without its [fbw.velocity] section (the last table of the file).
    let text = std::fs::read_to_string(assets().join("aircraft/evtol_8prop.toml")).unwrap();
    let cut = text
        .find("[fbw.velocity]")
        .expect("the eVTOL file has a velocity section");
    let dir = std::env::temp_dir().join(format!("tiltsim-design-novel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("no_velocity.toml");
    std::fs::write(&path, &text[..cut]).unwrap();
    let e = run_design(DesignArgs {
        aircraft: path,
        airspeed_q: vec![0.01, 0.44],
        climb_q: vec![0.01, 1.6, 1.8],
        lag: 0.15,
        recovery_q: 100.0,
        gust_psd: 0.0045,
        write: false,
    })
    .unwrap_err()
    .to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        e.contains("fbw.velocity") && e.contains("no_velocity.toml"),
        "{e}"
    );
}

/// The chain of order `m` (first state measured; with `accelerometer` also its input),
/// behind the lag `tau`, written out (plant states, then the lag state).
fn lagged_chain(m: usize, accelerometer: bool, tau: f64) -> StateSpace {
    let n = m + 1;
    let mut a = vec![vec![0.0; n]; n];
    for (i, row) in a.iter_mut().enumerate().take(m) {
        row[i + 1] = 1.0;
    }
    a[m][m] = -1.0 / tau;
    let mut b = vec![vec![0.0]; n];
    b[m][0] = 1.0 / tau;
    let mut c = vec![vec![0.0; n]];
    c[0][0] = 1.0;
    if accelerometer {
        let mut acc = vec![0.0; n];
        acc[m] = 1.0;
        c.push(acc);
    }
    let rows = |v: &Vec<Vec<f64>>| from_rows(&v.iter().map(|r| r.as_slice()).collect::<Vec<_>>());
    StateSpace::new(rows(&a), rows(&b), rows(&c))
}

#[test]
fn the_flown_observers_leave_the_state_feedback_loop_at_the_plant_input() {
    let d = design(&DesignWeights::default(), &ObserverNoise::default()).unwrap();
    let kv = [d.airspeed_gains[1], d.airspeed_gains[0]];
    let [w, zeta, kih] = d.climb_gains;
    let kh = [kih, w * w, 2.0 * zeta * w];
    for tau in [0.05, 0.15, 0.4] {
        for omega in [0.05, 0.3, 1.0, 20.0] {
            let lv = [std::f64::consts::SQRT_2 * omega, omega * omega];
            let lh = [3.0 * omega, 3.0 * omega * omega, omega.powi(3)];
            let flown_v =
                input_disk_margin(&lagged_chain(1, true, tau), &flown_compensator(&kv, &lv))
                    .unwrap();
            let flown_h =
                input_disk_margin(&lagged_chain(2, true, tau), &flown_compensator(&kh, &lh))
                    .unwrap();
            let (lqr_v, lqr_h) = (chain_disk_margin(&kv, tau), chain_disk_margin(&kh, tau));
            assert!(
                (flown_v.alpha - lqr_v.alpha).abs() < 1e-9,
                "{flown_v:?} {lqr_v:?}"
            );
            assert!(
                (flown_h.alpha - lqr_h.alpha).abs() < 1e-9,
                "{flown_h:?} {lqr_h:?}"
            );
        }
        // The same gains in a model-based observer (no accelerometer) lose climb margin.
        let mb = input_disk_margin(
            &lagged_chain(2, false, tau),
            &model_based_compensator(&kh, &[3.0, 3.0]),
        )
        .unwrap();
        assert!(mb.alpha < 0.9 * chain_disk_margin(&kh, tau).alpha, "{mb:?}");
    }
}

#[test]
fn the_model_based_airspeed_compensator_is_its_hand_written_transfer_function() {
    // V̂ = (u + l y)/(s + l), u = −(k_V + k_iV/s) V̂  ⇒  u = −K_c y with
    // K_c = l (k_V s + k_iV) / (s² + (l + k_V) s + k_iV).
    let (kiv, kv, l) = (0.1, 0.8, 2.5);
    let c = model_based_compensator(&[kiv, kv], &[l]);
    for w in [0.01, 0.3, 1.0, 7.0, 100.0] {
        let (re, im) = c.response(w).unwrap();
        let (nr, ni) = (l * kiv, l * kv * w);
        let (dr, di) = (kiv - w * w, (l + kv) * w);
        let d2 = dr * dr + di * di;
        let (er, ei) = ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2);
        let scale = er.hypot(ei);
        assert!((re[(0, 0)] - er).abs() < 1e-10 * scale, "{w}");
        assert!((im[(0, 0)] - ei).abs() < 1e-10 * scale, "{w}");
    }
}

#[test]
fn loop_transfer_recovery_approaches_the_state_feedback_margins() {
    // From q = 1 m²/s³ on (observers faster than the regulators) the model-based loops'
    // margins grow with every decade of q towards the state-feedback ones.
    let base = design(&DesignWeights::default(), &ObserverNoise::default()).unwrap();
    let kv = [base.airspeed_gains[1], base.airspeed_gains[0]];
    let [w, zeta, kih] = base.climb_gains;
    let kh = [kih, w * w, 2.0 * zeta * w];
    let lag = DesignWeights::default().lag_s;
    let mut last = [0.0_f64; 2];
    for e in 0..=8 {
        let q = 10f64.powi(e);
        let r = model_based_lqg(q, &kv, &kh, lag, &ObserverNoise::default()).unwrap();
        for (k, prev) in last.iter_mut().enumerate() {
            let a = r.margins[k].alpha;
            assert!(a > *prev - 1e-9, "loop {k}, q = 1e{e}: {a} after {prev}");
            assert!(
                a < base.margins[k].alpha + 1e-9,
                "loop {k}: {a} beyond the LQR"
            );
            *prev = a;
        }
    }
    for (k, a) in last.iter().enumerate() {
        let target = base.margins[k].alpha;
        assert!(*a > 0.98 * target, "loop {k}: {a} vs {target}");
    }
    // Without recovery the climb loop is far below it (26.8° against 54.9°).
    let none = &base.recovery[0];
    assert_eq!(none.q_m2ps3, 0.0);
    assert!(none.margins[1].alpha < 0.6 * base.margins[1].alpha);
}
