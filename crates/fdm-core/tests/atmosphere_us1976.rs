//! U.S. Standard Atmosphere 1976 against the independent reference table
//! `tests/reference/us1976.csv` (computed with the `fluids` Python package).
use fdm_core::atmosphere::{
    geometric_altitude_m, AirState, Us1976, GAS_CONSTANT_J_PER_MOL_K, HEAT_CAPACITY_RATIO,
    LAYER_BASE_GEOPOTENTIAL_M, MAX_ALTITUDE_M, MIN_ALTITUDE_M, MOLAR_MASS_KG_PER_MOL,
};

/// Required agreement with the reference, relative.
const TOLERANCE: f64 = 1e-5;

/// One reference row: altitude [m] and the five properties.
#[derive(Clone, Copy, Debug)]
struct Row {
    altitude_m: f64,
    values: [f64; 5],
}

const NAMES: [&str; 5] = [
    "temperature",
    "pressure",
    "density",
    "speed of sound",
    "viscosity",
];

fn reference() -> Vec<Row> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/reference/us1976.csv"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header = lines.next().expect("empty reference file");
    assert_eq!(
        header.trim(),
        "altitude_geometric_m,temperature_K,pressure_Pa,density_kg_m3,\
         speed_of_sound_m_s,dynamic_viscosity_Pa_s"
    );
    let rows: Vec<Row> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|x| x.trim().parse().unwrap_or_else(|e| panic!("{l}: {e}")))
                .collect();
            assert_eq!(f.len(), 6, "{l}");
            Row {
                altitude_m: f[0],
                values: [f[1], f[2], f[3], f[4], f[5]],
            }
        })
        .collect();
    assert!(rows.len() >= 180, "only {} reference rows", rows.len());
    rows
}

