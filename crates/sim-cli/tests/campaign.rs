//! Monte Carlo campaigns (`sim_cli::campaign`, `tiltsim campaign`): a run is a function of
//! the campaign seed and its index alone (the same on one thread or two, alone or among
//! others, with fewer or more runs), the draw is applied as stated (the built aircraft's
//! mass and inertia are the file's times the factors; the failure is a `rotor_out` of the
//! drawn rotor at the drawn time), the CSV table reads back to the records, a run flown
//! again with its outputs (`--replay K`) is the run of the table, and the command writes
//! its tables and refuses bad settings with exit status 2 naming the key.
use sim_cli::campaign::{campaign_csv, csv_columns, Campaign, CampaignSettings, PARAMETERS};
use sim_cli::scenario_file::FailureAction;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenarios/evtol_fbw_rotor_failure.toml")
}

fn settings(runs: u64) -> CampaignSettings {
    CampaignSettings {
        runs,
        seed: 42,
        duration_s: Some(2.5),
        turbulence: Some("light".into()),
        rotor_failure_fraction: 0.5,
        ..CampaignSettings::default()
    }
}

#[test]
fn runs_do_not_depend_on_threads_order_or_the_number_of_runs() {
    let c = Campaign::load(&scenario(), settings(6)).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| c.run_all(None))
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| c.run_all(None))
        .unwrap();
    assert_eq!(one.len(), 6);
    // Equal to the bit: the Debug text prints every f64 exactly (and NaN as NaN, which
    // `==` would not match), and so does the CSV table.
    assert_eq!(format!("{one:?}"), format!("{two:?}"));
    let names = c.criteria_names();
    assert_eq!(campaign_csv(&names, &one), campaign_csv(&names, &two));
    // Run 4 alone, and in a campaign of 50 runs, is run 4 of the campaign of 6.
    assert_eq!(
        format!("{:?}", c.run_one(4).unwrap()),
        format!("{:?}", one[4])
    );
    let bigger = Campaign::load(&scenario(), settings(50)).unwrap();
    assert_eq!(
        format!("{:?}", bigger.sample(4)),
        format!("{:?}", one[4].sample)
    );
    for r in &one {
        assert!(!r.crashed && !r.non_finite, "run {}: {r:?}", r.sample.run);
        assert_eq!(r.simulated_s, 2.5);
    }
    // Different runs draw differently.
    assert_ne!(one[0].sample.factors, one[1].sample.factors);
    assert_ne!(one[0].sample.sensor_seed, one[1].sample.sensor_seed);
}

#[test]
fn the_draw_is_applied_to_the_aircraft_and_the_failures() {
    let c = Campaign::load(&scenario(), settings(200)).unwrap();
    let nominal = &c.nominal.aircraft.file;
    let mut failures = 0;
    for k in 0..200 {
        let d = c.sample(k);
        for f in d.factors {
            assert!((0.9..=1.1).contains(&f), "run {k}: factor {f}");
        }
        if k < 5 {
            let s = c.scenario_for(&d).unwrap();
            let m = &s.aircraft.model.airframe;
            // From the file's values, not the built nominal model.
            assert_eq!(m.mass_kg, nominal.airframe.mass_kg * d.factors[0]);
            assert_eq!(
                m.inertia_cg_b_kgm2[(1, 1)],
                nominal.airframe.inertia.iyy_kgm2 * d.factors[1]
            );
            assert_eq!(s.seed, d.sensor_seed);
            // The scenario's own failure (rotor 1 at 2 s) stays; the drawn one is added.
            let drawn: Vec<_> = s.failures.iter().filter(|f| f.time_s != 2.0).collect();
            match d.failed_rotor {
                Some(r) => {
                    assert_eq!(drawn.len(), 1);
                    assert_eq!(drawn[0].time_s, d.failure_time_s);
                    assert!(matches!(
                        drawn[0].actions[0],
                        FailureAction::Motor(i, fdm_core::motor::MotorHealth::Failed) if i == r - 1
                    ));
                }
                None => assert!(drawn.is_empty()),
            }
        }
        if let Some(r) = d.failed_rotor {
            failures += 1;
            assert!((1..=8).contains(&r));
            assert!(d.failure_time_s >= 0.625 && d.failure_time_s <= 1.875);
        } else {
            assert!(d.failure_time_s.is_nan());
        }
    }
    // Binomial(200, 0.5): within ±4.5 σ.
    assert!((68..=132).contains(&failures), "{failures} failures");
}

