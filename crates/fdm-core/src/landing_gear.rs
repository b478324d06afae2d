//! Landing gear: wheels as compressible spring-damper ground contacts with friction
//! (METHODS §1.4, refined so that touchdown, ground roll and lift-off are continuous).
//!
//! Ground: flat, at NED down-coordinate `ground_down_m` (positive down). For wheel `i`
//! with contact point `r_i` in body axes (bottom of the tyre at full extension), attitude
//! `C_nb` (body → NED), reference-point position `p` and velocity `v` in NED and body
//! rate `ω_b`:
//!
//! - contact-point height and velocity: `p_i = p + C_nb r_i`,
//!   `v_i = v + C_nb (ω_b × r_i)`;
//! - penetration `δ = p_i,down − ground_down` (contact when `δ > 0`), rate `δ̇ = v_i,down`;
//! - normal force, pushing only: `N = max(0, k δ + c φ(δ) δ̇)` with the damping onset
//!   `φ(δ) = min(1, δ/δ_on)`. Beyond `δ_on` this is the plain spring-damper
//!   `max(0, k δ + c δ̇)`; the ramp makes `N → 0` as `δ → 0`, so the force is continuous at
//!   touchdown even when the wheel arrives with a sink rate (`δ_on = 0` turns it off);
//! - ground-plane axes: the rolling direction `e_x` is the wheel heading
//!   `(cos s, sin s, 0)_b` (steer angle `s`, positive nose-right about body z) mapped to
//!   NED and projected onto the ground plane; the side direction is `e_y = e_down × e_x`;
//! - friction with the regularised sign `σ(u) = u / (|u| + v_ε)`, continuous through zero
//!   slip speed (`v_ε` default 0.05 m/s):
//!   `F_x = −μ_x N σ(v_i·e_x)`, `F_y = −μ_side N σ(v_i·e_y)`, where
//!   `μ_x = μ_roll + b·max(0, μ_brake − μ_roll)` for brake command `b ∈ [0, 1]`;
//! - friction circle: if `|(F_x, F_y)| > μ_max N` the pair is scaled down to `μ_max N`;
//! - wheel force in NED `F_i = F_x e_x + F_y e_y − N e_down`, in body axes
//!   `F_i,b = C_nbᵀ F_i`, applied at the ground point `r_c = r_i − δ C_nbᵀ e_down`;
//!   totals `F_b = Σ F_i,b`, `M_b = Σ r_c × F_i,b` about the body reference point.
//!
//! Near zero slip the friction acts as a viscous damper of coefficient `μ N / v_ε`
//! [N·s/m]; an explicit integrator needs a step well below `m v_ε / (μ N)`, and a
//! stationary aircraft under a steady horizontal force creeps at about
//! `v_ε F/(μ N)` instead of sticking.
//!
//! Robustness: outputs are finite for any finite input (any attitude, including upside
//! down, and huge speeds): the normal force is bounded by [`FORCE_LIMIT_N`] (a numerical
//! guard far above any physical load), `σ` saturates at ±1 for infinite slip speeds, and
//! non-finite intermediate results are replaced by zero or the nearest finite value.
//! `C_nb` should be a rotation matrix; other finite matrices give finite but meaningless
//! results. Nothing panics and nothing allocates: at most [`MAX_WHEELS`] wheels.
use libm::{cos, hypot, sin};
use nalgebra::{Matrix3, Vector3};

/// Maximum number of wheels in a [`LandingGear`].
pub const MAX_WHEELS: usize = 8;

/// Default regularisation speed `v_ε` of the friction sign [m/s].
pub const DEFAULT_FRICTION_SPEED_MPS: f64 = 0.05;

/// Default damping onset depth `δ_on` \[m\]: damping ramps in over the first centimetre.
pub const DEFAULT_DAMPING_ONSET_M: f64 = 0.01;

/// Upper bound of a wheel's normal force \[N\] (numerical guard only: 10¹² N).
pub const FORCE_LIMIT_N: f64 = 1.0e12;

/// One wheel (strut plus tyre) of the landing gear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheel {
    /// Contact point at full extension (bottom of the tyre) in body axes, relative to
    /// the body reference point \[m\].
    pub position_b_m: Vector3<f64>,
    /// Spring stiffness k [N/m], > 0.
    pub stiffness_npm: f64,
    /// Damping coefficient c [N·s/m], ≥ 0.
    pub damping_nspm: f64,
    /// Rolling friction coefficient μ_roll [-], in [0, 0.7].
    pub rolling_friction: f64,
    /// Side (lateral) friction coefficient μ_side [-], ≥ 0.
    pub side_friction: f64,
    /// Longitudinal friction coefficient at full brake μ_brake [-], ≥ 0; a value not above
    /// `rolling_friction` (e.g. 0) means the wheel has no brake.
    pub brake_friction: f64,
    /// Friction circle μ_max [-], ≥ 0: the total ground-plane friction is at most μ_max N.
    pub friction_limit: f64,
    /// Steering authority \[rad\], ≥ 0: the steer command is limited to ±this; 0 for a
    /// fixed wheel.
    pub max_steer_rad: f64,
}

/// Why a [`Wheel`] is invalid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WheelParamError {
    /// A parameter is NaN or infinite.
    NonFinite,
    /// The stiffness is zero or negative.
    NonPositiveStiffness,
    /// The damping is negative.
    NegativeDamping,
    /// The rolling friction coefficient is outside [0, 0.7].
    RollingFrictionOutOfRange,
    /// The side, brake or limiting friction coefficient is negative.
    NegativeFriction,
    /// The steering authority is negative.
    NegativeSteerLimit,
}

/// Why a [`LandingGear`] or a change to it is invalid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GearError {
    /// Already [`MAX_WHEELS`] wheels, or (for [`LandingGear::set_wheel`]) no wheel at
    /// that index.
    TooManyWheels,
    /// The wheel at this index (or the one being added) is invalid.
    InvalidWheel(usize, WheelParamError),
    /// The friction regularisation speed is not finite and > 0.
    InvalidFrictionSpeed,
    /// The damping onset depth is not finite and ≥ 0.
    InvalidDampingOnset,
    /// The weight-on-wheels threshold is not finite and ≥ 0.
    InvalidWeightOnWheelsThreshold,
}

