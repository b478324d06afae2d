//! A synthetic stitched-model table set of the XV-15's size (METHODS §4.3–4.4), for
//! benchmarking: generated from a seed, never stored.
//!
//! Grid (the full set): altitude {0, 3048} m × nacelle 0…90° every 5° (19) × flap
//! {0, 20, 40, 75}° × airspeed 0…280 kt every 5 kt (57) = 8664 points; fewer axes keep the
//! last ones (1: airspeed; 2: nacelle × airspeed; 3: altitude × nacelle × airspeed).
//! States: the nine rigid-body states, then `n_x − 9` higher-order states (12 real modes —
//! 6 inflow, 6 engine — and second-order pairs: the symmetric wing bending
//! −0.67 ± 15.26j, then rotor and structural modes of 20–80 rad/s); inputs `n_u`.
//!
//! Rigid-body modes (of `A + K`, the table plus the kinematic terms the plant adds, see
//! [`crate::stitch_kinematics`]) move with a conversion parameter
//! `c = ½ (1 − β/90°) + ½ min(V / 180 kt, 1)` from the hover set to the airplane set of
//! METHODS §4.4 (short period −0.64, −0.26 / −1.52 ± 2.33j; phugoid ±0.14 ± 0.39j /
//! −0.28 ± 0.21j; Dutch roll ±0.04 ± 0.21j / −0.66 ± 1.53j; roll −0.73 / −0.85; spiral
//! −0.06 / −0.11), each pair interpolated in its trace and determinant, so every point is
//! stable: the two unstable hover pairs are mirrored to the stable half-plane (the set
//! must be stable to benchmark long runs). Altitude scales the damping by
//! `0.7 + 0.3 e^{−h/9000 m}`, flap raises the stiffness by up to 10 %. Each mode owns a
//! 2 × 2 block — (v, r) Dutch roll, (φ, p) roll and spiral, (θ, q) phugoid, (u, w) short
//! period — with random couplings from earlier blocks only and from the higher-order
//! states into the rigid body, so `A + K` is block-triangular and its eigenvalues are
//! exactly the designed ones. The set is for cost, not physics: the (θ, q) and (φ, p)
//! blocks place their modes through attitude columns, which a table built from a physical
//! model does not have.
//!
//! Trim: `u = V`, `v = w = 0`, `θ_t = 0.08 (1 − c) − 0.02` rad, inputs smooth in ρ.
use crate::stitch_file::{AxisData, TableData, RIGID_NAMES};
use crate::stitch_kinematics::kinematic_jacobian;
use fdm_core::random::stream;
use fdm_core::stitch_table::{AxisKind, RIGID_STATES};

const KT: f64 = 0.514_444;

/// What to generate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynthSpec {
    /// States (≥ 9).
    pub n_x: usize,
    /// Inputs.
    pub n_u: usize,
    /// Scheduling parameters (1–4).
    pub n_axes: usize,
    /// Seed of the couplings.
    pub seed: u64,
}

impl Default for SynthSpec {
    /// The XV-15 size: 91 states, 11 inputs, 4 axes, seed 1.
    fn default() -> Self {
        Self {
            n_x: 91,
            n_u: 11,
            n_axes: 4,
            seed: 1,
        }
    }
}

/// Eigenvalue pairs (trace, determinant) of the designed rigid-body modes at conversion
/// `c`, altitude `h_m` and flap `flap_deg`: Dutch roll, roll/spiral, phugoid, short period.
pub fn mode_blocks(c: f64, h_m: f64, flap_deg: f64) -> [(f64, f64); 4] {
    let pair = |re: f64, im: f64| (2.0 * re, re * re + im * im);
    let reals = |a: f64, b: f64| (a + b, a * b);
    let hover = [
        pair(-0.04, 0.21),
        reals(-0.73, -0.06),
        pair(-0.14, 0.39),
        reals(-0.64, -0.26),
    ];
    let plane = [
        pair(-0.66, 1.53),
        reals(-0.85, -0.11),
        pair(-0.28, 0.21),
        pair(-1.52, 2.33),
    ];
    let damp = 0.7 + 0.3 * (-h_m / 9000.0).exp();
    let stiff = 1.0 + 0.1 * flap_deg / 75.0;
    let mut out = [(0.0, 0.0); 4];
    for k in 0..4 {
        let tr = (1.0 - c) * hover[k].0 + c * plane[k].0;
        let det = (1.0 - c) * hover[k].1 + c * plane[k].1;
        out[k] = (tr * damp, det * stiff);
    }
    out
}

