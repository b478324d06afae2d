//! Stitched-model tables and the stitched plant (METHODS §4): the table format's bad-input
//! errors, multilinear interpolation against multilinear functions (which it must
//! reproduce exactly, extrapolation included), the synthetic set's rigid-body modes
//! against METHODS §4.4's table, and the plant built from the 8-rotor eVTOL against the
//! nonlinear model — frequency responses at the anchor against the point model's, and
//! doublet time histories (RMSE of METHODS §4.5).
use fdm_core::integrator::rk4_step;
use fdm_core::linearize::{linearize, Frame};
use fdm_core::stitch_table::{checksum, AxisKind, Table, TableError, AXIS_VALUES_OFFSET};
use fdm_core::stitched::{corners, workspace_len, StitchedPlant};
use fdm_core::tiltrotor::{AircraftState, StateVector};
use fdm_core::Vector3;
use sim_cli::aircraft_file::Aircraft;
use sim_cli::stitch_build::{build, state_map, BuildSpec};
use sim_cli::stitch_file::{check_names, load, AxisData, TableData};
use sim_cli::stitch_synth::{synth, SynthSpec};
use sim_cli::trim_grid::{level_lines, trim_line};
use sim_cli::trim_presets::{environment_at, DEFAULT_MAX_PITCH_RAD};
use std::path::PathBuf;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn small_synth() -> Vec<u8> {
    synth(&SynthSpec {
        n_x: 12,
        n_u: 3,
        n_axes: 2,
        seed: 7,
    })
    .to_bytes()
    .expect("serializes")
}

fn reseal(b: &mut [u8]) {
    let end = b.len() - 8;
    let s = checksum(&b[..end]);
    b[end..].copy_from_slice(&s.to_le_bytes());
}

