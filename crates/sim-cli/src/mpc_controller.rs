//! Adaptive LPV model-predictive transition control as a SIL controller
//! (`[controller] kind = "mpc"`, METHODS §5).
//!
//! # Each tick
//! 1. The scheduling tilt ρ is the tilt of the first tilting rotor as the controller's
//!    actuator model has it: the aircraft file's own first-order, rate-limited tilt,
//!    motor and surface models ([`fdm_core::actuator`], [`fdm_core::motor`]) driven by
//!    the commands the controller sent (the sensor suite has no tilt resolver, rotor
//!    tachometer or surface position sensor; without failures the model reproduces the
//!    plant's actuators).
//! 2. The LPV model is interpolated at ρ ([`crate::lpv_model`]) and the measured state is
//!    formed: `u, w` from the GPS velocity rotated into body axes with the IMU attitude,
//!    `q` and `θ` from the IMU, `h` from the barometer, rotor speeds and the pitch-surface
//!    position from the actuator model.
//! 3. The reference: speed `V_ref` from `autopilot.speed_mps` (else the corridor speed
//!    at ρ) along the trim's flight path, `u_ref = u₀ + (V_ref − V₀) cos α₀`,
//!    `w_ref = w₀ + (V_ref − V₀) sin α₀`; pitch θ₀(ρ); `q = 0`; and the vertical-speed
//!    law of \[S\] `v_z = −k_h ΔH` (k_h = 0.3 /s) as the output
//!    `y_vz = ḣ + k_h (h − h_ref)` weighted to zero, with the linearized
//!    `ḣ = sin θ₀ ũ − cos θ₀ w̃ + (u₀ cos θ₀ + w₀ sin θ₀) θ̃`; `h_ref` from
//!    `autopilot.altitude_m`, else the altitude at engagement, plus the integral of the
//!    altitude error (gain `ki_altitude_per_s`, 0.3 /s, clamped to ±10 m), which removes
//!    the bias of the interpolated equilibria.
//! 4. The condensed QP over the horizon ([`crate::mpc`]) with the input bounds (rotor
//!    speeds within the motors' limits, the pitch surface within
//!    `±pitch_surface_limit_rad`, 0.1 rad as in \[S\]) and rate bounds; its first input is
//!    applied. The terminal weight is the discrete Riccati solution of each grid model
//!    ([`crate::discrete::dare`]), interpolated like the model: with a 5-step horizon
//!    of 1 ms the QP then equals the infinite-horizon LQ law wherever no bound is
//!    active (without it a 5 ms horizon sees almost none of the response).
//! 5. The tilt commands are the scenario's (`tilt_deg.*`, the 2°/s schedule); the
//!    other surfaces keep the scenario's commands.
//!
//! # The hand-over
//! One controller flies the whole schedule: at the end of the transition the scheduling
//! parameter reaches the cruise model and stays there, so no law is switched and there is
//! no switching transient (the published controller switches to an LTI cruise law at
//! 45 s, METHODS §5).
//!
//! # Fallback
//! A QP that clarabel does not solve (`PrimalInfeasible`, `MaxIterations`,
//! `NumericalError`, …) is not applied. The controller applies the next input of the last
//! accepted plan (the plan shifted by one step); once that plan is used up, it moves the
//! inputs toward the trim `u₀(ρ)` within the rate bounds and the input bounds (hold trim).
//! The first failed step of every episode is reported as an event with its time and the
//! solver status, and the return to solved QPs with the episode's length; the count of
//! failed solves is an internal signal (`qp_failures`).
use crate::aircraft_file::Aircraft;
use crate::controller::{Controller, ControllerSetup, PilotInput};
use crate::discrete::{dare, Mat};
use crate::error::{Error, Result};
use crate::lpv_model::{LpvModel, LpvSpec, Scheduled, X_H, X_Q, X_THETA, X_U, X_W};
use crate::mpc::{condense, MpcData, QpSolver};
use crate::sensors::SensorFrame;
use fdm_core::motor::MotorHealth;
use fdm_core::tiltrotor::{Commands, MAX_ROTORS, MAX_SURFACES};
use std::time::Instant;

pub use crate::mpc_settings::MpcSettings;

/// Per-step timing and status, for benchmarks and summaries.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MpcStats {
    /// Wall time of each step's condensing and QP solve \[s\].
    pub step_times_s: Vec<f64>,
    /// Wall time of each step's QP solve alone \[s\].
    pub solve_times_s: Vec<f64>,
    /// Interior-point iterations of each step.
    pub iterations: Vec<u32>,
    /// QPs not solved.
    pub failures: u64,
    /// Steps flown on the fallback.
    pub fallback_steps: u64,
}