fn values(s: &AirState) -> [f64; 5] {
    [
        s.temperature_k,
        s.pressure_pa,
        s.density_kgpm3,
        s.speed_of_sound_mps,
        s.dynamic_viscosity_pas,
    ]
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Relative errors of the model against one row.
fn errors(row: &Row) -> [f64; 5] {
    let got = values(&Us1976::default().at_geometric(row.altitude_m));
    let mut e = [0.0; 5];
    for i in 0..5 {
        e[i] = rel(got[i], row.values[i]);
    }
    e
}

/// Whether the row sits on a layer boundary. Those rows' altitudes are rounded to the
/// millimetre while their values belong to the exact boundary, which alone costs up to
/// about 1e-7 in pressure and density.
fn on_boundary(row: &Row) -> bool {
    LAYER_BASE_GEOPOTENTIAL_M[1..]
        .iter()
        .any(|&hb| (row.altitude_m - geometric_altitude_m(hb)).abs() < 1e-3)
}

#[test]
fn every_reference_row() {
    let rows = reference();
    // Worst (relative error, altitude) per quantity: all rows, rows off the boundaries.
    let mut worst = [(0.0_f64, 0.0_f64); 5];
    let mut worst_inner = [(0.0_f64, 0.0_f64); 5];
    for row in &rows {
        let e = errors(row);
        for i in 0..5 {
            assert!(
                e[i] <= TOLERANCE,
                "{} at {} m: relative error {:e}",
                NAMES[i],
                row.altitude_m,
                e[i]
            );
            if e[i] > worst[i].0 {
                worst[i] = (e[i], row.altitude_m);
            }
            if !on_boundary(row) && e[i] > worst_inner[i].0 {
                worst_inner[i] = (e[i], row.altitude_m);
            }
        }
    }
    for i in 0..5 {
        eprintln!(
            "worst relative error, {:>14}: {:.3e} at {} m; off the boundaries {:.3e} at {} m",
            NAMES[i], worst[i].0, worst[i].1, worst_inner[i].0, worst_inner[i].1
        );
    }
}

#[test]
fn layer_boundaries() {
    let rows = reference();
    let atm = Us1976::default();
    let expected_t = [216.65, 216.65, 228.65, 270.65, 270.65, 214.65, 186.946];
    // The standard's tabulated base pressures (Table 4, 7 significant digits).
    let expected_p = [
        22_632.06,
        5_474.889,
        868.0187,
        110.9063,
        66.93887,
        3.956420,
        0.373_383_6,
    ];
    for (k, &hb) in LAYER_BASE_GEOPOTENTIAL_M[1..].iter().enumerate() {
        let h = geometric_altitude_m(hb);
        // The reference row at the boundary (its altitude is rounded to the millimetre).
        let row = rows
            .iter()
            .find(|r| (r.altitude_m - h).abs() < 1e-3)
            .unwrap_or_else(|| panic!("no reference row at H = {hb} m (h = {h} m)"));
        let e = errors(row);
        for i in 0..5 {
            assert!(
                e[i] <= TOLERANCE,
                "{} at boundary {hb}: {:e}",
                NAMES[i],
                e[i]
            );
        }
        let s = atm.at_geometric(h);
        assert!((s.temperature_k - expected_t[k]).abs() < 1e-9, "T at {hb}");
        assert!(rel(s.pressure_pa, expected_p[k]) < 1e-6, "p at {hb}");
        // Continuity across the boundary, 1 mm either side.
        let below = values(&atm.at_geometric(h - 1e-3));
        let above = values(&atm.at_geometric(h + 1e-3));
        for i in 0..5 {
            assert!(
                rel(above[i], below[i]) < 1e-6,
                "{} jumps at {hb}: {} vs {}",
                NAMES[i],
                below[i],
                above[i]
            );
        }
    }
}

#[test]
fn points_between_boundaries() {
    let rows = reference();
    // Points inside each layer, all of them reference rows.
    for h in [
        5_000.0, 15_000.0, 25_000.0, 40_000.0, 49_000.0, 60_000.0, 78_000.0, 83_000.0, 85_500.0,
    ] {
        let row = rows
            .iter()
            .find(|r| r.altitude_m == h)
            .unwrap_or_else(|| panic!("no reference row at {h} m"));
        let e = errors(row);
        for i in 0..5 {
            assert!(e[i] <= TOLERANCE, "{} at {h}: {:e}", NAMES[i], e[i]);
        }
    }
    // The example printed in the `fluids` documentation at 5 km.
    let s = Us1976::default().at_geometric(5_000.0);
    assert!(rel(s.pressure_pa, 54_048.286_145_761_41) < 1e-9);
    assert!(rel(s.density_kgpm3, 0.736_428_420_779_974_3) < 1e-9);
    assert!(rel(s.dynamic_viscosity_pas, 1.628_248_135_362_207e-5) < 1e-9);
    assert!(rel(s.speed_of_sound_mps, 320.545_519_670_403_5) < 1e-9);
}

#[test]
fn below_sea_level() {
    // The standard's table at −5 km: T = 320.676 K, p = 1.7776e5 Pa, ρ = 1.9311 kg/m³.
    let s = Us1976::default().at_geometric(-5_000.0);
    assert!((s.temperature_k - 320.676).abs() < 1e-3);
    assert!(rel(s.pressure_pa, 1.7776e5) < 1e-4);
    assert!(rel(s.density_kgpm3, 1.9311) < 1e-4);
}

#[test]
fn pressure_and_density_decrease_with_altitude() {
    let atm = Us1976::default();
    let mut prev = atm.at_geometric(MIN_ALTITUDE_M);
    let mut h = MIN_ALTITUDE_M;
    while h < MAX_ALTITUDE_M {
        h += 10.0;
        let s = atm.at_geometric(h);
        assert!(s.pressure_pa < prev.pressure_pa, "p at {h}");
        assert!(s.density_kgpm3 < prev.density_kgpm3, "rho at {h}");
        prev = s;
    }
}

#[test]
fn temperature_offset() {
    let standard = Us1976::default();
    let specific_gas_constant = GAS_CONSTANT_J_PER_MOL_K / MOLAR_MASS_KG_PER_MOL;
    for dt in [15.0, -20.0] {
        let hot = Us1976 {
            temperature_offset_k: dt,
        };
        for h in [
            -5_000.0, 0.0, 3_000.0, 11_019.068, 30_000.0, 60_000.0, 86_000.0,
        ] {
            let s = standard.at_geometric(h);
            let o = hot.at_geometric(h);
            let t = s.temperature_k;
            assert!((o.temperature_k - (t + dt)).abs() < 1e-12);
            assert_eq!(o.pressure_pa, s.pressure_pa, "pressure at {h}");
            assert!(rel(o.density_kgpm3, s.density_kgpm3 * t / (t + dt)) < 1e-13);
            let a = (HEAT_CAPACITY_RATIO * specific_gas_constant * (t + dt)).sqrt();
            assert!(rel(o.speed_of_sound_mps, a) < 1e-13);
            let mu = 1.458e-6 * (t + dt).powf(1.5) / (t + dt + 110.4);
            assert!(rel(o.dynamic_viscosity_pas, mu) < 1e-12);
        }
    }
}

fn assert_physical(s: &AirState, what: &str) {
    for (name, v) in NAMES.iter().zip(values(s)) {
        assert!(v.is_finite() && v > 0.0, "{name} = {v} for {what}");
    }
}

#[test]
fn extreme_inputs_are_clamped() {
    let atm = Us1976::default();
    let low = atm.at_geometric(MIN_ALTITUDE_M);
    let high = atm.at_geometric(MAX_ALTITUDE_M);
    for h in [
        f64::NEG_INFINITY,
        f64::MIN,
        -1e300,
        -6_356_766.0,
        -6_356_766.0 - 1e-3,
        -1e6,
        -5_000.001,
    ] {
        let s = atm.at_geometric(h);
        assert_physical(&s, &format!("h = {h}"));
        assert_eq!(s, low, "h = {h}");
    }
    for h in [86_000.001, 1e5, 6_356_766.0, 1e300, f64::MAX, f64::INFINITY] {
        let s = atm.at_geometric(h);
        assert_physical(&s, &format!("h = {h}"));
        assert_eq!(s, high, "h = {h}");
    }
    // NaN altitude: the sea-level state.
    let s = atm.at_geometric(f64::NAN);
    assert_physical(&s, "h = NaN");
    assert_eq!(s, atm.at_geometric(0.0));
    for h in [-0.0, f64::MIN_POSITIVE, -f64::MIN_POSITIVE, 5e-324] {
        assert_physical(&atm.at_geometric(h), &format!("h = {h}"));
    }

    // Extreme temperature offsets.
    for dt in [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN,
        1e6,
        -1e6,
        -288.15,
        -500.0,
    ] {
        let a = Us1976 {
            temperature_offset_k: dt,
        };
        for h in [f64::NAN, -1e9, -5_000.0, 0.0, 40_000.0, 86_000.0, 1e9] {
            assert_physical(&a.at_geometric(h), &format!("dT = {dt}, h = {h}"));
        }
    }
    let nan_offset = Us1976 {
        temperature_offset_k: f64::NAN,
    };
    assert_eq!(nan_offset.at_geometric(1_000.0), atm.at_geometric(1_000.0));
}
