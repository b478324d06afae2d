//! Earth models: flat NED and the rotating WGS-84 ellipsoid with J2 gravitation.
//!
//! The Earth frame `e` is the frame the equations of motion are written in:
//! - [`FlatEarth`]: a non-rotating NED frame with its origin on the surface at a reference
//!   geodetic point; altitude is `-pos_e.z`; gravity constant or inverse-square in altitude;
//! - [`Wgs84`]: Earth-centred, Earth-fixed axes (x through lat 0 / lon 0, z through the
//!   north pole) rotating at `ω_ie` about z. Gravitation from the J2 potential
//!   `U = -GM/r [1 - J2 (a/r)² (3 sin²φc - 1)/2]`:
//!   `g_x = -GM x/r³ [1 + 3/2 J2 (a/r)² (1 - 5 z²/r²)]` (and y alike),
//!   `g_z = -GM z/r³ [1 + 3/2 J2 (a/r)² (3 - 5 z²/r²)]`.
//!   Centrifugal and Coriolis terms are not part of gravitation: the equations of motion
//!   add them (see [`crate::rigid_body`]).
//!
//! Geodetic ↔ ECEF: `x = (N + h) cos φ cos λ`, `y = (N + h) cos φ sin λ`,
//! `z = (N (1 - e²) + h) sin φ`, `N = a / √(1 - e² sin² φ)`; the inverse iterates on φ
//! (Bowring) with `h = p cos φ + z sin φ - a √(1 - e² sin² φ)`, which holds at the poles.
use crate::quaternion::Quaternion;
use libm::{atan2, cos, sin, sqrt};
use nalgebra::{Matrix3, Vector3};

/// A geodetic position.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude \[rad\], positive north.
    pub latitude_rad: f64,
    /// Longitude \[rad\], positive east.
    pub longitude_rad: f64,
    /// Height above the ellipsoid (flat Earth: above the reference point) \[m\].
    pub altitude_m: f64,
}

/// How gravity varies on the flat Earth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlatGravity {
    /// The same acceleration everywhere [m/s²].
    Constant(f64),
    /// `g0 (R / (R + h))²` with sea-level gravity `g0` [m/s²] and radius `R` \[m\].
    InverseSquare {
        /// Gravity at zero altitude [m/s²].
        g0_mps2: f64,
        /// Earth radius \[m\].
        radius_m: f64,
    },
}

/// A flat, non-rotating Earth: the Earth frame is NED at a reference point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatEarth {
    /// The geodetic point at the origin of the NED frame (altitude of the origin too).
    pub origin: Geodetic,
    /// The gravity model.
    pub gravity: FlatGravity,
}

impl Default for FlatEarth {
    fn default() -> Self {
        Self {
            origin: Geodetic::default(),
            gravity: FlatGravity::Constant(STANDARD_GRAVITY_MPS2),
        }
    }
}

/// Standard gravity g₀ [m/s²].
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;
/// Mean Earth radius used to map flat-Earth offsets to latitude and longitude \[m\].
pub const MEAN_RADIUS_M: f64 = 6_371_008.8;

/// The WGS-84 ellipsoid with J2 gravitation, rotating about its z axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wgs84 {
    /// Semi-major axis a \[m\].
    pub semi_major_axis_m: f64,
    /// Flattening f [-].
    pub flattening: f64,
    /// Rotation rate ω_ie [rad/s].
    pub rotation_rate_radps: f64,
    /// Gravitational parameter GM [m³/s²].
    pub gm_m3ps2: f64,
    /// Second zonal harmonic J2 [-].
    pub j2: f64,
}

impl Default for Wgs84 {
    /// The WGS-84 defining constants (NIMA TR8350.2).
    fn default() -> Self {
        Self {
            semi_major_axis_m: 6_378_137.0,
            flattening: 1.0 / 298.257_223_563,
            rotation_rate_radps: 7.292_115e-5,
            gm_m3ps2: 3.986_004_418e14,
            j2: 1.082_629_821_313_8e-3,
        }
    }
}

/// Either Earth model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EarthModel {
    /// Flat, non-rotating NED.
    Flat(FlatEarth),
    /// Rotating WGS-84 ellipsoid.
    Wgs84(Wgs84),
}

impl Wgs84 {
    /// First eccentricity squared e² = f (2 - f).
    pub fn e2(&self) -> f64 {
        self.flattening * (2.0 - self.flattening)
    }

    /// ECEF position of a geodetic point \[m\].
    pub fn geodetic_to_ecef(&self, g: &Geodetic) -> Vector3<f64> {
        let (sl, cl) = (sin(g.latitude_rad), cos(g.latitude_rad));
        let (so, co) = (sin(g.longitude_rad), cos(g.longitude_rad));
        let e2 = self.e2();
        let n = self.semi_major_axis_m / sqrt(1.0 - e2 * sl * sl);
        Vector3::new(
            (n + g.altitude_m) * cl * co,
            (n + g.altitude_m) * cl * so,
            (n * (1.0 - e2) + g.altitude_m) * sl,
        )
    }