/// The MPC controller (module header).
pub struct MpcController {
    settings: MpcSettings,
    lpv: LpvModel,
    terminal: Vec<Mat>,
    r: Mat,
    solver: QpSolver,
    aircraft: Aircraft,
    period_s: f64,
    // Run state.
    act: Commands,
    applied: Vec<f64>,
    plan: Vec<f64>,
    plan_next: usize,
    engaged: bool,
    h_ref0: f64,
    speed_integral_mps: f64,
    altitude_integral_m: f64,
    in_fallback: Option<(f64, u64)>,
    events: Vec<(f64, String)>,
    stats: MpcStats,
    sched: Scheduled,
    last_status: &'static str,
    last_tilt_rad: f64,
    last_v_ref: f64,
    last_theta_ref: f64,
    last_iterations: u32,
}

impl std::fmt::Debug for MpcController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MpcController")
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

fn status_name(s: clarabel::solver::SolverStatus) -> &'static str {
    use clarabel::solver::SolverStatus as S;
    match s {
        S::Unsolved => "Unsolved",
        S::Solved => "Solved",
        S::PrimalInfeasible => "PrimalInfeasible",
        S::DualInfeasible => "DualInfeasible",
        S::AlmostSolved => "AlmostSolved",
        S::AlmostPrimalInfeasible => "AlmostPrimalInfeasible",
        S::AlmostDualInfeasible => "AlmostDualInfeasible",
        S::MaxIterations => "MaxIterations",
        S::MaxTime => "MaxTime",
        S::NumericalError => "NumericalError",
        S::InsufficientProgress => "InsufficientProgress",
        S::CallbackTerminated => "CallbackTerminated",
    }
}

impl MpcController {
    /// Builds the LPV model and the terminal weights for `aircraft` at a control period
    /// of `period_s`.
    pub fn new(aircraft: &Aircraft, settings: MpcSettings, period_s: f64) -> Result<Self> {
        let bad = |key: &str, r: String| Error::config(&aircraft.path, key, r);
        if settings.horizon == 0 || settings.horizon > 100 {
            return Err(bad(
                "controller.horizon",
                format!("must be 1 to 100 steps, got {}", settings.horizon),
            ));
        }
        let lpv = LpvModel::build(
            aircraft,
            &LpvSpec {
                models: settings.models,
                cruise_speed_mps: settings.cruise_speed_mps,
                altitude_m: settings.altitude_m,
                step_s: period_s,
            },
        )?;
        let m = lpv.input_len();
        let r = Mat::diag(
            &(0..m)
                .map(|j| {
                    if j < lpv.rotor_groups.len() {
                        settings.r_rotor
                    } else {
                        settings.r_surface
                    }
                })
                .collect::<Vec<_>>(),
        );
        let mut terminal = Vec::with_capacity(lpv.models.len());
        for g in &lpv.models {
            let q = stage_weight(&settings, lpv.state_len(), &g.x0);
            let p = dare(&g.a, &g.b, &q, &r).ok_or_else(|| {
                Error::Run(format!(
                    "MPC: no stabilizing Riccati solution for the model at tilt {:.1}° \
                     ({:.2} m/s): the reduced model is not stabilizable or the weights not \
                     detectable",
                    g.tilt_rad.to_degrees(),
                    g.speed_mps
                ))
            })?;
            terminal.push(p);
        }
        let sched = lpv.scheduled();
        Ok(Self {
            solver: QpSolver::new(
                m,
                settings.horizon,
                settings.max_iter,
                settings.qp_tolerance,
            ),
            settings,
            terminal,
            r,
            aircraft: aircraft.clone(),
            period_s,
            act: Commands::default(),
            applied: vec![0.0; m],
            plan: Vec::new(),
            plan_next: 0,
            engaged: false,
            h_ref0: 0.0,
            speed_integral_mps: 0.0,
            altitude_integral_m: 0.0,
            in_fallback: None,
            events: Vec::new(),
            stats: MpcStats::default(),
            sched,
            last_status: "",
            last_tilt_rad: 0.0,
            last_v_ref: 0.0,
            last_theta_ref: 0.0,
            last_iterations: 0,
            lpv,
        })
    }

