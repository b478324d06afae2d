//! Constrained weighted-least-squares control allocation by an active-set method.
//!
//! # Problem
//! For `M` virtual controls (3–6: moments and forces, body axes) and `N` actuators
//! (rotor speeds, tilts, surfaces, in the caller's units), effectiveness `B` (M × N,
//! virtual-control units per actuator unit), request `v`, preferred position `u_pref`:
//!
//! ```text
//! minimize    ‖W_v (B u − v)‖² + γ ‖W_u (u − u_pref)‖²
//! subject to  u_lo ≤ u ≤ u_hi,
//!             u_lo,i = max(u_min,i, u_i,prev − u̇_max,i · dt)
//!             u_hi,i = min(u_max,i, u_i,prev + u̇_max,i · dt)
//! ```
//!
//! `W_v`, `W_u` diagonal, γ > 0, `W_u > 0`, so the problem is strictly convex and has one
//! solution. The primary term asks for the request, the secondary one (small γ) chooses
//! among the solutions the one nearest the preferred position (e.g. hover tilt, a
//! minimum-power rotor speed). Where the rate window lies wholly outside the position
//! limits (a position beyond a limit that just moved) the interval collapses onto the
//! limit nearest the position.
//!
//! # Method
//! Primal active set on the box constraints, as in Härkegård's allocation algorithms:
//! every actuator is free or fixed at one of its bounds. Each iteration solves the
//! equality-constrained problem over the free actuators (the fixed ones at their bound),
//!
//! ```text
//! min ‖ [W_v B_F ; √γ W_u,F] u_F − [W_v (v − B_X u_X) ; √γ W_u,F u_pref,F] ‖²
//! ```
//!
//! by a QR factorization built with Givens rotations: the lower block is already upper
//! triangular (diagonal, ≥ √γ w > 0), and the M rows of the upper block are rotated into
//! it one at a time (cost O(M n_F²), no normal equations, R never singular). If the
//! solution stays within the bounds the step is taken and the Lagrange multipliers of
//! the fixed actuators are checked, with the gradient
//! `g = Bᵀ W_v² (B u − v) + γ W_u² (u − u_pref)`: `g_i ≥ 0` at a lower bound and
//! `g_i ≤ 0` at an upper bound mean optimal; otherwise the most negative multiplier's
//! actuator is freed. If the solution leaves the bounds, the step is shortened to the
//! first bound it meets and that actuator is fixed there. Every iterate is feasible and
//! the cost never rises, so stopping at the iteration cap still gives a usable, bounded
//! command.
//!
//! The solve is warm-started: actuators that ended on a bound in the previous call start
//! fixed on that bound, free ones start at their previous command (clamped into the new
//! bounds). At 100 Hz the active set rarely changes between steps, so one or two
//! iterations are the rule.
//!
//! # Failed actuators and bad data
//! - `failed[i]`: the actuator is removed from the problem and held at its position
//!   (clamped to its position limits); its effect `B_i u_i` is folded into the request.
//! - a column of `B` with a NaN or infinite entry: the actuator is excluded (its effect is
//!   unknown), commanded to hold its position within its bounds, and left out of `B u`.
//! - position limits that are NaN, inverted, or `u_min = +∞` / `u_max = −∞`: excluded,
//!   command held at the position (or 0) limited by whichever limits are usable.
//! - a NaN or negative rate limit, a non-finite or negative `dt`, or a non-finite position:
//!   no rate window (position limits only); ±∞ position limits are allowed (unbounded).
//! - a non-finite preferred position: the position (or the middle of the bounds) is used.
//! - a non-finite request component: that axis is ignored this step (weight 0) and its
//!   unachieved part reported as 0, flagged in [`Allocation::ignored_axes`].
//!
//! Whatever the input, the commands are finite and within the bounds; a numerical failure
//! (overflow in the subproblem) stops the iteration with [`AllocationStatus::Degenerate`]
//! and the last feasible iterate.
#![allow(clippy::needless_range_loop)] // index loops read like the matrix algebra they implement
use super::clamp;
use crate::error::{non_negative, positive};
use crate::math::Real;
use crate::FbwError;
use nalgebra::{SMatrix, SVector};

/// Iteration cap of [`WlsSettings::uniform`].
pub const DEFAULT_MAX_ITERATIONS: u16 = 100;

