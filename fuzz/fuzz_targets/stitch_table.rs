//! Stitched-model table loading on arbitrary bytes (docs/stitch-table-format.md): the
//! host loader `sim_cli::stitch_file::parse` (the no_std reader
//! `fdm_core::stitch_table::Table::parse` plus the file name) returns a table or an error
//! naming the file, never panics. Each input is tried twice: as given, and with its last
//! eight bytes replaced by the checksum of the rest, so that mutations reach the checks
//! behind the checksum.
//!
//! On a table it accepts: the declared layout is the file's length; every name, axis
//! value, trim, `[A B]` and `[C D]` entry reads back finite; the table written again by the
//! host writer (`TableData::to_bytes`) parses to the same view, and writing that view
//! once more gives the same bytes (the writer's form is a fixed point); `check_names`
//! accepts the table's own names and refuses a changed one; `Axis::locate` on each grid
//! value gives that value back and stays in the grid's cells on any value (NaN, ±∞);
//! the stitched plant over the table (when its inertia is invertible) evaluates, blends
//! and takes an RK4 step from the first trim point with an out-of-grid external
//! parameter, without a size error.
#![no_main]
use fdm_core::stitch_table::{checksum, f64_at, Table};
use fdm_core::stitched::{workspace_len, StitchedPlant};
use libfuzzer_sys::fuzz_target;
use sim_cli::stitch_file::{check_names, parse, AxisData, TableData};
use std::path::Path;

/// Largest plant workspace tried [f64] (the table's own size bounds it; this keeps a
/// large input from allocating hundreds of megabytes).
const MAX_WORKSPACE: usize = 1 << 22;

fuzz_target!(|data: &[u8]| {
    check(data);
    if data.len() >= 8 {
        let mut fixed = data.to_vec();
        let end = fixed.len() - 8;
        let sum = checksum(&fixed[..end]);
        fixed[end..].copy_from_slice(&sum.to_le_bytes());
        check(&fixed);
    }
});

fn check(bytes: &[u8]) {
    let path = Path::new("fuzz/table.tss");
    match parse(path, bytes) {
        Ok(t) => accepted(&t, bytes),
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.starts_with("fuzz/table.tss:"),
                "error does not name the file: {m}"
            );
        }
    }
}

/// Names and units `0..n` as owned strings.
fn names<'a>(n: usize, f: impl Fn(usize) -> (&'a str, &'a str)) -> Vec<(String, String)> {
    (0..n)
        .map(|i| {
            let (a, b) = f(i);
            (a.to_string(), b.to_string())
        })
        .collect()
}

/// The table as the host writer's input.
fn table_data(t: &Table<'_>) -> TableData {
    let axes = (0..t.n_axes())
        .map(|a| {
            let ax = t.axis(a).expect("an axis below n_axes");
            AxisData {
                kind: ax.kind,
                name: ax.name.to_string(),
                values: (0..ax.len()).map(|i| ax.value(i)).collect(),
            }
        })
        .collect();
    let rec_len = t.layout().record_len();
    let mut records = Vec::with_capacity(t.n_points() * rec_len);
    for p in 0..t.n_points() {
        let r = t.record(p);
        assert_eq!(r.len(), 8 * rec_len, "record {p} has the wrong length");
        records.extend((0..rec_len).map(|k| f64_at(r, 8 * k)));
    }
    TableData {
        axes,
        states: names(t.n_x(), |i| t.state_name(i)),
        inputs: names(t.n_u(), |i| t.input_name(i)),
        outputs: names(t.n_y(), |i| t.output_name(i)),
        mass_kg: t.mass_kg,
        inertia_kgm2: t.inertia_kgm2,
        gravity_mps2: t.gravity_mps2,
        records,
    }
}