#[test]
fn table_loading_rejects_bad_input_with_what_and_where() {
    let good = small_synth();
    let t = Table::parse(&good).expect("valid table");
    assert_eq!(
        (t.n_x(), t.n_u(), t.n_axes(), t.n_points()),
        (12, 3, 2, 19 * 57)
    );
    assert_eq!(t.state_name(7), ("theta", "rad"));
    assert_eq!(t.axis(1).map(|a| a.kind), Some(AxisKind::Airspeed));

    let mut b = good.clone();
    b[0] = b'X';
    assert_eq!(Table::parse(&b).unwrap_err(), TableError::BadMagic);

    let mut b = good.clone();
    b[8..12].copy_from_slice(&2u32.to_le_bytes());
    assert_eq!(
        Table::parse(&b).unwrap_err(),
        TableError::UnsupportedVersion(2)
    );

    let b = &good[..good.len() - 9];
    assert!(matches!(Table::parse(b), Err(TableError::Truncated { .. })));
    assert!(matches!(
        Table::parse(&good[..100]),
        Err(TableError::Truncated { .. })
    ));

    let mut b = good.clone();
    b.extend_from_slice(&[0; 8]);
    assert!(matches!(
        Table::parse(&b),
        Err(TableError::TrailingBytes { .. })
    ));

    let mut b = good.clone();
    b[28..32].copy_from_slice(&6u32.to_le_bytes());
    assert_eq!(
        Table::parse(&b).unwrap_err(),
        TableError::BadHeader {
            field: "n_rigid",
            value: 6
        }
    );

    // A flipped bit in the data: the checksum catches it.
    let mut b = good.clone();
    let k = good.len() - 800;
    b[k] ^= 0x10;
    assert!(matches!(Table::parse(&b), Err(TableError::Checksum { .. })));

    // A NaN with a valid checksum: named, with its offset.
    let mut b = good.clone();
    let off = t.layout().data_offset() + 8 * 40;
    b[off..off + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    reseal(&mut b);
    assert_eq!(
        Table::parse(&b).unwrap_err(),
        TableError::NotFinite {
            what: "table entry",
            offset: off as u64
        }
    );

    // Axis values of both signs near f64::MAX: increasing and finite, but their spacing
    // is not (interpolation would divide by it), so they are refused.
    let mut wide = good.clone();
    let (o0, o1) = (AXIS_VALUES_OFFSET + 19 * 8, AXIS_VALUES_OFFSET + 20 * 8);
    wide[o0..o0 + 8].copy_from_slice(&(-1e308f64).to_le_bytes());
    wide[o1..o1 + 8].copy_from_slice(&1e308f64.to_le_bytes());
    reseal(&mut wide);
    assert_eq!(
        Table::parse(&wide).unwrap_err(),
        TableError::AxisSpacing { axis: 1, index: 1 }
    );

    // Through the host loader the message names the file.
    let dir = std::env::temp_dir().join(format!("tiltsim-stitch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("nan.tss");
    std::fs::write(&path, &b).unwrap();
    let msg = load(&path).unwrap_err().to_string();
    assert!(msg.contains("nan.tss") && msg.contains("NaN"), "{msg}");

    // Names that do not match the model.
    let ok_path = dir.join("ok.tss");
    std::fs::write(&ok_path, &good).unwrap();
    let bytes = load(&ok_path).expect("loads");
    let t = Table::parse(&bytes).unwrap();
    let mut states: Vec<String> = (0..12).map(|i| t.state_name(i).0.to_string()).collect();
    let inputs: Vec<String> = (0..3).map(|i| t.input_name(i).0.to_string()).collect();
    check_names(&ok_path, &t, &states, &inputs, None).expect("same names");
    states[10] = "rotor".into();
    let msg = check_names(&ok_path, &t, &states, &inputs, None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("ok.tss") && msg.contains("state 10"), "{msg}");
    let axes = vec!["airspeed_mps".to_string()];
    assert!(check_names(&ok_path, &t, &states[..12], &inputs, Some(&axes)).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The fuzz target's seed tables (fuzz/corpus/stitch_table), laid out by
/// fuzz/make_stitch_corpus.py from docs/stitch-table-format.md alone: the reader accepts
/// the valid ones with the sizes, names, header reals and entries the script wrote
/// (entry `k` of point `p` is `sin(0.37 k + 1.3 p) (1 + 0.1 p)`), and refuses each damaged
/// one for the reason it was damaged for.
#[test]
fn fuzz_seed_tables_written_from_the_format_document_load_as_laid_out() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/stitch_table");
    let read = |name: &str| std::fs::read(dir.join(name)).expect("seed file");
    let entry =
        |p: usize, k: usize| (0.37 * k as f64 + 1.3 * p as f64).sin() * (1.0 + 0.1 * p as f64);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15;

    // File, (n_x, n_u, n_y), axis names, grid points.
    type Seed = (
        &'static str,
        (usize, usize, usize),
        &'static [&'static str],
        usize,
    );
    let valid: [Seed; 3] = [
        ("valid_airspeed.tss", (11, 2, 0), &["airspeed_mps"], 2),
        (
            "valid_3axes_outputs.tss",
            (9, 1, 1),
            &["altitude_m", "tilt_deg", "airspeed_mps"],
            4,
        ),
        (
            "valid_4axes_single_point.tss",
            (9, 0, 0),
            &["altitude_m", "tilt_deg", "flap_deg", "airspeed_mps"],
            1,
        ),
    ];
    for (file, (n_x, n_u, n_y), axes, points) in valid {
        let bytes = read(file);
        let t = Table::parse(&bytes).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(
            (t.n_x(), t.n_u(), t.n_y(), t.n_points()),
            (n_x, n_u, n_y, points),
            "{file}"
        );
        let names: Vec<&str> = (0..t.n_axes())
            .filter_map(|a| t.axis(a).map(|x| x.name))
            .collect();
        assert_eq!(names, axes, "{file}");
        assert_eq!(t.state_name(7), ("theta", "rad"), "{file}");
        assert_eq!(t.mass_kg, 1200.0);
        assert_eq!(t.inertia_kgm2, [900.0, 1100.0, 1800.0, 0.0, -40.0, 0.0]);
        assert_eq!(t.gravity_mps2, 9.80665);
        let n_z = n_x + n_u;
        for p in 0..points {
            for k in 0..n_z {
                assert!(close(t.trim(p, k), entry(p, k)), "{file}: trim({p}, {k})");
            }
            for j in 0..n_z {
                for i in 0..n_x {
                    assert!(close(t.ab(p, i, j), entry(p, n_z + j * n_x + i)), "{file}");
                }
                for i in 0..n_y {
                    let k = n_z * (1 + n_x) + j * n_y + i;
                    assert!(
                        close(t.cd(p, i, j), entry(p, k)),
                        "{file}: cd({p}, {i}, {j})"
                    );
                }
            }
        }
    }
    assert_eq!(
        Table::parse(&read("valid_airspeed.tss"))
            .map(|t| t.state_name(9))
            .ok(),
        Some(("rotor_speed[0]", "rev/s"))
    );

    let err = |file: &str| Table::parse(&read(file)).err();
    assert!(matches!(
        err("truncated.tss"),
        Some(TableError::Truncated { .. })
    ));
    assert!(matches!(
        err("trailing_bytes.tss"),
        Some(TableError::TrailingBytes { .. })
    ));
    assert_eq!(err("bad_magic.tss"), Some(TableError::BadMagic));
    assert_eq!(
        err("bad_version.tss"),
        Some(TableError::UnsupportedVersion(2))
    );
    assert!(matches!(
        err("bad_checksum.tss"),
        Some(TableError::Checksum { .. })
    ));
    assert!(matches!(
        err("nan_entry.tss"),
        Some(TableError::NotFinite {
            what: "table entry",
            ..
        })
    ));
    assert_eq!(
        err("axis_not_increasing.tss"),
        Some(TableError::AxisNotIncreasing { axis: 0, index: 1 })
    );
    assert!(matches!(
        err("name_not_utf8.tss"),
        Some(TableError::BadName { .. })
    ));
    assert_eq!(
        err("unused_axis_count.tss"),
        Some(TableError::BadHeader {
            field: "unused_axis",
            value: 3
        })
    );
    assert_eq!(
        err("axis_spacing_overflow.tss"),
        Some(TableError::AxisSpacing { axis: 0, index: 1 })
    );
    assert!(matches!(
        err("zero_mass.tss"),
        Some(TableError::BadHeader { field: "mass", .. })
    ));
}

#[test]
fn multilinear_interpolation_reproduces_multilinear_data_and_extrapolates_linearly() {
    let axes = vec![
        AxisData {
            kind: AxisKind::Altitude,
            name: "a".into(),
            values: vec![0.0, 1.0, 3.0],
        },
        AxisData {
            kind: AxisKind::External,
            name: "b".into(),
            values: vec![10.0, 20.0],
        },
        AxisData {
            kind: AxisKind::Airspeed,
            name: "c".into(),
            values: vec![-1.0, 0.0, 2.0, 5.0],
        },
    ];
    let states = (0..9).map(|i| (format!("s{i}"), "-".to_string())).collect();
    let mut t = TableData::zeroed(axes.clone(), states, vec![("u".into(), "-".into())]);
    let f = |a: f64, b: f64, c: f64| {
        1.0 + 2.0 * a - 0.5 * b + 0.1 * c + 0.3 * a * b - 0.02 * b * c + 0.05 * a * b * c
    };
    let mut p = 0;
    for &a in &axes[0].values {
        for &b in &axes[1].values {
            for &c in &axes[2].values {
                let r = t.record_mut(p);
                r[0] = f(a, b, c);
                // A(u̇, p) = f too (n_z = 10, n_x = 9): the plant's blend of the matrices.
                r[10 + 3 * 9] = f(a, b, c);
                p += 1;
            }
        }
    }
    let bytes = t.to_bytes().unwrap();
    let table = Table::parse(&bytes).unwrap();
    let probes = [
        [0.5, 12.0, 1.0, 0.0],
        [2.9, 19.0, 4.9, 0.0],
        [1.0, 10.0, 0.0, 0.0], // on grid lines: fewer corners
        [-1.0, 25.0, 7.0, 0.0],
        [4.0, 5.0, -3.0, 0.0],
    ];
    for rho in probes {
        let c = corners(&table, &rho);
        let v: f64 = (0..c.count)
            .map(|k| c.weights[k] * table.trim(c.points[k], 0))
            .sum();
        let want = f(rho[0], rho[1], rho[2]);
        assert!(
            (v - want).abs() < 1e-9 * want.abs().max(1.0),
            "{rho:?}: {v} vs {want}"
        );
    }
    // The plant's matrices (blended per step through the partial sums over the external
    // axis): with the scheduling frozen at ρ and x = trim + δ·e_p, u̇ = A(u̇, p)(ρ) δ.
    let mut work = vec![0.0; workspace_len(&table)];
    let mut plant = StitchedPlant::new(table, &mut work).unwrap();
    for rho in probes {
        plant.freeze(Some(rho));
        let want = f(rho[0], rho[1], rho[2]);
        let mut x = vec![0.0; 12];
        x[0] = want;
        x[3] = 1e-3;
        plant.begin_step(&x, 0.003).unwrap();
        let mut x_dot = vec![0.0; 12];
        plant.derivative(&x, &[0.0], &mut x_dot).unwrap();
        assert!(
            (x_dot[0] - want * 1e-3).abs() < 1e-12 * want.abs().max(1.0),
            "{rho:?}: {} vs {}",
            x_dot[0],
            want * 1e-3
        );
    }
    assert_eq!(corners(&table, &probes[2]).count, 1);
    let out = corners(&table, &probes[3]).outside;
    assert_eq!(&out[..3], &[-1, 1, 1]);
}

/// Central-difference Jacobian of the plant's rigid-body and higher-order rates
/// (positions left out) with respect to its states and inputs.
fn plant_jacobian(
    plant: &mut StitchedPlant<'_, '_>,
    x0: &[f64],
    u0: &[f64],
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let n_x = x0.len() - 3;
    let n_u = u0.len();
    let mut a = vec![vec![0.0; n_x]; n_x];
    let mut b = vec![vec![0.0; n_u]; n_x];
    let mut fp = vec![0.0; x0.len()];
    let mut fm = vec![0.0; x0.len()];
    let h = 1e-6;
    for j in 0..n_x + n_u {
        let (mut xp, mut xm, mut up, mut um) = (x0.to_vec(), x0.to_vec(), u0.to_vec(), u0.to_vec());
        if j < n_x {
            xp[j] += h;
            xm[j] -= h;
        } else {
            up[j - n_x] += h;
            um[j - n_x] -= h;
        }
        plant.derivative(&xp, &up, &mut fp).unwrap();
        plant.derivative(&xm, &um, &mut fm).unwrap();
        for i in 0..n_x {
            let d = (fp[i] - fm[i]) / (2.0 * h);
            if j < n_x {
                a[i][j] = d;
            } else {
                b[i][j - n_x] = d;
            }
        }
    }
    (a, b)
}

/// `y = e_outᵀ (jωI − A)⁻¹ b` as (magnitude [dB], phase [deg]), by Gaussian elimination
/// of the real form `[−A −ωI; ωI −A] [x_r; x_i] = [b; 0]`.
fn freq_response(a: &[Vec<f64>], b: &[f64], out: usize, w: f64) -> (f64, f64) {
    let n = a.len();
    let m = 2 * n;
    let mut g = vec![vec![0.0; m + 1]; m];
    for i in 0..n {
        for j in 0..n {
            g[i][j] = -a[i][j];
            g[n + i][n + j] = -a[i][j];
        }
        g[i][n + i] = -w;
        g[n + i][i] = w;
        g[i][m] = b[i];
    }
    for c in 0..m {
        let p = (c..m)
            .max_by(|&x, &y| g[x][c].abs().total_cmp(&g[y][c].abs()))
            .unwrap();
        g.swap(c, p);
        for r in 0..m {
            if r != c {
                let f = g[r][c] / g[c][c];
                if f != 0.0 {
                    let pivot = g[c].clone();
                    for (gk, pk) in g[r][c..].iter_mut().zip(&pivot[c..]) {
                        *gk -= f * pk;
                    }
                }
            }
        }
    }
    let re = g[out][m] / g[out][out];
    let im = g[n + out][m] / g[n + out][n + out];
    (
        20.0 * (re * re + im * im).sqrt().log10(),
        im.atan2(re) / DEG,
    )
}

fn eigenvalues(a: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let n = a.len();
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[i][j]);
    let eig = m.eigen().expect("eigen");
    let s = eig.S();
    (0..n)
        .map(|k| {
            let l = s.column_vector()[k];
            (l.re, l.im)
        })
        .collect()
}

#[test]
fn synthetic_set_has_the_designed_rigid_body_modes_of_methods_4_4() {
    let bytes = synth(&SynthSpec {
        n_x: 15,
        n_u: 3,
        n_axes: 2,
        seed: 3,
    })
    .to_bytes()
    .unwrap();
    let table = Table::parse(&bytes).unwrap();
    let mut work = vec![0.0; workspace_len(&table)];
    // METHODS §4.4, hover (β = 90°, 0 kt; unstable pairs mirrored) and airplane (0°, 180 kt).
    type Case = (f64, f64, Vec<(f64, f64)>);
    let cases: [Case; 2] = [
        (
            90.0,
            0.0,
            vec![
                (-0.64, 0.0),
                (-0.26, 0.0),
                (-0.14, 0.39),
                (-0.04, 0.21),
                (-0.06, 0.0),
                (-0.73, 0.0),
            ],
        ),
        (
            0.0,
            table.axis(1).unwrap().value(36), // 180 kt
            vec![
                (-1.52, 2.33),
                (-0.28, 0.21),
                (-0.66, 1.53),
                (-0.11, 0.0),
                (-0.85, 0.0),
            ],
        ),
    ];
    for (nacelle, v, want) in cases {
        let mut plant = StitchedPlant::new(table, &mut work).unwrap();
        let rho = [nacelle, v, 0.0, 0.0];
        plant.freeze(Some(rho));
        let c = corners(plant.table(), &rho);
        assert_eq!(c.count, 1, "an anchor point");
        let p = c.points[0];
        let mut x0: Vec<f64> = (0..15).map(|k| plant.table().trim(p, k)).collect();
        x0.extend([0.0, 0.0, 0.0]);
        let u0: Vec<f64> = (0..3).map(|k| plant.table().trim(p, 15 + k)).collect();
        plant.reset(&x0).unwrap();
        let (a, _) = plant_jacobian(&mut plant, &x0, &u0);
        let eig = eigenvalues(&a);
        for (re, im) in want {
            let best = eig
                .iter()
                .map(|&(r, i)| ((r - re).powi(2) + (i - im).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-4,
                "β = {nacelle}°: {re} ± {im}j missing in {eig:?}"
            );
        }
        assert!(eig.iter().all(|&(r, _)| r < 1e-6), "stable: {eig:?}");
    }
}

fn evtol() -> Aircraft {
    Aircraft::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/aircraft/evtol_8prop.toml"),
    )
    .expect("shipped aircraft")
}

/// Minimum-norm input directions producing unit roll, pitch and yaw acceleration in the
/// point model at steady actuator state: the columns of `B_pqr⁺ = B_pqrᵀ (B_pqr B_pqrᵀ)⁻¹`,
/// where `B_pqr` holds the derivatives of ṗ, q̇, ṙ with respect to the rotor speed and
/// surface states each input drives (first-order actuators of unit gain).
fn primary_inputs(b_pqr: &[Vec<f64>; 3]) -> [Vec<f64>; 3] {
    let n = b_pqr[0].len();
    let mut g = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            g[i][j] = (0..n).map(|k| b_pqr[i][k] * b_pqr[j][k]).sum();
        }
    }
    let gi = nalgebra::Matrix3::from_fn(|i, j| g[i][j])
        .try_inverse()
        .expect("controllable");
    core::array::from_fn(|axis| {
        (0..n)
            .map(|k| (0..3).map(|i| b_pqr[i][k] * gi[(i, axis)]).sum())
            .collect()
    })
}