impl Wheel {
    /// A fixed, unbraked wheel at `position_b_m` [m, body axes] with stiffness
    /// `stiffness_npm` [N/m] and damping `damping_nspm` [N·s/m], and typical tyre-on-
    /// concrete friction: μ_roll = 0.02, μ_side = 0.5, μ_max = 0.8.
    pub const fn new(position_b_m: Vector3<f64>, stiffness_npm: f64, damping_nspm: f64) -> Self {
        Self {
            position_b_m,
            stiffness_npm,
            damping_nspm,
            rolling_friction: 0.02,
            side_friction: 0.5,
            brake_friction: 0.0,
            friction_limit: 0.8,
            max_steer_rad: 0.0,
        }
    }

    /// Checks finiteness, k > 0, c ≥ 0, μ_roll ∈ [0, 0.7], other coefficients ≥ 0.
    pub fn validate(&self) -> Result<(), WheelParamError> {
        let p = &self.position_b_m;
        let all = [
            p.x,
            p.y,
            p.z,
            self.stiffness_npm,
            self.damping_nspm,
            self.rolling_friction,
            self.side_friction,
            self.brake_friction,
            self.friction_limit,
            self.max_steer_rad,
        ];
        if !all.iter().all(|v| v.is_finite()) {
            return Err(WheelParamError::NonFinite);
        }
        if self.stiffness_npm <= 0.0 {
            return Err(WheelParamError::NonPositiveStiffness);
        }
        if self.damping_nspm < 0.0 {
            return Err(WheelParamError::NegativeDamping);
        }
        if !(0.0..=0.7).contains(&self.rolling_friction) {
            return Err(WheelParamError::RollingFrictionOutOfRange);
        }
        if self.side_friction < 0.0 || self.brake_friction < 0.0 || self.friction_limit < 0.0 {
            return Err(WheelParamError::NegativeFriction);
        }
        if self.max_steer_rad < 0.0 {
            return Err(WheelParamError::NegativeSteerLimit);
        }
        Ok(())
    }
}

/// Kinematic state of the body as seen by the gear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearBodyState {
    /// Position of the body reference point in NED \[m\].
    pub pos_ned_m: Vector3<f64>,
    /// Attitude: direction-cosine matrix body → NED (`v_n = c_nb v_b`).
    pub c_nb: Matrix3<f64>,
    /// Velocity of the reference point relative to the ground, NED axes [m/s].
    pub v_ned_mps: Vector3<f64>,
    /// Body angular rate relative to NED, body axes [rad/s].
    pub omega_b_radps: Vector3<f64>,
}

/// Pilot/FCS inputs to the gear, per wheel (same index as the wheels).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct GearInputs {
    /// Steer angle per wheel \[rad\], positive turns the wheel's heading toward body +y;
    /// limited to ±`max_steer_rad` of the wheel.
    pub steer_rad: [f64; MAX_WHEELS],
    /// Brake command per wheel [-], limited to [0, 1].
    pub brake: [f64; MAX_WHEELS],
}

/// Result of a gear evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearOutput {
    /// Total gear force on the body, body axes \[N\].
    pub force_b_n: Vector3<f64>,
    /// Total gear moment about the body reference point, body axes [N·m].
    pub moment_b_nm: Vector3<f64>,
    /// Normal (ground-reaction) force per wheel \[N\], ≥ 0; 0 beyond `count`.
    pub normal_force_n: [f64; MAX_WHEELS],
    /// Penetration per wheel \[m\], 0 when not touching the ground.
    pub penetration_m: [f64; MAX_WHEELS],
    /// Magnitude of the ground-plane friction per wheel \[N\].
    pub friction_force_n: [f64; MAX_WHEELS],
    /// Number of wheels evaluated.
    pub count: usize,
    /// True when the summed normal force exceeds the gear's weight-on-wheels threshold.
    pub weight_on_wheels: bool,
}

impl Default for GearOutput {
    fn default() -> Self {
        Self {
            force_b_n: Vector3::zeros(),
            moment_b_nm: Vector3::zeros(),
            normal_force_n: [0.0; MAX_WHEELS],
            penetration_m: [0.0; MAX_WHEELS],
            friction_force_n: [0.0; MAX_WHEELS],
            count: 0,
            weight_on_wheels: false,
        }
    }
}

/// A set of up to [`MAX_WHEELS`] wheels and the contact-model settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandingGear {
    wheels: [Wheel; MAX_WHEELS],
    count: usize,
    /// The largest `‖r_i‖₁ = |x| + |y| + |z|` of the wheels' contact points \[m\]: no wheel
    /// reaches further below the reference point than `‖C_nb row 3‖∞ · reach_m`.
    reach_m: f64,
    /// Friction regularisation speed v_ε [m/s], > 0.
    pub friction_speed_mps: f64,
    /// Damping onset depth δ_on \[m\], ≥ 0 (0: damping acts fully from first contact).
    pub damping_onset_m: f64,
    /// Summed normal force above which `weight_on_wheels` is set \[N\], ≥ 0.
    pub weight_on_wheels_threshold_n: f64,
}

impl Default for LandingGear {
    fn default() -> Self {
        Self::new()
    }
}

/// `x` limited to `[lo, hi]` (NaN gives `lo`); never panics, unlike `f64::clamp`.
#[inline]
fn limit(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

/// NaN → 0, ±∞ → ±f64::MAX.
#[inline]
fn finite(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        limit(x, -f64::MAX, f64::MAX)
    }
}

/// Regularised sign `u / (|u| + eps)` in (−1, 1); ±1 for infinite `u`, 0 for NaN.
#[inline]
fn soft_sign(u: f64, eps: f64) -> f64 {
    if u.is_nan() {
        0.0
    } else if u == f64::INFINITY {
        1.0
    } else if u == f64::NEG_INFINITY {
        -1.0
    } else {
        let s = u / (u.abs() + eps);
        if s.is_nan() {
            0.0
        } else {
            limit(s, -1.0, 1.0)
        }
    }
}

impl LandingGear {
    const EMPTY_WHEEL: Wheel = Wheel::new(Vector3::new(0.0, 0.0, 0.0), 1.0, 0.0);

    /// An empty gear with the default settings ([`DEFAULT_FRICTION_SPEED_MPS`],
    /// [`DEFAULT_DAMPING_ONSET_M`], threshold 0 N).
    pub const fn new() -> Self {
        Self {
            wheels: [Self::EMPTY_WHEEL; MAX_WHEELS],
            count: 0,
            reach_m: 0.0,
            friction_speed_mps: DEFAULT_FRICTION_SPEED_MPS,
            damping_onset_m: DEFAULT_DAMPING_ONSET_M,
            weight_on_wheels_threshold_n: 0.0,
        }
    }