/// The conversion parameter of the module header.
pub fn conversion(nacelle_deg: f64, airspeed_mps: f64) -> f64 {
    (0.5 * (1.0 - nacelle_deg / 90.0) + 0.5 * (airspeed_mps / (180.0 * KT)).min(1.0))
        .clamp(0.0, 1.0)
}

fn axes(n_axes: usize) -> Vec<AxisData> {
    let all = [
        AxisData {
            kind: AxisKind::Altitude,
            name: "altitude_m".into(),
            values: vec![0.0, 3048.0],
        },
        AxisData {
            kind: AxisKind::External,
            name: "nacelle_deg".into(),
            values: (0..19).map(|i| 5.0 * i as f64).collect(),
        },
        AxisData {
            kind: AxisKind::External,
            name: "flap_deg".into(),
            values: vec![0.0, 20.0, 40.0, 75.0],
        },
        AxisData {
            kind: AxisKind::Airspeed,
            name: "airspeed_mps".into(),
            values: (0..57).map(|i| 5.0 * KT * i as f64).collect(),
        },
    ];
    let keep: &[usize] = match n_axes {
        1 => &[3],
        2 => &[1, 3],
        3 => &[0, 1, 3],
        _ => &[0, 1, 2, 3],
    };
    keep.iter().map(|&i| all[i].clone()).collect()
}

/// Kinds of the higher-order states: a list of blocks, each `(first state, size,
/// frequency [rad/s] or pole, damping)`.
fn higher_order_blocks(
    n_x: usize,
    rng: &mut fdm_core::random::Pcg32,
) -> Vec<(usize, usize, f64, f64)> {
    let n_h = n_x - RIGID_STATES;
    let n_real = n_h.min(12) + (n_h - n_h.min(12)) % 2;
    let mut blocks = Vec::new();
    let mut i = RIGID_STATES;
    let mut first_pair = true;
    while i + 2 <= n_x - n_real {
        let (w, z) = if first_pair {
            (15.27, 0.67 / 15.27)
        } else {
            (20.0 + 60.0 * rng.uniform(), 0.05 + 0.25 * rng.uniform())
        };
        first_pair = false;
        blocks.push((i, 2, w, z));
        i += 2;
    }
    while i < n_x {
        // Inflow (fast) first, then engine.
        let pole = if blocks.iter().filter(|b| b.1 == 1).count() < 6 {
            -(10.0 + 20.0 * rng.uniform())
        } else {
            -(2.0 + 3.0 * rng.uniform())
        };
        blocks.push((i, 1, pole, 0.0));
        i += 1;
    }
    blocks
}

