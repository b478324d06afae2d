//! Rigid-body equations of motion about a body reference point, in a possibly rotating
//! Earth frame.
//!
//! State: position of the reference point O in the Earth frame `pos_e`, attitude `q_eb`,
//! velocity of O relative to the Earth in body axes `v_b`, and body rate relative to
//! inertial space in body axes `ω` (= `omega_b`). The Earth frame rotates at `ω_ie`
//! (zero on the flat Earth); `r_b` is `pos_e` in body axes.
//!
//! The inertial acceleration of O, in body axes, is `a_O = v̇_b + k` with
//! `k = (ω + ω_ie) × v_b + ω_ie × (ω_ie × r_b)` (transport, Coriolis and centrifugal
//! terms). With the centre of gravity at `c` from O, Newton and Euler about O give the
//! generalized mass-matrix form
//!
//! ```text
//! [ m·1      -m[c×] ] [ v̇_b ]   [ F + m g - m k - m ω×(ω×c)      ]
//! [ m[c×]     I_O   ] [ ω̇   ] = [ M_O + c×(m g) - ω×(I_O ω) - m c×k ]
//! ```
//!
//! with `I_O = I_G + m (|c|² 1 - c cᵀ)` (parallel axes), `F`, `M_O` the external loads
//! other than gravity (moments about O) and `g` the gravitation at O.
//!
//! Solution by block elimination: with `f`, `μ` the upper and lower right-hand sides, the
//! first row gives `v̇_b = f/m + c × ω̇`; substituted into the second, and since
//! `I_O + m [c×][c×] = I_G` (the Schur complement of `m·1`), `I_G ω̇ = μ − c × f`, a
//! symmetric positive-definite 3 × 3 system. The 6 × 6 mass matrix is positive definite
//! exactly when `m > 0` and `I_G` is. The mass properties
//! are an argument of every evaluation, so a configuration-dependent mass matrix (rotor
//! masses that move with tilt) enters by passing the current `m`, `c`, `I_G`; the extra
//! loads of moving internal masses and spinning rotors (`İ ω`, `ω × h`, `ḣ`, `2 m ω × ċ`)
//! are added by the caller to `F` and `M_O`.
//!
//! Kinematics: `ṗos_e = C_eb v_b`, `q̇_eb = ½ q_eb ⊗ (0, ω - C_be ω_ie)`.
use crate::quaternion::Quaternion;
use nalgebra::{Matrix3, SVector, Vector3};

/// Number of scalars in a packed [`RigidBodyState`].
pub const STATE_LEN: usize = 13;

/// Mass properties of the whole vehicle at one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Total mass \[kg\].
    pub mass_kg: f64,
    /// Centre of gravity relative to the reference point, body axes \[m\].
    pub cg_b_m: Vector3<f64>,
    /// Inertia tensor about the centre of gravity, body axes [kg·m²] (products of
    /// inertia with the sign convention `I_xz = -∫ x z dm` held in the off-diagonals).
    pub inertia_cg_b_kgm2: Matrix3<f64>,
}

/// Why a set of mass properties is not physical.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MassPropertiesError {
    /// The mass is not a finite positive number.
    NonPositiveMass,
    /// An entry of the CG or inertia is not finite.
    NotFinite,
    /// The inertia tensor is not symmetric.
    InertiaNotSymmetric,
    /// The inertia tensor is not positive definite.
    InertiaNotPositiveDefinite,
    /// The principal moments violate the triangle inequality (no real body has them).
    InertiaTriangleInequality,
}

impl MassProperties {
    /// Inertia about the reference point, body axes [kg·m²].
    pub fn inertia_ref_b(&self) -> Matrix3<f64> {
        self.inertia_cg_b_kgm2 + parallel_axis(&self.cg_b_m, self.mass_kg)
    }

