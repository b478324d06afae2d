//! The discrete LPV prediction model of the transition (METHODS §5, [S 51–52]): trimmed,
//! linearized and discretized models at a grid of tilt angles of the tilting rotors,
//! interpolated linearly in the measured tilt, with the equilibria.
//!
//! # The grid and the corridor
//! `n` models at tilts equally spaced from the hover tilt to the cruise tilt of the
//! tilting rotors (the aircraft file's `hover_deg`, `cruise_deg`): 4 models are 90°, 60°,
//! 30°, 0° and 10 models 10° apart on the 6-rotor UAM vehicle. Each is a level-flight trim
//! ([`crate::trim_presets::Preset::Level`], tilt given) at the corridor speed
//! `V(δ) = V_c (δ_h − δ)/(δ_h − δ_c)`: airspeed rising linearly from 0 in hover to the
//! cruise speed `V_c` as the rotors tilt forward. On the UAM vehicle every such point
//! trims at 304.8 m (check with `tiltsim trim assets/aircraft/uam_6rotor.toml --preset
//! level --speed V --tilt-deg D --altitude 304.8`); a point that does not trim is an
//! error naming the tilt and speed.
//!
//! # Reduced state and inputs
//! Longitudinal, symmetric flight, one coordinate per mirror pair:
//!
//! - states `u, w` \[m/s\] (body velocity), `q` \[rad/s\], `θ` \[rad\], `h` \[m\]
//!   (altitude, `= −down`), one rotor speed per mirror group \[rev/s\]
//!   ([`crate::trim_presets::mirror_groups`]: the front, middle and rear pairs), the
//!   pitch-surface deflection \[rad\] ([`crate::trim_presets::pitch_surface_mask`]: both
//!   ruddervators moved together);
//! - inputs: the speed command of each rotor group \[rev/s\] and the pitch-surface
//!   command \[rad\].
//!
//! The tilt is not an input: it follows the transition schedule and is the scheduling
//! parameter ρ (as \[S\] holds the tilt rate at π/(2·45) ± ε). Lateral states, yaw and
//! the lateral surfaces are left out (they stay at their trim in symmetric flight).
//!
//! With `T` the embedding of a reduced coordinate into the full linear state (a group's
//! members all move together, `h = −down`) and `S` the selection of one representative
//! row per reduced state, `A_r = S A T`, `B_r = S B T_u` — exact for symmetric motions,
//! because mirror images have identical rows.
//!
//! The rotor-speed rows are set from the motor law `ṅ = (n_cmd − n)/τ`
//! ([`fdm_core::motor`], exact inside the speed range) rather than taken from the
//! differences: where a trim has a rotor stopped at its lower speed bound (the front and
//! rear pairs of the UAM vehicle at 30° and 0°), the central difference straddles the
//! bound and halves the slope.
//!
//! # Discretization and interpolation
//! Each reduced model is discretized with the exact zero-order hold over the control step
//! ([`crate::discrete::zoh`], the matrix exponential of `[A B; 0 0] T`). Between the two
//! neighbouring grid tilts `δ_i ≤ ρ ≤ δ_{i+1}`, with `λ = (ρ − δ_i)/(δ_{i+1} − δ_i)`,
//! `A(ρ) = A_i + λ (A_{i+1} − A_i)` and likewise `B`, `x₀`, `u₀` [S 51]; outside the grid
//! the end model holds. The prediction is equilibrium-shifted [S 52]:
//! `x(k+1) = x₀(ρ) + A(ρ) (x(k) − x₀(ρ)) + B(ρ) (u(k) − u₀(ρ))`.
use crate::aircraft_file::Aircraft;
use crate::discrete::{zoh, Mat};
use crate::error::{Error, Result};
use crate::trim_grid::trim_line;
use crate::trim_presets::{
    environment_at, mirror_groups, pitch_surface_mask, tilting_mask, TiltSetting, TrimRequest,
    DEFAULT_MAX_PITCH_RAD,
};
use fdm_core::linearize::{input_of, linearize, Frame};
use fdm_core::tiltrotor::{AircraftState, Commands, MAX_ROTORS};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Index of `u` in the reduced state.
pub const X_U: usize = 0;
/// Index of `w`.
pub const X_W: usize = 1;
/// Index of `q`.
pub const X_Q: usize = 2;
/// Index of `θ`.
pub const X_THETA: usize = 3;
/// Index of the altitude `h`.
pub const X_H: usize = 4;
/// Number of rigid-body states in the reduced state.
pub const RIGID_STATES: usize = 5;

