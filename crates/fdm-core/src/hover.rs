//! Hover thrust distribution: the per-rotor thrusts that hold a tilt-rotor in hover at
//! zero airspeed (METHODS §1.3 "hover control effectiveness" [B 3.46] and the
//! vertical-take-off trim of §2 [S 49–50], without the vertical acceleration).
//!
//! # Frames and units
//! Body axes (x forward, y right, z down), moments about the whole-vehicle centre of
//! gravity `c` at the given tilts; thrust T \[N\], lengths \[m\], speeds n \[rev/s\].
//!
//! # Equations
//! Rotor i has its hub at `p_i`, thrust axis `x_i` (unit, body axes; `-z` at δ = 90°),
//! spin sign `s_i` (+1 clockwise seen along `x_i`, see [`crate::propeller`]) and, at zero
//! inflow, the torque-to-thrust ratio `k_i = Q_i / T_i` \[m\] (independent of n for every
//! thrust model: `c_Q0/c_T0` (linear), `c_P(0) D / (2π c_T(0))` (table),
//! `C_Q R / C_T` (constant)). Per unit thrust it gives the force `x_i` and the moment
//! about the CG `(p_i − c) × x_i − s_i k_i x_i` (thrust arm plus reaction torque).
//! Hover asks for the upward force to equal the weight W and the three moments to vanish:
//!
//! ```text
//! A T = b,   A = [ −x_i,z ; (p_i − c) × x_i − s_i k_i x_i ]  (4 × n),   b = (W, 0, 0, 0)
//! ```
//!
//! Among the solutions the minimum-norm one (Moore–Penrose, as in the vertical-take-off
//! trim of [S 49–50]): `T = Aᵀ (A Aᵀ)⁺ b`. The three moment rows are divided by a
//! reference length `ℓ = max |p_i − c|` first, so that the 4 × 4 Gram matrix `G = A Aᵀ` is
//! well scaled; `G⁺` comes from its symmetric eigendecomposition, dropping eigenvalues
//! below [`SINGULAR_RATIO`] × the largest. With full rank this is `Aᵀ G⁻¹ b`. A layout of
//! lower rank whose equations stay consistent (e.g. four rotors where the yaw row is a
//! combination of the roll and pitch rows: the diagonal-pair failure of [S §5.1]) still
//! gets its minimum-norm solution, reported with [`ThrustDistribution::rank`] < 4.
//! The outcome is [`HoverStatus::Singular`] when the equations cannot all be met — the
//! residual `|A T − b|` exceeds [`RESIDUAL_TOLERANCE`] × W (fewer independent rotors than
//! the loads need, all hubs on a line with the CG off it, …) — and
//! [`HoverStatus::NegativeThrust`] when a thrust comes out below `−10⁻⁹ W` (the
//! minimum-norm solution would need a rotor to push down; a bounded allocation might
//! still exist). Horizontal force components of tilted rotors are not balanced; they are
//! reported as [`HoverSolution::residual_force_b_n`].
//!
//! Rotor speeds follow from each propeller's
//! [`crate::propeller::Propeller::speed_for_thrust_revps`] at zero inflow, limited by the
//! motor's maximum speed ([`HoverStatus::SpeedLimit`] when a thrust is out of reach).
//!
//! Nothing panics and nothing allocates: non-finite inputs give
//! [`HoverStatus::InvalidInput`] with zero thrusts.
use crate::propeller::{Propeller, RotorInflow};
use crate::rigid_body::MassProperties;
use crate::rotor_coupling::{couple, RotorBody, RotorMotion, RotorPose};
use crate::tiltrotor::{TiltRotor, MAX_ROTORS};
use nalgebra::{Matrix4, SMatrix, Vector3, Vector4};

/// Eigenvalues of the scaled `A Aᵀ` below this fraction of the largest are dropped from
/// the pseudo-inverse (they count as rank deficiency).
pub const SINGULAR_RATIO: f64 = 1.0e-10;

/// Largest residual `|A T − b|` (scaled rows) accepted as balanced, relative to the weight.
pub const RESIDUAL_TOLERANCE: f64 = 1.0e-6;

/// Relative tolerance on negative thrusts: `T_i < −NEGATIVE_TOLERANCE · W` is infeasible,
/// smaller negative values (round-off) are set to 0.
pub const NEGATIVE_TOLERANCE: f64 = 1.0e-9;