struct Flight {
    rates_dps: Vec<[f64; 3]>,
    angles_deg: Vec<[f64; 3]>,
}

fn doublet(t: f64, amp: f64) -> f64 {
    if (0.5..1.0).contains(&t) {
        amp
    } else if (1.0..1.5).contains(&t) {
        -amp
    } else {
        0.0
    }
}

/// The inputs a doublet moves.
#[derive(Clone, Copy, PartialEq)]
enum DoubletInputs {
    /// Rotor speeds and surfaces.
    SpeedsAndSurfaces,
    /// The tilts (a differential tilt: the minimum-norm direction of a moment).
    Tilts,
}

/// Stitched vs nonlinear doublet responses at a trim of the eVTOL; returns the axis and
/// the RMSE of (p, q, r) [deg/s] and (φ, θ, ψ) [deg] for doublets (0.5 s each way from
/// t = 0.5 s, 3 s flown) on the roll, pitch and yaw inputs of `amps` [rad/s² of angular
/// acceleration] (an axis of amplitude 0 is not flown) among `inputs`.
fn doublet_rmse(
    speeds: &[f64],
    tilt_deg: f64,
    anchor: usize,
    amps: [f64; 3],
    inputs: DoubletInputs,
) -> Vec<(usize, [f64; 3], [f64; 3])> {
    let a = evtol();
    let (data, _) = build(
        &a,
        &BuildSpec {
            speeds_mps: speeds.to_vec(),
            tilts_deg: vec![tilt_deg],
            altitudes_m: vec![0.0],
        },
    )
    .expect("builds");
    let bytes = data.to_bytes().unwrap();
    let table = Table::parse(&bytes).unwrap();
    let (n_x, n_u) = (table.n_x(), table.n_u());
    let map = state_map(&a);
    // The anchor's trim along the same warm-started speed line as the build (the
    // solution set of a trim with spare unknowns is a manifold: a cold start can land on
    // another point of it).
    let line = &level_lines(speeds, &[tilt_deg * DEG], &[0.0], DEFAULT_MAX_PITCH_RAD)[0];
    let o = trim_line(&a, line, true).unwrap().swap_remove(anchor);
    assert!(o.converged());
    let env = environment_at(0.0);
    let lin = linearize(&a.model, &env, &o.operating_point());
    let is_tilt = |li: usize| (8..16).contains(&li);
    let b_pqr: [Vec<f64>; 3] = core::array::from_fn(|i| {
        (0..map.inputs.len())
            .map(|k| {
                if is_tilt(map.inputs[k]) == (inputs == DoubletInputs::Tilts) {
                    lin.a[(3 + i, map.states[9 + k])]
                } else {
                    0.0
                }
            })
            .collect()
    });
    let dirs = primary_inputs(&b_pqr);
    let h = 0.002;
    let steps = (3.0 / h) as usize;
    let mut out = Vec::new();
    for (axis, (dir, amp)) in dirs.iter().zip(amps).enumerate() {
        if amp == 0.0 {
            continue;
        }
        // Nonlinear.
        let frame = Frame::at(&env, &o.result.state);
        let mut xs: StateVector = o.result.state.to_vector();
        let mut nl = Flight {
            rates_dps: vec![],
            angles_deg: vec![],
        };
        let faults = o.problem.problem.faults;
        for k in 0..steps {
            let t = k as f64 * h;
            let mut cmd = o.result.commands;
            for (i, &li) in map.inputs.iter().enumerate() {
                let d = doublet(t, amp) * dir[i];
                if li < 8 {
                    cmd.rotor_speed_revps[li] += d;
                } else if li < 16 {
                    cmd.tilt_rad[li - 8] += d;
                } else {
                    cmd.surface_rad[li - 16] += d;
                }
            }
            let lx = frame.to_lin(&AircraftState::from_vector(&xs));
            nl.rates_dps.push([lx[3] / DEG, lx[4] / DEG, lx[5] / DEG]);
            nl.angles_deg.push([lx[6] / DEG, lx[7] / DEG, lx[8] / DEG]);
            let mut f = |_t: f64, x: &StateVector| {
                a.model
                    .derivative(&env, x, &cmd, &faults, &Vector3::zeros())
                    .0
            };
            xs = rk4_step(&mut f, t, &xs, h);
            let q = fdm_core::quaternion::Quaternion::new(xs[3], xs[4], xs[5], xs[6]).normalized();
            xs[3] = q.w;
            xs[4] = q.x;
            xs[5] = q.y;
            xs[6] = q.z;
        }
        // Stitched.
        let mut work = vec![0.0; workspace_len(&table)];
        let mut plant = StitchedPlant::new(table, &mut work).unwrap();
        let x0 = frame.to_lin(&o.result.state);
        let mut x: Vec<f64> = map.states.iter().map(|&li| x0[li]).collect();
        x.extend([0.0, 0.0, 0.0]);
        let u_trim: Vec<f64> = map
            .inputs
            .iter()
            .map(|&li| fdm_core::linearize::input_of(&o.result.commands)[li])
            .collect();
        plant.reset(&x).unwrap();
        let mut scratch = vec![0.0; 4 * (n_x + 3)];
        let mut st = Flight {
            rates_dps: vec![],
            angles_deg: vec![],
        };
        for k in 0..steps {
            let t = k as f64 * h;
            let u: Vec<f64> = (0..n_u)
                .map(|i| u_trim[i] + doublet(t, amp) * dir[i])
                .collect();
            st.rates_dps.push([x[3] / DEG, x[4] / DEG, x[5] / DEG]);
            st.angles_deg.push([x[6] / DEG, x[7] / DEG, x[8] / DEG]);
            plant.rk4_step(&mut x, &u, h, &mut scratch).unwrap();
        }
        let rmse = |a: &[[f64; 3]], b: &[[f64; 3]]| -> [f64; 3] {
            core::array::from_fn(|i| {
                (a.iter()
                    .zip(b)
                    .map(|(x, y)| (x[i] - y[i]).powi(2))
                    .sum::<f64>()
                    / a.len() as f64)
                    .sqrt()
            })
        };
        let peak = nl
            .rates_dps
            .iter()
            .fold(0.0f64, |m, v| m.max(v[axis].abs()));
        let du = dir.iter().fold(0.0f64, |m, v| m.max((v * amp).abs()));
        println!("  doublet {axis}: peak rate {peak:.2} deg/s, largest input step {du:.3}");
        assert!(
            peak > 2.0,
            "the doublet moves the aircraft: peak rate {peak} deg/s"
        );
        out.push((
            axis,
            rmse(&nl.rates_dps, &st.rates_dps),
            rmse(&nl.angles_deg, &st.angles_deg),
        ));
    }
    out
}