    /// Adds a validated wheel; returns its index.
    pub fn add_wheel(&mut self, wheel: Wheel) -> Result<usize, GearError> {
        wheel
            .validate()
            .map_err(|e| GearError::InvalidWheel(self.count, e))?;
        let index = self.count;
        match self.wheels.get_mut(index) {
            Some(slot) => {
                *slot = wheel;
                self.count += 1;
                self.reach_m = self.reach();
                Ok(index)
            }
            None => Err(GearError::TooManyWheels),
        }
    }

    /// Replaces the wheel at `index` with a validated wheel (e.g. a failure scenario).
    pub fn set_wheel(&mut self, index: usize, wheel: Wheel) -> Result<(), GearError> {
        wheel
            .validate()
            .map_err(|e| GearError::InvalidWheel(index, e))?;
        if index >= self.count {
            return Err(GearError::TooManyWheels);
        }
        match self.wheels.get_mut(index) {
            Some(slot) => {
                *slot = wheel;
                self.reach_m = self.reach();
                Ok(())
            }
            None => Err(GearError::TooManyWheels),
        }
    }

    /// The wheels, in the order added.
    pub fn wheels(&self) -> &[Wheel] {
        self.wheels.get(..self.count).unwrap_or(&[])
    }

    /// The largest `‖r_i‖₁` of the wheels (0 without wheels).
    fn reach(&self) -> f64 {
        self.wheels()
            .iter()
            .map(|w| w.position_b_m.abs().sum())
            .fold(0.0, f64::max)
    }

    /// Number of wheels.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Checks the settings and every wheel.
    pub fn validate(&self) -> Result<(), GearError> {
        if !(self.friction_speed_mps.is_finite() && self.friction_speed_mps > 0.0) {
            return Err(GearError::InvalidFrictionSpeed);
        }
        if !(self.damping_onset_m.is_finite() && self.damping_onset_m >= 0.0) {
            return Err(GearError::InvalidDampingOnset);
        }
        if !(self.weight_on_wheels_threshold_n.is_finite()
            && self.weight_on_wheels_threshold_n >= 0.0)
        {
            return Err(GearError::InvalidWeightOnWheelsThreshold);
        }
        for (i, w) in self.wheels().iter().enumerate() {
            w.validate().map_err(|e| GearError::InvalidWheel(i, e))?;
        }
        Ok(())
    }

    /// Forces and moments of all wheels on flat ground at NED down-coordinate
    /// `ground_down_m` \[m\] (positive down), for body state `state` and inputs `inputs`.
    #[inline]
    pub fn evaluate(
        &self,
        state: &GearBodyState,
        ground_down_m: f64,
        inputs: &GearInputs,
    ) -> GearOutput {
        if self.clear_of(state, ground_down_m) {
            GearOutput {
                count: self.count.min(MAX_WHEELS),
                weight_on_wheels: 0.0 > self.weight_on_wheels_threshold_n,
                ..GearOutput::default()
            }
        } else {
            self.contacts(state, ground_down_m, inputs)
        }
    }

    /// True when no wheel can touch the ground, so that [`Self::contacts`] would skip every
    /// one: even the farthest reach along the down direction `d` (the third row of `C_nb`)
    /// stays above it, `|d·r_i| ≤ ‖d‖∞ ‖r_i‖₁ ≤ ‖d‖∞ reach`. The relative margin covers
    /// the rounding of the dot products, the absolute one that of the subtractions; NaN or
    /// infinite inputs give false.
    fn clear_of(&self, state: &GearBodyState, ground_down_m: f64) -> bool {
        let c = &state.c_nb;
        let down_max = c[(2, 0)].abs().max(c[(2, 1)].abs()).max(c[(2, 2)].abs());
        let z_m = state.pos_ned_m.z;
        let reach_m =
            down_max * self.reach_m * (1.0 + 1.0e-9) + 1.0e-9 * (ground_down_m.abs() + z_m.abs());
        ground_down_m - z_m > reach_m && reach_m < f64::INFINITY
    }