/// What to build.
#[derive(Clone, Debug, PartialEq)]
pub struct LpvSpec {
    /// Number of models (≥ 2), equally spaced from the hover to the cruise tilt.
    pub models: usize,
    /// Cruise speed `V_c` at the cruise tilt \[m/s\].
    pub cruise_speed_mps: f64,
    /// Altitude of the trims \[m\].
    pub altitude_m: f64,
    /// Discretization step \[s\].
    pub step_s: f64,
}

/// One coordinate of the reduced model: its members in the full linear state (or input)
/// with their signs.
#[derive(Clone, Debug, PartialEq)]
pub struct Coordinate {
    /// Name, with the unit.
    pub name: String,
    /// `(full index, sign)` of each member.
    pub members: Vec<(usize, f64)>,
}

/// One grid model.
#[derive(Clone, Debug, PartialEq)]
pub struct GridModel {
    /// Tilt of the tilting rotors \[rad\].
    pub tilt_rad: f64,
    /// Corridor airspeed \[m/s\].
    pub speed_mps: f64,
    /// Continuous A (reduced).
    pub a_c: Mat,
    /// Continuous B (reduced).
    pub b_c: Mat,
    /// Discrete A.
    pub a: Mat,
    /// Discrete B.
    pub b: Mat,
    /// Equilibrium state.
    pub x0: Vec<f64>,
    /// Equilibrium input.
    pub u0: Vec<f64>,
    /// Richardson error estimate of the linearization.
    pub jacobian_error: f64,
    /// The trimmed aircraft state.
    pub trim_state: AircraftState,
    /// The trimmed commands.
    pub trim_commands: Commands,
}

/// The model interpolated at one tilt.
#[derive(Clone, Debug, PartialEq)]
pub struct Scheduled {
    /// Discrete A(ρ).
    pub a: Mat,
    /// Discrete B(ρ).
    pub b: Mat,
    /// Equilibrium state x₀(ρ).
    pub x0: Vec<f64>,
    /// Equilibrium input u₀(ρ).
    pub u0: Vec<f64>,
}

/// The LPV model (module header).
#[derive(Clone, Debug, PartialEq)]
pub struct LpvModel {
    /// What was built.
    pub spec: LpvSpec,
    /// Reduced states.
    pub states: Vec<Coordinate>,
    /// Reduced inputs.
    pub inputs: Vec<Coordinate>,
    /// Mirror groups of rotors (bit masks), in input order.
    pub rotor_groups: Vec<u16>,
    /// The pitch surfaces (bit mask).
    pub pitch_surfaces: u16,
    /// The tilting rotors (bit mask).
    pub tilting: u16,
    /// Hover tilt of the tilting rotors \[rad\].
    pub hover_tilt_rad: f64,
    /// Cruise tilt of the tilting rotors \[rad\].
    pub cruise_tilt_rad: f64,
    /// Grid models, in increasing tilt.
    pub models: Vec<GridModel>,
}

fn members(mask: u16, offset: usize) -> Vec<(usize, f64)> {
    (0..16)
        .filter(|i| mask >> i & 1 == 1)
        .map(|i| (offset + i, 1.0))
        .collect()
}