#[test]
fn evtol_hover_doublets_stitched_vs_nonlinear_rmse_below_2() {
    print_and_check(
        "hover (90°, 0 m/s)",
        &doublet_rmse(
            &[0.0, 4.0, 8.0],
            90.0,
            0,
            [0.3, 0.3, 0.15],
            DoubletInputs::SpeedsAndSurfaces,
        ),
    );
}

/// A yaw doublet by differential tilt in hover, the strongest yaw control there (a table
/// without the tilts as states answered it with nothing).
#[test]
fn evtol_hover_differential_tilt_yaw_doublet_stitched_vs_nonlinear_rmse_below_2() {
    print_and_check(
        "hover (90°, 0 m/s), differential tilt",
        &doublet_rmse(
            &[0.0, 4.0, 8.0],
            90.0,
            0,
            [0.0, 0.0, 0.3],
            DoubletInputs::Tilts,
        ),
    );
}

/// At every anchor of a one-axis (airspeed) table at `tilt_deg`: the largest difference
/// of the p/roll, q/pitch and r/yaw frequency responses (0.1–31.6 rad/s) between the
/// stitched plant (scheduling frozen at the anchor, linearized numerically) and the
/// point model (the full 36-state linearization of the nonlinear model at a fresh trim).
fn anchor_response_difference(speeds: &[f64], tilt_deg: f64) -> (f64, f64) {
    let a = evtol();
    let (data, report) = build(
        &a,
        &BuildSpec {
            speeds_mps: speeds.to_vec(),
            tilts_deg: vec![tilt_deg],
            altitudes_m: vec![0.0],
        },
    )
    .unwrap();
    assert!(report.clipped.is_empty(), "every anchor trims");
    let bytes = data.to_bytes().unwrap();
    let table = Table::parse(&bytes).unwrap();
    let map = state_map(&a);
    let env = environment_at(0.0);
    let mut worst = (0.0f64, 0.0f64);
    let line = &level_lines(speeds, &[tilt_deg * DEG], &[0.0], DEFAULT_MAX_PITCH_RAD)[0];
    let trims = trim_line(&a, line, true).unwrap();
    for (p, (&v, o)) in speeds.iter().zip(&trims).enumerate() {
        assert!(o.converged());
        let lin = linearize(&a.model, &env, &o.operating_point());
        let n = lin.a.nrows();
        let a_pt: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| lin.a[(i, j)]).collect())
            .collect();
        let b_pqr: [Vec<f64>; 3] = core::array::from_fn(|i| {
            (0..map.inputs.len())
                .map(|k| lin.a[(3 + i, map.states[9 + k])])
                .collect()
        });
        let dirs = primary_inputs(&b_pqr);
        let mut work = vec![0.0; workspace_len(&table)];
        let mut plant = StitchedPlant::new(table, &mut work).unwrap();
        plant.freeze(Some([v, 0.0, 0.0, 0.0]));
        let mut x0: Vec<f64> = (0..table.n_x()).map(|k| table.trim(p, k)).collect();
        x0.extend([0.0, 0.0, 0.0]);
        let u0: Vec<f64> = (0..table.n_u())
            .map(|k| table.trim(p, table.n_x() + k))
            .collect();
        plant.reset(&x0).unwrap();
        let (a_st, b_st) = plant_jacobian(&mut plant, &x0, &u0);
        for (axis, dir) in dirs.iter().enumerate() {
            let b_point: Vec<f64> = (0..n)
                .map(|i| {
                    map.inputs
                        .iter()
                        .zip(dir)
                        .map(|(&j, d)| lin.b[(i, j)] * d)
                        .sum()
                })
                .collect();
            let b_stitched: Vec<f64> = (0..a_st.len())
                .map(|i| (0..dir.len()).map(|j| b_st[i][j] * dir[j]).sum())
                .collect();
            for k in 0..25 {
                let w = 0.1 * 10f64.powf(2.5 * k as f64 / 24.0);
                let (m1, p1) = freq_response(&a_pt, &b_point, 3 + axis, w);
                let (m2, p2) = freq_response(&a_st, &b_stitched, 3 + axis, w);
                let dp = ((p1 - p2 + 540.0) % 360.0 - 180.0).abs();
                if (m1 - m2).abs() > 0.05 || dp > 0.5 {
                    println!(
                        "  V {v} axis {axis} w {w:.3}: {m1:.3} dB {p1:.2}° vs {m2:.3} dB {p2:.2}°"
                    );
                }
                worst = (worst.0.max((m1 - m2).abs()), worst.1.max(dp));
            }
        }
    }
    worst
}