    /// Checks that the properties describe a real body.
    pub fn validate(&self) -> Result<(), MassPropertiesError> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(MassPropertiesError::NonPositiveMass);
        }
        let i = &self.inertia_cg_b_kgm2;
        if !(i.iter().all(|v| v.is_finite()) && self.cg_b_m.iter().all(|v| v.is_finite())) {
            return Err(MassPropertiesError::NotFinite);
        }
        let scale = i.abs().max().max(f64::MIN_POSITIVE);
        if (i - i.transpose()).abs().max() > 1e-12 * scale {
            return Err(MassPropertiesError::InertiaNotSymmetric);
        }
        // Sylvester's criterion on the leading minors.
        let m1 = i[(0, 0)];
        let m2 = i[(0, 0)] * i[(1, 1)] - i[(0, 1)] * i[(1, 0)];
        if !(m1 > 0.0 && m2 > 0.0 && i.determinant() > 0.0) {
            return Err(MassPropertiesError::InertiaNotPositiveDefinite);
        }
        let eig = i.symmetric_eigenvalues();
        let tol = 1e-12 * scale;
        for k in 0..3 {
            if eig[k] > eig[(k + 1) % 3] + eig[(k + 2) % 3] + tol {
                return Err(MassPropertiesError::InertiaTriangleInequality);
            }
        }
        Ok(())
    }
}

/// `m (|p|² 1 − p pᵀ)` [kg·m²]: the inertia about the reference point of a point mass
/// `m` \[kg\] at `p` \[m\] (the parallel-axis term), written out as the symmetric matrix
/// `m [[y²+z², −xy, −xz], [−xy, x²+z², −yz], [−xz, −yz, x²+y²]]`.
#[inline(always)]
pub fn parallel_axis(p: &Vector3<f64>, m: f64) -> Matrix3<f64> {
    let (x, y, z) = (p.x, p.y, p.z);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (-m * x * y, -m * x * z, -m * y * z);
    Matrix3::new(
        m * (yy + zz),
        xy,
        xz,
        xy,
        m * (xx + zz),
        yz,
        xz,
        yz,
        m * (xx + yy),
    )
}

/// External loads other than gravity, body axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads {
    /// Force \[N\].
    pub force_b_n: Vector3<f64>,
    /// Moment about the reference point [N·m].
    pub moment_b_nm: Vector3<f64>,
}

impl core::ops::Add for Loads {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        Self {
            force_b_n: self.force_b_n + rhs.force_b_n,
            moment_b_nm: self.moment_b_nm + rhs.moment_b_nm,
        }
    }
}

impl core::ops::AddAssign for Loads {
    fn add_assign(&mut self, rhs: Self) {
        *self = *self + rhs;
    }
}

/// The rigid-body state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBodyState {
    /// Position of the reference point in the Earth frame \[m\].
    pub pos_e_m: Vector3<f64>,
    /// Attitude: rotates body vectors into the Earth frame.
    pub q_eb: Quaternion,
    /// Velocity of the reference point relative to the Earth, body axes [m/s].
    pub v_b_mps: Vector3<f64>,
    /// Body rate relative to inertial space, body axes [rad/s].
    pub omega_b_radps: Vector3<f64>,
}

impl Default for RigidBodyState {
    fn default() -> Self {
        Self {
            pos_e_m: Vector3::zeros(),
            q_eb: Quaternion::IDENTITY,
            v_b_mps: Vector3::zeros(),
            omega_b_radps: Vector3::zeros(),
        }
    }
}

