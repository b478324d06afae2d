//! Multibody coupling of tilting, spinning rotors with the airframe (METHODS §1.1, after
//! Su et al. 2022 [S 7, 14–32]).
//!
//! Each rotor assembly (rotor plus the nacelle that tilts with it) has mass `m_i` with its
//! centre at the hub, and inertia `J_i^r` about the hub in its own frame `r` (x_r = thrust
//! and spin axis, axisymmetric about x_r). The assembly tilts by `δ_i` about the body axis
//! `a_i` through the pivot `q_i`; its frame is `C_br(δ) = R(a_i, δ_i) C_br0`, so the hub sits
//! at `p_i = q_i + C_br ℓ_r` for the pylon vector `ℓ_r` (rotor frame). Its angular velocity
//! relative to the airframe is `ω_i^rel = δ̇_i a_i + Ω_i x_r` (Ω: spin rate, rad/s).
//!
//! With `ℓ = C_br ℓ_r` and body-frame time derivatives:
//! - hub velocity and acceleration relative to the airframe:
//!   `ṗ_i = δ̇ a × ℓ`, `p̈_i = δ̈ a × ℓ + δ̇ a × (δ̇ a × ℓ)`;
//! - whole-vehicle mass properties (configuration dependent, [S 20]):
//!   `m = m_B + Σ m_i`, `m c = m_B c_B + Σ m_i p_i`,
//!   `I_O = I_B,O + Σ [J_i + m_i (|p_i|² 1 - p_i p_iᵀ)]`, `J_i = C_br J_i^r C_rb`;
//! - internal linear momentum `Σ m_i ṗ_i` and angular momentum about O
//!   `h = Σ [m_i p_i × ṗ_i + J_i ω_i^rel]`;
//! - the extra loads that the rigid-body equations of [`crate::rigid_body`] need, because
//!   they treat the vehicle as rigid with the current `m, c, I_O`:
//!   `F_int = -Σ m_i (p̈_i + 2 ω × ṗ_i)` (inertial force of tilting rotors, [S 29]) and
//!   `M_int = -(İ_O ω + ḣ + ω × h)` with
//!   `İ_O = Σ [[ω_t×] J_i - J_i [ω_t×] + m_i (2 p_i·ṗ_i 1 - ṗ_i p_iᵀ - p_i ṗ_iᵀ)]`
//!   (`ω_t = δ̇ a`: the rotor frame turns with tilt only) and
//!   `ḣ = Σ [m_i p_i × p̈_i + J̇_i ω_i^rel + J_i (δ̈ a + Ω̇ x_r + Ω (ω_t × x_r))]`.
//!   These are the rotor-acceleration, inertia-rate and gyroscopic moments of [S 30–32];
//!   the `J_i Ω̇ x_r` part is the reaction torque of spin acceleration.
//!
//! With no external load the total linear momentum `m v_O + ω × (m c) + Σ m_i ṗ_i` and the
//! total angular momentum are conserved exactly by these equations; the tests check it.
use crate::rigid_body::{parallel_axis, Loads, MassProperties};
use libm::sincos;
use nalgebra::{Matrix3, Vector3};

/// The fixed geometry and inertia of one tilting rotor assembly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorBody {
    /// Mass of the tilting assembly (rotor, hub, nacelle) \[kg\], centred at the hub.
    pub mass_kg: f64,
    /// Inertia about the hub in the rotor frame (x_r = spin axis) [kg·m²]; axisymmetric
    /// about x_r.
    pub inertia_r_kgm2: Matrix3<f64>,
    /// Tilt pivot, body axes, from the reference point \[m\].
    pub pivot_b_m: Vector3<f64>,
    /// Hub relative to the pivot, rotor frame \[m\] (the pylon).
    pub pylon_r_m: Vector3<f64>,
    /// Unit tilt axis, body axes (body y for a conventional tilt-rotor).
    pub tilt_axis_b: Vector3<f64>,
    /// Rotor frame at zero tilt: `C_br0` (columns: x_r, y_r, z_r in body axes).
    pub c_br0: Matrix3<f64>,
}

/// The motion of one rotor at an instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorMotion {
    /// Tilt angle \[rad\].
    pub tilt_rad: f64,
    /// Tilt rate [rad/s].
    pub tilt_rate_radps: f64,
    /// Tilt acceleration [rad/s²].
    pub tilt_accel_radps2: f64,
    /// Spin rate about x_r [rad/s] (signed: positive is right-handed about x_r).
    pub spin_radps: f64,
    /// Spin acceleration [rad/s²].
    pub spin_accel_radps2: f64,
}