/// Relative tolerance on the Lagrange multipliers (against the size of the terms that
/// make up the gradient), below which a slightly negative multiplier counts as zero.
const MULTIPLIER_TOLERANCE: Real = 1.0e-10;

/// Weights and limits of the allocator (validated by [`WlsAllocator::new`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WlsSettings<const M: usize, const N: usize> {
    /// Diagonal of `W_v` (≥ 0; 0 drops an axis), per virtual-control unit.
    pub virtual_weights: SVector<Real, M>,
    /// Diagonal of `W_u` (> 0), per actuator unit.
    pub actuator_weights: SVector<Real, N>,
    /// Weight γ > 0 of the secondary objective.
    pub gamma: Real,
    /// Iteration cap (≥ 1); each iteration is one subproblem solve.
    pub max_iterations: u16,
}

impl<const M: usize, const N: usize> WlsSettings<M, N> {
    /// Unit weights, the given γ and [`DEFAULT_MAX_ITERATIONS`].
    pub fn uniform(gamma: Real) -> Self {
        Self {
            virtual_weights: SVector::repeat(1.0),
            actuator_weights: SVector::repeat(1.0),
            gamma,
            max_iterations: DEFAULT_MAX_ITERATIONS,
        }
    }
}

/// Per-actuator limits and state for one allocation step (all vectors indexed by
/// actuator, in the actuator's own unit `[u]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorLimits<const N: usize> {
    /// Lower position limit `u_min` \[u\] (may be −∞).
    pub position_min: SVector<Real, N>,
    /// Upper position limit `u_max` \[u\] (may be +∞).
    pub position_max: SVector<Real, N>,
    /// Rate limit `u̇_max` \[u/s\] (≥ 0; +∞ for none).
    pub rate_max_per_s: SVector<Real, N>,
    /// Current position `u_prev` \[u\] (the measured position or the last command).
    pub position: SVector<Real, N>,
    /// Preferred position `u_pref` \[u\] of the secondary objective.
    pub preferred: SVector<Real, N>,
    /// Actuators that have failed: held at their position, not allocated.
    pub failed: [bool; N],
}

impl<const N: usize> ActuatorLimits<N> {
    /// All actuators `|u| ≤ limit`, `|u̇| ≤ rate_max_per_s`, at position 0, preferring 0,
    /// none failed.
    pub fn symmetric(limit: Real, rate_max_per_s: Real) -> Self {
        Self {
            position_min: SVector::repeat(-limit),
            position_max: SVector::repeat(limit),
            rate_max_per_s: SVector::repeat(rate_max_per_s),
            position: SVector::zeros(),
            preferred: SVector::zeros(),
            failed: [false; N],
        }
    }

    /// The bounds `[u_lo, u_hi]` of one step of `dt_s` for actuator `i` (see the module
    /// header), or `None` if its position limits are unusable.
    pub fn step_bounds(&self, i: usize, dt_s: Real) -> Option<(Real, Real)> {
        let pmin = *self.position_min.get(i)?;
        let pmax = *self.position_max.get(i)?;
        if pmin.is_nan() || pmax.is_nan() || pmin > pmax || pmin == Real::INFINITY {
            return None;
        }
        if pmax == Real::NEG_INFINITY {
            return None;
        }
        let pos = self.position[i];
        let rate = self.rate_max_per_s[i];
        let step = rate * dt_s; // NaN for ∞ · 0: no window
        if pos.is_finite() && rate >= 0.0 && dt_s >= 0.0 && dt_s.is_finite() && step >= 0.0 {
            let lo = (pos - step).max(pmin);
            let hi = (pos + step).min(pmax);
            if lo <= hi {
                return Some((lo, hi));
            }
            let nearest = clamp(pos, pmin, pmax);
            return Some((nearest, nearest));
        }
        Some((pmin, pmax))
    }
}

/// How an allocation step ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AllocationStatus {
    /// All multipliers non-negative: the commands solve the problem.
    Converged,
    /// The iteration cap was reached: the commands are feasible, the cost lower than at
    /// the start, but not necessarily optimal.
    IterationCap,
    /// The subproblem or the multipliers overflowed in floating point (values near
    /// `f64::MAX`); the commands are the last feasible iterate.
    Degenerate,
}

/// Where an actuator ended up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuatorRole {
    /// Strictly between (or on, without being held by) its bounds.
    Free,
    /// Held on its lower bound by the optimum (or its bounds collapsed to a point).
    AtLower,
    /// Held on its upper bound by the optimum.
    AtUpper,
    /// Marked failed: held at its position, not allocated.
    Failed,
    /// Left out because its column of `B` or its position limits are not usable.
    Excluded,
}