    /// Geodetic position of an ECEF point. Converges to well below a micrometre for any
    /// point outside the Earth's core; never fails (the centre maps to latitude 0).
    pub fn ecef_to_geodetic(&self, r: &Vector3<f64>) -> Geodetic {
        let a = self.semi_major_axis_m;
        let e2 = self.e2();
        let p = sqrt(r.x * r.x + r.y * r.y);
        let lon = atan2(r.y, r.x);
        let mut lat = atan2(r.z, p * (1.0 - e2));
        let mut h = 0.0;
        for _ in 0..8 {
            let (sl, cl) = (sin(lat), cos(lat));
            let w = sqrt(1.0 - e2 * sl * sl);
            let n = a / w;
            h = p * cl + r.z * sl - a * w;
            let next = atan2(r.z, p * (1.0 - e2 * n / (n + h)));
            let done = (next - lat).abs() < 1e-15;
            lat = next;
            if done {
                break;
            }
        }
        Geodetic {
            latitude_rad: lat,
            longitude_rad: lon,
            altitude_m: h,
        }
    }

    /// J2 gravitational acceleration at an ECEF point [m/s²] (zero at the centre).
    pub fn gravitation_ecef(&self, r: &Vector3<f64>) -> Vector3<f64> {
        let r2 = r.norm_squared();
        if r2 <= 0.0 || !r2.is_finite() {
            return Vector3::zeros();
        }
        let rn = sqrt(r2);
        let k = -self.gm_m3ps2 / (r2 * rn);
        let f = 1.5 * self.j2 * self.semi_major_axis_m * self.semi_major_axis_m / r2;
        let zz = 5.0 * r.z * r.z / r2;
        Vector3::new(
            k * r.x * (1.0 + f * (1.0 - zz)),
            k * r.y * (1.0 + f * (1.0 - zz)),
            k * r.z * (1.0 + f * (3.0 - zz)),
        )
    }
}

/// Direction-cosine matrix `C_en` from local NED to ECEF at a latitude and longitude.
pub fn dcm_ecef_from_ned(latitude_rad: f64, longitude_rad: f64) -> Matrix3<f64> {
    let (sl, cl) = (sin(latitude_rad), cos(latitude_rad));
    let (so, co) = (sin(longitude_rad), cos(longitude_rad));
    Matrix3::new(
        -sl * co,
        -so,
        -cl * co,
        -sl * so,
        co,
        -cl * so,
        cl,
        0.0,
        -sl,
    )
}

impl EarthModel {
    /// Rotation of the Earth frame relative to inertial space, in Earth axes [rad/s].
    pub fn omega_ie_e(&self) -> Vector3<f64> {
        match self {
            Self::Flat(_) => Vector3::zeros(),
            Self::Wgs84(w) => Vector3::new(0.0, 0.0, w.rotation_rate_radps),
        }
    }

