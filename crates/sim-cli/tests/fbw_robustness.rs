//! Monte Carlo robustness of the FBW inner loops (sim_cli::fbw_robustness): the nominal
//! FBW flying roll, pitch and yaw rate steps on eVTOLs sampled with inertia ±10 %, CG
//! ±40 mm, actuator lags ±30 % and propeller coefficients ±10 % — every sample stable,
//! and the same draw flown twice gives the same outcome. (The README's 500-sample figures
//! come from `tiltsim robustness`.)
use sim_cli::fbw_robustness::{run_campaign, run_sample, step_scenarios, summarize, Spread};
use sim_cli::scenario_file::Scenario;
use std::path::Path;

fn base() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenarios/evtol_fbw_hover_robustness.toml");
    Scenario::load(&p).unwrap()
}

#[test]
fn every_sampled_aircraft_is_stable_under_the_nominal_fbw() {
    let outcomes = run_campaign(&base(), &Spread::default(), 11, 24, None).unwrap();
    let s = summarize(&outcomes);
    eprintln!("{s:?}");
    for o in &outcomes {
        assert!(
            o.stable,
            "sample {}: {} ({:?})",
            o.draw.sample, o.reason, o.draw
        );
        for m in &o.steps {
            assert!(m.rise_s < 0.5, "{:?}", o.steps);
        }
    }
    assert_eq!(s.samples, 24);
    assert_eq!(s.stable, 24);
}

#[test]
fn a_sample_is_reproducible_and_differs_from_the_nominal_aircraft() {
    let b = base();
    let steps = step_scenarios(&b).unwrap();
    let a = run_sample(&steps, &Spread::default(), 3, 5).unwrap();
    let again = run_sample(&steps, &Spread::default(), 3, 5).unwrap();
    assert_eq!(a, again);
    let zero = Spread {
        inertia: 0.0,
        cg_m: 0.0,
        actuator_lag: 0.0,
        propeller: 0.0,
    };
    let nominal = run_sample(&steps, &zero, 3, 5).unwrap();
    assert_ne!(a.steps, nominal.steps);
}

#[test]
fn an_open_loop_scenario_is_refused_naming_the_key() {
    let mut b = base();
    b.controller_kind = "open_loop".into();
    let e = step_scenarios(&b).unwrap_err().to_string();
    assert!(e.contains("controller.kind") && e.contains("FBW"), "{e}");
}