/// One rotor as the hover distribution sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoverRotor {
    /// Hub position, body axes, from the reference point \[m\].
    pub hub_b_m: Vector3<f64>,
    /// Unit thrust axis `x_r`, body axes \[-\].
    pub thrust_axis_b: Vector3<f64>,
    /// Reaction torque on the airframe along `x_r` per unit thrust \[m\]: `−s Q/T` at zero
    /// inflow (negative for a clockwise rotor absorbing power).
    pub reaction_torque_per_thrust_m: f64,
}

/// Outcome of a hover distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HoverStatus {
    /// Every thrust is non-negative and every speed within its motor's limit.
    Feasible,
    /// The thrusts balance the aircraft, but this rotor's thrust needs more than its
    /// motor's maximum speed (its speed is reported as 0 and not reachable).
    SpeedLimit {
        /// Index of the first rotor out of reach.
        rotor: usize,
    },
    /// The minimum-norm solution needs this rotor (the most negative) to push down.
    NegativeThrust {
        /// Index of the rotor with the most negative thrust.
        rotor: usize,
    },
    /// The equations cannot all be met (rank-deficient and inconsistent): weight and
    /// moments cannot all be balanced.
    Singular,
    /// A propeller makes no positive thrust at zero inflow (its index).
    NoStaticThrust {
        /// Index of the rotor.
        rotor: usize,
    },
    /// Non-finite or non-physical input (weight, positions, axes), or no rotors.
    InvalidInput,
}

impl HoverStatus {
    /// True when the thrust distribution itself balances the aircraft
    /// ([`Self::Feasible`] or [`Self::SpeedLimit`]).
    pub fn balanced(&self) -> bool {
        matches!(self, Self::Feasible | Self::SpeedLimit { .. })
    }
}

/// Per-rotor thrusts from [`distribute`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustDistribution {
    /// Outcome.
    pub status: HoverStatus,
    /// Thrust of each rotor \[N\] (the first `count` entries; zero unless balanced, except
    /// for [`HoverStatus::NegativeThrust`] where the unclipped solution is kept).
    pub thrust_n: [f64; MAX_ROTORS],
    /// Number of rotors.
    pub count: usize,
    /// Rank of the 4 × n system (4 unless some equations are redundant) \[-\].
    pub rank: usize,
    /// Net force of the thrusts, body axes \[N\] (`z` ≈ −W when balanced).
    pub force_b_n: Vector3<f64>,
    /// Net moment of the thrusts and reaction torques about the CG, body axes \[N·m\].
    pub moment_cg_b_nm: Vector3<f64>,
}

impl ThrustDistribution {
    fn failed(status: HoverStatus, count: usize) -> Self {
        Self {
            status,
            thrust_n: [0.0; MAX_ROTORS],
            count,
            rank: 0,
            force_b_n: Vector3::zeros(),
            moment_cg_b_nm: Vector3::zeros(),
        }
    }
}

