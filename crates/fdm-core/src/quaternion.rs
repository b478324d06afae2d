//! Attitude quaternions and Euler angles.
//!
//! Convention (stated once, used everywhere): Hamilton quaternions, scalar first,
//! `q = (w, x, y, z)`. A quaternion `q_ab` rotates vectors of frame `b` into frame `a`:
//! `v_a = q_ab ⊗ (0, v_b) ⊗ q_ab*`, and its direction-cosine matrix `C_ab` does the same.
//! Composition: `q_ac = q_ab ⊗ q_bc`.
//!
//! Kinematics: `q̇_ab = ½ q_ab ⊗ (0, ω_ab_b)` with `ω_ab_b` the rate of `b` relative to
//! `a` in `b` axes.
//!
//! Euler angles are the aerospace 3-2-1 sequence (yaw ψ, pitch θ, roll φ):
//! `q_nb = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)`.
use libm::{asin, atan2, cos, sin, sqrt};
use nalgebra::{Matrix3, Vector3};

/// A Hamilton quaternion, scalar first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quaternion {
    /// Scalar part.
    pub w: f64,
    /// Vector part, x.
    pub x: f64,
    /// Vector part, y.
    pub y: f64,
    /// Vector part, z.
    pub z: f64,
}

/// Euler angles of the 3-2-1 sequence \[rad\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EulerAngles {
    /// Roll φ about x \[rad\].
    pub roll_rad: f64,
    /// Pitch θ about y \[rad\].
    pub pitch_rad: f64,
    /// Yaw ψ about z \[rad\].
    pub yaw_rad: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quaternion {
    /// The identity rotation.
    pub const IDENTITY: Self = Self {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// A quaternion from its four components, scalar first.
    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Self { w, x, y, z }
    }

    /// Rotation by `angle_rad` about the unit vector `axis`.
    pub fn from_axis_angle(axis: &Vector3<f64>, angle_rad: f64) -> Self {
        let (s, c) = (sin(0.5 * angle_rad), cos(0.5 * angle_rad));
        Self::new(c, s * axis.x, s * axis.y, s * axis.z)
    }

    /// The rotation `q_nb` of the 3-2-1 Euler angles.
    pub fn from_euler(e: &EulerAngles) -> Self {
        let (sr, cr) = (sin(0.5 * e.roll_rad), cos(0.5 * e.roll_rad));
        let (sp, cp) = (sin(0.5 * e.pitch_rad), cos(0.5 * e.pitch_rad));
        let (sy, cy) = (sin(0.5 * e.yaw_rad), cos(0.5 * e.yaw_rad));
        Self::new(
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        )
    }

    /// The 3-2-1 Euler angles of this rotation, read as `q_nb`. Pitch is clamped to ±90°
    /// (the argument of `asin` is clamped, so rounding never gives NaN).
    pub fn to_euler(&self) -> EulerAngles {
        let Self { w, x, y, z } = *self;
        let s = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0);
        EulerAngles {
            roll_rad: atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            pitch_rad: asin(s),
            yaw_rad: atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
        }
    }

    /// Hamilton product `self ⊗ rhs`.
    pub fn mul(&self, r: &Self) -> Self {
        let l = self;
        Self::new(
            l.w * r.w - l.x * r.x - l.y * r.y - l.z * r.z,
            l.w * r.x + l.x * r.w + l.y * r.z - l.z * r.y,
            l.w * r.y - l.x * r.z + l.y * r.w + l.z * r.x,
            l.w * r.z + l.x * r.y - l.y * r.x + l.z * r.w,
        )
    }

    /// The conjugate (the inverse rotation for a unit quaternion).
    pub fn conjugate(&self) -> Self {
        Self::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Euclidean norm.
    pub fn norm(&self) -> f64 {
        sqrt(self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z)
    }

    /// The unit quaternion in the same direction; the identity if the norm is zero or
    /// not finite.
    pub fn normalized(&self) -> Self {
        let n = self.norm();
        if n > 0.0 && n.is_finite() {
            Self::new(self.w / n, self.x / n, self.y / n, self.z / n)
        } else {
            Self::IDENTITY
        }
    }

    /// Rotates a vector: `q ⊗ (0, v) ⊗ q*` (for a unit quaternion).
    pub fn rotate(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let u = Vector3::new(self.x, self.y, self.z);
        let t = 2.0 * u.cross(v);
        v + self.w * t + u.cross(&t)
    }

    /// Rotates a vector by the inverse rotation: `q* ⊗ (0, v) ⊗ q`.
    pub fn inverse_rotate(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.conjugate().rotate(v)
    }

    /// Direction-cosine matrix `C_ab` of `q_ab` (unit quaternion).
    pub fn to_dcm(&self) -> Matrix3<f64> {
        let Self { w, x, y, z } = *self;
        Matrix3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        )
    }

    /// The unit quaternion of a direction-cosine matrix (Shepperd's method, which picks
    /// the largest pivot so it is accurate for every rotation). Scalar part ≥ 0.
    pub fn from_dcm(c: &Matrix3<f64>) -> Self {
        let tr = c[(0, 0)] + c[(1, 1)] + c[(2, 2)];
        let q = if tr >= c[(0, 0)] && tr >= c[(1, 1)] && tr >= c[(2, 2)] {
            let s = 2.0 * sqrt((1.0 + tr).max(0.0));
            Self::new(
                0.25 * s,
                (c[(2, 1)] - c[(1, 2)]) / s,
                (c[(0, 2)] - c[(2, 0)]) / s,
                (c[(1, 0)] - c[(0, 1)]) / s,
            )
        } else if c[(0, 0)] >= c[(1, 1)] && c[(0, 0)] >= c[(2, 2)] {
            let s = 2.0 * sqrt((1.0 + c[(0, 0)] - c[(1, 1)] - c[(2, 2)]).max(0.0));
            Self::new(
                (c[(2, 1)] - c[(1, 2)]) / s,
                0.25 * s,
                (c[(0, 1)] + c[(1, 0)]) / s,
                (c[(0, 2)] + c[(2, 0)]) / s,
            )
        } else if c[(1, 1)] >= c[(2, 2)] {
            let s = 2.0 * sqrt((1.0 + c[(1, 1)] - c[(0, 0)] - c[(2, 2)]).max(0.0));
            Self::new(
                (c[(0, 2)] - c[(2, 0)]) / s,
                (c[(0, 1)] + c[(1, 0)]) / s,
                0.25 * s,
                (c[(1, 2)] + c[(2, 1)]) / s,
            )
        } else {
            let s = 2.0 * sqrt((1.0 + c[(2, 2)] - c[(0, 0)] - c[(1, 1)]).max(0.0));
            Self::new(
                (c[(1, 0)] - c[(0, 1)]) / s,
                (c[(0, 2)] + c[(2, 0)]) / s,
                (c[(1, 2)] + c[(2, 1)]) / s,
                0.25 * s,
            )
        };
        let q = q.normalized();
        if q.w < 0.0 {
            Self::new(-q.w, -q.x, -q.y, -q.z)
        } else {
            q
        }
    }

    /// Time derivative `q̇ = ½ q ⊗ (0, ω)` for the rate `omega_radps` of the rotated frame
    /// relative to the reference frame, in rotated-frame axes.
    pub fn derivative(&self, omega_radps: &Vector3<f64>) -> Self {
        let d = self.mul(&Self::new(0.0, omega_radps.x, omega_radps.y, omega_radps.z));
        Self::new(0.5 * d.w, 0.5 * d.x, 0.5 * d.y, 0.5 * d.z)
    }

    /// The components as an array `[w, x, y, z]`.
    pub fn to_array(&self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::FRAC_PI_2;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn euler_round_trip() {
        let e = EulerAngles {
            roll_rad: 0.3,
            pitch_rad: -0.7,
            yaw_rad: 2.5,
        };
        let back = Quaternion::from_euler(&e).to_euler();
        assert!(close(back.roll_rad, e.roll_rad, 1e-14));
        assert!(close(back.pitch_rad, e.pitch_rad, 1e-14));
        assert!(close(back.yaw_rad, e.yaw_rad, 1e-14));
    }

    #[test]
    fn yaw_90_turns_north_into_east() {
        let q = Quaternion::from_euler(&EulerAngles {
            yaw_rad: FRAC_PI_2,
            ..Default::default()
        });
        let v = q.rotate(&Vector3::new(1.0, 0.0, 0.0));
        assert!((v - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn pitch_up_raises_the_nose() {
        // Body x pitched up 10°: in NED it points north and up (negative down).
        let q = Quaternion::from_euler(&EulerAngles {
            pitch_rad: 10f64.to_radians(),
            ..Default::default()
        });
        let nose_n = q.rotate(&Vector3::x());
        assert!(nose_n.z < 0.0 && close(nose_n.z, -(10f64.to_radians()).sin(), 1e-15));
    }

    #[test]
    fn dcm_and_quaternion_agree() {
        let q = Quaternion::new(0.3, -0.5, 0.7, 0.2).normalized();
        let v = Vector3::new(0.4, -1.2, 3.0);
        assert!((q.to_dcm() * v - q.rotate(&v)).norm() < 1e-14);
        let back = Quaternion::from_dcm(&q.to_dcm());
        let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
        for (a, b) in back.to_array().iter().zip(q.to_array().iter()) {
            assert!(close(*a, sign * b, 1e-14));
        }
    }

    #[test]
    fn normalizing_zero_gives_identity() {
        assert_eq!(
            Quaternion::new(0.0, 0.0, 0.0, 0.0).normalized(),
            Quaternion::IDENTITY
        );
        assert_eq!(
            Quaternion::new(f64::NAN, 0.0, 0.0, 0.0).normalized(),
            Quaternion::IDENTITY
        );
    }
}