    /// The LPV model flown.
    pub fn lpv(&self) -> &LpvModel {
        &self.lpv
    }

    /// The terminal weights of the grid models.
    pub fn terminal_weights(&self) -> &[Mat] {
        &self.terminal
    }

    /// Timing and status since the last reset.
    pub fn stats(&self) -> &MpcStats {
        &self.stats
    }

    /// The settings.
    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// The input bounds (absolute) and per-step rate bounds.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let s = &self.settings;
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        let mut du = Vec::new();
        for &g in &self.lpv.rotor_groups {
            let i = g.trailing_zeros() as usize;
            let motor = &self.aircraft.model.rotors[i].motor;
            lo.push(motor.min_speed_revps);
            hi.push(motor.max_speed_revps);
            du.push(s.rotor_accel_revps2 * self.period_s);
        }
        if self.lpv.pitch_surfaces != 0 {
            lo.push(-s.pitch_surface_limit_rad);
            hi.push(s.pitch_surface_limit_rad);
            du.push(s.pitch_surface_rate_radps * self.period_s);
        }
        (lo, hi, du)
    }

    /// The reduced inputs of a command set.
    fn reduced_inputs(&self, c: &Commands) -> Vec<f64> {
        let mut u: Vec<f64> = self
            .lpv
            .rotor_groups
            .iter()
            .map(|g| c.rotor_speed_revps[g.trailing_zeros() as usize])
            .collect();
        if self.lpv.pitch_surfaces != 0 {
            u.push(c.surface_rad[self.lpv.pitch_surfaces.trailing_zeros() as usize]);
        }
        u
    }

    fn emit(&mut self, t_s: f64, text: String) {
        self.events.push((t_s, text));
    }

    /// The next input when the QP failed (module header): the last plan shifted, then
    /// the trim approached within the rate and input bounds.
    fn fallback(&mut self, lo: &[f64], hi: &[f64], du: &[f64]) -> Vec<f64> {
        let m = self.lpv.input_len();
        if self.plan_next < self.settings.horizon && self.plan.len() == m * self.settings.horizon {
            let k = self.plan_next;
            self.plan_next += 1;
            return self.plan[k * m..(k + 1) * m].to_vec();
        }
        (0..m)
            .map(|j| {
                let target = self.sched.u0[j].clamp(lo[j].min(hi[j]), hi[j].max(lo[j]));
                let prev = self.applied[j];
                prev + (target - prev).clamp(-du[j], du[j])
            })
            .collect()
    }
}

/// The stage weight at the equilibrium `x0` (module header: the state weights and the
/// vertical-speed law output).
pub fn stage_weight(s: &MpcSettings, n: usize, x0: &[f64]) -> Mat {
    let mut q = Mat::zeros(n, n);
    *q.at_mut(X_U, X_U) += s.q_u;
    *q.at_mut(X_W, X_W) += s.q_w;
    *q.at_mut(X_Q, X_Q) += s.q_q;
    *q.at_mut(X_THETA, X_THETA) += s.q_theta;
    *q.at_mut(X_H, X_H) += s.q_h;
    let c = climb_row(s, n, x0);
    for i in 0..n {
        for j in 0..n {
            *q.at_mut(i, j) += s.q_vz * c[i] * c[j];
        }
    }
    q
}

/// The row `c` of `y_vz = c x̃ = ḣ + k_h (h − h_ref)` at the equilibrium `x0`.
pub fn climb_row(s: &MpcSettings, n: usize, x0: &[f64]) -> Vec<f64> {
    let (u0, w0, th0) = (x0[X_U], x0[X_W], x0[X_THETA]);
    let mut c = vec![0.0; n];
    c[X_U] = th0.sin();
    c[X_W] = -th0.cos();
    c[X_THETA] = u0 * th0.cos() + w0 * th0.sin();
    c[X_H] = s.climb_gain_per_s;
    c
}

/// Body velocity from a NED velocity and 3-2-1 Euler angles.
fn body_velocity(v_ned: [f64; 3], roll: f64, pitch: f64, yaw: f64) -> [f64; 3] {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sp, cp) = yaw.sin_cos();
    let [n, e, d] = v_ned;
    // C_bn = R_x(φ) R_y(θ) R_z(ψ).
    let x1 = cp * n + sp * e;
    let y1 = -sp * n + cp * e;
    let x2 = ct * x1 - st * d;
    let z2 = st * x1 + ct * d;
    [x2, cf * y1 + sf * z2, -sf * y1 + cf * z2]
}

