//! Unit conversions for the file and display boundary. Exact where the definitions are
//! exact (international foot and pound, 1959; nautical mile, 1929).

/// Metres per foot.
pub const M_PER_FT: f64 = 0.3048;
/// Kilograms per pound-mass.
pub const KG_PER_LBM: f64 = 0.453_592_37;
/// Standard gravity [m/s²] (defines the pound-force).
pub const G0_MPS2: f64 = 9.806_65;
/// Newtons per pound-force.
pub const N_PER_LBF: f64 = KG_PER_LBM * G0_MPS2;
/// Kilograms per slug (1 lbf·s²/ft).
pub const KG_PER_SLUG: f64 = N_PER_LBF / M_PER_FT;
/// Metres per nautical mile.
pub const M_PER_NMI: f64 = 1852.0;
/// Kelvin per degree Rankine.
pub const K_PER_RANKINE: f64 = 5.0 / 9.0;
/// Pascal per lbf/ft².
pub const PA_PER_PSF: f64 = N_PER_LBF / (M_PER_FT * M_PER_FT);
/// kg/m³ per slug/ft³.
pub const KGPM3_PER_SLUGPFT3: f64 = KG_PER_SLUG / (M_PER_FT * M_PER_FT * M_PER_FT);
/// Newton-metres per foot-pound-force.
pub const NM_PER_FTLBF: f64 = N_PER_LBF * M_PER_FT;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_units_match_their_published_values() {
        assert!((KG_PER_SLUG - 14.593_902_937_206_4).abs() < 1e-10);
        assert!((N_PER_LBF - 4.448_221_615_260_5).abs() < 1e-12);
        assert!((PA_PER_PSF - 47.880_258_980_3).abs() < 1e-9);
        assert!((KGPM3_PER_SLUGPFT3 - 515.378_818_393).abs() < 1e-6);
    }
}