    /// Gravitational acceleration at `pos_e`, Earth axes [m/s²]. On the flat Earth this is
    /// the whole of gravity; on WGS-84 the centrifugal term is added by the equations of
    /// motion.
    pub fn gravitation_e(&self, pos_e: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Self::Flat(f) => {
                let g = match f.gravity {
                    FlatGravity::Constant(g) => g,
                    FlatGravity::InverseSquare { g0_mps2, radius_m } => {
                        let h = f.origin.altitude_m - pos_e.z;
                        let k = radius_m / (radius_m + h).max(1.0);
                        g0_mps2 * k * k
                    }
                };
                Vector3::new(0.0, 0.0, g)
            }
            Self::Wgs84(w) => w.gravitation_ecef(pos_e),
        }
    }

    /// The geodetic position of `pos_e`. On the flat Earth, north and east offsets map to
    /// latitude and longitude on a sphere of the mean radius about the origin.
    pub fn geodetic(&self, pos_e: &Vector3<f64>) -> Geodetic {
        match self {
            Self::Flat(f) => {
                let lat = f.origin.latitude_rad + pos_e.x / MEAN_RADIUS_M;
                let c = cos(f.origin.latitude_rad).max(1e-9);
                Geodetic {
                    latitude_rad: lat,
                    longitude_rad: f.origin.longitude_rad + pos_e.y / (MEAN_RADIUS_M * c),
                    altitude_m: f.origin.altitude_m - pos_e.z,
                }
            }
            Self::Wgs84(w) => w.ecef_to_geodetic(pos_e),
        }
    }

    /// The Earth-frame position of a geodetic point (inverse of [`Self::geodetic`]).
    pub fn position_e(&self, g: &Geodetic) -> Vector3<f64> {
        match self {
            Self::Flat(f) => {
                let c = cos(f.origin.latitude_rad).max(1e-9);
                Vector3::new(
                    (g.latitude_rad - f.origin.latitude_rad) * MEAN_RADIUS_M,
                    (g.longitude_rad - f.origin.longitude_rad) * MEAN_RADIUS_M * c,
                    f.origin.altitude_m - g.altitude_m,
                )
            }
            Self::Wgs84(w) => w.geodetic_to_ecef(g),
        }
    }

    /// `q_en`: rotates local-NED vectors at `g` into the Earth frame (the identity on the
    /// flat Earth, whose Earth frame is NED).
    pub fn q_en(&self, g: &Geodetic) -> Quaternion {
        match self {
            Self::Flat(_) => Quaternion::IDENTITY,
            Self::Wgs84(_) => {
                Quaternion::from_dcm(&dcm_ecef_from_ned(g.latitude_rad, g.longitude_rad))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodetic_round_trip_to_a_millimetre_everywhere() {
        let w = Wgs84::default();
        let mut worst: f64 = 0.0;
        for i in 0..=36 {
            for h in [-400.0, 0.0, 9_144.0, 86_000.0, 400_000.0] {
                let g = Geodetic {
                    latitude_rad: (-90.0 + 5.0 * i as f64).to_radians(),
                    longitude_rad: (i as f64 * 17.0 - 180.0).to_radians(),
                    altitude_m: h,
                };
                let r = w.geodetic_to_ecef(&g);
                let back = w.geodetic_to_ecef(&w.ecef_to_geodetic(&r));
                worst = worst.max((back - r).norm());
            }
        }
        assert!(worst < 1e-3, "worst round-trip error {worst} m");
    }

    #[test]
    fn ecef_axes_are_where_wgs84_puts_them() {
        let w = Wgs84::default();
        let on_equator = w.geodetic_to_ecef(&Geodetic::default());
        assert!((on_equator - Vector3::new(6_378_137.0, 0.0, 0.0)).norm() < 1e-9);
        let pole = w.geodetic_to_ecef(&Geodetic {
            latitude_rad: core::f64::consts::FRAC_PI_2,
            ..Default::default()
        });
        let b = 6_378_137.0 * (1.0 - w.flattening);
        assert!((pole - Vector3::new(0.0, 0.0, b)).norm() < 1e-6);
    }

    #[test]
    fn ned_axes_point_north_east_down() {
        // At lat 0, lon 0: north = +z, east = +y, down = -x of ECEF.
        let c = dcm_ecef_from_ned(0.0, 0.0);
        assert!((c * Vector3::x() - Vector3::z()).norm() < 1e-15);
        assert!((c * Vector3::y() - Vector3::y()).norm() < 1e-15);
        assert!((c * Vector3::z() + Vector3::x()).norm() < 1e-15);
        let q = EarthModel::Wgs84(Wgs84::default()).q_en(&Geodetic {
            latitude_rad: 0.4,
            longitude_rad: -1.1,
            altitude_m: 0.0,
        });
        let c = dcm_ecef_from_ned(0.4, -1.1);
        assert!((q.to_dcm() - c).norm() < 1e-14);
    }

    #[test]
    fn j2_gravity_is_stronger_at_the_pole_and_points_down() {
        let w = Wgs84::default();
        let eq = w.gravitation_ecef(&Vector3::new(6_378_137.0, 0.0, 0.0));
        let b = 6_378_137.0 * (1.0 - w.flattening);
        let pole = w.gravitation_ecef(&Vector3::new(0.0, 0.0, b));
        // Gravitation (no centrifugal) at the equator ≈ 9.814, at the pole ≈ 9.832 m/s².
        assert!((eq.norm() - 9.814).abs() < 2e-3, "{}", eq.norm());
        assert!((pole.norm() - 9.832).abs() < 2e-3, "{}", pole.norm());
        assert!(eq.x < 0.0 && eq.y == 0.0 && eq.z == 0.0);
        assert!(w.gravitation_ecef(&Vector3::zeros()) == Vector3::zeros());
    }

    #[test]
    fn flat_inverse_square_gravity_falls_with_altitude() {
        let e = EarthModel::Flat(FlatEarth {
            origin: Geodetic::default(),
            gravity: FlatGravity::InverseSquare {
                g0_mps2: 9.80665,
                radius_m: 6_356_766.0,
            },
        });
        let g0 = e.gravitation_e(&Vector3::zeros()).z;
        let g10 = e.gravitation_e(&Vector3::new(0.0, 0.0, -10_000.0)).z;
        let expect = 9.80665 * (6_356_766.0f64 / 6_366_766.0).powi(2);
        assert!((g0 - 9.80665).abs() < 1e-12 && (g10 - expect).abs() < 1e-12);
    }
}