impl Controller for MpcController {
    fn name(&self) -> &str {
        "mpc"
    }

    fn reset(&mut self, setup: &ControllerSetup<'_>) {
        self.act = setup.initial_commands;
        self.applied = self.reduced_inputs(&setup.initial_commands);
        self.plan.clear();
        self.plan_next = 0;
        self.engaged = false;
        self.speed_integral_mps = 0.0;
        self.altitude_integral_m = 0.0;
        self.in_fallback = None;
        self.events.clear();
        self.stats = MpcStats::default();
        self.period_s = setup.period_s;
    }

    fn step(&mut self, t_s: f64, sensors: &SensorFrame, pilot: &PilotInput) -> Commands {
        let started = Instant::now();
        let n = self.lpv.state_len();
        let m = self.lpv.input_len();
        let imu = &sensors.imu.value;
        if !self.engaged {
            self.h_ref0 = if sensors.baro_altitude_m.valid {
                sensors.baro_altitude_m.value
            } else {
                self.settings.altitude_m
            };
            self.engaged = true;
        }
        // 1–2. Scheduling and the interpolated model.
        let tilt_index = (0..MAX_ROTORS).find(|&i| self.lpv.tilting >> i & 1 == 1);
        let rho = tilt_index.map_or(self.lpv.hover_tilt_rad, |i| self.act.tilt_rad[i]);
        self.lpv.interpolate(rho, &mut self.sched);
        let (gi, gj, lam) = self.lpv.bracket(rho);
        let p = self.terminal[gi]
            .add_scaled(lam, &self.terminal[gj].add_scaled(-1.0, &self.terminal[gi]));
        let x0 = self.sched.x0.clone();
        let q = stage_weight(&self.settings, n, &x0);
        let vb = body_velocity(
            [
                sensors.gps.value.v_ned_mps.x,
                sensors.gps.value.v_ned_mps.y,
                sensors.gps.value.v_ned_mps.z,
            ],
            imu.euler.roll_rad,
            imu.euler.pitch_rad,
            imu.euler.yaw_rad,
        );
        let mut x = vec![0.0; n];
        x[X_U] = vb[0];
        x[X_W] = vb[2];
        x[X_Q] = imu.omega_b_radps.y;
        x[X_THETA] = imu.euler.pitch_rad;
        x[X_H] = sensors.baro_altitude_m.value;
        let act_now = self.reduced_inputs(&self.act);
        // The actuator states follow the reduced inputs' order (groups, then surface).
        x[crate::lpv_model::RIGID_STATES..].copy_from_slice(&act_now);
        // 3. Reference.
        let h_ref = pilot.autopilot("altitude_m").unwrap_or(self.h_ref0);
        let v0 = x0[X_U].hypot(x0[X_W]);
        let alpha0 = x0[X_W].atan2(x0[X_U]);
        let v_ref = pilot
            .autopilot("speed_mps")
            .unwrap_or_else(|| self.lpv.corridor_speed_mps(rho));
        // Integral action on the speed and altitude errors (added to the references, so
        // that a ramp in speed and the bias of the interpolated equilibria leave no
        // steady error), clamped to ±10 m/s and ±10 m.
        let speed = x[X_U].hypot(x[X_W]);
        let dt = self.period_s;
        self.speed_integral_mps = (self.speed_integral_mps
            + self.settings.ki_speed_per_s * (v_ref - speed) * dt)
            .clamp(-10.0, 10.0);
        self.altitude_integral_m = (self.altitude_integral_m
            + self.settings.ki_altitude_per_s * (h_ref - x[X_H]) * dt)
            .clamp(-10.0, 10.0);
        let dv = v_ref + self.speed_integral_mps - v0;
        let mut r = vec![0.0; n];
        r[X_U] = dv * alpha0.cos();
        r[X_W] = dv * alpha0.sin();
        // y_vz = c x̃ with x̃_h = h − x₀_h; shift so that the law reads h − h_ref.
        r[X_H] = h_ref + self.altitude_integral_m - x0[X_H];
        let xt: Vec<f64> = x.iter().zip(&x0).map(|(a, b)| a - b).collect();
        // 4. Bounds and the QP.
        let (lo, hi, du) = self.bounds();
        let u0 = self.sched.u0.clone();
        let lo_t: Vec<f64> = lo.iter().zip(&u0).map(|(a, b)| a - b).collect();
        let hi_t: Vec<f64> = hi.iter().zip(&u0).map(|(a, b)| a - b).collect();
        let prev_t: Vec<f64> = self.applied.iter().zip(&u0).map(|(a, b)| a - b).collect();
        let data = MpcData {
            a: &self.sched.a,
            b: &self.sched.b,
            q: &q,
            p: &p,
            r: &self.r,
            x0: &xt,
            x_ref: &r,
            u_min: &lo_t,
            u_max: &hi_t,
            du_max: &du,
            u_prev: &prev_t,
        };
        let c = condense(&data, self.settings.horizon);
        let solve_started = Instant::now();
        let sol = self.solver.solve(&c);
        self.stats
            .solve_times_s
            .push(solve_started.elapsed().as_secs_f64());
        self.stats.iterations.push(sol.iterations);
        self.last_status = status_name(sol.status);
        self.last_iterations = sol.iterations;
        let u_new = if sol.accepted() {
            if let Some((t0, steps)) = self.in_fallback.take() {
                self.emit(
                    t_s,
                    format!(
                        "MPC: QP solved again after {steps} fallback steps since t = {t0:.3} s"
                    ),
                );
            }
            self.plan = (0..self.settings.horizon)
                .flat_map(|k| (0..m).map(move |j| (k, j)))
                .map(|(k, j)| sol.u[k * m + j] + u0[j])
                .collect();
            self.plan_next = 1;
            self.plan[..m].to_vec()
        } else {
            self.stats.failures += 1;
            self.stats.fallback_steps += 1;
            match self.in_fallback.as_mut() {
                Some((_, steps)) => *steps += 1,
                None => {
                    self.in_fallback = Some((t_s, 1));
                    let text = format!(
                        "MPC: QP not solved at t = {t_s:.3} s (clarabel status {}); fallback: \
                         the last feasible plan shifted, then hold trim",
                        self.last_status
                    );
                    self.emit(t_s, text);
                }
            }
            self.fallback(&lo, &hi, &du)
        };
        self.applied = u_new;
        // 5. Commands.
        let mut cmd = pilot.actuators;
        for (k, &g) in self.lpv.rotor_groups.iter().enumerate() {
            for i in 0..MAX_ROTORS {
                if g >> i & 1 == 1 {
                    cmd.rotor_speed_revps[i] = self.applied[k];
                }
            }
        }
        if self.lpv.pitch_surfaces != 0 {
            for j in 0..MAX_SURFACES {
                if self.lpv.pitch_surfaces >> j & 1 == 1 {
                    cmd.surface_rad[j] = self.applied[m - 1];
                }
            }
        }
        // The actuator model, advanced over the tick.
        let model = &self.aircraft.model;
        for i in 0..model.rotors_used() {
            let ru = &model.rotors[i];
            self.act.rotor_speed_revps[i] = ru.motor.step(
                self.act.rotor_speed_revps[i],
                cmd.rotor_speed_revps[i],
                MotorHealth::Healthy,
                self.period_s,
            );
            self.act.tilt_rad[i] =
                ru.tilt
                    .step(self.act.tilt_rad[i], cmd.tilt_rad[i], self.period_s);
        }
        for j in 0..model.surface_count() {
            self.act.surface_rad[j] = model.surface_actuators[j].step(
                self.act.surface_rad[j],
                cmd.surface_rad[j],
                self.period_s,
            );
        }
        self.last_tilt_rad = rho;
        self.last_v_ref = v_ref;
        self.last_theta_ref = x0[X_THETA];
        self.stats
            .step_times_s
            .push(started.elapsed().as_secs_f64());
        cmd
    }

    fn mode(&self) -> &str {
        if self.in_fallback.is_some() {
            "fallback"
        } else {
            "lpv mpc"
        }
    }

    fn internals(&self, out: &mut Vec<(&'static str, f64)>) {
        out.extend([
            ("schedule_tilt_deg", self.last_tilt_rad.to_degrees()),
            ("speed_ref_mps", self.last_v_ref),
            ("pitch_ref_deg", self.last_theta_ref.to_degrees()),
            ("qp_iterations", f64::from(self.last_iterations)),
            ("qp_failures", self.stats.failures as f64),
            (
                "qp_solve_time_us",
                self.stats.solve_times_s.last().copied().unwrap_or(0.0) * 1e6,
            ),
        ]);
    }

    fn take_events(&mut self, out: &mut Vec<(f64, String)>) {
        out.append(&mut self.events);
    }
}
