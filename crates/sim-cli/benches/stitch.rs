//! Stitched-plant benchmark (METHODS §4.6): a 10 s simulation with RK4 at 3 ms on the
//! synthetic XV-15-size table set (`tiltsim stitch synth`), for 9, 51 and 91 states with
//! four scheduling parameters and for 1–4 parameters with 91 states. Prints the median
//! wall time of five runs, the real-time factor, the operation count of the cost model
//! of [N 11] (`O(n_x² 2^nρ)`) relative to the full set, and the bytes of table data read
//! per step and per evaluation (the matrices blended once per step, the trim vectors of
//! every corner and the blended matrix at each stage) against this machine's read
//! bandwidth, measured in the same run (a 256 MB streaming sum).
//!
//! Run: `cargo bench -p sim-cli --bench stitch`.
use fdm_core::stitch_table::Table;
use fdm_core::stitched::{workspace_len, StitchedPlant};
use sim_cli::stitch_synth::{synth, SynthSpec};
use std::hint::black_box;
use std::time::Instant;

const KT: f64 = 0.514_444;
const STEP_S: f64 = 0.003;
const DURATION_S: f64 = 10.0;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Streaming read bandwidth [bytes/s]: sum of a 256 MB buffer, median of five passes.
fn read_bandwidth() -> f64 {
    let n = 32 << 20;
    let buf: Vec<f64> = (0..n).map(|i| (i % 7) as f64).collect();
    let mut t = Vec::new();
    for _ in 0..5 {
        let t0 = Instant::now();
        let mut acc = [0.0f64; 8];
        for c in buf.chunks_exact(8) {
            for (a, v) in acc.iter_mut().zip(c) {
                *a += v;
            }
        }
        black_box(acc);
        t.push(t0.elapsed().as_secs_f64());
    }
    (8 * n) as f64 / median(t)
}

/// Nabi's per-evaluation operation count [N 11] (without N_t).
fn nabi_ops(n_x: usize, n_u: usize, counts: &[usize]) -> f64 {
    let (nx, nu) = (n_x as f64, n_u as f64);
    let f: f64 = counts.iter().map(|&k| (k as f64).log2()).sum::<f64>()
        + 3.0 * ((1u32 << counts.len()) as f64 - 1.0);
    let n1 = (nx + nu) * f;
    let n2 = nx * nx * f;
    let n3 = nx * nu * f;
    let n4 = nx + nu;
    let n5 = 2.0 * nx * nx - 15.0 * nx - 6.0 * nu + 2.0 * nx * nu + 31.0;
    let n6 = nx * 4.0;
    n1 + n2 + n3 + n4 + n5 + n6 + 50.0
}

struct Row {
    n_x: usize,
    n_axes: usize,
    points: usize,
    wall_s: f64,
    corners: usize,
    bytes_per_step: f64,
    ops: f64,
}

fn run(n_x: usize, n_axes: usize) -> Row {
    let spec = SynthSpec {
        n_x,
        n_u: 11,
        n_axes,
        seed: 1,
    };
    let data = synth(&spec);
    let bytes = data.to_bytes().expect("synthetic table serializes");
    drop(data);
    let table = Table::parse(&bytes).expect("synthetic table parses");
    let counts: Vec<usize> = (0..table.n_axes())
        .filter_map(|a| table.axis(a).map(|x| x.len()))
        .collect();
    let (nx, nu) = (table.n_x(), table.n_u());
    let mut work = vec![0.0; workspace_len(&table)];
    let mut scratch = vec![0.0; 4 * (nx + 3)];
    let mut times = Vec::new();
    let mut corners = 0;
    for _ in 0..5 {
        let mut plant = StitchedPlant::new(table, &mut work).expect("plant");
        // Off every grid line: altitude 1000 m, nacelle 62.5°, flap 10°, 122.5 kt.
        for a in 0..table.n_axes() {
            match table.axis(a).map(|x| x.name) {
                Some("nacelle_deg") => plant.set_external(a, 62.5),
                Some("flap_deg") => plant.set_external(a, 10.0),
                _ => {}
            }
        }
        let mut x = vec![0.0; nx + 3];
        x[0] = 122.5 * KT;
        x[nx + 2] = -1000.0;
        let mut u = vec![0.0; nu];
        plant.reset(&x).expect("reset");
        let steps = (DURATION_S / STEP_S).round() as usize;
        let t0 = Instant::now();
        for k in 0..steps {
            let t = k as f64 * STEP_S;
            // Doublet on the first input.
            u[0] = if (1.0..2.0).contains(&t) {
                0.01
            } else if (2.0..3.0).contains(&t) {
                -0.01
            } else {
                0.0
            };
            plant
                .rk4_step(&mut x, &u, STEP_S, &mut scratch)
                .expect("step");
        }
        times.push(t0.elapsed().as_secs_f64());
        black_box(&x);
        corners = plant.matrix_corners();
    }
    let n_z = nx + nu;
    // Per step: the blended matrices (the partial blends over the external axes, or the
    // corners themselves) once, the trim vectors of every corner of the cell (the bench
    // point is off every grid line: 2^nρ) at each of the four stages, and the blended
    // [A B] once per stage.
    let trim_corners = 1usize << counts.len();
    let bytes_per_step = 8.0 * (corners * nx * n_z + 4 * trim_corners * n_z + 4 * nx * n_z) as f64;
    Row {
        n_x: nx,
        n_axes: counts.len(),
        points: table.n_points(),
        wall_s: median(times),
        corners,
        bytes_per_step,
        ops: nabi_ops(nx, nu, &counts),
    }
}

fn main() {
    let bw = read_bandwidth();
    println!("stitched plant: 10 s, RK4, h = 3 ms (3333 steps), median of 5 runs, one core");
    println!(
        "machine read bandwidth (256 MB streaming sum, median of 5): {:.2} GB/s",
        bw / 1e9
    );
    let cases = [(9, 4), (51, 4), (91, 4), (91, 1), (91, 2), (91, 3)];
    let rows: Vec<Row> = cases.iter().map(|&(n, a)| run(n, a)).collect();
    let full = rows
        .iter()
        .find(|r| r.n_x == 91 && r.n_axes == 4)
        .map_or(1.0, |r| r.wall_s);
    let full_ops = nabi_ops(91, 11, &[2, 19, 4, 57]);
    println!(
        "{:>4} {:>3} {:>6} {:>7} {:>9} {:>8} {:>10} {:>11} {:>10} {:>12} {:>9}",
        "n_x",
        "nρ",
        "points",
        "corners",
        "wall ms",
        "RT x",
        "t/t_full",
        "model/full",
        "KB/step",
        "KB/eval",
        "GB/s used"
    );
    for r in &rows {
        let steps = (DURATION_S / STEP_S).round();
        println!(
            "{:>4} {:>3} {:>6} {:>7} {:>9.2} {:>8.0} {:>10.3} {:>11.3} {:>10.1} {:>12.1} {:>9.2}",
            r.n_x,
            r.n_axes,
            r.points,
            r.corners,
            1e3 * r.wall_s,
            DURATION_S / r.wall_s,
            r.wall_s / full,
            r.ops / full_ops,
            r.bytes_per_step / 1e3,
            r.bytes_per_step / 4e3,
            r.bytes_per_step * steps / r.wall_s / 1e9
        );
    }
    println!(
        "target: 10 s simulated in at most 0.1 s (>= 100x real time) with 91 states and 4 parameters"
    );
}
