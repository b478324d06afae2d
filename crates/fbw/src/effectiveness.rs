//! The on-board control-effectiveness model: forces and moments of the propellers and
//! surfaces at the current operating point, and their derivatives in every actuator
//! (METHODS §3.1–3.2 [B 4.1, 5.1–5.5], generalized to any tilt axis).
//!
//! # Actuators and virtual controls
//! Actuator vector `u` ([`ACTUATORS`] long): rotor speeds n_i \[rev/s\] at
//! `0..MAX_ENGINES`, tilts δ_i \[rad\] at [`TILT_OFFSET`]`..`, surface deflections
//! \[rad\] at [`SURFACE_OFFSET`]`..`; unused slots have zero columns. Virtual controls
//! `v` ([`VIRTUAL_CONTROLS`]): moment about the CG (L, M, N) \[N·m\] and the body force
//! components X, Z \[N\], body axes.
//!
//! # Engines
//! Engine i tilts by δ about the unit axis `a_i` through its pivot `p_i`; at δ = 0 its
//! thrust axis is `x0_i` and its hub sits at `p_i + l0_i`. With `R(δ)` the rotation about
//! `a_i`, `x = R x0`, hub `h = p + R l0`, and `∂(R w)/∂δ = a × (R w)`. The air arrives
//! at every hub with the airspeed V from the direction of the angle of attack α
//! (side-slip and the body rates left out): `v_air = −V ê`, `ê = (cos α, 0, sin α)`.
//! Its component against the thrust axis is the axial inflow `v_ax = V (x · ê)`, the
//! rest the edgewise flow `v_e = v_air + v_ax x` in the disc plane. The propeller
//! coefficients are quadratics in the advance ratio `J = v_ax / (n D)`:
//!
//! ```text
//! T = ρ D⁴ n² c_T(J),   Q = ρ D⁵ n² c_P(J) / (2π)
//! ∂T/∂n = ρ D⁴ n (2 c_T − J c_T'),   ∂T/∂v_ax = ρ D³ n c_T'          (Q alike, D⁵/2π)
//! ∂v_ax/∂δ = V ((a × x) · ê),   ∂v_e/∂δ = V ((ê · (a × x)) x + (ê · x) (a × x))
//! ```
//! In the edgewise flow the plant's propeller (`fdm_core::propeller`, [B 3.20–3.21])
//! makes an H-force along `v_e` and moves its thrust point towards the advancing blade,
//! which below the cap `k μ < 1` is the hub moment
//! `d × T x = s k T v_e / (2π n)` (the offset `d = s (k / (2π n)) x × v_e`):
//!
//! ```text
//! H = h₀ n v_e,  h₀ = c_H ρ D³ / π          M_off = s k ρ D⁴ n c_T(J) v_e / (2π)
//! F = T x + H,   M = (h − c) × F − s Q x + M_off          (s = +1 clockwise seen along x)
//! ∂F/∂n = T_n x + h₀ v_e,   ∂F/∂δ = T_v (∂v_ax/∂δ) x + T (a × x) + h₀ n ∂v_e/∂δ
//! ∂M/∂n = (h − c) × ∂F/∂n − s Q_n x + s k ρ D⁴ (c_T − J c_T') v_e / (2π)
//! ∂M/∂δ = (a × (h − p)) × F + (h − c) × ∂F/∂δ − s (Q_v (∂v_ax/∂δ) x + Q (a × x))
//!         + s k ρ D⁴ n (c_T' (∂v_ax/∂δ) / (n D) v_e + c_T ∂v_e/∂δ) / (2π)
//! ```
//! with `c` the CG. J is clamped to the range the coefficients were fitted on, and n to
//! at least [`MIN_SPEED_FOR_ADVANCE_RATIO_REVPS`] inside J. Beyond the cap
//! (`k |v_e| ≥ π n D`) the offset moment and its derivatives are scaled by
//! `π n D / (k |v_e|)`, so the offset stays at most half a diameter as in the plant.
//!
//! # Surfaces
//! `M_j = q̂ S (b c_l,j, c̄ c_m,j, b c_n,j) δ_j`, `Z_j = −q̂ S c_L,j δ_j` [B 4.1] with the
//! dynamic pressure `q̂ = ½ ρ max(V_m² − R, 0) · w(V_m)` corrected for the pitot noise
//! variance R [B 4.4] and faded by `w` from 0 below the minimum usable airspeed to 1 a
//! fade width above it [B 4.5] (the caller computes `w`,
//! [`crate::allocation::minimum_surface_airspeed_mps`]); surfaces with zero effectiveness
//! are then held at their preferred position by the allocator's secondary objective.
use crate::math::Real;
use nalgebra::{SMatrix, SVector, Vector3};