/// Rotation by `angle` about the unit axis `a` (Rodrigues):
/// `R = cos θ 1 + sin θ [a×] + (1 − cos θ) a aᵀ`.
#[inline(always)]
pub fn axis_rotation(a: &Vector3<f64>, angle_rad: f64) -> Matrix3<f64> {
    let (s, c) = sincos_near_quadrant(angle_rad);
    let k = 1.0 - c;
    let (x, y, z) = (a.x, a.y, a.z);
    let (kxy, kxz, kyz) = (k * x * y, k * x * z, k * y * z);
    let (sx, sy, sz) = (s * x, s * y, s * z);
    Matrix3::new(
        c + k * x * x,
        kxy - sz,
        kxz + sy,
        kxy + sz,
        c + k * y * y,
        kyz - sx,
        kxz - sy,
        kyz + sx,
        c + k * z * z,
    )
}

/// `(sin θ, cos θ)`, evaluated about π/2 for tilts near hover so the argument stays in the
/// range where libm needs no argument reduction (`sin θ = cos(θ − π/2)`,
/// `cos θ = −sin(θ − π/2)`).
#[inline]
fn sincos_near_quadrant(angle_rad: f64) -> (f64, f64) {
    use core::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    if angle_rad > FRAC_PI_4 && angle_rad < 3.0 * FRAC_PI_4 {
        let (s, c) = sincos(angle_rad - FRAC_PI_2);
        (c, -s)
    } else {
        sincos(angle_rad)
    }
}

/// Bit pattern of the 3 × 3 identity, column-major.
const IDENTITY_BITS: [u64; 9] = {
    let (one, zero) = (0x3ff0_0000_0000_0000, 0);
    [one, zero, zero, zero, one, zero, zero, zero, one]
};

/// True when `m` is bit for bit the identity (a `-0.0` entry reads as not the identity,
/// which only costs the general product). Compares the bits without branches.
#[inline(always)]
fn is_identity(m: &Matrix3<f64>) -> bool {
    let mut diff = 0;
    for (x, b) in m.as_slice().iter().zip(IDENTITY_BITS) {
        diff |= x.to_bits() ^ b;
    }
    diff == 0
}

/// True when `j` is `diag(J_s, J_t, J_t)` (axisymmetric about x): its off-diagonal
/// entries are `+0.0` bit for bit (any other zero only costs the general product) and
/// its last two diagonal entries are equal.
#[inline(always)]
fn is_axisymmetric(j: &Matrix3<f64>) -> bool {
    let mut off = 0;
    for (k, x) in j.as_slice().iter().enumerate() {
        if k % 4 != 0 {
            off |= x.to_bits();
        }
    }
    off == 0 && j[(1, 1)] == j[(2, 2)]
}

/// `(C J Cᵀ, C J Cᵀ x)` with `x` the first column of C (the spin axis). For an inertia
/// that is axisymmetric about the rotor's x axis these are `J_t 1 + (J_s − J_t) x xᵀ` and
/// `J_s x`.
#[inline(always)]
fn rotate_inertia(c: &Matrix3<f64>, j: &Matrix3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let (x, y, z) = (c[(0, 0)], c[(1, 0)], c[(2, 0)]);
    if is_axisymmetric(j) {
        let (js, jt) = (j[(0, 0)], j[(1, 1)]);
        let d = js - jt;
        let (xy, xz, yz) = (d * x * y, d * x * z, d * y * z);
        (
            Matrix3::new(
                jt + d * x * x,
                xy,
                xz,
                xy,
                jt + d * y * y,
                yz,
                xz,
                yz,
                jt + d * z * z,
            ),
            Vector3::new(js * x, js * y, js * z),
        )
    } else {
        let jb = c * j * c.transpose();
        let jx = jb * Vector3::new(x, y, z);
        (jb, jx)
    }
}

/// One rotor's geometry at its current tilt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorPose {
    /// Rotor frame to body: `C_br`.
    pub c_br: Matrix3<f64>,
    /// Hub position, body axes \[m\].
    pub hub_b_m: Vector3<f64>,
    /// Hub velocity relative to the airframe [m/s].
    pub hub_rate_b_mps: Vector3<f64>,
    /// Hub acceleration relative to the airframe [m/s²].
    pub hub_accel_b_mps2: Vector3<f64>,
    /// Inertia about the hub, body axes [kg·m²].
    pub inertia_b_kgm2: Matrix3<f64>,
    /// `J_i x_r`: the angular momentum per unit spin rate, body axes [kg·m²]
    /// (`J_s x_r` for an axisymmetric rotor).
    pub spin_inertia_b_kgm2: Vector3<f64>,
}

