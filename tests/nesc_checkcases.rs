//! The five NASA NESC 6-DOF atmospheric check-cases (01, 02, 03, 06, 09): every column
//! that the reference tools' files hold must stay within the spread of those tools (or
//! the stated floor where they agree to the last digit), on a common time base.
use sim_cli::checkcase_report::run_case;
use tiltsim_tests::repo_path;

fn check(case: &str) {
    let path = repo_path(&format!("assets/checkcases/{case}.toml"));
    let report = run_case(&path, None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.trajectory.len(), 301, "30 s at 0.1 s");
    let c = &report.comparison;
    // Every column the references have is compared: count the distinct reference columns.
    let mut expected = std::collections::BTreeSet::new();
    for r in std::fs::read_dir(repo_path("tests/reference/nesc")).unwrap() {
        let p = r.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with(&format!("{case}_sim_")) {
            let text = std::fs::read_to_string(&p).unwrap();
            for col in text.lines().next().unwrap().split(',') {
                if col != "time" {
                    expected.insert(col.trim().to_string());
                }
            }
        }
    }
    let compared: std::collections::BTreeSet<String> =
        c.columns.iter().map(|r| r.column.clone()).collect();
    assert_eq!(
        compared, expected,
        "columns compared vs columns in the reference files"
    );
    let failures: Vec<String> = c
        .columns
        .iter()
        .filter(|r| !r.pass)
        .map(|r| {
            format!(
                "{}: error {:.4e} at t = {} s > tolerance {:.4e} (spread {:.4e})",
                r.column, r.max_error, r.max_error_time_s, r.tolerance, r.tool_spread
            )
        })
        .collect();
    assert!(failures.is_empty(), "{case}:\n{}", failures.join("\n"));
}

#[test]
fn atmos_01_dragless_sphere() {
    check("atmos_01");
}

#[test]
fn atmos_02_tumbling_brick() {
    check("atmos_02");
}

#[test]
fn atmos_03_tumbling_brick_with_damping() {
    check("atmos_03");
}

#[test]
fn atmos_06_sphere_with_drag() {
    check("atmos_06");
}

#[test]
fn atmos_09_eastward_ballistic_arc() {
    check("atmos_09");
}

#[test]
fn the_adaptive_reference_integrator_agrees_with_rk4() {
    // Fly case 09 with Dormand–Prince at tight tolerances and compare with RK4 at 2 ms.
    let path = repo_path("assets/checkcases/atmos_09.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace(
        "method = \"rk4\"\nstep_s = 0.002",
        "method = \"dopri5\"\nstep_s = 0.01\nrtol = 1e-12\natol = 1e-9",
    );
    assert!(text.contains("dopri5"));
    let dir = std::env::temp_dir().join(format!("tiltsim-dopri-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tmp = dir.join("atmos_09_dopri5.toml");
    let text = text.replace("\"../", &format!("\"{}/", repo_path("assets").display()));
    std::fs::write(&tmp, text).unwrap();
    let adaptive = run_case(&tmp, None).unwrap();
    let fixed = run_case(&path, None).unwrap();
    let a = adaptive.trajectory.column("altitudeMsl_ft").unwrap();
    let f = fixed.trajectory.column("altitudeMsl_ft").unwrap();
    let worst = a
        .iter()
        .zip(f)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "RK4 vs Dormand–Prince altitude: {worst} ft");
    assert!(adaptive.comparison.pass());
    let _ = std::fs::remove_dir_all(&dir);
}