/// Most engines the FBW handles.
pub const MAX_ENGINES: usize = 8;
/// Most control surfaces the FBW handles.
pub const MAX_SURFACES: usize = 8;
/// Offset of the tilts in the actuator vector.
pub const TILT_OFFSET: usize = MAX_ENGINES;
/// Offset of the surfaces in the actuator vector.
pub const SURFACE_OFFSET: usize = 2 * MAX_ENGINES;
/// Length of the actuator vector.
pub const ACTUATORS: usize = 2 * MAX_ENGINES + MAX_SURFACES;
/// Virtual controls: L, M, N, X, Z.
pub const VIRTUAL_CONTROLS: usize = 5;
/// Smallest speed used to form the advance ratio \[rev/s\].
pub const MIN_SPEED_FOR_ADVANCE_RATIO_REVPS: Real = 1.0;

/// Effectiveness matrix `∂v/∂u`.
pub type Effectiveness = SMatrix<Real, VIRTUAL_CONTROLS, ACTUATORS>;
/// Virtual-control vector (L, M, N, X, Z).
pub type VirtualControls = SVector<Real, VIRTUAL_CONTROLS>;
/// Actuator vector.
pub type ActuatorVector = SVector<Real, ACTUATORS>;

/// One engine of the on-board model (module header).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EngineModel {
    /// Tilt pivot, body axes \[m\].
    pub pivot_b_m: Vector3<Real>,
    /// Hub from the pivot at zero tilt, body axes \[m\].
    pub pylon_b_m: Vector3<Real>,
    /// Unit tilt axis, body axes.
    pub tilt_axis_b: Vector3<Real>,
    /// Unit thrust axis at zero tilt, body axes.
    pub thrust_axis_b: Vector3<Real>,
    /// Diameter \[m\].
    pub diameter_m: Real,
    /// `c_T(J) = c₀ + c₁ J + c₂ J²`.
    pub thrust_coefficients: [Real; 3],
    /// `c_P(J) = c₀ + c₁ J + c₂ J²`.
    pub power_coefficients: [Real; 3],
    /// Largest advance ratio of the fit.
    pub advance_ratio_max: Real,
    /// Spin sign s (+1 clockwise seen along the thrust axis).
    pub spin_sign: Real,
    /// Speed limits \[rev/s\].
    pub speed_min_revps: Real,
    /// Speed limits \[rev/s\].
    pub speed_max_revps: Real,
    /// Speed-command rate limit \[rev/s²\] (+∞: none).
    pub speed_rate_revps2: Real,
    /// Tilt limits \[rad\].
    pub tilt_min_rad: Real,
    /// Tilt limits \[rad\].
    pub tilt_max_rad: Real,
    /// Tilt rate limit \[rad/s\].
    pub tilt_rate_radps: Real,
    /// Thrust-point offset gain k of the edgewise flow (0: none; module header).
    pub thrust_offset_gain: Real,
    /// H-force coefficient c_H of the edgewise flow (0: none; module header).
    pub h_force_coefficient: Real,
}

/// One surface of the on-board model (module header).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceModel {
    /// `(c_l, c_m, c_n)` per radian.
    pub moment_coefficients_per_rad: Vector3<Real>,
    /// `c_L` per radian.
    pub lift_per_rad: Real,
    /// Deflection limits \[rad\].
    pub min_rad: Real,
    /// Deflection limits \[rad\].
    pub max_rad: Real,
    /// Rate limit \[rad/s\].
    pub rate_radps: Real,
}