/// Minimum-norm hover thrusts of `rotors` (at most [`MAX_ROTORS`]; extra entries are
/// ignored) about the CG `cg_b_m` \[m\] for the weight `weight_n` \[N\] (equations in the
/// module header).
pub fn distribute(
    rotors: &[HoverRotor],
    cg_b_m: &Vector3<f64>,
    weight_n: f64,
) -> ThrustDistribution {
    let n = rotors.len().min(MAX_ROTORS);
    let rotors = rotors.get(..n).unwrap_or(&[]);
    let finite3 = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    let inputs_ok = n > 0
        && weight_n.is_finite()
        && weight_n > 0.0
        && finite3(cg_b_m)
        && rotors.iter().all(|r| {
            finite3(&r.hub_b_m)
                && finite3(&r.thrust_axis_b)
                && r.thrust_axis_b.norm() > 0.5
                && r.reaction_torque_per_thrust_m.is_finite()
        });
    if !inputs_ok {
        return ThrustDistribution::failed(HoverStatus::InvalidInput, n);
    }

    // Per-unit-thrust force and moment about the CG; reference length for scaling.
    let mut force = [Vector3::zeros(); MAX_ROTORS];
    let mut moment = [Vector3::zeros(); MAX_ROTORS];
    let mut ell: f64 = 0.0;
    for (i, r) in rotors.iter().enumerate() {
        let x = r.thrust_axis_b / r.thrust_axis_b.norm();
        let arm = r.hub_b_m - cg_b_m;
        ell = ell
            .max(arm.norm())
            .max(r.reaction_torque_per_thrust_m.abs());
        if let (Some(f), Some(m)) = (force.get_mut(i), moment.get_mut(i)) {
            *f = x;
            *m = arm.cross(&x) + x * r.reaction_torque_per_thrust_m;
        }
    }
    let ell = if ell > 0.0 { ell } else { 1.0 };

    // Scaled A (4 × MAX_ROTORS; unused columns are zero and do not change the solution).
    let mut a = SMatrix::<f64, 4, MAX_ROTORS>::zeros();
    for i in 0..n {
        let (f, m) = (force[i], moment[i] / ell);
        a[(0, i)] = -f.z;
        a[(1, i)] = m.x;
        a[(2, i)] = m.y;
        a[(3, i)] = m.z;
    }
    let g: Matrix4<f64> = a * a.transpose();
    if !g.iter().all(|x| x.is_finite()) {
        return ThrustDistribution::failed(HoverStatus::InvalidInput, n);
    }
    let Some(eig) = g.try_symmetric_eigen(f64::EPSILON, 1000) else {
        return ThrustDistribution::failed(HoverStatus::Singular, n);
    };
    let b = Vector4::new(weight_n, 0.0, 0.0, 0.0);
    let hi = eig.eigenvalues.max();
    if !(hi > 0.0 && hi.is_finite()) {
        return ThrustDistribution::failed(HoverStatus::Singular, n);
    }
    // λ = G⁺ b over the eigenvalues kept.
    let mut lambda = Vector4::zeros();
    let mut rank = 0;
    for k in 0..4 {
        let s = eig.eigenvalues[k];
        if s > SINGULAR_RATIO * hi {
            let v = eig.eigenvectors.column(k);
            lambda += v * (v.dot(&b) / s);
            rank += 1;
        }
    }
    let t = a.transpose() * lambda;
    let residual = (a * t - b).norm();
    if residual.is_nan() || residual > RESIDUAL_TOLERANCE * weight_n {
        return ThrustDistribution {
            rank,
            ..ThrustDistribution::failed(HoverStatus::Singular, n)
        };
    }

    let mut thrust = [0.0; MAX_ROTORS];
    let mut worst: Option<(usize, f64)> = None;
    for i in 0..n {
        let ti = t[i];
        if !ti.is_finite() {
            return ThrustDistribution::failed(HoverStatus::Singular, n);
        }
        if ti < -NEGATIVE_TOLERANCE * weight_n && worst.is_none_or(|(_, w)| ti < w) {
            worst = Some((i, ti));
        }
        thrust[i] = ti;
    }
    let status = match worst {
        Some((rotor, _)) => HoverStatus::NegativeThrust { rotor },
        None => {
            for x in thrust.iter_mut() {
                *x = x.max(0.0);
            }
            HoverStatus::Feasible
        }
    };
    let mut f_tot = Vector3::zeros();
    let mut m_tot = Vector3::zeros();
    for i in 0..n {
        f_tot += force[i] * thrust[i];
        m_tot += moment[i] * thrust[i];
    }
    ThrustDistribution {
        status,
        thrust_n: thrust,
        count: n,
        rank,
        force_b_n: f_tot,
        moment_cg_b_nm: m_tot,
    }
}

/// Reaction torque on the airframe along `x_r` per unit thrust at zero inflow \[m\]:
/// `−s Q/T` from the propeller's own loads at density `density_kgpm3` \[kg/m³\]; `None` when
/// it makes no positive static thrust.
pub fn reaction_torque_per_thrust_m(propeller: &Propeller, density_kgpm3: f64) -> Option<f64> {
    // Q/T does not depend on n at zero inflow; 10 rev/s keeps the numbers well scaled.
    let l = propeller.loads(
        &RotorInflow::from_air_velocity(Vector3::zeros()),
        10.0,
        density_kgpm3,
        340.0,
    );
    if l.thrust_n > 0.0 && l.thrust_n.is_finite() {
        Some(l.moment_r_nm.x / l.thrust_n)
    } else {
        None
    }
}