#[test]
fn evtol_anchor_frequency_responses_equal_the_point_models() {
    for (label, speeds, tilt) in [
        ("hover", &[0.0, 4.0, 8.0][..], 90.0),
        ("conversion", &[18.0, 21.0, 24.0][..], 45.0),
        ("cruise", &[20.0, 23.0, 26.0][..], 0.0),
    ] {
        let (db, deg) = anchor_response_difference(speeds, tilt);
        println!(
            "{label} anchors {speeds:?} m/s at {tilt}°: largest |Δ| of p/roll, q/pitch, r/yaw \
             over 0.1–31.6 rad/s: {db:.2e} dB, {deg:.2e} deg"
        );
        assert!(db < 0.1 && deg < 1.0, "{label}: {db} dB, {deg} deg");
    }
}

fn print_and_check(label: &str, r: &[(usize, [f64; 3], [f64; 3])]) {
    for &(k, rates, angles) in r {
        println!(
            "{label} doublet {}: RMSE p q r {:.3} {:.3} {:.3} deg/s, φ θ ψ {:.3} {:.3} {:.3} deg",
            ["roll", "pitch", "yaw"][k],
            rates[0],
            rates[1],
            rates[2],
            angles[0],
            angles[1],
            angles[2]
        );
        assert!(
            rates.iter().chain(&angles).all(|&e| e < 2.0),
            "{label}: {rates:?} {angles:?}"
        );
    }
}