/// The vehicle as the FBW knows it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VehicleModel {
    /// Engines; the first `engine_count` are used.
    pub engines: [EngineModel; MAX_ENGINES],
    /// Number of engines.
    pub engine_count: usize,
    /// Surfaces; the first `surface_count` are used.
    pub surfaces: [SurfaceModel; MAX_SURFACES],
    /// Number of surfaces.
    pub surface_count: usize,
    /// CG, body axes \[m\].
    pub cg_b_m: Vector3<Real>,
    /// Wing reference area \[m²\].
    pub reference_area_m2: Real,
    /// Span \[m\].
    pub span_m: Real,
    /// Mean chord \[m\].
    pub chord_m: Real,
    /// Air density assumed \[kg/m³\].
    pub density_kgpm3: Real,
}

/// The operating point of [`VehicleModel::evaluate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Actuator positions (rotor speeds, tilts, surfaces).
    pub actuators: ActuatorVector,
    /// Airspeed the propellers see \[m/s\] (≥ 0).
    pub airspeed_mps: Real,
    /// Angle of attack of that air \[rad\] (0 when unknown).
    pub alpha_rad: Real,
    /// Corrected and faded surface dynamic pressure `q̂` \[Pa\].
    pub surface_dynamic_pressure_pa: Real,
}

fn quadratic(c: &[Real; 3], j: Real) -> (Real, Real) {
    (c[0] + (c[1] + c[2] * j) * j, c[1] + 2.0 * c[2] * j)
}

/// `R(a, δ) w` by Rodrigues' formula, with `(s, c) = (sin δ, cos δ)`.
fn rotate(a: &Vector3<Real>, (s, c): (Real, Real), w: &Vector3<Real>) -> Vector3<Real> {
    w * c + a.cross(w) * s + a * (a.dot(w) * (1.0 - c))
}