impl RotorBody {
    /// The pose at a given motion.
    #[inline(always)]
    pub fn pose(&self, m: &RotorMotion) -> RotorPose {
        let r = axis_rotation(&self.tilt_axis_b, m.tilt_rad);
        let c_br = if is_identity(&self.c_br0) {
            r
        } else {
            r * self.c_br0
        };
        let l = c_br * self.pylon_r_m;
        let (rate, accel) = if m.tilt_rate_radps == 0.0 && m.tilt_accel_radps2 == 0.0 {
            (Vector3::zeros(), Vector3::zeros())
        } else {
            let wt = self.tilt_axis_b * m.tilt_rate_radps;
            let at = self.tilt_axis_b * m.tilt_accel_radps2;
            (wt.cross(&l), at.cross(&l) + wt.cross(&wt.cross(&l)))
        };
        let (inertia_b, spin_inertia_b) = rotate_inertia(&c_br, &self.inertia_r_kgm2);
        RotorPose {
            c_br,
            hub_b_m: self.pivot_b_m + l,
            hub_rate_b_mps: rate,
            hub_accel_b_mps2: accel,
            inertia_b_kgm2: inertia_b,
            spin_inertia_b_kgm2: spin_inertia_b,
        }
    }
}

/// Whole-vehicle mass properties and the internal-motion loads (see the module header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledBody {
    /// Mass properties of the whole vehicle at this configuration.
    pub mass: MassProperties,
    /// Whole-vehicle inertia about the reference point, body axes [kg·m²]
    /// (`mass.inertia_ref_b()`, as summed).
    pub inertia_ref_b_kgm2: Matrix3<f64>,
    /// The internal-motion loads `F_int`, `M_int` to add to the external loads.
    pub internal_loads: Loads,
    /// Internal linear momentum `Σ m_i ṗ_i`, body axes [kg·m/s].
    pub internal_momentum_b: Vector3<f64>,
    /// Internal angular momentum about the reference point `h`, body axes [kg·m²/s].
    pub internal_angular_momentum_b: Vector3<f64>,
}

/// Combines the airframe with its rotors at their current motion.
///
/// `airframe` holds the mass properties of everything that does not tilt; `omega_b` is the
/// body rate relative to inertial space. `poses[i]` must be `rotors[i].pose(&motions[i])`.
pub fn couple(
    airframe: &MassProperties,
    rotors: &[RotorBody],
    motions: &[RotorMotion],
    poses: &[RotorPose],
    omega_b_radps: &Vector3<f64>,
) -> CoupledBody {
    couple_each(
        airframe,
        rotors
            .iter()
            .zip(motions)
            .zip(poses)
            .map(|((r, m), p)| (r, m, p)),
        omega_b_radps,
    )
}

/// [`couple`] over `(body, motion, pose)` triples from any source (no copies of the
/// rotor parameters).
#[inline]
pub fn couple_each<'a>(
    airframe: &MassProperties,
    rotors: impl Iterator<Item = (&'a RotorBody, &'a RotorMotion, &'a RotorPose)>,
    omega_b_radps: &Vector3<f64>,
) -> CoupledBody {
    let mut c = Coupler::new(airframe, omega_b_radps);
    for (rb, mo, ps) in rotors {
        c.add(rb, mo, ps);
    }
    c.finish()
}

/// The mass sums of [`Coupler`]: the total mass, its first moment `Σ m p` and the inertia
/// about the body origin, airframe and rotors at their poses. They depend on the poses
/// alone, so a caller whose poses did not change can keep them ([`Coupler::with_mass`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassSums {
    m: f64,
    mc: Vector3<f64>,
    i_o: Matrix3<f64>,
}

impl MassSums {
    /// The airframe alone.
    #[inline]
    pub fn airframe(airframe: &MassProperties) -> Self {
        Self {
            m: airframe.mass_kg,
            mc: airframe.cg_b_m * airframe.mass_kg,
            i_o: airframe.inertia_ref_b(),
        }
    }

    /// Adds one rotor assembly at its pose `ps`.
    #[inline(always)]
    pub fn add(&mut self, rb: &RotorBody, ps: &RotorPose) {
        let mi = rb.mass_kg;
        let p = ps.hub_b_m;
        self.m += mi;
        self.mc += p * mi;
        self.i_o += ps.inertia_b_kgm2 + parallel_axis(&p, mi);
    }
}

