//! Software-in-the-loop runs of the scenario files in `assets/scenarios`: open-loop hovers
//! of both vehicles, a gust response, a rotor failure with the expected roll, pitch and
//! yaw, determinism, divergence handling, scenario errors found before a run, and a
//! `tiltsim run` killed with SIGKILL part-way.
use sim_cli::controller::OpenLoop;
use sim_cli::read_mcap::read_log;
use sim_cli::scenario_file::Scenario;
use sim_cli::sil_run::{run, RunOptions, RunOutcome};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario(name: &str) -> Scenario {
    Scenario::load(&repo().join("assets/scenarios").join(name)).unwrap()
}

struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("tiltsim-sil-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Self(d)
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn fly(s: &Scenario, log: Option<PathBuf>) -> RunOutcome {
    let opts = RunOptions {
        log_path: log,
        ..RunOptions::default()
    };
    run(s, &mut OpenLoop, &opts).unwrap()
}

fn col<'a>(o: &'a RunOutcome, name: &str) -> &'a [f64] {
    o.trajectory
        .column(name)
        .unwrap_or_else(|| panic!("no signal {name}"))
}

fn at(o: &RunOutcome, name: &str, t_s: f64) -> f64 {
    let t = col(o, "time");
    let k = t.iter().position(|&x| x >= t_s - 1e-9).unwrap();
    col(o, name)[k]
}

#[test]
fn frozen_trim_hovers_hold_their_point_on_both_vehicles() {
    for f in ["evtol_hover.toml", "uam_hover.toml"] {
        let s = scenario(f);
        let o = fly(&s, None);
        assert!(o.passed(), "{f}: {:?}", o.criteria);
        // A trimmed hover is an equilibrium: nothing moves for the first seconds.
        let alt = col(&o, "altitude_m");
        let speed = col(&o, "airspeed_mps");
        for k in 0..=500 {
            assert!((alt[k] - alt[0]).abs() < 1e-6, "{f}: {} at {k}", alt[k]);
            assert!(speed[k] < 1e-6, "{f}: {}", speed[k]);
        }
        // The log rate is 100 Hz: 10 s give 1001 samples.
        assert_eq!(o.trajectory.len(), 1001, "{f}");
        assert_eq!(o.steps, 10_000);
    }
}

#[test]
fn gust_response_follows_the_air() {
    let s = scenario("evtol_gust.toml");
    let o = fly(&s, None);
    assert!(o.passed(), "{:?}", o.criteria);
    // Before the gust: still. The gust's wind peaks at 5 m/s south at 2 s (1-cosine,
    // 1 s rise); the airspeed seen is the wind less the vehicle's own (small) drift.
    assert!(at(&o, "airspeed_mps", 0.99) < 1e-6);
    let wind = col(&o, "wind_north_mps");
    let peak_wind = wind.iter().cloned().fold(0.0, f64::min);
    assert!((peak_wind + 5.0).abs() < 1e-3, "{peak_wind}");
    assert!((at(&o, "wind_north_mps", 2.0) + 5.0).abs() < 1e-3);
    let peak_speed = col(&o, "airspeed_mps").iter().cloned().fold(0.0, f64::max);
    assert!(peak_speed > 4.0 && peak_speed < 5.5, "{peak_speed}");
    // The air pushes the vehicle south.
    assert!(at(&o, "north_m", 3.0) < -0.1, "{}", at(&o, "north_m", 3.0));
    // After the gust (t > 3 s) the wind is gone again.
    assert!(at(&o, "wind_north_mps", 3.5).abs() < 1e-9);
}

#[test]
fn rotor_failure_rolls_left_pitches_down_and_yaws_left() {
    let s = scenario("uam_rotor_failure.toml");
    let o = fly(&s, None);
    assert!(o.passed(), "{:?}", o.criteria);
    assert_eq!(o.events.len(), 1);
    assert_eq!(o.events[0].kind, "failure");
    assert!((o.events[0].time_s - 1.0).abs() < 1e-12);
    // Rotor 1 spins down; the others hold their speed (open loop).
    assert!(at(&o, "rotor_speed_revps_1", 2.0) < 0.5 * at(&o, "rotor_speed_revps_1", 0.5));
    assert!((at(&o, "rotor_speed_revps_2", 2.0) - at(&o, "rotor_speed_revps_2", 0.5)).abs() < 1e-9);
    // Clear motion of the expected signs half a second after the failure.
    assert!(
        at(&o, "roll_deg", 1.5) < -1.0,
        "{}",
        at(&o, "roll_deg", 1.5)
    );
    assert!(
        at(&o, "pitch_deg", 1.5) < -1.0,
        "{}",
        at(&o, "pitch_deg", 1.5)
    );
    assert!(at(&o, "r_degps", 1.5) < -0.5, "{}", at(&o, "r_degps", 1.5));
}

