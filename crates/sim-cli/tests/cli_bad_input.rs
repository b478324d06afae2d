//! Bad input on the command line: a malformed or out-of-range vehicle or case file fails
//! with exit code 2, an error naming the file, the key and the reason, and no output.
use std::path::{Path, PathBuf};
use std::process::Command;

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("tiltsim-cli-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Self(d)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes a copy of check-case 02 and its vehicle into `dir`, with edits applied to each,
/// and returns the case path.
fn case_with(
    dir: &Path,
    case_edit: &dyn Fn(String) -> String,
    vehicle_edit: &dyn Fn(String) -> String,
) -> PathBuf {
    let vehicle = std::fs::read_to_string(assets().join("vehicles/nesc_brick.toml")).unwrap();
    std::fs::write(dir.join("brick.toml"), vehicle_edit(vehicle)).unwrap();
    let case = std::fs::read_to_string(assets().join("checkcases/atmos_02.toml")).unwrap();
    let case = case
        .replace("\"../vehicles/nesc_brick.toml\"", "\"brick.toml\"")
        .replace(
            "\"../../tests/",
            &format!("\"{}/", assets().join("../tests").display()),
        );
    let path = dir.join("case.toml");
    std::fs::write(&path, case_edit(case)).unwrap();
    path
}

fn expect_config_error(
    tag: &str,
    case_edit: &dyn Fn(String) -> String,
    vehicle_edit: &dyn Fn(String) -> String,
    file: &str,
    key: &str,
    reason: &str,
) {
    let s = Scratch::new(tag);
    let case = case_with(&s.0, case_edit, vehicle_edit);
    let out = s.0.join("out");
    let r = Command::new(env!("CARGO_BIN_EXE_tiltsim"))
        .arg("checkcase")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{tag}: stderr {stderr}");
    assert!(
        stderr.contains(file),
        "{tag}: names the file {file}: {stderr}"
    );
    assert!(stderr.contains(key), "{tag}: names the key {key}: {stderr}");
    assert!(
        stderr.contains(reason),
        "{tag}: gives the reason {reason:?}: {stderr}"
    );
    assert!(!out.exists(), "{tag}: no output may be written");
}

fn same(s: String) -> String {
    s
}

#[test]
fn unknown_key_in_the_vehicle_file() {
    expect_config_error(
        "unknown-key",
        &same,
        &|v| v.replace("mass_kg =", "mass_kilograms ="),
        "brick.toml",
        "mass_kilograms",
        "unknown field",
    );
}

#[test]
fn negative_mass() {
    expect_config_error(
        "negative-mass",
        &same,
        &|v| v.replace("mass_kg = 2.2679618958564323", "mass_kg = -2.0"),
        "brick.toml",
        "mass_kg",
        "positive",
    );
}

#[test]
fn inertia_not_positive_definite() {
    expect_config_error(
        "inertia",
        &same,
        &|v| {
            v.replace(
                "izz_kgm2 = 0.009754655939231737",
                "izz_kgm2 = 0.009754655939231737\nixz_kgm2 = 0.01",
            )
        },
        "brick.toml",
        "inertia",
        "positive definite",
    );
}

#[test]
fn latitude_outside_90_degrees() {
    expect_config_error(
        "latitude",
        &|c| c.replace("latitude_deg = 0.0", "latitude_deg = 91.0"),
        &same,
        "case.toml",
        "initial.latitude_deg",
        "[-90, 90]",
    );
}

#[test]
fn non_positive_step() {
    expect_config_error(
        "step",
        &|c| c.replace("step_s = 0.002", "step_s = 0.0"),
        &same,
        "case.toml",
        "integrator.step_s",
        "positive",
    );
}

#[test]
fn unknown_key_in_the_case_file() {
    expect_config_error(
        "case-key",
        &|c| c.replace("duration_s = 30.0", "duration_s = 30.0\nduraton = 3"),
        &same,
        "case.toml",
        "duraton",
        "unknown field",
    );
}

#[test]
fn a_good_case_writes_its_trajectory_and_comparison() {
    let s = Scratch::new("good");
    let case = case_with(
        &s.0,
        &|c| c.replace("duration_s = 30.0", "duration_s = 1.0"),
        &same,
    );
    let out = s.0.join("out");
    let r = Command::new(env!("CARGO_BIN_EXE_tiltsim"))
        .args(["checkcase", "--quiet", "--out"])
        .arg(&out)
        .arg(&case)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(out.join("atmos_02.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 11,
        "header and 11 rows for 1 s at 0.1 s"
    );
    assert!(csv.starts_with("time,gePosition_ft_X"));
    assert!(out.join("atmos_02_comparison.csv").is_file());
}

#[test]
fn the_flight_computer_commands_refuse_what_they_cannot_fly() {
    let s = Scratch::new("pil");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_tiltsim"))
            .args(args)
            .output()
            .unwrap()
    };
    let open_loop = assets().join("scenarios/evtol_hover.toml");
    let fbw = assets().join("scenarios/evtol_transition.toml");
    let out = s.0.join("out");
    let out = out.to_str().unwrap();
    // An open-loop scenario: no FBW to put on the flight computer.
    for cmd in ["pil", "firmware-inputs"] {
        let mut args = vec![cmd, open_loop.to_str().unwrap(), "--out", out];
        if cmd == "pil" {
            args.extend(["--firmware", "/nonexistent.elf"]);
        }
        let r = run(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{cmd}: {err}");
        assert!(
            err.contains("evtol_hover.toml") && err.contains("controller.kind"),
            "{cmd}: {err}"
        );
    }
    // No firmware where it is said to be.
    let r = run(&[
        "pil",
        fbw.to_str().unwrap(),
        "--firmware",
        "/nonexistent.elf",
        "--out",
        out,
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        !r.status.success() && err.contains("/nonexistent.elf"),
        "{err}"
    );
    // A duration that is not one.
    let r = run(&[
        "firmware-inputs",
        fbw.to_str().unwrap(),
        "--duration=-1",
        "--out",
        out,
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && err.contains("--duration"), "{err}");
    assert!(
        !Path::new(out).join("params.tspb").exists(),
        "nothing written on bad input"
    );
}
