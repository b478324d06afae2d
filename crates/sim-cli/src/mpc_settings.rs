//! The settings of the LPV MPC controller (`[controller] kind = "mpc"`,
//! [`crate::mpc_controller`]): plain data, read with the scenario file.

/// The settings of the MPC controller.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcSettings {
    /// Number of LPV models (grid tilts equally spaced from hover to cruise).
    pub models: usize,
    /// Horizon N \[steps\].
    pub horizon: usize,
    /// Cruise speed at the cruise tilt \[m/s\] (the corridor's end).
    pub cruise_speed_mps: f64,
    /// Altitude of the trims and the default altitude reference \[m\].
    pub altitude_m: f64,
    /// Weight of the `u` error \[1/(m/s)²\].
    pub q_u: f64,
    /// Weight of the `w` error \[1/(m/s)²\].
    pub q_w: f64,
    /// Weight of the pitch-rate error \[1/(rad/s)²\].
    pub q_q: f64,
    /// Weight of the pitch error \[1/rad²\].
    pub q_theta: f64,
    /// Weight of the altitude error \[1/m²\].
    pub q_h: f64,
    /// Weight of the vertical-speed law output `ḣ + k_h ΔH` \[1/(m/s)²\].
    pub q_vz: f64,
    /// Gain of the vertical-speed law `v_z = −k_h ΔH` \[1/s\].
    pub climb_gain_per_s: f64,
    /// Integral gain on the speed error, added to the speed reference \[1/s\] (0 by
    /// default: it removes the lag of the speed ramp but then overshoots at its end).
    pub ki_speed_per_s: f64,
    /// Integral gain on the altitude error, added to the altitude reference \[1/s\].
    pub ki_altitude_per_s: f64,
    /// Weight of each rotor-speed command deviation \[1/(rev/s)²\].
    pub r_rotor: f64,
    /// Weight of the pitch-surface command deviation \[1/rad²\].
    pub r_surface: f64,
    /// Pitch-surface command bound `±` \[rad\].
    pub pitch_surface_limit_rad: f64,
    /// Pitch-surface command rate bound \[rad/s\].
    pub pitch_surface_rate_radps: f64,
    /// Rotor-speed command rate bound \[rev/s²\].
    pub rotor_accel_revps2: f64,
    /// Iteration limit of each QP.
    pub max_iter: u32,
    /// Gap and feasibility tolerance of each QP.
    pub qp_tolerance: f64,
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self {
            models: 4,
            horizon: 5,
            cruise_speed_mps: 68.0,
            altitude_m: 304.8,
            q_u: 10.0,
            q_w: 1.0,
            q_q: 10.0,
            q_theta: 1000.0,
            q_vz: 1000.0,
            q_h: 10_000.0,
            climb_gain_per_s: 0.3,
            ki_speed_per_s: 0.0,
            ki_altitude_per_s: 0.3,
            r_rotor: 1.0,
            r_surface: 100.0,
            pitch_surface_limit_rad: 0.1,
            pitch_surface_rate_radps: 80.0_f64.to_radians(),
            rotor_accel_revps2: 20.0,
            max_iter: 50,
            qp_tolerance: 1e-6,
        }
    }
}