impl RigidBodyState {
    /// Packs the state as `[pos_e(3), q_eb(4: w x y z), v_b(3), omega_b(3)]`.
    pub fn to_vector(&self) -> SVector<f64, STATE_LEN> {
        let mut x = SVector::<f64, STATE_LEN>::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&self.pos_e_m);
        x.fixed_rows_mut::<4>(3)
            .copy_from_slice(&self.q_eb.to_array());
        x.fixed_rows_mut::<3>(7).copy_from(&self.v_b_mps);
        x.fixed_rows_mut::<3>(10).copy_from(&self.omega_b_radps);
        x
    }

    /// Unpacks a state packed by [`Self::to_vector`] (the quaternion is taken as is).
    pub fn from_vector(x: &SVector<f64, STATE_LEN>) -> Self {
        Self {
            pos_e_m: x.fixed_rows::<3>(0).into(),
            q_eb: Quaternion::new(x[3], x[4], x[5], x[6]),
            v_b_mps: x.fixed_rows::<3>(7).into(),
            omega_b_radps: x.fixed_rows::<3>(10).into(),
        }
    }
}

/// Time derivative of the state and the accelerations behind it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBodyDerivative {
    /// `ṗos_e` [m/s].
    pub pos_dot_e_mps: Vector3<f64>,
    /// `q̇_eb` [1/s].
    pub q_dot: Quaternion,
    /// `v̇_b` (body-axis derivative) [m/s²].
    pub v_dot_b_mps2: Vector3<f64>,
    /// `ω̇` [rad/s²].
    pub omega_dot_b_radps2: Vector3<f64>,
}

impl RigidBodyDerivative {
    /// Packs the derivative in the layout of [`RigidBodyState::to_vector`].
    pub fn to_vector(&self) -> SVector<f64, STATE_LEN> {
        RigidBodyState {
            pos_e_m: self.pos_dot_e_mps,
            q_eb: self.q_dot,
            v_b_mps: self.v_dot_b_mps2,
            omega_b_radps: self.omega_dot_b_radps2,
        }
        .to_vector()
    }
}

/// Solves `A x = b` for a symmetric positive-definite 3 × 3 matrix `A` (its lower
/// triangle is read) by the factorization `A = L D Lᵀ` (unit lower-triangular `L`,
/// diagonal `D`): `D₁ = a₁₁`, `l₂₁ = a₂₁/D₁`, `l₃₁ = a₃₁/D₁`, `D₂ = a₂₂ − l₂₁ a₂₁`,
/// `l₃₂ = (a₃₂ − l₃₁ a₂₁)/D₂`, `D₃ = a₃₃ − l₃₁ a₃₁ − l₃₂² D₂`, then `L y = b`, `Lᵀ x = y/D`.
/// `None` unless every `D_k > 0` (A positive definite; also catches NaN).
fn solve_spd3(a: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let d1 = a[(0, 0)];
    if d1.is_nan() || d1 <= 0.0 {
        return None;
    }
    let (a21, a31, a32) = (a[(1, 0)], a[(2, 0)], a[(2, 1)]);
    let (l21, l31) = (a21 / d1, a31 / d1);
    let d2 = a[(1, 1)] - l21 * a21;
    if d2.is_nan() || d2 <= 0.0 {
        return None;
    }
    let l32 = (a32 - l31 * a21) / d2;
    let d3 = a[(2, 2)] - l31 * a31 - l32 * l32 * d2;
    if d3.is_nan() || d3 <= 0.0 {
        return None;
    }
    let y2 = b.y - l21 * b.x;
    let y3 = b.z - l31 * b.x - l32 * y2;
    let x3 = y3 / d3;
    let x2 = y2 / d2 - l32 * x3;
    let x1 = b.x / d1 - l21 * x2 - l31 * x3;
    Some(Vector3::new(x1, x2, x3))
}

/// Evaluates the equations of motion (see the module header).
///
/// `gravitation_e_mps2` is the gravitational acceleration at the reference point and
/// `omega_ie_e_radps` the Earth frame's inertial rotation, both in Earth axes. Returns
/// zero accelerations if the mass matrix is not positive definite (mass properties that
/// [`MassProperties::validate`] rejects: `m ≤ 0` or `I_G` not positive definite).
pub fn derivative(
    state: &RigidBodyState,
    mass: &MassProperties,
    loads: &Loads,
    gravitation_e_mps2: &Vector3<f64>,
    omega_ie_e_radps: &Vector3<f64>,
) -> RigidBodyDerivative {
    let q = state.q_eb;
    derivative_in_body_axes(
        state,
        mass,
        &mass.inertia_ref_b(),
        loads,
        &q.inverse_rotate(gravitation_e_mps2),
        &q.inverse_rotate(omega_ie_e_radps),
    )
}