/// Result of one allocation step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation<const M: usize, const N: usize> {
    /// Actuator commands `u` \[u\], finite and within `[lower, upper]`.
    pub command: SVector<Real, N>,
    /// Achieved virtual control `B u` (columns of excluded actuators left out).
    pub achieved: SVector<Real, M>,
    /// Unachieved part `v − B u` (0 on ignored axes).
    pub unachieved: SVector<Real, M>,
    /// Step bounds `u_lo` used (position and rate limits combined).
    pub lower: SVector<Real, N>,
    /// Step bounds `u_hi` used.
    pub upper: SVector<Real, N>,
    /// Role of each actuator at the end.
    pub roles: [ActuatorRole; N],
    /// Axes whose request was not finite and which were ignored.
    pub ignored_axes: [bool; M],
    /// Subproblem solves used.
    pub iterations: u16,
    /// Outcome.
    pub status: AllocationStatus,
}

/// Warm-started active-set WLS allocator for `M` virtual controls and `N` actuators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WlsAllocator<const M: usize, const N: usize> {
    settings: WlsSettings<M, N>,
    sqrt_gamma: Real,
    last_command: [Real; N],
    last_side: [i8; N],
}

impl<const M: usize, const N: usize> WlsAllocator<M, N> {
    /// Allocator with validated settings and no warm start yet.
    pub fn new(settings: WlsSettings<M, N>) -> Result<Self, FbwError> {
        for &w in settings.virtual_weights.iter() {
            non_negative("virtual_weights", w)?;
        }
        let gamma = positive("gamma", settings.gamma)?;
        let sqrt_gamma = crate::math::sqrt(gamma);
        for &w in settings.actuator_weights.iter() {
            positive("actuator_weights", w)?;
            let diagonal = sqrt_gamma * w;
            if !(diagonal > 0.0 && (diagonal * diagonal).is_finite() && diagonal * diagonal > 0.0) {
                return Err(FbwError::InvalidParameter {
                    parameter: "actuator_weights",
                    value: w,
                    reason: "γ w² must stay a normal positive number",
                });
            }
        }
        if settings.max_iterations == 0 {
            return Err(FbwError::InvalidParameter {
                parameter: "max_iterations",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            settings,
            sqrt_gamma,
            last_command: [Real::NAN; N],
            last_side: [0; N],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &WlsSettings<M, N> {
        &self.settings
    }

    /// Forgets the warm start (the next step starts from the actuator positions, all
    /// free).
    pub fn reset(&mut self) {
        self.last_command = [Real::NAN; N];
        self.last_side = [0; N];
    }

    /// One allocation step of length `dt_s` \[s\]: effectiveness `b`, request `request`,
    /// actuator limits and state `limits`. See the module header.
    pub fn allocate(
        &mut self,
        b: &SMatrix<Real, M, N>,
        request: &SVector<Real, M>,
        limits: &ActuatorLimits<N>,
        dt_s: Real,
    ) -> Allocation<M, N> {
        let gamma = self.settings.gamma;
        let w_u = &self.settings.actuator_weights;

        // Axes.
        let mut ignored_axes = [false; M];
        let mut w_v = [0.0 as Real; M];
        let mut v = [0.0 as Real; M];
        for j in 0..M {
            if request[j].is_finite() {
                v[j] = request[j];
                w_v[j] = self.settings.virtual_weights[j];
            } else {
                ignored_axes[j] = true;
            }
        }

        // Actuators: bounds, roles, start point, preferred positions.
        let mut lower = [0.0 as Real; N];
        let mut upper = [0.0 as Real; N];
        let mut u = [0.0 as Real; N];
        let mut pref = [0.0 as Real; N];
        let mut roles = [ActuatorRole::Free; N];
        let mut movable = [false; N];
        let mut side = [0_i8; N];
        let mut column_ok = [true; N];
        for i in 0..N {
            column_ok[i] = (0..M).all(|j| b[(j, i)].is_finite());
            let pos = limits.position[i];
            let hold = if pos.is_finite() { pos } else { 0.0 };
            let Some((lo, hi)) = limits.step_bounds(i, dt_s) else {
                let (pmin, pmax) = (limits.position_min[i], limits.position_max[i]);
                let mut c = hold;
                if pmin.is_finite() {
                    c = c.max(pmin);
                }
                if pmax.is_finite() {
                    c = c.min(pmax);
                }
                lower[i] = c;
                upper[i] = c;
                u[i] = c;
                roles[i] = ActuatorRole::Excluded;
                continue;
            };
            lower[i] = lo;
            upper[i] = hi;
            let held = clamp(hold, lo, hi);
            if !column_ok[i] {
                u[i] = held;
                roles[i] = ActuatorRole::Excluded;
                continue;
            }
            if limits.failed[i] {
                u[i] = held;
                roles[i] = ActuatorRole::Failed;
                continue;
            }
            let p = limits.preferred[i];
            pref[i] = if p.is_finite() {
                p
            } else if pos.is_finite() {
                held
            } else if lo.is_finite() && hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                held
            };
            if lo == hi {
                u[i] = lo;
                roles[i] = ActuatorRole::AtLower;
                continue;
            }
            movable[i] = true;
            match self.last_side[i] {
                -1 if lo.is_finite() => {
                    u[i] = lo;
                    side[i] = -1;
                }
                1 if hi.is_finite() => {
                    u[i] = hi;
                    side[i] = 1;
                }
                _ => {
                    let start = if self.last_command[i].is_finite() {
                        self.last_command[i]
                    } else {
                        held
                    };
                    u[i] = clamp(start, lo, hi);
                }
            }
        }

        // Request less the actuators that do not move in this step.
        let mut target = v;
        for j in 0..M {
            for i in 0..N {
                if column_ok[i] && !movable[i] {
                    target[j] -= b[(j, i)] * u[i];
                }
            }
        }

        let mut iterations: u16 = 0;
        let mut status = AllocationStatus::IterationCap;
        while iterations < self.settings.max_iterations {
            iterations += 1;
            // Free subproblem.
            let mut free = [0_usize; N];
            let mut nf = 0;
            for i in 0..N {
                if movable[i] && side[i] == 0 {
                    free[nf] = i;
                    nf += 1;
                }
            }
            if nf > 0 {
                let mut rhs = target;
                for j in 0..M {
                    for i in 0..N {
                        if movable[i] && side[i] != 0 {
                            rhs[j] -= b[(j, i)] * u[i];
                        }
                    }
                }
                let Some(solution) = self.solve_free(b, &free, nf, &rhs, &w_v, &pref) else {
                    status = AllocationStatus::Degenerate;
                    break;
                };
                // Ratio test: the longest step toward the solution that stays feasible.
                let mut alpha = 1.0 as Real;
                let mut blocking: Option<(usize, i8)> = None;
                for c in 0..nf {
                    let i = free[c];
                    let target_u = solution[c];
                    let (bound, s) = if target_u > upper[i] {
                        (upper[i], 1)
                    } else if target_u < lower[i] {
                        (lower[i], -1)
                    } else {
                        continue;
                    };
                    let ratio = (bound - u[i]) / (target_u - u[i]);
                    let ratio = if ratio.is_finite() {
                        ratio.max(0.0)
                    } else {
                        0.0
                    };
                    if ratio < alpha {
                        alpha = ratio;
                        blocking = Some((i, s));
                    }
                }
                if let Some((k, s)) = blocking {
                    for c in 0..nf {
                        let i = free[c];
                        u[i] = clamp(u[i] + alpha * (solution[c] - u[i]), lower[i], upper[i]);
                    }
                    u[k] = if s > 0 { upper[k] } else { lower[k] };
                    side[k] = s;
                    continue;
                }
                for c in 0..nf {
                    let i = free[c];
                    u[i] = clamp(solution[c], lower[i], upper[i]);
                }
            }
            // Multipliers of the actuators held on a bound.
            let mut residual = [0.0 as Real; M];
            let mut magnitude = [0.0 as Real; M];
            for j in 0..M {
                let mut s = -v[j];
                let mut m = v[j].abs();
                for i in 0..N {
                    if column_ok[i] {
                        s += b[(j, i)] * u[i];
                        m += (b[(j, i)] * u[i]).abs();
                    }
                }
                residual[j] = s;
                magnitude[j] = m;
            }
            let mut most_negative = 0.0 as Real;
            let mut release: Option<usize> = None;
            let mut overflow = false;
            for i in 0..N {
                if !(movable[i] && side[i] != 0) {
                    continue;
                }
                let wu2 = gamma * w_u[i] * w_u[i];
                let mut g = wu2 * (u[i] - pref[i]);
                let mut scale = wu2 * (u[i].abs() + pref[i].abs());
                for j in 0..M {
                    let wv2 = w_v[j] * w_v[j];
                    g += wv2 * b[(j, i)] * residual[j];
                    scale += wv2 * b[(j, i)].abs() * magnitude[j];
                }
                let lambda = if side[i] < 0 { g } else { -g };
                if !(lambda.is_finite() && scale.is_finite()) {
                    overflow = true;
                    break;
                }
                let tolerance = MULTIPLIER_TOLERANCE * scale + Real::MIN_POSITIVE;
                if lambda < -tolerance && lambda < most_negative {
                    most_negative = lambda;
                    release = Some(i);
                }
            }
            if overflow {
                status = AllocationStatus::Degenerate;
                break;
            }
            match release {
                Some(i) => side[i] = 0,
                None => {
                    status = AllocationStatus::Converged;
                    break;
                }
            }
        }

        // Outputs.
        let mut command = SVector::<Real, N>::zeros();
        for i in 0..N {
            let c = clamp(u[i], lower[i], upper[i]);
            command[i] = if c.is_finite() {
                c
            } else {
                status = AllocationStatus::Degenerate;
                clamp(0.0, lower[i], upper[i])
            };
            if movable[i] {
                roles[i] = match side[i] {
                    -1 => ActuatorRole::AtLower,
                    1 => ActuatorRole::AtUpper,
                    _ => ActuatorRole::Free,
                };
                self.last_command[i] = command[i];
                self.last_side[i] = side[i];
            } else {
                self.last_command[i] = Real::NAN;
                self.last_side[i] = 0;
            }
        }
        let mut achieved = SVector::<Real, M>::zeros();
        let mut unachieved = SVector::<Real, M>::zeros();
        for j in 0..M {
            let mut s = 0.0;
            for i in 0..N {
                if column_ok[i] {
                    s += b[(j, i)] * command[i];
                }
            }
            achieved[j] = s;
            unachieved[j] = if ignored_axes[j] { 0.0 } else { request[j] - s };
        }
        Allocation {
            command,
            achieved,
            unachieved,
            lower: SVector::from(lower),
            upper: SVector::from(upper),
            roles,
            ignored_axes,
            iterations,
            status,
        }
    }

    /// Least-squares solution over the free actuators `free[..nf]` (module header):
    /// Givens QR of `[W_v B_F; √γ W_u,F]`, then back substitution. `None` if anything
    /// overflowed.
    fn solve_free(
        &self,
        b: &SMatrix<Real, M, N>,
        free: &[usize; N],
        nf: usize,
        rhs: &[Real; M],
        w_v: &[Real; M],
        pref: &[Real; N],
    ) -> Option<[Real; N]> {
        let mut r = [[0.0 as Real; N]; N];
        let mut z = [0.0 as Real; N];
        for c in 0..nf {
            let i = free[c];
            let d = self.sqrt_gamma * self.settings.actuator_weights[i];
            r[c][c] = d;
            z[c] = d * pref[i];
        }
        let mut row = [0.0 as Real; N];
        for j in 0..M {
            if w_v[j] == 0.0 {
                continue;
            }
            for c in 0..nf {
                row[c] = w_v[j] * b[(j, free[c])];
            }
            let mut t = w_v[j] * rhs[j];
            for c in 0..nf {
                if row[c] == 0.0 {
                    continue;
                }
                let h = crate::math::hypot(r[c][c], row[c]);
                let (cs, sn) = (r[c][c] / h, row[c] / h);
                r[c][c] = h;
                row[c] = 0.0;
                for k in (c + 1)..nf {
                    let (rk, ak) = (r[c][k], row[k]);
                    r[c][k] = cs * rk + sn * ak;
                    row[k] = cs * ak - sn * rk;
                }
                let zc = z[c];
                z[c] = cs * zc + sn * t;
                t = cs * t - sn * zc;
            }
        }
        let mut x = [0.0 as Real; N];
        for c in (0..nf).rev() {
            let mut s = z[c];
            for k in (c + 1)..nf {
                s -= r[c][k] * x[k];
            }
            x[c] = s / r[c][c];
        }
        if x[..nf].iter().all(|v| v.is_finite()) {
            Some(x)
        } else {
            None
        }
    }
}