/// Generates the table set of `spec` (module header).
pub fn synth(spec: &SynthSpec) -> TableData {
    let n_x = spec.n_x.max(RIGID_STATES);
    let n_u = spec.n_u;
    let mut states: Vec<(String, String)> = RIGID_NAMES
        .iter()
        .map(|(n, u)| (n.to_string(), u.to_string()))
        .collect();
    for i in RIGID_STATES..n_x {
        states.push((format!("h{}", i - RIGID_STATES), "-".into()));
    }
    let inputs = (0..n_u).map(|i| (format!("u{i}"), "-".into())).collect();
    let axes = axes(spec.n_axes.clamp(1, 4));
    let mut t = TableData::zeroed(axes, states, inputs);
    t.mass_kg = 5897.0;
    t.inertia_kgm2 = [67_800.0, 34_200.0, 92_600.0, 0.0, 1_300.0, 0.0];
    let g = t.gravity_mps2;

    // Random structure, fixed per seed (smooth over the grid).
    let mut rng = stream(spec.seed, 0x5717_c4ed);
    let hblocks = higher_order_blocks(n_x, &mut rng);
    let n_z = n_x + n_u;
    let mut coupling = vec![0.0; n_x * n_z];
    for v in coupling.iter_mut() {
        *v = 2.0 * rng.uniform() - 1.0;
    }
    let l = t.layout();
    let counts: Vec<usize> = t.axes.iter().map(|a| a.values.len()).collect();
    let names: Vec<String> = t.axes.iter().map(|a| a.name.clone()).collect();
    let values: Vec<Vec<f64>> = t.axes.iter().map(|a| a.values.clone()).collect();
    for p in 0..l.n_points() {
        // Per-axis indices (row-major, last fastest).
        let mut rem = p;
        let mut rho = [0.0f64; 4]; // altitude, nacelle, flap, airspeed
        rho[1] = 90.0;
        for a in (0..counts.len()).rev() {
            let i = rem % counts[a];
            rem /= counts[a];
            let slot = match names[a].as_str() {
                "altitude_m" => 0,
                "nacelle_deg" => 1,
                "flap_deg" => 2,
                _ => 3,
            };
            rho[slot] = values[a][i];
        }
        let [h, nac, flap, v] = rho;
        let c = conversion(nac, v);
        let theta_t = 0.08 * (1.0 - c) - 0.02;
        let rec = t.record_mut(p);
        // Trim.
        rec[0] = v;
        rec[7] = theta_t;
        for j in 0..n_u {
            rec[n_x + j] = 0.1 * (j as f64 + 1.0) * (1.0 - c) + 0.02 * c * j as f64;
        }
        // A_full, rigid rows by blocks (v,r), (φ,p), (θ,q), (u,w).
        let mut af = vec![0.0; n_x * n_x]; // row-major for building
        let set = |af: &mut Vec<f64>, i: usize, j: usize, x: f64| af[i * n_x + j] = x;
        let blocks = mode_blocks(c, h, flap);
        // (v, r): [[a, 1], [a² − det, a]] with a = tr/2.
        let pair_block = |af: &mut Vec<f64>, i: usize, j: usize, (tr, det): (f64, f64)| {
            let a = 0.5 * tr;
            set(af, i, i, a);
            set(af, i, j, 1.0);
            set(af, j, i, a * a - det);
            set(af, j, j, a);
        };
        pair_block(&mut af, 1, 5, blocks[0]);
        // (φ, p) and (θ, q): kinematic row φ̇ = p (+ tan θ_t r from the earlier block),
        // ṗ = −det φ + tr p.
        set(&mut af, 3, 6, -blocks[1].1);
        set(&mut af, 3, 3, blocks[1].0);
        set(&mut af, 4, 7, -blocks[2].1);
        set(&mut af, 4, 4, blocks[2].0);
        pair_block(&mut af, 0, 2, blocks[3]);
        // Couplings from earlier blocks into later rows (block lower-triangular).
        let order: [&[usize]; 4] = [&[1, 5], &[6, 3], &[7, 4], &[0, 2]];
        for (bi, rows) in order.iter().enumerate() {
            for &row in rows.iter().filter(|&&r| r < 6) {
                for cols in &order[..bi] {
                    for &col in cols.iter() {
                        let k = coupling[row * n_z + col];
                        set(&mut af, row, col, 0.05 * k * (1.0 + 0.3 * c));
                    }
                }
            }
        }
        // Higher-order blocks and their pull on the rigid body.
        for &(i0, size, w, z) in &hblocks {
            let ws = w * (1.0 + 0.1 * c);
            if size == 2 {
                set(&mut af, i0, i0 + 1, 1.0);
                set(&mut af, i0 + 1, i0, -ws * ws);
                set(&mut af, i0 + 1, i0 + 1, -2.0 * z * ws);
            } else {
                set(&mut af, i0, i0, w * (1.0 + 0.1 * c));
            }
            for row in 0..6 {
                set(&mut af, row, i0, 0.01 * coupling[row * n_z + i0]);
            }
        }
        // Store A = A_full − K in the rigid rows (the Euler rows stay zero), column-major.
        let k = kinematic_jacobian([v, 0.0, 0.0], 0.0, theta_t, g);
        for i in 0..n_x {
            if (6..9).contains(&i) {
                continue;
            }
            for j in 0..n_x {
                let kij = if i < 9 && j < 9 { k[i][j] } else { 0.0 };
                rec[n_z + j * n_x + i] = af[i * n_x + j] - kij;
            }
        }
        // B: control power on the rigid rows, drive of the higher-order states.
        for j in 0..n_u {
            for i in 0..n_x {
                if (6..9).contains(&i) {
                    continue;
                }
                let s = if i < 6 { 0.5 } else { 2.0 };
                rec[n_z + (n_x + j) * n_x + i] = s * coupling[i * n_z + n_x + j] * (1.0 + 0.2 * c);
            }
        }
    }
    t
}