impl VehicleModel {
    /// The virtual controls at `op`, with the effectiveness `∂v/∂u` written into `b`
    /// (module header). Non-finite operating values give non-finite columns, which the
    /// allocator excludes.
    pub fn evaluate(&self, op: &OperatingPoint, b: &mut Effectiveness) -> VirtualControls {
        // Zero columns for the unused slots; every used one is written below.
        let engines = self.engine_count.min(MAX_ENGINES);
        let surfaces = self.surface_count.min(MAX_SURFACES);
        for i in engines..MAX_ENGINES {
            b.set_column(i, &VirtualControls::zeros());
            b.set_column(TILT_OFFSET + i, &VirtualControls::zeros());
        }
        for j in surfaces..MAX_SURFACES {
            b.set_column(SURFACE_OFFSET + j, &VirtualControls::zeros());
        }
        let mut v = VirtualControls::zeros();
        let rho = self.density_kgpm3;
        let airspeed = op.airspeed_mps.max(0.0);
        let (sin_a, cos_a) = crate::math::sincos(op.alpha_rad);
        let e_air = Vector3::new(cos_a, 0.0, sin_a);
        for (i, e) in self.engines.iter().enumerate().take(engines) {
            let n = op.actuators[i].max(0.0);
            let tilt = op.actuators[TILT_OFFSET + i];
            let sin_cos = crate::math::sincos(tilt);
            let x = rotate(&e.tilt_axis_b, sin_cos, &e.thrust_axis_b);
            let dx = e.tilt_axis_b.cross(&x);
            let l = rotate(&e.tilt_axis_b, sin_cos, &e.pylon_b_m);
            let dl = e.tilt_axis_b.cross(&l);
            let arm = e.pivot_b_m + l - self.cg_b_m;
            let d = e.diameter_m;
            let (x_e, dx_e) = (x.dot(&e_air), dx.dot(&e_air));
            let v_ax = airspeed * x_e;
            let dv_ax = airspeed * dx_e;
            let v_edge = (x * x_e - e_air) * airspeed;
            let dv_edge = (x * dx_e + dx * x_e) * airspeed;
            let n_j = n.max(MIN_SPEED_FOR_ADVANCE_RATIO_REVPS);
            let j_raw = v_ax / (n_j * d);
            let j = j_raw.max(0.0).min(e.advance_ratio_max);
            let in_range = j == j_raw;
            let (ct, dct) = quadratic(&e.thrust_coefficients, j);
            let (cp, dcp) = quadratic(&e.power_coefficients, j);
            let (dct, dcp) = if in_range { (dct, dcp) } else { (0.0, 0.0) };
            let d4 = rho * d * d * d * d;
            let d5 = d4 * d / (2.0 * crate::math::consts::PI);
            let thrust = d4 * n * n * ct;
            let torque = d5 * n * n * cp;
            let (thrust_n, thrust_v, torque_n, torque_v) = if n >= MIN_SPEED_FOR_ADVANCE_RATIO_REVPS
            {
                (
                    d4 * n * (2.0 * ct - j * dct),
                    d4 * n * dct / d,
                    d5 * n * (2.0 * cp - j * dcp),
                    d5 * n * dcp / d,
                )
            } else {
                (2.0 * d4 * n * ct, 0.0, 2.0 * d5 * n * cp, 0.0)
            };
            let s = e.spin_sign;
            // Edgewise loads (module header): H-force and thrust-offset moment.
            let h0 = e.h_force_coefficient * rho * d * d * d / crate::math::consts::PI;
            let k = e.thrust_offset_gain;
            let v_tip = crate::math::consts::PI * n * d;
            let k_edge = k * crate::math::sqrt(v_edge.dot(&v_edge));
            let cap = if k_edge > v_tip { v_tip / k_edge } else { 1.0 };
            let g_off = s * k * cap * d4 / (2.0 * crate::math::consts::PI);
            let offset = v_edge * (g_off * n * ct);
            let offset_n = if n >= MIN_SPEED_FOR_ADVANCE_RATIO_REVPS {
                v_edge * (g_off * (ct - j * dct))
            } else {
                v_edge * (g_off * ct)
            };
            let offset_d = (v_edge * (dct * dv_ax / (n_j * d)) + dv_edge * ct) * (g_off * n);
            let force = x * thrust + v_edge * (h0 * n);
            let moment = arm.cross(&force) - x * (s * torque) + offset;
            let force_n = x * thrust_n + v_edge * h0;
            let moment_n = arm.cross(&force_n) - x * (s * torque_n) + offset_n;
            let force_d = x * (thrust_v * dv_ax) + dx * thrust + dv_edge * (h0 * n);
            let moment_d = dl.cross(&force) + arm.cross(&force_d)
                - (x * (torque_v * dv_ax) + dx * torque) * s
                + offset_d;
            v += stack(&moment, &force);
            b.set_column(i, &stack(&moment_n, &force_n));
            b.set_column(TILT_OFFSET + i, &stack(&moment_d, &force_d));
        }
        let q = op.surface_dynamic_pressure_pa;
        let qs = q * self.reference_area_m2;
        for (j, sf) in self.surfaces.iter().enumerate().take(surfaces) {
            let c = &sf.moment_coefficients_per_rad;
            let column = VirtualControls::new(
                qs * self.span_m * c[0],
                qs * self.chord_m * c[1],
                qs * self.span_m * c[2],
                0.0,
                -qs * sf.lift_per_rad,
            );
            let delta = op.actuators[SURFACE_OFFSET + j];
            v += column * delta;
            b.set_column(SURFACE_OFFSET + j, &column);
        }
        v
    }
}