#[test]
fn the_csv_table_reads_back_to_the_records() {
    let c = Campaign::load(&scenario(), settings(2)).unwrap();
    let records = c.run_all(None).unwrap();
    let names = c.criteria_names();
    let csv = campaign_csv(&names, &records);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), csv_columns(&names).len());
    assert_eq!(header.len(), 3 + PARAMETERS.len() + 9 + names.len() + 1);
    for (line, r) in lines.zip(&records) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), header.len());
        assert_eq!(f[0].parse::<u64>().unwrap(), r.sample.run);
        for (i, k) in r.sample.factors.iter().enumerate() {
            assert_eq!(f[3 + i].parse::<f64>().unwrap(), *k);
        }
        let col = |n: &str| f[header.iter().position(|h| *h == n).unwrap()];
        assert_eq!(
            col("worst_altitude_deviation_m").parse::<f64>().unwrap(),
            r.worst_altitude_deviation_m
        );
        assert_eq!(col("crashed"), r.crashed.to_string());
    }
}

#[test]
fn a_replayed_run_is_the_run_of_the_table_and_writes_the_outputs_of_a_run() {
    let c = Campaign::load(&scenario(), settings(6)).unwrap();
    // A run that draws a rotor failure, and one that does not.
    let failing = (0..6)
        .find(|&k| c.sample(k).failed_rotor.is_some())
        .unwrap();
    let intact = (0..6)
        .find(|&k| c.sample(k).failed_rotor.is_none())
        .unwrap();
    let out = std::env::temp_dir().join(format!("tiltsim-replay-{}", std::process::id()));
    for k in [failing, intact] {
        let dir = out.join(format!("run_{k}"));
        let (record, outcome) = c.replay(k, &dir, true, false, None).unwrap();
        assert_eq!(
            format!("{record:?}"),
            format!("{:?}", c.run_one(k).unwrap())
        );
        assert_eq!(
            outcome
                .criteria
                .iter()
                .map(|x| x.margin)
                .collect::<Vec<_>>(),
            record.margins
        );
        for ext in ["mcap", "json", "csv"] {
            let f = dir.join(format!("evtol_fbw_rotor_failure.{ext}"));
            assert!(f.is_file(), "{} missing", f.display());
        }
    }
    let _ = std::fs::remove_dir_all(&out);

    // The command: the draw and the outcome printed, the outputs in <out>/<stem>/run_K/.
    let bin = env!("CARGO_BIN_EXE_tiltsim");
    let o = Command::new(bin)
        .args(["campaign", scenario().to_str().unwrap(), "--runs", "6"])
        .args(["--seed", "42", "--duration", "2.5", "--turbulence", "light"])
        .args(["--rotor-failure-fraction", "0.5", "--no-plot", "--replay"])
        .arg(failing.to_string())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let expected = c.run_one(failing).unwrap();
    assert_eq!(
        o.status.code(),
        Some(if expected.passed() { 0 } else { 1 }),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rotor = expected.sample.failed_rotor.unwrap();
    assert!(
        stdout.contains(&format!("run {failing} of campaign seed 42")),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("rotor {rotor} out at")),
        "{stdout}"
    );
    let dir = out
        .join("evtol_fbw_rotor_failure")
        .join(format!("run_{failing}"));
    assert!(dir.join("evtol_fbw_rotor_failure.mcap").is_file());
    assert!(!dir.join("evtol_fbw_rotor_failure.png").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_command_writes_its_tables_and_refuses_bad_settings() {
    let out = std::env::temp_dir().join(format!("tiltsim-campaign-{}", std::process::id()));
    let bin = env!("CARGO_BIN_EXE_tiltsim");
    let o = Command::new(bin)
        .args([
            "campaign",
            scenario().to_str().unwrap(),
            "--runs",
            "3",
            "--seed",
            "9",
        ])
        .args([
            "--duration",
            "2.2",
            "--turbulence",
            "light",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.code() == Some(0) || o.status.code() == Some(1),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("3 runs"), "{stdout}");
    let dir = out.join("evtol_fbw_rotor_failure");
    let csv = std::fs::read_to_string(dir.join("campaign.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("campaign.json")).unwrap()).unwrap();
    assert_eq!(json["records"].as_array().unwrap().len(), 3);
    assert_eq!(json["summary"]["runs"], 3);
    let _ = std::fs::remove_dir_all(&out);

    let o = Command::new(bin)
        .args(["campaign", scenario().to_str().unwrap(), "--spread", "0.9"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("parameter_spread"));
}