/// The sums behind [`couple`], built one rotor at a time (so a caller can add each rotor
/// while it evaluates that rotor's other loads).
#[derive(Clone, Copy, Debug)]
pub struct Coupler {
    w: Vector3<f64>,
    mass: MassSums,
    i_o_dot: Matrix3<f64>,
    f_int: Vector3<f64>,
    h: Vector3<f64>,
    h_dot: Vector3<f64>,
    p_int: Vector3<f64>,
}

impl Coupler {
    /// Starts from the airframe alone, at body rate `omega_b_radps` (inertial).
    #[inline]
    pub fn new(airframe: &MassProperties, omega_b_radps: &Vector3<f64>) -> Self {
        Self::with_mass(MassSums::airframe(airframe), omega_b_radps)
    }

    /// Starts from mass sums already complete (every rotor added to them): rotors are then
    /// added with [`Self::add_motion`].
    #[inline]
    pub fn with_mass(mass: MassSums, omega_b_radps: &Vector3<f64>) -> Self {
        Self {
            w: *omega_b_radps,
            mass,
            i_o_dot: Matrix3::zeros(),
            f_int: Vector3::zeros(),
            h: Vector3::zeros(),
            h_dot: Vector3::zeros(),
            p_int: Vector3::zeros(),
        }
    }

    /// Adds one rotor at its motion; `ps` must be `rb.pose(mo)`.
    ///
    /// `J ω_rel = J ω_t + (J x_r) Ω`, so a rotor whose tilt is still adds only its spin
    /// terms `(J x_r) Ω` and `(J x_r) Ω̇`.
    #[inline(always)]
    pub fn add(&mut self, rb: &RotorBody, mo: &RotorMotion, ps: &RotorPose) {
        self.mass.add(rb, ps);
        self.add_motion(rb, mo, ps);
    }

    /// The mass sums so far.
    #[inline]
    pub fn mass(&self) -> MassSums {
        self.mass
    }

    /// Adds one rotor's motion terms (spin and tilt momenta, internal loads) but not its
    /// mass (for a coupler started [`Self::with_mass`]).
    #[inline(always)]
    pub fn add_motion(&mut self, rb: &RotorBody, mo: &RotorMotion, ps: &RotorPose) {
        let mi = rb.mass_kg;
        let p = ps.hub_b_m;
        let jx = ps.spin_inertia_b_kgm2;

        self.h += jx * mo.spin_radps;
        self.h_dot += jx * mo.spin_accel_radps2;
        // Terms of a tilting assembly (all zero while the tilt is still).
        if mo.tilt_rate_radps != 0.0 || mo.tilt_accel_radps2 != 0.0 {
            let w = self.w;
            let pd = ps.hub_rate_b_mps;
            let pdd = ps.hub_accel_b_mps2;
            let j = ps.inertia_b_kgm2;
            let x_r = ps.c_br.column(0).into_owned();
            let wt = rb.tilt_axis_b * mo.tilt_rate_radps;
            let w_rel = wt + x_r * mo.spin_radps;
            let wtx = wt.cross_matrix();
            let j_dot = wtx * j - j * wtx;
            self.i_o_dot += j_dot
                + (Matrix3::identity() * (2.0 * p.dot(&pd))
                    - pd * p.transpose()
                    - p * pd.transpose())
                    * mi;
            self.f_int -= (pdd + 2.0 * w.cross(&pd)) * mi;
            self.p_int += pd * mi;
            self.h += p.cross(&pd) * mi + j * wt;
            let w_rel_dot_tilt =
                rb.tilt_axis_b * mo.tilt_accel_radps2 + wt.cross(&x_r) * mo.spin_radps;
            self.h_dot += p.cross(&pdd) * mi + j_dot * w_rel + j * w_rel_dot_tilt;
        }
    }