/// [`derivative`] with the inputs a caller may already hold in body axes: the inertia
/// about the reference point `inertia_ref_b_kgm2` (= `mass.inertia_ref_b()`), the
/// gravitation `gravitation_b_mps2` and the Earth rate `omega_ie_b_radps`.
#[inline]
pub(crate) fn derivative_in_body_axes(
    state: &RigidBodyState,
    mass: &MassProperties,
    inertia_ref_b_kgm2: &Matrix3<f64>,
    loads: &Loads,
    gravitation_b_mps2: &Vector3<f64>,
    omega_ie_b_radps: &Vector3<f64>,
) -> RigidBodyDerivative {
    let q = state.q_eb;
    let v = state.v_b_mps;
    let w = state.omega_b_radps;
    let m = mass.mass_kg;
    let c = mass.cg_b_m;
    let g_b = *gravitation_b_mps2;
    let wie_b = *omega_ie_b_radps;
    // Transport and centripetal terms; on a non-rotating Earth only ω × v.
    let k = if wie_b == Vector3::zeros() {
        w.cross(&v)
    } else {
        let r_b = q.inverse_rotate(&state.pos_e_m);
        (w + wie_b).cross(&v) + wie_b.cross(&wie_b.cross(&r_b))
    };
    let i_o = *inertia_ref_b_kgm2;

    let f = loads.force_b_n + m * g_b - m * k - m * w.cross(&w.cross(&c));
    let mo = loads.moment_b_nm + c.cross(&(m * g_b)) - w.cross(&(i_o * w)) - m * c.cross(&k);

    // Block elimination (module header): I_G ω̇ = μ − c × f, then v̇ = f/m + c × ω̇.
    let solved = if m > 0.0 {
        solve_spd3(&mass.inertia_cg_b_kgm2, &(mo - c.cross(&f)))
    } else {
        None
    };
    let (v_dot, w_dot) = match solved {
        Some(w_dot) => (f / m + c.cross(&w_dot), w_dot),
        None => (Vector3::zeros(), Vector3::zeros()),
    };

    RigidBodyDerivative {
        pos_dot_e_mps: q.rotate(&v),
        q_dot: q.derivative(&(w - wie_b)),
        v_dot_b_mps2: v_dot,
        omega_dot_b_radps2: w_dot,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quaternion::EulerAngles;

    fn brick() -> MassProperties {
        MassProperties {
            mass_kg: 2.0,
            cg_b_m: Vector3::zeros(),
            inertia_cg_b_kgm2: Matrix3::from_diagonal(&Vector3::new(0.1, 0.3, 0.35)),
        }
    }

    #[test]
    fn pitched_body_feels_gravity_along_its_nose_and_belly() {
        // Flat Earth, NED: gravity (0, 0, g). Pitched up 10°, the body-axis gravity is
        // (-g sin θ, 0, g cos θ), so a body at rest accelerates tail-first and down.
        let g = 9.80665;
        let theta = 10f64.to_radians();
        let s = RigidBodyState {
            q_eb: Quaternion::from_euler(&EulerAngles {
                pitch_rad: theta,
                ..Default::default()
            }),
            ..Default::default()
        };
        let d = derivative(
            &s,
            &brick(),
            &Loads::default(),
            &Vector3::new(0.0, 0.0, g),
            &Vector3::zeros(),
        );
        let expect = Vector3::new(-g * theta.sin(), 0.0, g * theta.cos());
        assert!(
            (d.v_dot_b_mps2 - expect).norm() < 1e-14,
            "{}",
            d.v_dot_b_mps2
        );
        assert!(d.omega_dot_b_radps2.norm() == 0.0);
    }

    #[test]
    fn offset_cg_form_equals_the_cg_form() {
        // The same physical body described about its CG and about a point 0.3 m behind
        // and 0.1 m above it must give the same CG acceleration and angular acceleration.
        let mut about_cg = brick();
        about_cg.inertia_cg_b_kgm2[(0, 2)] = -0.02;
        about_cg.inertia_cg_b_kgm2[(2, 0)] = -0.02;
        let c = Vector3::new(0.3, 0.0, 0.1);
        let about_o = MassProperties {
            cg_b_m: c,
            ..about_cg
        };
        let w = Vector3::new(0.4, -0.2, 0.9);
        let v_g = Vector3::new(10.0, 1.0, -2.0);
        let loads_g = Loads {
            force_b_n: Vector3::new(3.0, -1.0, 2.0),
            moment_b_nm: Vector3::new(0.1, 0.2, -0.3),
        };
        let g = Vector3::new(0.0, 0.0, 9.8);
        let q = Quaternion::from_euler(&EulerAngles {
            roll_rad: 0.2,
            pitch_rad: 0.1,
            yaw_rad: 1.0,
        });
        let s_g = RigidBodyState {
            q_eb: q,
            v_b_mps: v_g,
            omega_b_radps: w,
            ..Default::default()
        };
        let d_g = derivative(&s_g, &about_cg, &loads_g, &g, &Vector3::zeros());
        // Same motion described at O = G - c.
        let v_o = v_g - w.cross(&c);
        let loads_o = Loads {
            force_b_n: loads_g.force_b_n,
            moment_b_nm: loads_g.moment_b_nm + c.cross(&loads_g.force_b_n),
        };
        let s_o = RigidBodyState {
            v_b_mps: v_o,
            ..s_g
        };
        let d_o = derivative(&s_o, &about_o, &loads_o, &g, &Vector3::zeros());
        assert!((d_o.omega_dot_b_radps2 - d_g.omega_dot_b_radps2).norm() < 1e-12);
        // CG velocity derivative (body axes): v̇_G = v̇_O + ω̇ × c.
        let vg_dot = d_o.v_dot_b_mps2 + d_o.omega_dot_b_radps2.cross(&c);
        assert!((vg_dot - d_g.v_dot_b_mps2).norm() < 1e-12);
    }

    #[test]
    fn validation_rejects_unphysical_bodies() {
        let mut b = brick();
        assert_eq!(b.validate(), Ok(()));
        b.mass_kg = -1.0;
        assert_eq!(b.validate(), Err(MassPropertiesError::NonPositiveMass));
        let mut b = brick();
        b.inertia_cg_b_kgm2[(1, 1)] = -0.3;
        assert_eq!(
            b.validate(),
            Err(MassPropertiesError::InertiaNotPositiveDefinite)
        );
        let mut b = brick();
        b.inertia_cg_b_kgm2[(2, 2)] = 1.0;
        assert_eq!(
            b.validate(),
            Err(MassPropertiesError::InertiaTriangleInequality)
        );
        let mut b = brick();
        b.inertia_cg_b_kgm2[(0, 1)] = 0.01;
        assert_eq!(b.validate(), Err(MassPropertiesError::InertiaNotSymmetric));
    }

    #[test]
    fn pack_and_unpack_are_inverse() {
        let s = RigidBodyState {
            pos_e_m: Vector3::new(1.0, 2.0, 3.0),
            q_eb: Quaternion::new(0.5, 0.5, -0.5, 0.5),
            v_b_mps: Vector3::new(4.0, 5.0, 6.0),
            omega_b_radps: Vector3::new(7.0, 8.0, 9.0),
        };
        assert_eq!(RigidBodyState::from_vector(&s.to_vector()), s);
    }
}