fn accepted(t: &Table<'_>, bytes: &[u8]) {
    let l = *t.layout();
    assert_eq!(l.file_len(), bytes.len(), "declared length");
    assert!(t.mass_kg > 0.0 && t.inertia_kgm2[..3].iter().all(|&j| j > 0.0));
    let n_z = l.n_z();

    // Every value reads back finite.
    for p in 0..t.n_points() {
        for k in 0..n_z {
            assert!(t.trim(p, k).is_finite(), "trim({p}, {k})");
        }
        for j in 0..n_z {
            for i in 0..l.n_x {
                assert!(t.ab(p, i, j).is_finite(), "ab({p}, {i}, {j})");
            }
            for i in 0..l.n_y {
                assert!(t.cd(p, i, j).is_finite(), "cd({p}, {i}, {j})");
            }
        }
        assert_eq!(t.trim_bytes(p).len(), 8 * n_z);
        assert_eq!(t.ab_bytes(p).len(), 8 * n_z * l.n_x);
    }
    assert!(
        t.record(t.n_points()).is_empty(),
        "a record past the last point"
    );

    // Written again, read again: the same view; the writer's bytes are a fixed point.
    let d = table_data(t);
    let b1 = d
        .to_bytes()
        .expect("the writer takes what the reader accepted");
    let t1 = Table::parse(&b1).expect("the reader accepts what the writer wrote");
    let d1 = table_data(&t1);
    assert!(
        same(&d, &d1),
        "the view changed through the writer: {d:?} / {d1:?}"
    );
    assert_eq!(
        b1,
        d1.to_bytes().expect("written twice"),
        "not a fixed point"
    );

    // The table's own names pass; a changed state name does not.
    let own = |v: &[(String, String)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    let (states, inputs) = (own(&d.states), own(&d.inputs));
    let axes: Vec<String> = d.axes.iter().map(|a| a.name.clone()).collect();
    let path = Path::new("fuzz/table.tss");
    check_names(path, t, &states, &inputs, Some(&axes)).expect("the table's own names");
    let mut other = states.clone();
    other[0].push('x');
    assert!(check_names(path, t, &other, &inputs, None).is_err());

    // Cells of each axis.
    for a in 0..t.n_axes() {
        let ax = t.axis(a).expect("an axis below n_axes");
        let k = ax.len();
        assert!(k >= 1);
        let last_cell = k.saturating_sub(2);
        for i in 0..k {
            let v = ax.value(i);
            let (c, w) = ax.locate(v);
            assert!(c <= last_cell && w.is_finite(), "axis {a}: locate({v})");
            if k >= 2 {
                let back = (1.0 - w) * ax.value(c) + w * ax.value(c + 1);
                let scale = ax.value(c).abs().max(ax.value(c + 1).abs());
                assert!(
                    (back - v).abs() <= 1e-9 * scale || (back - v).abs() <= 1e-300,
                    "axis {a}: locate({v}) = ({c}, {w}) gives {back}"
                );
            }
        }
        for v in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1e308,
            1e308,
            0.0,
        ] {
            let (c, w) = ax.locate(v);
            assert!(
                c <= last_cell && !w.is_nan(),
                "axis {a}: locate({v}) = ({c}, {w})"
            );
        }
        let idx: Vec<usize> = (0..t.n_axes())
            .map(|b| if b == a { k - 1 } else { 0 })
            .collect();
        assert!(t.point_index(&idx).is_some_and(|p| p < t.n_points()));
        let mut past = idx.clone();
        past[a] = k;
        assert!(t.point_index(&past).is_none());
    }

    // The stitched plant over the table.
    let n = workspace_len(t);
    if n > MAX_WORKSPACE {
        return;
    }
    let mut work = vec![0.0; n];
    let Ok(mut plant) = StitchedPlant::new(*t, &mut work) else {
        return; // a singular inertia tensor is refused
    };
    let mut x: Vec<f64> = (0..l.n_x).map(|k| t.trim(0, k)).collect();
    x.extend([0.0, 0.0, -100.0]);
    let u: Vec<f64> = (0..l.n_u).map(|k| t.trim(0, l.n_x + k)).collect();
    for a in 0..t.n_axes() {
        let ax = t.axis(a).expect("an axis below n_axes");
        plant.set_external(a, ax.value(0) - 1.0);
    }
    plant.reset(&x).expect("a state of the plant's length");
    let mut x_dot = vec![0.0; x.len()];
    plant
        .derivative(&x, &u, &mut x_dot)
        .expect("state, input and derivative of the plant's lengths");
    let mut scratch = vec![0.0; 4 * x.len()];
    plant
        .rk4_step(&mut x, &u, 0.01, &mut scratch)
        .expect("an RK4 step with the plant's lengths");
}

/// Equal views, with the reals compared bit for bit.
fn same(a: &TableData, b: &TableData) -> bool {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    a.axes.len() == b.axes.len()
        && a.axes.iter().zip(&b.axes).all(|(x, y)| {
            x.kind == y.kind && x.name == y.name && bits(&x.values) == bits(&y.values)
        })
        && a.states == b.states
        && a.inputs == b.inputs
        && a.outputs == b.outputs
        && a.mass_kg.to_bits() == b.mass_kg.to_bits()
        && bits(&a.inertia_kgm2) == bits(&b.inertia_kgm2)
        && a.gravity_mps2.to_bits() == b.gravity_mps2.to_bits()
        && bits(&a.records) == bits(&b.records)
}