impl LpvModel {
    /// Trims, linearizes, reduces and discretizes the grid of `spec` for `a`
    /// (module header).
    pub fn build(a: &Aircraft, spec: &LpvSpec) -> Result<Self> {
        let bad = |key: &str, r: String| Error::config(&a.path, key, r);
        if spec.models < 2 || spec.models > 91 {
            return Err(bad(
                "controller.models",
                format!("need 2 to 91 models, got {}", spec.models),
            ));
        }
        if !(spec.cruise_speed_mps.is_finite() && spec.cruise_speed_mps > 0.0) {
            return Err(bad(
                "controller.cruise_speed_mps",
                format!("must be positive, got {}", spec.cruise_speed_mps),
            ));
        }
        if !(spec.step_s.is_finite() && spec.step_s > 0.0) {
            return Err(bad(
                "controller.rate_hz",
                format!("the step must be positive, got {} s", spec.step_s),
            ));
        }
        let tilting = tilting_mask(a);
        let Some(first_tilting) = (0..a.rotors.len()).find(|&i| tilting >> i & 1 == 1) else {
            return Err(bad(
                "rotors",
                "the LPV transition model needs a tilting rotor".into(),
            ));
        };
        let (hover, cruise) = (
            a.rotors[first_tilting].hover_tilt_rad,
            a.rotors[first_tilting].cruise_tilt_rad,
        );
        if (hover - cruise).abs() < 1e-6 {
            return Err(bad(
                "rotors.tilt",
                "hover and cruise tilts are equal: no transition".into(),
            ));
        }
        let rotor_groups = mirror_groups(a, &[]);
        let pitch_surfaces = pitch_surface_mask(a);

        // Reduced coordinates.
        let mut states = vec![
            Coordinate {
                name: "u_mps".into(),
                members: vec![(0, 1.0)],
            },
            Coordinate {
                name: "w_mps".into(),
                members: vec![(2, 1.0)],
            },
            Coordinate {
                name: "q_radps".into(),
                members: vec![(4, 1.0)],
            },
            Coordinate {
                name: "theta_rad".into(),
                members: vec![(7, 1.0)],
            },
            Coordinate {
                name: "altitude_m".into(),
                members: vec![(11, -1.0)],
            },
        ];
        let mut inputs = Vec::new();
        for (k, g) in rotor_groups.iter().enumerate() {
            states.push(Coordinate {
                name: format!("rotor_speed_group{}_revps", k + 1),
                members: members(*g, 12),
            });
            inputs.push(Coordinate {
                name: format!("rotor_speed_cmd_group{}_revps", k + 1),
                members: members(*g, 0),
            });
        }
        if pitch_surfaces != 0 {
            states.push(Coordinate {
                name: "pitch_surface_rad".into(),
                members: members(pitch_surfaces, 12 + 2 * MAX_ROTORS),
            });
            inputs.push(Coordinate {
                name: "pitch_surface_cmd_rad".into(),
                members: members(pitch_surfaces, 2 * MAX_ROTORS),
            });
        }

        // The corridor, from hover to cruise, trimmed in order (each warm-started from the
        // previous point).
        let n = spec.models;
        let grid: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let f = i as f64 / (n - 1) as f64;
                (hover + f * (cruise - hover), f * spec.cruise_speed_mps)
            })
            .collect();
        let line: Vec<TrimRequest> = grid
            .iter()
            .map(|&(tilt, v)| TrimRequest {
                max_pitch_rad: DEFAULT_MAX_PITCH_RAD,
                ..TrimRequest::level(v, TiltSetting::Given(tilt), spec.altitude_m)
            })
            .collect();
        let trims = trim_line(a, &line, true)?;
        let env = environment_at(spec.altitude_m);
        let mut models = Vec::with_capacity(n);
        for (o, &(tilt, v)) in trims.iter().zip(&grid) {
            if !o.converged() {
                return Err(Error::Run(format!(
                    "LPV model: the level trim at tilt {:.1}° and {v:.2} m/s did not \
                     converge (residual {:.3e}); the corridor V(δ) = V_c (δ_h − δ)/(δ_h − δ_c) \
                     must trim at every grid tilt",
                    tilt / DEG,
                    o.result.residual_norm
                )));
            }
            let lin = linearize(&a.model, &env, &o.operating_point());
            let frame = Frame::at(&env, &o.result.state);
            let x_full = frame.to_lin(&o.result.state);
            let u_full = input_of(&o.result.commands);
            let reduce =
                |row: &Coordinate, col: &[(usize, f64)], m: &dyn Fn(usize, usize) -> f64| {
                    let (ri, rs) = row.members[0];
                    col.iter().map(|&(ci, cs)| rs * cs * m(ri, ci)).sum::<f64>()
                };
            let mut a_c = Mat::from_fn(states.len(), states.len(), |i, j| {
                reduce(&states[i], &states[j].members, &|r, c| lin.a[(r, c)])
            });
            let mut b_c = Mat::from_fn(states.len(), inputs.len(), |i, j| {
                reduce(&states[i], &inputs[j].members, &|r, c| lin.b[(r, c)])
            });
            // Motor rows from the motor law itself (module header).
            for (k, g) in rotor_groups.iter().enumerate() {
                let tau = a.model.rotors[g.trailing_zeros() as usize]
                    .motor
                    .time_constant_s
                    .max(fdm_core::motor::MIN_TIME_CONSTANT_S);
                let row = RIGID_STATES + k;
                for j in 0..states.len() {
                    *a_c.at_mut(row, j) = if j == row { -1.0 / tau } else { 0.0 };
                }
                for j in 0..inputs.len() {
                    *b_c.at_mut(row, j) = if j == k { 1.0 / tau } else { 0.0 };
                }
            }
            let mut x0: Vec<f64> = states
                .iter()
                .map(|s| {
                    let (i, sgn) = s.members[0];
                    sgn * x_full[i]
                })
                .collect();
            x0[X_H] = spec.altitude_m;
            let u0: Vec<f64> = inputs.iter().map(|c| u_full[c.members[0].0]).collect();
            let (a_d, b_d) = zoh(&a_c, &b_c, spec.step_s);
            models.push(GridModel {
                tilt_rad: tilt,
                speed_mps: v,
                a_c,
                b_c,
                a: a_d,
                b: b_d,
                x0,
                u0,
                jacobian_error: lin.a_error.max(lin.b_error),
                trim_state: o.result.state,
                trim_commands: o.result.commands,
            });
        }
        models.sort_by(|p, q| p.tilt_rad.total_cmp(&q.tilt_rad));
        Ok(Self {
            spec: spec.clone(),
            states,
            inputs,
            rotor_groups,
            pitch_surfaces,
            tilting,
            hover_tilt_rad: hover,
            cruise_tilt_rad: cruise,
            models,
        })
    }

    /// Number of reduced states.
    pub fn state_len(&self) -> usize {
        self.states.len()
    }

    /// Number of reduced inputs.
    pub fn input_len(&self) -> usize {
        self.inputs.len()
    }

    /// The neighbouring grid models of `tilt_rad` and the weight `λ` of the upper one
    /// (clamped to the grid).
    pub fn bracket(&self, tilt_rad: f64) -> (usize, usize, f64) {
        let m = &self.models;
        let last = m.len() - 1;
        if !tilt_rad.is_finite() || tilt_rad <= m[0].tilt_rad {
            return (0, 0, 0.0);
        }
        if tilt_rad >= m[last].tilt_rad {
            return (last, last, 0.0);
        }
        let i = m
            .windows(2)
            .position(|w| tilt_rad < w[1].tilt_rad)
            .unwrap_or(last - 1);
        let lam = (tilt_rad - m[i].tilt_rad) / (m[i + 1].tilt_rad - m[i].tilt_rad);
        (i, i + 1, lam)
    }

    /// An empty [`Scheduled`] of the right sizes.
    pub fn scheduled(&self) -> Scheduled {
        let (n, m) = (self.state_len(), self.input_len());
        Scheduled {
            a: Mat::zeros(n, n),
            b: Mat::zeros(n, m),
            x0: vec![0.0; n],
            u0: vec![0.0; m],
        }
    }

    /// Interpolates the model at `tilt_rad` into `out` [S 51] (module header).
    pub fn interpolate(&self, tilt_rad: f64, out: &mut Scheduled) {
        let (i, j, lam) = self.bracket(tilt_rad);
        let (p, q) = (&self.models[i], &self.models[j]);
        let mix = |o: &mut [f64], a: &[f64], b: &[f64]| {
            for ((o, a), b) in o.iter_mut().zip(a).zip(b) {
                *o = a + lam * (b - a);
            }
        };
        mix(&mut out.a.data, &p.a.data, &q.a.data);
        mix(&mut out.b.data, &p.b.data, &q.b.data);
        mix(&mut out.x0, &p.x0, &q.x0);
        mix(&mut out.u0, &p.u0, &q.u0);
    }

    /// The corridor speed at `tilt_rad` \[m/s\] (module header), clamped to `[0, V_c]`.
    pub fn corridor_speed_mps(&self, tilt_rad: f64) -> f64 {
        let f = ((self.hover_tilt_rad - tilt_rad) / (self.hover_tilt_rad - self.cruise_tilt_rad))
            .clamp(0.0, 1.0);
        f * self.spec.cruise_speed_mps
    }
}