#[test]
fn evtol_conversion_doublets_stitched_vs_nonlinear_rmse_below_2() {
    print_and_check(
        "conversion (45°, 21 m/s)",
        &doublet_rmse(
            &[18.0, 21.0, 24.0],
            45.0,
            1,
            [1.0, 0.5, 0.5],
            DoubletInputs::SpeedsAndSurfaces,
        ),
    );
}

#[test]
fn evtol_cruise_doublets_stitched_vs_nonlinear_rmse_below_2() {
    print_and_check(
        "cruise (0°, 23 m/s)",
        &doublet_rmse(
            &[20.0, 23.0, 26.0],
            0.0,
            1,
            [2.0, 1.0, 1.0],
            DoubletInputs::SpeedsAndSurfaces,
        ),
    );
}

#[test]
fn build_clips_speeds_outside_the_trimmable_corridor_to_the_edge_model() {
    // At tilt 0 the eVTOL trims in level flight from its stall speed, 19.2 m/s (README,
    // `tiltsim envelope`): 0 and 10 m/s must hold the 20 m/s model.
    let a = evtol();
    let (t, report) = build(
        &a,
        &BuildSpec {
            speeds_mps: vec![0.0, 10.0, 20.0, 22.0],
            tilts_deg: vec![0.0],
            altitudes_m: vec![0.0],
        },
    )
    .unwrap();
    let clipped: Vec<(f64, f64)> = report
        .clipped
        .iter()
        .map(|c| (c.speed_mps, c.from_speed_mps))
        .collect();
    assert_eq!(clipped, vec![(0.0, 20.0), (10.0, 20.0)]);
    assert_eq!(report.converged, 2);
    let n = t.layout().record_len();
    let rec = |p: usize| &t.records[p * n..(p + 1) * n];
    assert_eq!(rec(0), rec(2));
    assert_eq!(rec(1), rec(2));
    assert_ne!(rec(3), rec(2));
    // The edge model is a level-flight trim at 20 m/s: u² + w² = V².
    let (u, w) = (rec(2)[0], rec(2)[2]);
    assert!(((u * u + w * w).sqrt() - 20.0).abs() < 1e-6);
}