    /// [`Self::evaluate`] wheel by wheel.
    fn contacts(
        &self,
        state: &GearBodyState,
        ground_down_m: f64,
        inputs: &GearInputs,
    ) -> GearOutput {
        let mut out = GearOutput {
            count: self.count.min(MAX_WHEELS),
            ..GearOutput::default()
        };
        let c = &state.c_nb;
        // Body-axes image of the NED down unit vector: third row of C_nb.
        let down_b = Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)]);
        let eps = if self.friction_speed_mps > 0.0 {
            self.friction_speed_mps
        } else {
            f64::MIN_POSITIVE
        };
        let onset = self.damping_onset_m;
        let mut total_normal_n = 0.0;
        let mut force_b = Vector3::zeros();
        let mut moment_b = Vector3::zeros();

        for (i, w) in self.wheels().iter().enumerate() {
            let r = w.position_b_m;
            let p_down_m = state.pos_ned_m.z + down_b.dot(&r);
            let delta_m = finite(p_down_m - ground_down_m);
            if delta_m.is_nan() || delta_m <= 0.0 {
                continue;
            }
            // Contact-point velocity in NED.
            let v_c = state.v_ned_mps + c * state.omega_b_radps.cross(&r);
            let delta_rate_mps = v_c.z;
            let ramp = if onset > 0.0 {
                (delta_m / onset).min(1.0)
            } else {
                1.0
            };
            let n_raw = w.stiffness_npm * delta_m + w.damping_nspm * ramp * delta_rate_mps;
            let normal_n = if n_raw > 0.0 {
                n_raw.min(FORCE_LIMIT_N)
            } else {
                0.0 // also NaN
            };
            if let Some(slot) = out.penetration_m.get_mut(i) {
                *slot = delta_m;
            }
            if normal_n <= 0.0 {
                continue;
            }

            // Ground-plane rolling and side directions (NED, horizontal, unit).
            let steer = limit(
                inputs.steer_rad.get(i).copied().unwrap_or(0.0),
                -w.max_steer_rad,
                w.max_steer_rad,
            );
            let steer = if steer.is_nan() { 0.0 } else { steer };
            let (ss, cs) = (sin(steer), cos(steer));
            let heading_n = c * Vector3::new(cs, ss, 0.0);
            let axle_n = c * Vector3::new(-ss, cs, 0.0);
            let nh = hypot(heading_n.x, heading_n.y);
            let na = hypot(axle_n.x, axle_n.y);
            let (ex_n, ex_e) = if nh > 0.0 && nh >= 1.0e-6 * na {
                (heading_n.x / nh, heading_n.y / nh)
            } else if na > 0.0 {
                // Heading (nearly) vertical: the axle fixes the frame.
                (axle_n.y / na, -axle_n.x / na)
            } else {
                (1.0, 0.0)
            };
            let (ey_n, ey_e) = (-ex_e, ex_n);

            let v_roll = v_c.x * ex_n + v_c.y * ex_e;
            let v_side = v_c.x * ey_n + v_c.y * ey_e;
            let brake = limit(inputs.brake.get(i).copied().unwrap_or(0.0), 0.0, 1.0);
            let brake = if brake.is_nan() { 0.0 } else { brake };
            let mu_x =
                w.rolling_friction + brake * (w.brake_friction - w.rolling_friction).max(0.0);
            let mut fx = -mu_x * normal_n * soft_sign(v_roll, eps);
            let mut fy = -w.side_friction * normal_n * soft_sign(v_side, eps);
            let f_mag = hypot(fx, fy);
            let f_max = w.friction_limit * normal_n;
            if f_mag > f_max {
                let scale = if f_mag.is_finite() {
                    f_max / f_mag
                } else {
                    0.0
                };
                fx *= scale;
                fy *= scale;
            }
            let fx = finite(fx);
            let fy = finite(fy);
            let f_ned = Vector3::new(fx * ex_n + fy * ey_n, fx * ex_e + fy * ey_e, -normal_n);
            let f_b = c.transpose() * f_ned;
            let r_contact = r - down_b * delta_m;
            force_b += f_b;
            moment_b += r_contact.cross(&f_b);
            total_normal_n += normal_n;
            if let Some(slot) = out.normal_force_n.get_mut(i) {
                *slot = normal_n;
            }
            if let Some(slot) = out.friction_force_n.get_mut(i) {
                *slot = hypot(fx, fy);
            }
        }

        out.force_b_n = force_b.map(finite);
        out.moment_b_nm = moment_b.map(finite);
        out.weight_on_wheels = total_normal_n > self.weight_on_wheels_threshold_n;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G_MPS2: f64 = 9.806_65;

    /// Aerospace 3-2-1 DCM body → NED, written out independently of the quaternion module.
    fn dcm(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
        let (sf, cf) = (sin(roll), cos(roll));
        let (st, ct) = (sin(pitch), cos(pitch));
        let (sp, cp) = (sin(yaw), cos(yaw));
        Matrix3::new(
            ct * cp,
            sf * st * cp - cf * sp,
            cf * st * cp + sf * sp,
            ct * sp,
            sf * st * sp + cf * cp,
            cf * st * sp - sf * cp,
            -st,
            sf * ct,
            cf * ct,
        )
    }

    fn state(
        pos: Vector3<f64>,
        c_nb: Matrix3<f64>,
        v: Vector3<f64>,
        w: Vector3<f64>,
    ) -> GearBodyState {
        GearBodyState {
            pos_ned_m: pos,
            c_nb,
            v_ned_mps: v,
            omega_b_radps: w,
        }
    }

    fn level_at(down_m: f64) -> GearBodyState {
        state(
            Vector3::new(0.0, 0.0, down_m),
            Matrix3::identity(),
            Vector3::zeros(),
            Vector3::zeros(),
        )
    }

    const X_NOSE_M: f64 = 3.0;
    const X_MAIN_M: f64 = -0.5;
    const Y_MAIN_M: f64 = 1.6;
    const Z_GEAR_M: f64 = 1.5;

    /// Nose wheel ahead of the CG (the body reference point), two mains behind it.
    fn tricycle(k: f64, c: f64) -> LandingGear {
        let mut g = LandingGear::new();
        let mut nose = Wheel::new(Vector3::new(X_NOSE_M, 0.0, Z_GEAR_M), k, c);
        nose.max_steer_rad = 0.5;
        g.add_wheel(nose).unwrap();
        for y in [-Y_MAIN_M, Y_MAIN_M] {
            let mut main = Wheel::new(Vector3::new(X_MAIN_M, y, Z_GEAR_M), k, c);
            main.brake_friction = 0.6;
            g.add_wheel(main).unwrap();
        }
        g
    }

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    #[test]
    fn static_load_split_matches_moment_balance() {
        let mass_kg = 2000.0;
        let weight_n = mass_kg * G_MPS2;
        let g = tricycle(2.0e6, 1.0e4);
        let none = GearInputs::default();
        // Solve for the equilibrium heave d and pitch θ: Σ F_down + W = 0, M_y = 0.
        let residual = |d: f64, th: f64| {
            let s = state(
                Vector3::new(0.0, 0.0, d),
                dcm(0.0, th, 0.0),
                Vector3::zeros(),
                Vector3::zeros(),
            );
            let o = g.evaluate(&s, 0.0, &none);
            let f_ned = s.c_nb * o.force_b_n;
            ([f_ned.z + weight_n, o.moment_b_nm.y], o, s)
        };
        let (mut d, mut th) = (-Z_GEAR_M + 0.003, 0.0);
        for _ in 0..30 {
            let (r0, _, _) = residual(d, th);
            let h = 1e-7;
            let (rd, _, _) = residual(d + h, th);
            let (rt, _, _) = residual(d, th + h);
            let j = [
                [(rd[0] - r0[0]) / h, (rt[0] - r0[0]) / h],
                [(rd[1] - r0[1]) / h, (rt[1] - r0[1]) / h],
            ];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            d -= (j[1][1] * r0[0] - j[0][1] * r0[1]) / det;
            th -= (-j[1][0] * r0[0] + j[0][0] * r0[1]) / det;
        }
        let (r, o, s) = residual(d, th);
        assert!(r[0].abs() < 1e-6 * weight_n && r[1].abs() < 1e-6 * weight_n);
        assert!(o.weight_on_wheels);
        let n = o.normal_force_n;
        assert!((n[1] - n[2]).abs() < 1e-9 * weight_n, "mains share equally");

        // Level statics with the body arms: nose share = W·(−x_m)/(x_n − x_m).
        let base = X_NOSE_M - X_MAIN_M;
        let nose_level = weight_n * (-X_MAIN_M) / base;
        let main_level = 0.5 * weight_n * X_NOSE_M / base;
        assert!(
            (n[0] - nose_level).abs() < 1e-3 * weight_n,
            "{} vs {}",
            n[0],
            nose_level
        );
        assert!((n[1] - main_level).abs() < 1e-3 * weight_n);

        // Exact statics with the horizontal arms of the ground points at the solved pose.
        let arm = |i: usize| {
            let w = g.wheels()[i];
            let down_b = s.c_nb.transpose() * Vector3::new(0.0, 0.0, 1.0);
            (s.c_nb * (w.position_b_m - down_b * o.penetration_m[i])).x
        };
        let (xn, xm) = (arm(0), arm(1));
        let nose_exact = weight_n * (-xm) / (xn - xm);
        assert!((n[0] - nose_exact).abs() < 1e-8 * weight_n);
        assert!((n[0] + n[1] + n[2] - weight_n).abs() < 1e-6 * weight_n);
        // Stiff springs: small penetrations, each N = k δ at rest.
        for (ni, di) in n.iter().zip(o.penetration_m.iter()).take(3) {
            assert!((ni - 2.0e6 * di).abs() < 1e-6 * weight_n);
        }
        assert!(th.abs() < 2e-3);
    }

    #[test]
    fn no_force_when_airborne() {
        let g = tricycle(1.0e5, 1.0e3);
        let s = state(
            Vector3::new(0.0, 0.0, -100.0),
            dcm(0.1, -0.05, 2.0),
            Vector3::new(30.0, 1.0, 5.0),
            Vector3::new(0.1, 0.2, 0.3),
        );
        let o = g.evaluate(&s, 0.0, &GearInputs::default());
        assert_eq!(o.force_b_n, Vector3::zeros());
        assert_eq!(o.moment_b_nm, Vector3::zeros());
        assert!(!o.weight_on_wheels);
        assert_eq!(o.count, 3);
        assert!(o.normal_force_n.iter().all(|&n| n == 0.0));
        // Raise the ground to 1.4 m below the reference point: the wheels (1.5 m below,
        // slightly tilted) now touch it.
        let o = g.evaluate(&s, -98.6, &GearInputs::default());
        assert!(o.weight_on_wheels);
    }

    #[test]
    fn force_is_continuous_through_touchdown_and_liftoff() {
        let k = 1.0e5;
        let c = 5.0e3;
        let g = tricycle(k, c);
        for &sink_mps in &[3.0, -3.0] {
            let mut prev: Option<Vector3<f64>> = None;
            let n_samples = 2001;
            let step_m = 1.0e-6;
            for j in 0..n_samples {
                let delta = (j as f64 - 1000.0) * step_m; // main-wheel penetration
                let pitch = 0.02_f64; // nose up: mains touch first
                let main_below_ref_m = -sin(pitch) * X_MAIN_M + cos(pitch) * Z_GEAR_M;
                let s = state(
                    Vector3::new(0.0, 0.0, delta - main_below_ref_m),
                    dcm(0.0, pitch, 0.0),
                    Vector3::new(20.0, 0.0, sink_mps),
                    Vector3::zeros(),
                );
                let o = g.evaluate(&s, 0.0, &GearInputs::default());
                let f = o.force_b_n;
                assert!(f.iter().all(|x| x.is_finite()));
                // Bound on the slope: k + c |δ̇|/δ_on per wheel, friction ≤ 0.8 N.
                let slope = 2.0 * 1.8 * (k + c * sink_mps.abs() / DEFAULT_DAMPING_ONSET_M);
                if let Some(p) = prev {
                    assert!((f - p).norm() <= slope * 1.2 * step_m, "jump at δ={delta}");
                }
                if delta.abs() <= 2.0e-6 {
                    assert!(f.norm() <= slope * 4.0e-6);
                }
                prev = Some(f);
            }
        }
    }

    #[test]
    fn friction_opposes_motion_and_vanishes_continuously() {
        let g = tricycle(1.0e5, 1.0e3);
        let inputs = GearInputs::default();
        let d0 = -Z_GEAR_M + 0.05;
        let mut last_mag = f64::INFINITY;
        for e in 0..12 {
            let speed = libm::pow(10.0, -f64::from(e)); // 1 m/s … 1e-11 m/s
            for &(vx, vy) in &[
                (speed, 0.0),
                (-speed, 0.0),
                (0.0, speed),
                (0.6 * speed, -0.8 * speed),
            ] {
                let mut s = level_at(d0);
                s.v_ned_mps = Vector3::new(vx, vy, 0.0);
                let o = g.evaluate(&s, 0.0, &inputs);
                let fh = Vector3::new(o.force_b_n.x, o.force_b_n.y, 0.0);
                assert!(fh.dot(&s.v_ned_mps) < 0.0, "friction opposes the velocity");
                // Regularised: |F| ≤ μ_side ΣN |v|/v_ε.
                let sum_n: f64 = o.normal_force_n.iter().sum();
                assert!(fh.norm() <= 0.5 * sum_n * speed / DEFAULT_FRICTION_SPEED_MPS + 1e-12);
                assert!(fh.norm() <= 0.8 * sum_n);
            }
            let mut s = level_at(d0);
            s.v_ned_mps = Vector3::new(speed, 0.0, 0.0);
            let mag = g.evaluate(&s, 0.0, &inputs).force_b_n.x.abs();
            assert!(mag < last_mag);
            last_mag = mag;
        }
        assert!(last_mag < 1e-6);
        // Exactly at rest: no friction.
        let o = g.evaluate(&level_at(d0), 0.0, &inputs);
        assert_eq!(o.force_b_n.x, 0.0);
        assert_eq!(o.force_b_n.y, 0.0);
        // Rolling fast: drag μ_roll N along the roll direction; yawed 90° it is lateral.
        let mut s = level_at(d0);
        s.v_ned_mps = Vector3::new(50.0, 0.0, 0.0);
        let o = g.evaluate(&s, 0.0, &inputs);
        let sum_n: f64 = o.normal_force_n.iter().sum();
        let sat = 50.0 / (50.0 + DEFAULT_FRICTION_SPEED_MPS);
        assert!((o.force_b_n.x + 0.02 * sum_n * sat).abs() < 1e-9 * sum_n);
        // Brakes on the mains raise the drag; the friction circle caps it.
        let mut braked = inputs;
        braked.brake = [1.0; MAX_WHEELS];
        let ob = g.evaluate(&s, 0.0, &braked);
        let expect =
            -(0.02 * o.normal_force_n[0] + 0.6 * (o.normal_force_n[1] + o.normal_force_n[2])) * sat;
        assert!((ob.force_b_n.x - expect).abs() < 1e-9 * sum_n);
        s.v_ned_mps = Vector3::new(50.0, 50.0, 0.0);
        let mut g = g;
        let mut grippy = g.wheels()[1];
        grippy.side_friction = 0.7;
        g.set_wheel(1, grippy).unwrap();
        assert_eq!(g.set_wheel(3, grippy), Err(GearError::TooManyWheels));
        let oc = g.evaluate(&s, 0.0, &braked);
        for i in 0..3 {
            assert!(oc.friction_force_n[i] <= 0.8 * oc.normal_force_n[i] * (1.0 + 1e-12));
        }
        assert!((oc.friction_force_n[1] - 0.8 * oc.normal_force_n[1]).abs() < 1e-9 * sum_n);
        // Yaw rotation on the spot: the friction moment opposes the rate.
        let mut s = level_at(d0);
        s.omega_b_radps = Vector3::new(0.0, 0.0, 0.5);
        assert!(g.evaluate(&s, 0.0, &inputs).moment_b_nm.z < 0.0);
    }

    #[test]
    fn steering_turns_the_rolling_direction() {
        let g = tricycle(1.0e5, 1.0e3);
        let mut s = level_at(-Z_GEAR_M + 0.05);
        s.v_ned_mps = Vector3::new(10.0, 0.0, 0.0);
        let mut inp = GearInputs::default();
        inp.steer_rad[0] = 0.3;
        let straight = g.evaluate(&s, 0.0, &GearInputs::default());
        let steered = g.evaluate(&s, 0.0, &inp);
        // The nose wheel now slips sideways toward -y relative to its heading, so a side
        // force toward +y (right) appears ahead of the CG: nose-right yaw moment.
        assert!(steered.force_b_n.y > 0.0 && straight.force_b_n.y.abs() < 1e-9);
        assert!(steered.moment_b_nm.z > 0.0);
        // Beyond the steering authority the angle is limited.
        inp.steer_rad[0] = 5.0;
        let full = g.evaluate(&s, 0.0, &inp);
        inp.steer_rad[0] = 0.5;
        assert_eq!(full, g.evaluate(&s, 0.0, &inp));
    }

    #[test]
    fn wheels_never_pull_the_aircraft_down() {
        let g = tricycle(1.0e5, 5.0e4);
        for j in 0..200 {
            let delta = 1e-4 * j as f64;
            let s = state(
                Vector3::new(0.0, 0.0, -Z_GEAR_M + delta),
                Matrix3::identity(),
                Vector3::new(5.0, 0.0, -20.0), // fast rebound
                Vector3::new(0.0, 0.3, 0.0),
            );
            let o = g.evaluate(&s, 0.0, &GearInputs::default());
            assert!(o.normal_force_n.iter().all(|&n| n >= 0.0));
            let f_ned = s.c_nb * o.force_b_n;
            assert!(f_ned.z <= 0.0, "down force {} at δ={delta}", f_ned.z);
        }
        // Strong rebound well inside the stroke: the damper would pull, N is clipped to 0.
        let mut s = level_at(-Z_GEAR_M + 0.02);
        s.v_ned_mps.z = -10.0;
        let o = g.evaluate(&s, 0.0, &GearInputs::default());
        assert_eq!(o.force_b_n, Vector3::zeros());
        assert!(!o.weight_on_wheels);
        assert!(o.penetration_m[0] > 0.0);
    }

    #[test]
    fn loads_are_mirror_symmetric() {
        // An asymmetric layout and its mirror image in the body x-z plane.
        let mk = |sign: f64| {
            let mut g = LandingGear::new();
            let pts = [(2.5, 0.3, 1.4), (-0.6, -1.7, 1.5), (-0.4, 1.5, 1.6)];
            for (i, &(x, y, z)) in pts.iter().enumerate() {
                let mut w = Wheel::new(
                    Vector3::new(x, sign * y, z),
                    1.0e5 * (1.0 + i as f64),
                    2.0e3,
                );
                w.side_friction = 0.4 + 0.1 * i as f64;
                w.brake_friction = 0.5;
                w.max_steer_rad = 0.6;
                g.add_wheel(w).unwrap();
            }
            g
        };
        let (ga, gb) = (mk(1.0), mk(-1.0));
        let m = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
        let mut rng = Lcg(11);
        for _ in 0..300 {
            let c = dcm(
                rng.range(-0.3, 0.3),
                rng.range(-0.3, 0.3),
                rng.range(-3.0, 3.0),
            );
            let sa = state(
                Vector3::new(
                    rng.range(-5.0, 5.0),
                    rng.range(-5.0, 5.0),
                    rng.range(-1.7, -1.3),
                ),
                c,
                Vector3::new(
                    rng.range(-10.0, 10.0),
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                ),
                Vector3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ),
            );
            let w = sa.omega_b_radps;
            let sb = state(
                m * sa.pos_ned_m,
                m * c * m,
                m * sa.v_ned_mps,
                Vector3::new(-w.x, w.y, -w.z),
            );
            let mut ia = GearInputs::default();
            for i in 0..3 {
                ia.steer_rad[i] = rng.range(-0.5, 0.5);
                ia.brake[i] = rng.next();
            }
            let mut ib = ia;
            for i in 0..3 {
                ib.steer_rad[i] = -ia.steer_rad[i];
            }
            let oa = ga.evaluate(&sa, 0.0, &ia);
            let ob = gb.evaluate(&sb, 0.0, &ib);
            let scale = 1.0 + oa.force_b_n.norm() + oa.moment_b_nm.norm();
            assert!((m * oa.force_b_n - ob.force_b_n).norm() < 1e-9 * scale);
            let ma = oa.moment_b_nm;
            assert!((Vector3::new(-ma.x, ma.y, -ma.z) - ob.moment_b_nm).norm() < 1e-9 * scale);
            for i in 0..3 {
                assert!((oa.normal_force_n[i] - ob.normal_force_n[i]).abs() < 1e-9 * scale);
            }
        }
        // Symmetric tricycle rolled right: the right main carries more than the left.
        let g = tricycle(1.0e5, 1.0e3);
        let mut s = level_at(-Z_GEAR_M + 0.03);
        s.c_nb = dcm(0.01, 0.0, 0.0);
        let o = g.evaluate(&s, 0.0, &GearInputs::default());
        assert!(o.normal_force_n[2] > o.normal_force_n[1]);
        s.c_nb = dcm(-0.01, 0.0, 0.0);
        let p = g.evaluate(&s, 0.0, &GearInputs::default());
        assert!((o.normal_force_n[2] - p.normal_force_n[1]).abs() < 1e-9 * o.normal_force_n[2]);
        assert!((o.force_b_n.y + p.force_b_n.y).abs() < 1e-9);
        assert!((o.moment_b_nm.x + p.moment_b_nm.x).abs() < 1e-6);
    }

    #[test]
    fn outputs_finite_for_any_finite_state() {
        let g = tricycle(3.0e5, 2.0e4);
        let mut rng = Lcg(2024);
        let mags = [1e-3, 1.0, 1e3, 1e6, 1e30, 1e300, f64::MAX];
        for n in 0..20_000 {
            let big = |rng: &mut Lcg| {
                let m = mags[(rng.next() * mags.len() as f64) as usize];
                rng.range(-1.0, 1.0) * m
            };
            let c = if n % 5 == 0 {
                // Arbitrary finite matrices, not rotations.
                Matrix3::from_fn(|_, _| big(&mut rng))
            } else {
                // Any attitude, upside down included.
                dcm(
                    rng.range(-4.0, 4.0),
                    rng.range(-2.0, 2.0),
                    rng.range(-4.0, 4.0),
                )
            };
            let pos = Vector3::new(
                big(&mut rng),
                big(&mut rng),
                rng.range(-3.0, 3.0) + if n % 3 == 0 { big(&mut rng) } else { 0.0 },
            );
            let v = Vector3::new(big(&mut rng), big(&mut rng), big(&mut rng));
            let w = Vector3::new(big(&mut rng), big(&mut rng), big(&mut rng));
            let s = state(pos, c, v, w);
            let mut inp = GearInputs::default();
            inp.steer_rad[0] = big(&mut rng);
            inp.brake[1] = big(&mut rng);
            let ground = rng.range(-2.0, 2.0);
            let o = g.evaluate(&s, ground, &inp);
            assert!(o
                .force_b_n
                .iter()
                .chain(o.moment_b_nm.iter())
                .all(|x| x.is_finite()));
            for i in 0..MAX_WHEELS {
                assert!(o.normal_force_n[i].is_finite() && o.normal_force_n[i] >= 0.0);
                assert!(o.normal_force_n[i] <= FORCE_LIMIT_N);
                assert!(o.penetration_m[i].is_finite() && o.friction_force_n[i].is_finite());
            }
        }
        // Non-finite inputs do not panic either.
        let s = state(
            Vector3::new(f64::NAN, 0.0, f64::INFINITY),
            Matrix3::from_element(f64::NAN),
            Vector3::from_element(f64::INFINITY),
            Vector3::from_element(f64::NEG_INFINITY),
        );
        let o = g.evaluate(&s, 0.0, &GearInputs::default());
        assert!(o.force_b_n.iter().all(|x| !x.is_nan()));
    }

    #[test]
    fn damped_drop_loses_energy_and_rests_at_static_penetration() {
        // 1-DOF: a 100 kg mass on one wheel at the reference point, dropped from 0.3 m.
        let (mass_kg, k, c) = (100.0, 2.0e4, 1.4e3);
        let mut g = LandingGear::new();
        g.add_wheel(Wheel::new(Vector3::zeros(), k, c)).unwrap();
        let accel = |d: f64, v: f64| {
            let mut s = level_at(d);
            s.v_ned_mps.z = v;
            let o = g.evaluate(&s, 0.0, &GearInputs::default());
            G_MPS2 + o.force_b_n.z / mass_kg
        };
        let energy = |d: f64, v: f64| {
            let delta = d.max(0.0);
            0.5 * mass_kg * v * v - mass_kg * G_MPS2 * d + 0.5 * k * delta * delta
        };
        let (mut d, mut v) = (-0.3, 0.0);
        let h = 2.0e-4;
        let e0 = energy(d, v);
        let mut e_prev = e0;
        let mut touched = false;
        for _ in 0..30_000 {
            let (k1d, k1v) = (v, accel(d, v));
            let (k2d, k2v) = (
                v + 0.5 * h * k1v,
                accel(d + 0.5 * h * k1d, v + 0.5 * h * k1v),
            );
            let (k3d, k3v) = (
                v + 0.5 * h * k2v,
                accel(d + 0.5 * h * k2d, v + 0.5 * h * k2v),
            );
            let (k4d, k4v) = (v + h * k3v, accel(d + h * k3d, v + h * k3v));
            d += h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            touched |= d > 0.0;
            let e = energy(d, v);
            assert!(e <= e_prev + 1e-6, "energy grew: {e} > {e_prev}");
            e_prev = e;
        }
        assert!(touched);
        let static_m = mass_kg * G_MPS2 / k;
        assert!(
            (d - static_m).abs() < 1e-9,
            "rest at {d}, expected {static_m}"
        );
        assert!(v.abs() < 1e-9);
        // Energy lost: from the drop height to the bottom of the static well.
        let e_rest = -mass_kg * G_MPS2 * static_m + 0.5 * k * static_m * static_m;
        assert!((e_prev - e_rest).abs() < 1e-6 && e_prev < e0);
    }

    #[test]
    fn gear_capacity_and_validation() {
        let mut g = LandingGear::new();
        let w = Wheel::new(Vector3::new(1.0, 0.0, 1.0), 1.0e5, 1.0e3);
        for i in 0..MAX_WHEELS {
            assert_eq!(g.add_wheel(w), Ok(i));
        }
        assert_eq!(g.add_wheel(w), Err(GearError::TooManyWheels));
        assert_eq!(g.count(), MAX_WHEELS);
        assert_eq!(g.validate(), Ok(()));
        let mut bad = w;
        bad.stiffness_npm = 0.0;
        assert_eq!(bad.validate(), Err(WheelParamError::NonPositiveStiffness));
        bad = w;
        bad.damping_nspm = -1.0;
        assert_eq!(bad.validate(), Err(WheelParamError::NegativeDamping));
        bad = w;
        bad.rolling_friction = 0.71;
        assert_eq!(
            bad.validate(),
            Err(WheelParamError::RollingFrictionOutOfRange)
        );
        bad = w;
        bad.friction_limit = -0.1;
        assert_eq!(bad.validate(), Err(WheelParamError::NegativeFriction));
        bad = w;
        bad.max_steer_rad = -0.1;
        assert_eq!(bad.validate(), Err(WheelParamError::NegativeSteerLimit));
        bad = w;
        bad.position_b_m.y = f64::NAN;
        assert_eq!(bad.validate(), Err(WheelParamError::NonFinite));
        let mut g2 = LandingGear::new();
        assert_eq!(
            g2.add_wheel(bad),
            Err(GearError::InvalidWheel(0, WheelParamError::NonFinite))
        );
        assert_eq!(g2.count(), 0);
        g2.friction_speed_mps = 0.0;
        assert_eq!(g2.validate(), Err(GearError::InvalidFrictionSpeed));
        g2.friction_speed_mps = 0.05;
        g2.damping_onset_m = -1.0;
        assert_eq!(g2.validate(), Err(GearError::InvalidDampingOnset));
        g2.damping_onset_m = 0.0;
        g2.weight_on_wheels_threshold_n = f64::NAN;
        assert_eq!(
            g2.validate(),
            Err(GearError::InvalidWeightOnWheelsThreshold)
        );
        // Weight-on-wheels threshold.
        let mut t = tricycle(1.0e5, 1.0e3);
        t.weight_on_wheels_threshold_n = 1.0e9;
        assert!(
            !t.evaluate(&level_at(-Z_GEAR_M + 0.01), 0.0, &GearInputs::default())
                .weight_on_wheels
        );
    }

    /// Every output of a gear as bits, in a fixed order.
    fn output_bits(o: &GearOutput) -> [u64; 32] {
        let mut b = [0u64; 32];
        let values = o
            .force_b_n
            .iter()
            .chain(o.moment_b_nm.iter())
            .chain(o.normal_force_n.iter())
            .chain(o.penetration_m.iter())
            .chain(o.friction_force_n.iter());
        for (slot, v) in b.iter_mut().zip(values) {
            *slot = v.to_bits();
        }
        b[30] = o.count as u64;
        b[31] = o.weight_on_wheels as u64;
        b
    }

    #[test]
    fn the_airborne_shortcut_gives_the_wheel_by_wheel_answer_to_the_bit() {
        let mut rng = Lcg(0x005e_ed0f_9ea2);
        let (mut clear, mut touching, mut near_and_clear) = (0, 0, 0);
        for case in 0..4000 {
            // A gear of 1..=MAX_WHEELS wheels anywhere within a few metres, one of them
            // replaced afterwards (the reach must follow `set_wheel` too).
            let n = 1 + case % MAX_WHEELS;
            let mut g = LandingGear::new();
            g.weight_on_wheels_threshold_n = if case % 7 == 0 { -1.0 } else { 50.0 };
            // Every fifth gear on the body z axis and level, where the bound is exact.
            let on_axis = case % 5 == 0;
            let wheel = |rng: &mut Lcg| {
                let r = if on_axis {
                    Vector3::new(0.0, 0.0, rng.range(0.1, 3.0))
                } else {
                    Vector3::new(
                        rng.range(-4.0, 4.0),
                        rng.range(-4.0, 4.0),
                        rng.range(-1.0, 3.0),
                    )
                };
                Wheel::new(r, rng.range(1.0e3, 1.0e5), rng.range(0.0, 5.0e3))
            };
            for _ in 0..n {
                g.add_wheel(wheel(&mut rng)).unwrap();
            }
            g.set_wheel(case % n, wheel(&mut rng)).unwrap();

            let c_nb = if on_axis {
                Matrix3::identity()
            } else {
                dcm(
                    rng.range(-3.2, 3.2),
                    rng.range(-1.6, 1.6),
                    rng.range(-3.2, 3.2),
                )
            };
            let ground_down_m = if case % 3 == 0 {
                0.0
            } else {
                rng.range(-500.0, 500.0)
            };
            // The lowest contact point's exact height decides; put it within ±1 mm of the
            // ground in most cases, far above it in the rest.
            let lowest_m = g
                .wheels()
                .iter()
                .map(|w| (c_nb * w.position_b_m).z)
                .fold(f64::NEG_INFINITY, f64::max);
            let gap_m = match case % 4 {
                0 => rng.range(0.01, 200.0),
                1 => rng.range(-1.0e-12, 1.0e-12),
                _ => rng.range(-1.0e-3, 1.0e-3),
            };
            let s = state(
                Vector3::new(
                    rng.range(-9.0, 9.0),
                    rng.range(-9.0, 9.0),
                    ground_down_m - lowest_m - gap_m,
                ),
                c_nb,
                Vector3::new(
                    rng.range(-20.0, 20.0),
                    rng.range(-20.0, 20.0),
                    rng.range(-5.0, 5.0),
                ),
                Vector3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ),
            );
            let inputs = GearInputs {
                steer_rad: [rng.range(-0.5, 0.5); MAX_WHEELS],
                brake: [rng.range(0.0, 1.0); MAX_WHEELS],
            };
            let fast = g.evaluate(&s, ground_down_m, &inputs);
            let slow = g.contacts(&s, ground_down_m, &inputs);
            assert_eq!(output_bits(&fast), output_bits(&slow), "case {case}: {s:?}");
            if g.clear_of(&s, ground_down_m) {
                clear += 1;
                if gap_m < 2.0e-3 {
                    near_and_clear += 1;
                }
            }
            if slow.penetration_m.iter().any(|&d| d > 0.0) {
                touching += 1;
            }
        }
        // A rounding corner the margins are for (found by search): the down row
        // `(m, 0, m)` makes the bound `m (a + b)` tight, and the dot product rounds above
        // it, so the wheel touches by 4e-16 m although the clearance equals the bound
        // plus one ulp.
        let m = 0.941_204_296_320_732;
        let mut g = LandingGear::new();
        g.add_wheel(Wheel::new(
            Vector3::new(2.054_938_167_602_133_4, 0.0, 2.090_191_428_467_161),
            1.0e5,
            1.0e3,
        ))
        .unwrap();
        let s = state(
            Vector3::new(0.0, 0.0, -3.901_413_784_626_640_3),
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, m, 0.0, m),
            Vector3::zeros(),
            Vector3::zeros(),
        );
        let slow = g.contacts(&s, 0.0, &GearInputs::default());
        assert!(slow.penetration_m[0] > 0.0);
        let fast = g.evaluate(&s, 0.0, &GearInputs::default());
        assert_eq!(output_bits(&fast), output_bits(&slow));

        // Both paths were taken, the shortcut also close to the ground.
        assert!(
            clear > 500 && touching > 1000 && near_and_clear > 50,
            "{clear} {touching} {near_and_clear}"
        );
    }
}
