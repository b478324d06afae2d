//! The signals of a SIL run: the columns of its trajectory, which criteria, plots and the
//! Python layer read by name (units in the names; rotors and surfaces numbered from 1 in
//! model order).
//!
//! | signal | meaning |
//! | --- | --- |
//! | `time` | simulation time \[s\] |
//! | `altitude_m`, `height_m` | altitude above the datum, height above the ground |
//! | `north_m`, `east_m`, `down_m` | north and east of the start point, down below the datum ([`local_ned_m`]) |
//! | `airspeed_mps`, `ground_speed_mps`, `climb_rate_mps` | true airspeed, horizontal ground speed, `−v_d` |
//! | `roll_deg`, `pitch_deg`, `yaw_deg` | 3-2-1 Euler angles |
//! | `p_degps`, `q_degps`, `r_degps` | body rates relative to the Earth |
//! | `alpha_deg`, `beta_deg` | angle of attack and sideslip |
//! | `load_factor` | `n_z = −F_z,ext / W` (1 in level flight) |
//! | `wind_north_mps`, `wind_east_mps`, `wind_down_mps` | the wind at the aircraft |
//! | `tilt_deg_<i>`, `tilt_cmd_deg_<i>` | tilt of rotor i and its command |
//! | `rotor_speed_revps_<i>`, `rotor_speed_cmd_revps_<i>` | rotor speed and command |
//! | `thrust_n_<i>` | rotor i's thrust along its axis |
//! | `surface_deg_<j>`, `surface_cmd_deg_<j>` | surface j and its command |
use crate::aircraft_file::Aircraft;
use fdm_core::earth::{Geodetic, MEAN_RADIUS_M};
use fdm_core::tiltrotor::{AircraftState, Commands, Outputs};
use fdm_core::Vector3;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The tilt angle of rotor `i` (numbered from 1) \[deg\] (aircraft runs): `tilt_deg_<i>`.
pub fn tilt_column(i: usize) -> String {
    format!("tilt_deg_{i}")
}

/// The speed of rotor `i` (numbered from 1) [rev/s] (aircraft runs): `rotor_speed_revps_<i>`.
pub fn rotor_speed_column(i: usize) -> String {
    format!("rotor_speed_revps_{i}")
}

/// The deflection of control surface `i` (numbered from 1) \[deg\] (aircraft runs):
/// `surface_deg_<i>`.
pub fn surface_column(i: usize) -> String {
    format!("surface_deg_{i}")
}

/// Position from the start point `(lat₀, lon₀)` \[rad\]: north and east on a sphere of the
/// mean radius (`(φ − φ₀) R`, `(λ − λ₀) R cos φ₀`), down below the datum \[m\].
pub fn local_ned_m(g: &Geodetic, start_lat_lon_rad: (f64, f64)) -> Vector3<f64> {
    let (lat0, lon0) = start_lat_lon_rad;
    Vector3::new(
        (g.latitude_rad - lat0) * MEAN_RADIUS_M,
        (g.longitude_rad - lon0) * MEAN_RADIUS_M * lat0.cos(),
        -g.altitude_m,
    )
}

/// Everything one row is computed from.
#[derive(Clone, Copy, Debug)]
pub struct SignalSample<'a> {
    /// Time \[s\].
    pub time_s: f64,
    /// The state.
    pub state: &'a AircraftState,
    /// The model's outputs at the state.
    pub outputs: &'a Outputs,
    /// The commands applied.
    pub commands: &'a Commands,
    /// The wind, NED \[m/s\].
    pub wind_ned_mps: &'a Vector3<f64>,
    /// Height of the ground above the datum \[m\].
    pub ground_altitude_m: f64,
    /// Start latitude and longitude \[rad\].
    pub start_lat_lon_rad: (f64, f64),
}

/// The columns of a run of an aircraft, and how to fill them.
#[derive(Clone, Debug)]
pub struct SignalLayout {
    names: Vec<String>,
    rotors: usize,
    surfaces: usize,
}

/// Every signal of a run of `aircraft`, in column order.
pub fn signal_names(aircraft: &Aircraft) -> Vec<String> {
    SignalLayout::new(aircraft).names
}

impl SignalLayout {
    /// The layout for `aircraft`.
    pub fn new(aircraft: &Aircraft) -> Self {
        let rotors = aircraft.model.rotors_used();
        let surfaces = aircraft.model.surface_count();
        let mut names: Vec<String> = [
            "time",
            "altitude_m",
            "height_m",
            "north_m",
            "east_m",
            "down_m",
            "airspeed_mps",
            "ground_speed_mps",
            "climb_rate_mps",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "p_degps",
            "q_degps",
            "r_degps",
            "alpha_deg",
            "beta_deg",
            "load_factor",
            "wind_north_mps",
            "wind_east_mps",
            "wind_down_mps",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for i in 1..=rotors {
            names.push(tilt_column(i));
            names.push(format!("tilt_cmd_deg_{i}"));
            names.push(rotor_speed_column(i));
            names.push(format!("rotor_speed_cmd_revps_{i}"));
            names.push(format!("thrust_n_{i}"));
        }
        for j in 1..=surfaces {
            names.push(surface_column(j));
            names.push(format!("surface_cmd_deg_{j}"));
        }
        Self {
            names,
            rotors,
            surfaces,
        }
    }

    /// Column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Fills `row` (cleared first) with the signals of `s`.
    pub fn row(&self, s: &SignalSample<'_>, row: &mut Vec<f64>) {
        row.clear();
        let fc = &s.outputs.flight;
        let e = fc.q_nb.to_euler();
        let p = local_ned_m(&fc.geodetic, s.start_lat_lon_rad);
        let v = fc.v_ned_mps;
        let w = fc.omega_eb_b_radps;
        let weight = s.outputs.mass.mass_kg * fc.gravitation_b_mps2.norm();
        let n_z = if weight > 0.0 {
            -s.outputs.external.force_b_n.z / weight
        } else {
            0.0
        };
        row.extend_from_slice(&[
            s.time_s,
            fc.geodetic.altitude_m,
            fc.geodetic.altitude_m - s.ground_altitude_m,
            p.x,
            p.y,
            p.z,
            fc.airspeed_mps,
            v.x.hypot(v.y),
            -v.z,
            e.roll_rad / DEG,
            e.pitch_rad / DEG,
            e.yaw_rad / DEG,
            w.x / DEG,
            w.y / DEG,
            w.z / DEG,
            fc.alpha_rad / DEG,
            fc.beta_rad / DEG,
            n_z,
            s.wind_ned_mps.x,
            s.wind_ned_mps.y,
            s.wind_ned_mps.z,
        ]);
        for i in 0..self.rotors {
            row.push(s.state.tilt_rad[i] / DEG);
            row.push(s.commands.tilt_rad[i] / DEG);
            row.push(s.state.rotor_speed_revps[i]);
            row.push(s.commands.rotor_speed_revps[i]);
            row.push(s.outputs.rotor[i].thrust_n);
        }
        for j in 0..self.surfaces {
            row.push(s.state.surface_rad[j] / DEG);
            row.push(s.commands.surface_rad[j] / DEG);
        }
    }
}