#[test]
fn table_reader_returns_an_error_and_never_panics_on_damaged_bytes() {
    let good = synth(&SynthSpec {
        n_x: 9,
        n_u: 1,
        n_axes: 1,
        seed: 2,
    })
    .to_bytes()
    .unwrap();
    // Every prefix, and every header byte set to a few values (checksum resealed so the
    // header checks themselves are reached).
    for len in 0..good.len() {
        assert!(Table::parse(&good[..len]).is_err(), "prefix {len}");
    }
    let header = Table::parse(&good).unwrap().layout().data_offset();
    let mut rng = fdm_core::random::stream(9, 1);
    for _ in 0..3000 {
        let mut b = good.clone();
        let k = (rng.uniform() * header as f64) as usize;
        b[k] = (rng.uniform() * 256.0) as u8;
        reseal(&mut b);
        if let Ok(t) = Table::parse(&b) {
            // Accepted: still a consistent view.
            assert_eq!(t.layout().file_len(), b.len());
        }
    }
}

fn write_scenario(dir: &std::path::Path, name: &str, plant: &str) -> PathBuf {
    let aircraft =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/aircraft/evtol_8prop.toml");
    let text = format!(
        "name = \"{name}\"\naircraft = \"{}\"\nduration_s = 3.0\nseed = 1\n\
         [initial]\ncondition = \"trim\"\npreset = \"hover\"\naltitude_m = 50.0\n\
         [plant]\n{plant}\n\
         [[command]]\nchannel = \"rotor_speed_revps.1\"\n\
         points = [[0.0, 0.0], [0.5, 0.0], [0.5, 1.0], [1.0, 1.0], [1.0, -1.0], [1.5, -1.0], [1.5, 0.0]]\n\
         interpolation = \"step\"\n",
        aircraft.display()
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn sil_scenarios_fly_the_stitched_plant_and_reject_tables_that_do_not_fit() {
    use sim_cli::controller::OpenLoop;
    use sim_cli::scenario_file::Scenario;
    use sim_cli::sil_run::{run, RunOptions};
    let dir = std::env::temp_dir().join(format!("tiltsim-stitch-sil-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (t, _) = build(
        &evtol(),
        &BuildSpec {
            speeds_mps: vec![0.0, 4.0, 8.0],
            tilts_deg: vec![90.0],
            altitudes_m: vec![50.0],
        },
    )
    .unwrap();
    t.write(&dir.join("hover.tss")).unwrap();
    let fly = |p: &std::path::Path| {
        let s = Scenario::load(p).expect("scenario loads");
        run(&s, &mut OpenLoop, &RunOptions::default()).expect("runs")
    };
    let nl = fly(&write_scenario(&dir, "nonlinear", "model = \"nonlinear\""));
    let st = fly(&write_scenario(
        &dir,
        "stitched",
        "model = \"stitched\"\ntable = \"hover.tss\"",
    ));
    assert!(st.divergence.is_none() && nl.divergence.is_none());
    let mut worst = 0.0f64;
    let mut peak = 0.0f64;
    for c in ["roll_deg", "pitch_deg", "yaw_deg"] {
        let (a, b) = (
            nl.trajectory.column(c).unwrap(),
            st.trajectory.column(c).unwrap(),
        );
        let rmse =
            (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        worst = worst.max(rmse);
        peak = a.iter().fold(peak, |m, v| m.max(v.abs()));
    }
    println!("SIL hover, one-rotor doublet: attitude RMSE stitched vs nonlinear {worst:.3} deg (peak {peak:.2} deg)");
    assert!(peak > 0.5 && worst < 2.0, "{worst} {peak}");
    assert!(st
        .events
        .iter()
        .all(|e| !e.text.contains("outside the grid")));

    // Bad input: no table; a table of another model (names and sizes).
    let bad = write_scenario(&dir, "no_table", "model = \"stitched\"");
    let msg = Scenario::load(&bad).unwrap_err().to_string();
    assert!(msg.contains("plant.table"), "{msg}");
    std::fs::write(dir.join("synth.tss"), small_synth()).unwrap();
    let bad = write_scenario(&dir, "synth", "model = \"stitched\"\ntable = \"synth.tss\"");
    let msg = Scenario::load(&bad).unwrap_err().to_string();
    assert!(
        msg.contains("plant.table") && msg.contains("synth.tss"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn table_reader_rejects_a_grid_whose_size_overflows() {
    let mut b = small_synth();
    // Four axes of 65 536 points each: 2^64 points.
    b[12..16].copy_from_slice(&4u32.to_le_bytes());
    for a in 0..4 {
        b[120 + 4 * a..124 + 4 * a].copy_from_slice(&3u32.to_le_bytes());
        b[136 + 4 * a..140 + 4 * a].copy_from_slice(&65_536u32.to_le_bytes());
    }
    let l = fdm_core::stitch_table::Layout {
        n_x: 12,
        n_u: 3,
        n_y: 0,
        counts: [65_536; 4],
        n_axes: 4,
    };
    b[32..40].copy_from_slice(&(l.data_offset() as u64).to_le_bytes());
    reseal(&mut b);
    assert!(matches!(
        Table::parse(&b),
        Err(TableError::BadHeader {
            field: "n_points",
            ..
        })
    ));
}