#[test]
fn same_scenario_and_seed_give_a_bit_identical_log() {
    let dir = Scratch::new("determinism");
    // Noise, turbulence and a command schedule: every random stream is exercised.
    let mut s = scenario("evtol_cruise_turbulence.toml");
    s.duration_s = 3.0;
    let a = fly(&s, Some(dir.path("a.mcap")));
    let b = fly(&s, Some(dir.path("b.mcap")));
    let (fa, fb) = (
        std::fs::read(dir.path("a.mcap")).unwrap(),
        std::fs::read(dir.path("b.mcap")).unwrap(),
    );
    assert!(fa.len() > 10_000);
    assert!(fa == fb, "the two logs differ");
    assert_eq!(a.trajectory.to_csv(), b.trajectory.to_csv());
    // Another seed draws other noise and turbulence.
    let c = fly(&s.with_seed(8), Some(dir.path("c.mcap")));
    assert_ne!(a.trajectory.to_csv(), c.trajectory.to_csv());
}

#[test]
fn the_log_holds_the_run() {
    let dir = Scratch::new("log");
    let s = scenario("uam_rotor_failure.toml");
    let o = fly(&s, Some(dir.path("run.mcap")));
    let log = read_log(dir.path("run.mcap")).unwrap();
    assert!(log.status.summary_present);
    // 2 s at 100 Hz: 201 samples on every sampled channel.
    for t in [
        "/state",
        "/tf",
        "/pose",
        "/forces",
        "/actuators",
        "/sensors",
        "/pilot",
        "/controller",
    ] {
        assert_eq!(log.channel(t).unwrap().len(), 201, "{t}");
    }
    // The failure and the four criteria as events.
    assert_eq!(log.channel("/events").unwrap().len(), 5);
    // The logged state is the trajectory's.
    let roll = log.channel("/state").unwrap().field("roll_rad").unwrap();
    let traj_roll = col(&o, "roll_deg");
    for (r, t) in roll.iter().zip(traj_roll) {
        assert!((r.to_degrees() - t).abs() < 1e-9);
    }
    assert_eq!(log.metadata["run"]["seed"], "1");
    assert_eq!(log.metadata["outcome"]["passed"], "true");
    assert!(log.metadata["scenario"]["text"].contains("rotor_out"));
    assert!(log.metadata["aircraft"]["text"].contains("UAM 6-rotor"));
}

fn write(dir: &Scratch, name: &str, text: &str) -> PathBuf {
    let p = dir.path(name);
    let aircraft = repo().join("assets/aircraft/uam_6rotor.toml");
    std::fs::write(
        &p,
        text.replace("@AIRCRAFT@", &aircraft.display().to_string()),
    )
    .unwrap();
    p
}

const BASE: &str = "name = \"t\"\naircraft = \"@AIRCRAFT@\"\nduration_s = 1.0\n";

#[test]
fn scenario_errors_name_the_file_key_and_reason_before_any_run() {
    let dir = Scratch::new("errors");
    let cases: &[(&str, &str, &[&str])] = &[
        ("unknown.toml", "bogus = 1\n", &["bogus"]),
        (
            "order.toml",
            "[[command]]\nchannel = \"tilt_deg.all\"\npoints = [[0.0, 0.0], [0.5, 1.0], [0.2, 0.0]]\n",
            &["command[0].points", "point 2", "must not decrease"],
        ),
        (
            "rotor.toml",
            "[[failure]]\ntime_s = 0.5\nkind = \"rotor_out\"\ntarget = \"9\"\n",
            &["failure[0].target", "rotor 9 does not exist", "1 … 6"],
        ),
        (
            "rotor_name.toml",
            "[[failure]]\ntime_s = 0.5\nkind = \"rotor_out\"\ntarget = \"rotor7\"\n",
            &["failure[0].target", "unknown rotor", "rotor1_front_left"],
        ),
        (
            "signal.toml",
            "[[criterion]]\nsignal = \"altitude_ft\"\nmax = 1.0\n",
            &["criterion[0].signal", "unknown signal \"altitude_ft\"", "altitude_m"],
        ),
        (
            "rate.toml",
            "[controller]\nrate_hz = 300.0\n",
            &["controller.rate_hz", "whole number of plant steps"],
        ),
        (
            "late.toml",
            "[[failure]]\ntime_s = 5.0\nkind = \"rotor_out\"\ntarget = \"1\"\n",
            &["failure[0].time_s", "[0, 1]"],
        ),
        (
            "sensor.toml",
            "[sensors.pitot]\nrate_hz = -1.0\n",
            &["sensors.pitot.rate_hz"],
        ),
        (
            "channel.toml",
            "[[command]]\nchannel = \"flaps.all\"\npoints = [[0.0, 1.0]]\n",
            &["command[0].channel", "unknown channel group"],
        ),
    ];
    for (name, extra, needles) in cases {
        let p = write(&dir, name, &format!("{BASE}{extra}"));
        let e = Scenario::load(&p).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(&p.display().to_string()), "{name}: {msg}");
        for n in *needles {
            assert!(msg.contains(n), "{name}: {msg:?} lacks {n:?}");
        }
        assert_eq!(e.exit_code(), 2, "{name}: {msg}");
    }
}