/// Hover of an assembled aircraft: mass properties, thrusts and speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoverSolution {
    /// Outcome (the distribution's status, or [`HoverStatus::SpeedLimit`]).
    pub status: HoverStatus,
    /// Whole-vehicle mass properties at the hover tilts.
    pub mass: MassProperties,
    /// Weight `m g` \[N\].
    pub weight_n: f64,
    /// Thrust of each rotor \[N\].
    pub thrust_n: [f64; MAX_ROTORS],
    /// Rotor speed for that thrust at zero inflow \[rev/s\] (0 where not reachable).
    pub speed_revps: [f64; MAX_ROTORS],
    /// Whether each speed is within the motor's maximum.
    pub speed_reachable: [bool; MAX_ROTORS],
    /// Number of rotors.
    pub count: usize,
    /// Rank of the hover equations (see [`ThrustDistribution::rank`]).
    pub rank: usize,
    /// Horizontal force left by tilted thrust vectors, body axes \[N\] (z component 0).
    pub residual_force_b_n: Vector3<f64>,
    /// Moment left about the CG (round-off when balanced), body axes \[N·m\].
    pub residual_moment_b_nm: Vector3<f64>,
}

/// Hover of `aircraft` with its rotors at `tilt_rad` \[rad\] (missing entries read as 0),
/// gravity `gravity_mps2` \[m/s²\] and air density `density_kgpm3` \[kg/m³\], at zero airspeed
/// (the whole-vehicle CG at these tilts, thrusts from [`distribute`], speeds from the
/// propellers).
pub fn hover(
    aircraft: &TiltRotor,
    tilt_rad: &[f64],
    gravity_mps2: f64,
    density_kgpm3: f64,
) -> HoverSolution {
    let nr = aircraft.rotors_used();
    let motions: [RotorMotion; MAX_ROTORS] = core::array::from_fn(|i| RotorMotion {
        tilt_rad: tilt_rad.get(i).copied().unwrap_or(0.0),
        ..Default::default()
    });
    let bodies: [RotorBody; MAX_ROTORS] = core::array::from_fn(|i| aircraft.rotors[i].body);
    let poses: [RotorPose; MAX_ROTORS] = core::array::from_fn(|i| bodies[i].pose(&motions[i]));
    let coupled = couple(
        &aircraft.airframe,
        bodies.get(..nr).unwrap_or(&[]),
        motions.get(..nr).unwrap_or(&[]),
        poses.get(..nr).unwrap_or(&[]),
        &Vector3::zeros(),
    );
    let mass = coupled.mass;
    let weight_n = mass.mass_kg * gravity_mps2;
    let mut sol = HoverSolution {
        status: HoverStatus::InvalidInput,
        mass,
        weight_n,
        thrust_n: [0.0; MAX_ROTORS],
        speed_revps: [0.0; MAX_ROTORS],
        speed_reachable: [false; MAX_ROTORS],
        count: nr,
        rank: 0,
        residual_force_b_n: Vector3::zeros(),
        residual_moment_b_nm: Vector3::zeros(),
    };
    let mut hr = [HoverRotor {
        hub_b_m: Vector3::zeros(),
        thrust_axis_b: Vector3::x(),
        reaction_torque_per_thrust_m: 0.0,
    }; MAX_ROTORS];
    for i in 0..nr {
        let Some(k) = reaction_torque_per_thrust_m(&aircraft.rotors[i].propeller, density_kgpm3)
        else {
            sol.status = HoverStatus::NoStaticThrust { rotor: i };
            return sol;
        };
        hr[i] = HoverRotor {
            hub_b_m: poses[i].hub_b_m,
            thrust_axis_b: poses[i].c_br.column(0).into_owned(),
            reaction_torque_per_thrust_m: k,
        };
    }
    let d = distribute(hr.get(..nr).unwrap_or(&[]), &mass.cg_b_m, weight_n);
    sol.status = d.status;
    sol.rank = d.rank;
    sol.thrust_n = d.thrust_n;
    sol.residual_force_b_n = Vector3::new(d.force_b_n.x, d.force_b_n.y, 0.0);
    sol.residual_moment_b_nm = d.moment_cg_b_nm;
    if d.status != HoverStatus::Feasible {
        return sol;
    }
    for i in 0..nr {
        let u = &aircraft.rotors[i];
        match u.propeller.speed_for_thrust_revps(
            d.thrust_n[i],
            0.0,
            density_kgpm3,
            u.motor.max_speed_revps,
        ) {
            Some(n) => {
                sol.speed_revps[i] = n;
                sol.speed_reachable[i] = true;
            }
            None => {
                if sol.status == HoverStatus::Feasible {
                    sol.status = HoverStatus::SpeedLimit { rotor: i };
                }
            }
        }
    }
    sol
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::ActuatorParams;
    use crate::aerodynamics::{AeroParams, ControlSurfaces};
    use crate::landing_gear::LandingGear;
    use crate::motor::Motor;
    use crate::propeller::{LinearCoefficients, SpinDirection, ThrustModel};
    use crate::tiltrotor::{RotorUnit, MAX_SURFACES};
    use core::f64::consts::FRAC_PI_2;
    use nalgebra::Matrix3;

    const G: f64 = 9.80665;
    const RHO: f64 = 1.225;

    fn up(x: f64, y: f64, k: f64) -> HoverRotor {
        HoverRotor {
            hub_b_m: Vector3::new(x, y, -0.1),
            thrust_axis_b: -Vector3::z(),
            reaction_torque_per_thrust_m: k,
        }
    }

    #[test]
    fn symmetric_quad_shares_the_weight_equally() {
        // X layout, diagonal pairs with the same spin: reaction torques cancel.
        let k = 0.02;
        let r = [
            up(0.5, 0.5, k),
            up(0.5, -0.5, -k),
            up(-0.5, -0.5, k),
            up(-0.5, 0.5, -k),
        ];
        let d = distribute(&r, &Vector3::zeros(), 100.0);
        assert_eq!((d.status, d.rank), (HoverStatus::Feasible, 4));
        let sum: f64 = d.thrust_n[..4].iter().sum();
        assert!((sum - 100.0).abs() < 1e-10, "sum {sum}");
        for t in &d.thrust_n[..4] {
            assert!((t - 25.0).abs() < 1e-10, "{t}");
        }
        assert!(d.moment_cg_b_nm.norm() < 1e-10);
        assert!((d.force_b_n + Vector3::new(0.0, 0.0, 100.0)).norm() < 1e-10);
    }

    #[test]
    fn offset_cg_follows_the_lever_rule() {
        // Front pair at x = 0.6, rear pair at x = −0.4 about the CG: front thrust over rear
        // thrust = 0.4 / 0.6, each pair's sum by the lever rule.
        let k = 0.015;
        let cg = Vector3::new(0.1, 0.0, 0.05);
        let r = [
            up(0.7, -0.5, k),
            up(0.7, 0.5, -k),
            up(-0.3, 0.5, k),
            up(-0.3, -0.5, -k),
        ];
        let w = 120.0;
        let d = distribute(&r, &cg, w);
        assert_eq!(d.status, HoverStatus::Feasible);
        let front = d.thrust_n[0] + d.thrust_n[1];
        let rear = d.thrust_n[2] + d.thrust_n[3];
        assert!((front - w * 0.4).abs() < 1e-9, "front {front}");
        assert!((rear - w * 0.6).abs() < 1e-9, "rear {rear}");
        assert!((d.thrust_n[0] - d.thrust_n[1]).abs() < 1e-9);
        assert!(d.moment_cg_b_nm.norm() < 1e-9);
    }

    #[test]
    fn hexa_minimum_norm_is_equal_and_balances_yaw() {
        // Six rotors, more unknowns than equations: equal thrusts are the minimum norm.
        let k = 0.03;
        let r = [
            up(1.0, -1.0, k),
            up(1.0, 1.0, -k),
            up(0.0, -1.5, -k),
            up(0.0, 1.5, k),
            up(-1.0, -1.0, k),
            up(-1.0, 1.0, -k),
        ];
        let d = distribute(&r, &Vector3::zeros(), 600.0);
        assert_eq!(d.status, HoverStatus::Feasible);
        for t in &d.thrust_n[..6] {
            assert!((t - 100.0).abs() < 1e-9, "{t}");
        }
    }

    #[test]
    fn redundant_yaw_row_still_gets_the_minimum_norm_solution() {
        // The four rotors left when a hexa loses a diagonal pair ([S §5.1]): front right,
        // middle left and right, rear left. Yaw is a combination of roll and pitch here
        // (rank 3), yet equal thrusts balance everything.
        let k = 0.02;
        let r = [
            up(4.0, 2.4, k),
            up(0.0, -4.6, -k),
            up(0.0, 4.6, k),
            up(-4.0, -2.4, -k),
        ];
        let d = distribute(&r, &Vector3::zeros(), 400.0);
        assert_eq!((d.status, d.rank), (HoverStatus::Feasible, 3));
        for t in &d.thrust_n[..4] {
            assert!((t - 100.0).abs() < 1e-9, "{t}");
        }
    }

    #[test]
    fn lateral_cg_offset_is_trimmed_by_differential_thrust() {
        let k = 0.02;
        let r = [
            up(0.5, 0.5, k),
            up(0.5, -0.5, -k),
            up(-0.5, -0.5, k),
            up(-0.5, 0.5, -k),
        ];
        let d = distribute(&r, &Vector3::new(0.0, 0.05, 0.0), 100.0);
        assert_eq!(d.status, HoverStatus::Feasible);
        assert!(d.moment_cg_b_nm.norm() < 1e-9);
        assert!((d.thrust_n[..4].iter().sum::<f64>() - 100.0).abs() < 1e-9);
        // Right-hand rotors (y = +0.5) carry (0.5 + 0.05) / 1.0 of the weight.
        let right = d.thrust_n[0] + d.thrust_n[3];
        assert!((right - 55.0).abs() < 1e-9, "{right}");
    }

    #[test]
    fn degenerate_layouts_are_a_status_not_a_panic() {
        let k = 0.02;
        // All hubs on the body x axis: no roll authority. Consistent while the CG is on
        // the line (rank 3, still balanced), singular once it is off it.
        let line = [
            up(1.0, 0.0, k),
            up(0.3, 0.0, -k),
            up(-0.3, 0.0, k),
            up(-1.0, 0.0, -k),
        ];
        let d = distribute(&line, &Vector3::zeros(), 10.0);
        assert_eq!((d.status, d.rank), (HoverStatus::Feasible, 3));
        assert!(d.moment_cg_b_nm.norm() < 1e-9);
        assert_eq!(
            distribute(&line, &Vector3::new(0.0, 0.02, 0.0), 10.0).status,
            HoverStatus::Singular
        );
        // Two rotors cannot balance pitch, roll and yaw about a CG off their axis.
        let two = [up(0.5, 0.5, k), up(-0.5, -0.5, -k)];
        assert_eq!(
            distribute(&two, &Vector3::new(0.1, 0.0, 0.0), 10.0).status,
            HoverStatus::Singular
        );
        // CG outside the rotor footprint: a rotor would have to push down.
        let quad = [
            up(0.5, 0.5, k),
            up(0.5, -0.5, -k),
            up(-0.5, -0.5, k),
            up(-0.5, 0.5, -k),
        ];
        assert!(matches!(
            distribute(&quad, &Vector3::new(0.8, 0.0, 0.0), 10.0).status,
            HoverStatus::NegativeThrust { .. }
        ));
        // Bad inputs.
        for w in [f64::NAN, 0.0, -1.0, f64::INFINITY] {
            assert_eq!(
                distribute(&quad, &Vector3::zeros(), w).status,
                HoverStatus::InvalidInput
            );
        }
        let mut bad = quad;
        bad[2].hub_b_m.x = f64::NAN;
        assert_eq!(
            distribute(&bad, &Vector3::zeros(), 1.0).status,
            HoverStatus::InvalidInput
        );
        assert_eq!(
            distribute(&[], &Vector3::zeros(), 1.0).status,
            HoverStatus::InvalidInput
        );
    }

    fn quad_aircraft(cg_x: f64) -> TiltRotor {
        let prop = |spin| Propeller {
            diameter_m: 0.4,
            model: ThrustModel::Linear(LinearCoefficients {
                c_t0_n_per_revps2: 4.0e-3,
                c_tv_n_per_mps_revps2: 0.0,
                c_q0_nm_per_revps2: 1.0e-4,
                c_qv_nm_per_mps_revps2: 0.0,
                reference_density_kgpm3: None,
            }),
            spin,
            thrust_offset_gain: 0.0,
            h_force_coefficient: 0.0,
        };
        let unit = |x: f64, y: f64, spin| RotorUnit {
            body: RotorBody {
                mass_kg: 0.5,
                inertia_r_kgm2: Matrix3::from_diagonal(&Vector3::new(0.002, 0.001, 0.001)),
                pivot_b_m: Vector3::new(x, y, 0.0),
                pylon_r_m: Vector3::new(0.1, 0.0, 0.0),
                tilt_axis_b: Vector3::y(),
                c_br0: Matrix3::identity(),
            },
            propeller: prop(spin),
            motor: Motor::new(0.05, 0.0, 150.0),
            tilt: ActuatorParams::new(0.1, 0.0, FRAC_PI_2, 1.0),
        };
        use SpinDirection::*;
        let u = [
            unit(0.5, 0.5, Clockwise),
            unit(0.5, -0.5, CounterClockwise),
            unit(-0.5, -0.5, Clockwise),
            unit(-0.5, 0.5, CounterClockwise),
        ];
        let rotors = core::array::from_fn(|i| u[i % 4]);
        TiltRotor {
            airframe: MassProperties {
                mass_kg: 8.0,
                cg_b_m: Vector3::new(cg_x, 0.0, 0.0),
                inertia_cg_b_kgm2: Matrix3::from_diagonal(&Vector3::new(0.5, 0.6, 1.0)),
            },
            aero: AeroParams {
                reference_area_m2: 0.5,
                span_m: 2.0,
                chord_m: 0.25,
                reference_point_b_m: Vector3::zeros(),
                c_d0: 0.03,
                c_d: 0.05,
                c_l_per_rad: 5.0,
                c_l0: 0.2,
                c_s_per_rad: -0.3,
                c_r_per_rad: -0.05,
                c_p: -0.1,
                c_p0: 0.0,
                c_y_per_rad: 0.05,
                c_d90: 1.2,
                c_d_beta90: 1.0,
                c_p90: -0.5,
                alpha_stall_rad: 0.25,
                stall_sharpness_per_rad: 40.0,
                c_lp: -0.4,
                c_lr: 0.0,
                c_mq: -10.0,
                c_np: 0.0,
                c_nr: -0.1,
                surfaces: ControlSurfaces::new(),
            },
            rotors,
            rotor_count: 4,
            surface_actuators: [ActuatorParams::new(0.05, -0.4, 0.4, 5.0); MAX_SURFACES],
            gear: LandingGear::new(),
        }
    }

    #[test]
    fn assembled_quad_hovers_on_equal_speeds() {
        let ac = quad_aircraft(0.0);
        let s = hover(&ac, &[FRAC_PI_2; 4], G, RHO);
        assert_eq!(s.status, HoverStatus::Feasible);
        assert!((s.mass.mass_kg - 10.0).abs() < 1e-12);
        let w = 10.0 * G;
        assert!((s.weight_n - w).abs() < 1e-9);
        for i in 0..4 {
            assert!((s.thrust_n[i] - w / 4.0).abs() < 1e-9);
            // n = √(T / c_T0)
            let n = libm::sqrt(w / 4.0 / 4.0e-3);
            assert!((s.speed_revps[i] - n).abs() < 1e-9, "{}", s.speed_revps[i]);
            assert!(s.speed_reachable[i]);
        }
        assert!(s.residual_force_b_n.norm() < 1e-9);
    }

    #[test]
    fn assembled_quad_with_offset_cg_loads_the_near_rotors() {
        // Airframe CG 0.1 m forward: whole-vehicle CG at 0.08 m (8 of 10 kg). Front rotors
        // at +0.5, rear at −0.5: front share (0.5 + 0.08) / 1.0 by the lever rule.
        let ac = quad_aircraft(0.1);
        let s = hover(&ac, &[FRAC_PI_2; 4], G, RHO);
        assert_eq!(s.status, HoverStatus::Feasible);
        assert!((s.mass.cg_b_m.x - 0.08).abs() < 1e-12);
        let front = s.thrust_n[0] + s.thrust_n[1];
        assert!(
            (front / s.weight_n - 0.58).abs() < 1e-9,
            "{}",
            front / s.weight_n
        );
        assert!(s.speed_revps[0] > s.speed_revps[2]);
        // A heavier aircraft exceeds the motors' 150 rev/s: a status, not a panic.
        let mut heavy = ac;
        heavy.airframe.mass_kg = 200.0;
        let s = hover(&heavy, &[FRAC_PI_2; 4], G, RHO);
        assert!(matches!(s.status, HoverStatus::SpeedLimit { .. }));
        assert!(s.status.balanced());
    }
}