    /// The whole-vehicle mass properties and internal loads.
    #[inline]
    pub fn finish(self) -> CoupledBody {
        let m = self.mass.m;
        let c = if m > 0.0 {
            self.mass.mc / m
        } else {
            Vector3::zeros()
        };
        // Back to inertia about the CG for MassProperties (it adds the parallel axes again).
        let i_cg = self.mass.i_o - parallel_axis(&c, m);
        let m_int = -(self.i_o_dot * self.w + self.h_dot + self.w.cross(&self.h));
        CoupledBody {
            mass: MassProperties {
                mass_kg: m,
                cg_b_m: c,
                inertia_cg_b_kgm2: i_cg,
            },
            inertia_ref_b_kgm2: self.mass.i_o,
            internal_loads: Loads {
                force_b_n: self.f_int,
                moment_b_nm: m_int,
            },
            internal_momentum_b: self.p_int,
            internal_angular_momentum_b: self.h,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shifted_sine_and_cosine_equal_libm() {
        for k in -400..=400 {
            let x = k as f64 * 0.01;
            let (s, c) = sincos_near_quadrant(x);
            assert!(
                (s - libm::sin(x)).abs() < 4e-16 && (c - libm::cos(x)).abs() < 4e-16,
                "{x}"
            );
        }
    }

    #[test]
    fn tilting_the_assembly_turns_thrust_from_forward_to_up() {
        let rb = RotorBody {
            mass_kg: 1.0,
            inertia_r_kgm2: Matrix3::identity(),
            pivot_b_m: Vector3::zeros(),
            pylon_r_m: Vector3::new(0.5, 0.0, 0.0),
            tilt_axis_b: Vector3::y(),
            c_br0: Matrix3::identity(),
        };
        let at = |deg: f64| {
            rb.pose(&RotorMotion {
                tilt_rad: deg.to_radians(),
                ..Default::default()
            })
        };
        let x0 = at(0.0).c_br.column(0).into_owned();
        let x90 = at(90.0).c_br.column(0).into_owned();
        assert!((x0 - Vector3::x()).norm() < 1e-15);
        assert!(
            (x90 + Vector3::z()).norm() < 1e-15,
            "90° tilt must thrust along -z"
        );
        assert!((at(90.0).hub_b_m - Vector3::new(0.0, 0.0, -0.5)).norm() < 1e-15);
    }

    #[test]
    fn mass_properties_of_a_rigid_configuration_match_the_parallel_axis_sum() {
        let airframe = MassProperties {
            mass_kg: 10.0,
            cg_b_m: Vector3::new(0.1, 0.0, 0.0),
            inertia_cg_b_kgm2: Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 2.5)),
        };
        let rb = RotorBody {
            mass_kg: 2.0,
            inertia_r_kgm2: Matrix3::from_diagonal(&Vector3::new(0.02, 0.01, 0.01)),
            pivot_b_m: Vector3::new(0.5, 1.0, 0.0),
            pylon_r_m: Vector3::zeros(),
            tilt_axis_b: Vector3::y(),
            c_br0: Matrix3::identity(),
        };
        let mo = RotorMotion::default();
        let ps = rb.pose(&mo);
        let cb = couple(&airframe, &[rb], &[mo], &[ps], &Vector3::zeros());
        assert!((cb.mass.mass_kg - 12.0).abs() < 1e-15);
        let c = (Vector3::new(0.1, 0.0, 0.0) * 10.0 + Vector3::new(0.5, 1.0, 0.0) * 2.0) / 12.0;
        assert!((cb.mass.cg_b_m - c).norm() < 1e-15);
        // Izz about the combined CG by hand: airframe 2.5 + 10·d1², rotor 0.01 + 2·d2².
        let d1 = Vector3::new(0.1, 0.0, 0.0) - c;
        let d2 = Vector3::new(0.5, 1.0, 0.0) - c;
        let izz =
            2.5 + 10.0 * (d1.x * d1.x + d1.y * d1.y) + 0.01 + 2.0 * (d2.x * d2.x + d2.y * d2.y);
        assert!((cb.mass.inertia_cg_b_kgm2[(2, 2)] - izz).abs() < 1e-12);
        assert!(cb.internal_loads.force_b_n.norm() == 0.0);
    }

