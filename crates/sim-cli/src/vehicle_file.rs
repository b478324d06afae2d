//! Constant-coefficient body files (`assets/vehicles/*.toml`).
//!
//! ```toml
//! name = "NESC sphere with drag"
//! mass_kg = 14.593902937206
//! cg_m = [0.0, 0.0, 0.0]          # from the reference point, body axes (optional)
//! [inertia]                       # about the CG, body axes [kg·m²]
//! ixx_kgm2 = 4.8809
//! iyy_kgm2 = 4.8809
//! izz_kgm2 = 4.8809
//! ixz_kgm2 = 0.0                  # products of inertia ∫xz dm etc. (optional, default 0);
//!                                 # the tensor holds -ixz off the diagonal
//! [aero]
//! reference_area_m2 = 0.018241
//! span_m = 0.0                    # optional, default 0
//! chord_m = 0.0
//! cd = 0.1
//! clp_per_rad = 0.0               # roll damping, with p·b/(2V)
//! cmq_per_rad = 0.0               # pitch damping, with q·c/(2V)
//! cnr_per_rad = 0.0               # yaw damping, with r·b/(2V)
//! ```
use crate::config_file::{finite, positive, read_toml};
use crate::error::{Error, Result};
use fdm_core::coefficient_body::CoefficientBody;
use fdm_core::rigid_body::{MassProperties, MassPropertiesError};
use fdm_core::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::Path;

/// The inertia table of a vehicle file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaFile {
    /// Moment of inertia about body x [kg·m²].
    pub ixx_kgm2: f64,
    /// Moment of inertia about body y [kg·m²].
    pub iyy_kgm2: f64,
    /// Moment of inertia about body z [kg·m²].
    pub izz_kgm2: f64,
    /// Product of inertia ∫xy dm [kg·m²].
    #[serde(default)]
    pub ixy_kgm2: f64,
    /// Product of inertia ∫xz dm [kg·m²].
    #[serde(default)]
    pub ixz_kgm2: f64,
    /// Product of inertia ∫yz dm [kg·m²].
    #[serde(default)]
    pub iyz_kgm2: f64,
}

impl InertiaFile {
    /// The inertia tensor (products enter with a minus sign).
    pub fn tensor(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.ixx_kgm2,
            -self.ixy_kgm2,
            -self.ixz_kgm2,
            -self.ixy_kgm2,
            self.iyy_kgm2,
            -self.iyz_kgm2,
            -self.ixz_kgm2,
            -self.iyz_kgm2,
            self.izz_kgm2,
        )
    }
}

/// The aerodynamic table of a vehicle file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroFile {
    /// Reference area \[m²\].
    pub reference_area_m2: f64,
    /// Reference span \[m\].
    #[serde(default)]
    pub span_m: f64,
    /// Reference chord \[m\].
    #[serde(default)]
    pub chord_m: f64,
    /// Drag coefficient [-].
    #[serde(default)]
    pub cd: f64,
    /// Roll damping [1/rad].
    #[serde(default)]
    pub clp_per_rad: f64,
    /// Pitch damping [1/rad].
    #[serde(default)]
    pub cmq_per_rad: f64,
    /// Yaw damping [1/rad].
    #[serde(default)]
    pub cnr_per_rad: f64,
}

/// A constant-coefficient body file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// Display name.
    pub name: String,
    /// Mass \[kg\].
    pub mass_kg: f64,
    /// CG from the reference point, body axes \[m\].
    #[serde(default)]
    pub cg_m: [f64; 3],
    /// Inertia about the CG.
    pub inertia: InertiaFile,
    /// Aerodynamics (none: a body in vacuum).
    pub aero: Option<AeroFile>,
}

/// Checks mass properties, naming the key at fault.
pub fn validate_mass(file: &Path, prefix: &str, m: &MassProperties) -> Result<()> {
    m.validate().map_err(|e| {
        let (key, reason) = match e {
            MassPropertiesError::NonPositiveMass => (
                "mass_kg",
                format!("must be a finite positive mass, got {}", m.mass_kg),
            ),
            MassPropertiesError::NotFinite => ("inertia", "holds a non-finite value".into()),
            MassPropertiesError::InertiaNotSymmetric => ("inertia", "is not symmetric".into()),
            MassPropertiesError::InertiaNotPositiveDefinite => (
                "inertia",
                "is not positive definite (check the moments and the products of inertia)".into(),
            ),
            MassPropertiesError::InertiaTriangleInequality => (
                "inertia",
                "principal moments break the triangle inequality (no real body has them)".into(),
            ),
        };
        Error::config(file, format!("{prefix}{key}"), reason)
    })
}

impl VehicleFile {
    /// Reads and validates a vehicle file.
    pub fn load(path: &Path) -> Result<CoefficientBody> {
        let f: VehicleFile = read_toml(path)?;
        f.build(path)
    }

    /// Validates the file's values and builds the body.
    pub fn build(&self, path: &Path) -> Result<CoefficientBody> {
        for (i, v) in self.cg_m.iter().enumerate() {
            finite(path, &format!("cg_m[{i}]"), *v)?;
        }
        let mass = MassProperties {
            mass_kg: self.mass_kg,
            cg_b_m: Vector3::from(self.cg_m),
            inertia_cg_b_kgm2: self.inertia.tensor(),
        };
        validate_mass(path, "", &mass)?;
        let a = self.aero.clone().unwrap_or(AeroFile {
            reference_area_m2: 1.0,
            span_m: 0.0,
            chord_m: 0.0,
            cd: 0.0,
            clp_per_rad: 0.0,
            cmq_per_rad: 0.0,
            cnr_per_rad: 0.0,
        });
        positive(path, "aero.reference_area_m2", a.reference_area_m2)?;
        for (k, v) in [
            ("aero.span_m", a.span_m),
            ("aero.chord_m", a.chord_m),
            ("aero.cd", a.cd),
            ("aero.clp_per_rad", a.clp_per_rad),
            ("aero.cmq_per_rad", a.cmq_per_rad),
            ("aero.cnr_per_rad", a.cnr_per_rad),
        ] {
            finite(path, k, v)?;
        }
        for (k, v) in [("aero.span_m", a.span_m), ("aero.chord_m", a.chord_m)] {
            if v < 0.0 {
                return Err(Error::config(
                    path,
                    k,
                    format!("must not be negative, got {v}"),
                ));
            }
        }
        Ok(CoefficientBody {
            mass,
            reference_area_m2: a.reference_area_m2,
            span_m: a.span_m,
            chord_m: a.chord_m,
            cd: a.cd,
            clp: a.clp_per_rad,
            cmq: a.cmq_per_rad,
            cnr: a.cnr_per_rad,
        })
    }
}