#[test]
fn a_diverging_run_stops_with_time_and_state_and_leaves_a_finished_log() {
    let dir = Scratch::new("diverge");
    // A 3000 m/s wind drives the airspeed (and the drag) far outside anything physical.
    let p = write(
        &dir,
        "storm.toml",
        &format!(
            "{BASE}[initial]\naltitude_m = 1000.0\n[wind]\nsteady_ned_mps = [3000.0, 0.0, 0.0]\n"
        ),
    );
    let s = Scenario::load(&p).unwrap();
    let o = fly(&s, Some(dir.path("storm.mcap")));
    let d = o.divergence.as_ref().expect("the run should diverge");
    assert!(d.time_s > 0.0 && d.time_s < 1.0, "{d}");
    assert!(d.to_string().contains("diverged at t = "), "{d}");
    assert!(!o.passed());
    let log = read_log(dir.path("storm.mcap")).unwrap();
    assert!(log.status.summary_present, "the log is finished");
    assert!(log.metadata["outcome"]["divergence"].contains(&d.state));

    // Through the command: exit status 1 and the message on stdout.
    let out = Command::new(env!("CARGO_BIN_EXE_tiltsim"))
        .args(["run", "--no-plot", "--out"])
        .arg(dir.path("cli"))
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("DIVERGED") && text.contains("diverged at t = "),
        "{text}"
    );
    assert!(dir.path("cli/storm/storm.mcap").exists());
}

#[test]
fn the_command_checks_every_file_before_flying_any() {
    let dir = Scratch::new("cli-errors");
    let good = repo().join("assets/scenarios/uam_hover.toml");
    let bad = write(
        &dir,
        "bad.toml",
        &format!("{BASE}[[criterion]]\nsignal = \"nope\"\nmax = 1.0\n"),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_tiltsim"))
        .args(["run", "--out"])
        .arg(dir.path("out"))
        .arg(&good)
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("criterion[0].signal"), "{err}");
    assert!(!dir.path("out").exists(), "nothing may be written");
}

#[test]
fn sigkill_part_way_leaves_a_log_readable_to_its_last_chunk() {
    let dir = Scratch::new("kill");
    // Ten minutes of simulated cruise: far longer than the test waits.
    let src = std::fs::read_to_string(repo().join("assets/scenarios/evtol_cruise_turbulence.toml"))
        .unwrap()
        .replace("duration_s = 120.0", "duration_s = 600.0")
        .replace(
            "aircraft = \"../aircraft/evtol_8prop.toml\"",
            &format!(
                "aircraft = \"{}\"",
                repo().join("assets/aircraft/evtol_8prop.toml").display()
            ),
        );
    let p = dir.path("long.toml");
    std::fs::write(&p, src).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tiltsim"))
        .args(["run", "--quiet", "--no-plot", "--out"])
        .arg(dir.path("out"))
        .arg(&p)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let log = dir.path("out/long/long.mcap");
    // Wait for a few closed chunks (each 0.5 s of simulated time).
    let started = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(50));
        let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
        if size > 200_000 || started.elapsed() > Duration::from_secs(60) {
            break;
        }
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success());
    let mut bytes = Vec::new();
    std::fs::File::open(&log)
        .unwrap()
        .read_to_end(&mut bytes)
        .unwrap();
    let data = read_log(&log).unwrap();
    assert!(
        !data.status.summary_present,
        "the run was killed before it finished"
    );
    let state = data.channel("/state").unwrap();
    assert!(state.len() > 50, "{} states recovered", state.len());
    // Every recovered sample is whole and in order at the log rate.
    for (k, t) in state.time.iter().enumerate() {
        assert!((t - k as f64 * 0.01).abs() < 1e-9, "state {k} at {t}");
    }
    for t in ["/tf", "/actuators", "/sensors", "/pilot", "/controller"] {
        let n = data.channel(t).unwrap().len();
        assert!(
            n + 1 >= state.len() && n <= state.len() + 1,
            "{t}: {n} vs {}",
            state.len()
        );
    }
    assert!(data.metadata["scenario"]["text"].contains("duration_s = 600.0"));
    println!(
        "killed after {:.2} s: {} bytes, {} states recovered",
        started.elapsed().as_secs_f64(),
        bytes.len(),
        state.len()
    );
}