fn stack(moment: &Vector3<Real>, force: &Vector3<Real>) -> VirtualControls {
    VirtualControls::new(moment[0], moment[1], moment[2], force[0], force[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn engine() -> EngineModel {
        EngineModel {
            pivot_b_m: Vector3::new(0.5, -0.4, -0.05),
            pylon_b_m: Vector3::new(0.12, 0.0, 0.0),
            tilt_axis_b: Vector3::new(0.0, 1.0, 0.0),
            thrust_axis_b: Vector3::new(1.0, 0.0, 0.0),
            diameter_m: 0.5,
            thrust_coefficients: [0.1, -0.17, 0.01],
            power_coefficients: [0.045, 0.0, -0.11],
            advance_ratio_max: 0.7,
            spin_sign: 1.0,
            speed_min_revps: 5.0,
            speed_max_revps: 100.0,
            speed_rate_revps2: Real::INFINITY,
            tilt_min_rad: -0.1,
            tilt_max_rad: 1.7,
            tilt_rate_radps: 0.5,
            thrust_offset_gain: 1.0,
            h_force_coefficient: 0.01,
        }
    }

    fn model() -> VehicleModel {
        let mut m = VehicleModel {
            engines: [engine(); MAX_ENGINES],
            engine_count: 2,
            surfaces: [SurfaceModel {
                moment_coefficients_per_rad: Vector3::new(0.14, -0.02, -0.01),
                lift_per_rad: 0.3,
                min_rad: -0.4,
                max_rad: 0.4,
                rate_radps: 7.0,
            }; MAX_SURFACES],
            surface_count: 1,
            cg_b_m: Vector3::new(0.01, 0.0, 0.02),
            reference_area_m2: 1.4,
            span_m: 3.8,
            chord_m: 0.38,
            density_kgpm3: 1.225,
        };
        m.engines[1].pivot_b_m = Vector3::new(-1.1, 0.4, -0.05);
        m.engines[1].tilt_axis_b = Vector3::new(0.1, 0.99, 0.0).normalize();
        m.engines[1].spin_sign = -1.0;
        m
    }

    #[test]
    fn derivatives_match_central_differences() {
        let m = model();
        let mut u = ActuatorVector::zeros();
        u[0] = 70.0;
        u[1] = 55.0;
        u[TILT_OFFSET] = 0.9;
        u[TILT_OFFSET + 1] = 0.4;
        u[SURFACE_OFFSET] = 0.05;
        let op = OperatingPoint {
            actuators: u,
            airspeed_mps: 12.0,
            alpha_rad: 0.15,
            surface_dynamic_pressure_pa: 80.0,
        };
        let mut b = Effectiveness::zeros();
        let v0 = m.evaluate(&op, &mut b);
        let mut scratch = Effectiveness::zeros();
        // Single precision: a larger step against the rounding of the differences, and
        // its truncation (3.7e-4 on a column of about 10 seen; 1e-5 relative fails).
        let (step, bound): (Real, Real) = if cfg!(feature = "f32") {
            (3e-3, 1e-4)
        } else {
            (1e-5, 1e-6)
        };
        for k in [0, 1, TILT_OFFSET, TILT_OFFSET + 1, SURFACE_OFFSET] {
            let h = step * (1.0 + u[k].abs());
            let mut plus = op;
            plus.actuators[k] += h;
            let mut minus = op;
            minus.actuators[k] -= h;
            let fd =
                (m.evaluate(&plus, &mut scratch) - m.evaluate(&minus, &mut scratch)) / (2.0 * h);
            for r in 0..VIRTUAL_CONTROLS {
                let scale = 1.0 + b.column(k).abs().max();
                assert!(
                    (fd[r] - b[(r, k)]).abs() < bound * scale,
                    "u{k} row {r}: {} vs {}",
                    fd[r],
                    b[(r, k)]
                );
            }
        }
        // Hover-like thrust is mostly along −z at δ = 0.9 rad … and finite.
        assert!(v0.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn a_cw_rotor_at_hover_tilt_yaws_the_airframe_right_and_lifts() {
        // Tilt π/2 about y puts the thrust axis x along −z; spinning clockwise seen along
        // x (s = +1), the reaction −s Q x = +Q e_z is a nose-right yaw moment, and the
        // thrust a force along −z.
        let mut m = model();
        m.engines[0].pivot_b_m = Vector3::zeros();
        m.engines[0].pylon_b_m = Vector3::zeros();
        m.cg_b_m = Vector3::zeros();
        m.engine_count = 1;
        m.surface_count = 0;
        let mut u = ActuatorVector::zeros();
        u[0] = 60.0;
        u[TILT_OFFSET] = crate::math::consts::FRAC_PI_2;
        let mut b = Effectiveness::zeros();
        let v = m.evaluate(
            &OperatingPoint {
                actuators: u,
                airspeed_mps: 0.0,
                alpha_rad: 0.0,
                surface_dynamic_pressure_pa: 0.0,
            },
            &mut b,
        );
        let q = 1.225 * (0.5 as Real).powi(5) / (2.0 * crate::math::consts::PI) * 3600.0 * 0.045;
        let bound: Real = if cfg!(feature = "f32") { 1e-6 } else { 1e-9 };
        assert!((v[2] - q).abs() < bound * q, "{} vs {q}", v[2]);
        let t = 1.225 * (0.5 as Real).powi(4) * 3600.0 * 0.1;
        assert!((v[4] + t).abs() < bound * t, "{} vs {}", v[4], -t);
    }
}