    /// Random rotor assemblies with axisymmetric inertia, evaluated twice: as given (the
    /// axisymmetric and identity shortcuts of `pose` and `Coupler::add`) and with the same
    /// matrices written so that the shortcuts do not apply (inertia turned about the spin
    /// axis, which leaves it unchanged up to rounding; `C_br0 = R C_br0'` with a `-0.0`
    /// entry), so the general products run. Both must agree to rounding, and the internal
    /// loads must match finite differences of the momenta along the motion (module header:
    /// `F_int = -Σ m_i (p̈_i + 2 ω × ṗ_i)`, `M_int = -(İ_O ω + ḣ + ω × h)`).
    #[test]
    fn shortcuts_agree_with_the_general_products_and_with_finite_differences() {
        use crate::quaternion::Quaternion;
        let mut rng = crate::random::Pcg32::new(17, 3);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
        let airframe = MassProperties {
            mass_kg: 12.0,
            cg_b_m: Vector3::new(0.05, -0.01, 0.02),
            inertia_cg_b_kgm2: Matrix3::new(1.1, 0.02, -0.05, 0.02, 1.6, 0.01, -0.05, 0.01, 2.3),
        };
        let mut worst: f64 = 0.0;
        for case in 0..200 {
            let unit = |v: Vector3<f64>| v / v.norm();
            let axis = unit(Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)));
            let (js, jt) = (u(0.001, 0.02), u(0.001, 0.02));
            let c0 = if case % 2 == 0 {
                Matrix3::identity()
            } else {
                Quaternion::from_axis_angle(
                    &unit(Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0))),
                    u(-3.0, 3.0),
                )
                .to_dcm()
            };
            let rb = RotorBody {
                mass_kg: u(0.2, 3.0),
                inertia_r_kgm2: Matrix3::from_diagonal(&Vector3::new(js, jt, jt)),
                pivot_b_m: Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-0.3, 0.3)),
                pylon_r_m: Vector3::new(u(-0.3, 0.3), u(-0.1, 0.1), u(-0.1, 0.1)),
                tilt_axis_b: axis,
                c_br0: c0,
            };
            let spin = Quaternion::from_axis_angle(&Vector3::x(), u(-3.0, 3.0)).to_dcm();
            let mut c0_general = c0;
            if c0_general[(1, 0)] == 0.0 {
                c0_general[(1, 0)] = -0.0;
            }
            let general = RotorBody {
                inertia_r_kgm2: spin * rb.inertia_r_kgm2 * spin.transpose(),
                c_br0: c0_general,
                ..rb
            };
            let still = case % 3 == 0;
            let mo = RotorMotion {
                tilt_rad: u(-0.5, 2.0),
                tilt_rate_radps: if still { 0.0 } else { u(-1.0, 1.0) },
                tilt_accel_radps2: if still { 0.0 } else { u(-3.0, 3.0) },
                spin_radps: u(-700.0, 700.0),
                spin_accel_radps2: u(-300.0, 300.0),
            };
            let w = Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0));
            let at =
                |b: &RotorBody, m: &RotorMotion| couple(&airframe, &[*b], &[*m], &[b.pose(m)], &w);
            let (a, g) = (at(&rb, &mo), at(&general, &mo));
            let rel = |x: Vector3<f64>, y: Vector3<f64>| {
                (x - y).norm() / x.norm().max(y.norm()).max(1e-300)
            };
            worst = worst
                .max(rel(
                    a.internal_angular_momentum_b,
                    g.internal_angular_momentum_b,
                ))
                .max(rel(
                    a.internal_loads.moment_b_nm,
                    g.internal_loads.moment_b_nm,
                ))
                .max(rel(a.internal_loads.force_b_n, g.internal_loads.force_b_n))
                .max(
                    (a.mass.inertia_cg_b_kgm2 - g.mass.inertia_cg_b_kgm2).norm()
                        / a.mass.inertia_cg_b_kgm2.norm(),
                );
            // Finite differences of h and I_O along the motion, in body axes.
            let eps = 1e-5;
            let shifted = |t: f64| RotorMotion {
                tilt_rad: mo.tilt_rad + mo.tilt_rate_radps * t + 0.5 * mo.tilt_accel_radps2 * t * t,
                tilt_rate_radps: mo.tilt_rate_radps + mo.tilt_accel_radps2 * t,
                spin_radps: mo.spin_radps + mo.spin_accel_radps2 * t,
                ..mo
            };
            let (ap, am) = (at(&general, &shifted(eps)), at(&general, &shifted(-eps)));
            let h_dot =
                (ap.internal_angular_momentum_b - am.internal_angular_momentum_b) / (2.0 * eps);
            let i_o = |c: &CoupledBody| c.mass.inertia_ref_b();
            let i_o_dot = (i_o(&ap) - i_o(&am)) / (2.0 * eps);
            let h = g.internal_angular_momentum_b;
            let m_expected = -(i_o_dot * w + h_dot + w.cross(&h));
            let scale = m_expected.norm().max(1e-3);
            assert!(
                (g.internal_loads.moment_b_nm - m_expected).norm() < 1e-6 * scale,
                "case {case}: {} vs {}",
                g.internal_loads.moment_b_nm,
                m_expected
            );
        }
        assert!(
            worst < 1e-12,
            "shortcuts and general products differ by {worst:e}"
        );
    }
}
