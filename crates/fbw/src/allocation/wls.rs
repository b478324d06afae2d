//! Constrained weighted-least-squares control allocation: an active-set method, damped
//! semismooth Newton on the dual.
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
//! Every actuator is free or held at one of its bounds. Each iteration solves the
//! equality-constrained problem over the free actuators (the held ones at their bound),
//!
//! ```text
//! min ‖ [W_v B_F ; √γ W_u,F] u_F − [W_v (v − B_X u_X) ; √γ W_u,F u_pref,F] ‖²
//! ```
//!
//! in its dual form (`solve_free`): with `Ã = W_v B_F (√γ W_u,F)⁻¹` the solution is
//! `u_F = u_pref,F + (√γ W_u,F)⁻¹ Ãᵀ w` with `(Ã Ãᵀ + I) w = e`, `e` the request
//! residual at `u_pref`, and `w` the least-squares solution of `[Ãᵀ; I] w ≈ [0; e]`,
//! QR-factorized by Givens rotations of the n_F rows of `Ãᵀ` into the identity: cost
//! O(n_F M²) rather than the primal O(M n_F²), the same condition number, no normal
//! equations, R never singular; then `Rᵀ z = e` (as `Kᵀ [0; e] = e`) and `R w = z`.
//! The QR of an iteration starts from the factor saved (eight rows at a time) within
//! the rows of the last iteration's factor that come before the first actuator the new
//! free set no longer has, rotates in the later ones it keeps and then the actuators
//! that joined, in any index order (`R` is the same up to rounding): an iteration that
//! only frees actuators rotates in just those, and actuators that join go last, where
//! leaving again costs least.
//! The scaled columns `W_v b_i` and `1/(√γ w_u,i)` are formed once per step, and the
//! rotations of one row are unrolled over the `M` columns (README "Flight computer"
//! has the instructions on the Cortex-M4F). The dual is the weighted request residual,
//! `W_v (B u − v) = −w`, so the multiplier of a held actuator comes without forming
//! `B u − v` (whose cancellation single precision could not resolve):
//! `g_i = −Σ_j w_v,j b_ji w_j + γ w_u,i² (u_i − u_pref,i)`; `g_i ≥ 0` at a lower bound
//! and `g_i ≤ 0` at an upper bound mean optimal.
//!
//! The iteration is a damped semismooth Newton method on the dual. For a dual point `w`
//! (M values) each actuator's minimizer is separable: its unclamped position
//! `s_i(w) = u_pref,i + a_iᵀ w / p_i` (`a_i = W_v b_i`, `p_i = γ w_u,i²`) limited to its
//! bounds, `u(w)`; the dual of half the cost,
//! `D(w) = −½‖w‖² + wᵀ W_v v + Σ_i min_{u_i in bounds} (½ p_i (u_i − u_pref,i)² − u_i a_iᵀ w)`,
//! is concave and once differentiable, `∇D(w) = −w − W_v (B u(w) − v)`, and `u` of its
//! maximizer is the solution. With the roles
//! of `u(w_k)` (free: strictly inside its bounds), the subproblem's dual above is the
//! Newton point `w_N`; the step `w_{k+1} = w_k + t (w_N − w_k)` takes the `t ∈ (0, 1]`
//! that maximizes `D` along the line (`Line::step`: `D'` there is piecewise linear
//! between the points where an actuator meets a bound; only the actuators whose role
//! differs at the two ends add to it), and the roles of `u(w_{k+1})` are the next
//! iteration's. The solution is reached when every free actuator of a subproblem
//! solution is within its bounds and every held one's multiplier has the right sign.
//! Taken whole every time, the step is block principal pivoting (Júdice and Pires: every
//! actuator on the wrong side of its optimality condition changes at once), which can
//! cycle on box constraints; the line search makes the dual rise at every step, every
//! iterate `u(w_k)` is feasible, and stopping at the cap gives one of them. On random
//! 6 × 24 problems (`tests/allocation_wls.rs`, cold-started) it takes 4.6 iterations on
//! feasible requests and 6.0 on infeasible ones, against 7.1 and 14.8 for block pivoting
//! with Härkegård's primal active-set method as its fallback (the scheme this replaced;
//! 13.9 and 34.7 for the primal method alone when that was measured).
//!
//! Single precision may not resolve the dual at the thrust limit (README "Flight
//! computer"): the roles then alternate about one dual point. The iteration stops where
//! a step changes no role or moves the dual by no more than its rounding (8 ulp of its
//! largest entry), and wherever it stops short of the solution (there, or at the cap) the
//! command is the last iterate or the start, whichever costs less formed directly, or
//! holding every actuator (its position limited to its bounds) if that costs less still:
//! neither of the two need (the start from the last step's dual puts actuators where
//! that dual does). Where `ε σ_max(Ã)²` is not small (`UNRESOLVED`, from the largest
//! diagonal entry of the last subproblem's factor; in single precision at the eVTOL's
//! rotor weights every step, in double precision never below `σ_max ≈ 2.6e5`) the
//! subproblem's solution `Ãᵀ w` keeps few or no digits, a converged step's command
//! may meet the optimality conditions to them and still cost more than the hold, and
//! the hold is taken if it costs less (both costs formed directly, in one pass). So the
//! command never costs more than holding, to the rounding of those costs. There (and in
//! the single-precision build at every step) the command is then refined by
//! `POLISH_SWEEPS` sweeps of coordinate descent on the cost itself: each movable
//! actuator in turn to the minimum along its own axis, within its bounds, with the
//! weighted residual kept up to date. Each such move lowers the cost (to its rounding),
//! and it needs no factor, so where the dual is not resolved it still converges: on the
//! recorded thrust-limit step the single-precision command goes from the hold's 9.93 to
//! 0.8046 (the double-precision optimum 0.7834).
//!
//! The solve is warm-started from the last step's dual: its positions and roles with this
//! step's bounds and columns are the start (in the checked PIL flight 894 of 1000 steps
//! take one iteration). Without one (the first step, after [`WlsAllocator::reset`] or an
//! overflow) the actuators that ended on a bound in the previous call start held on that
//! bound, free ones at their previous command (clamped into the new bounds), and the
//! first Newton step is taken whole. Measured (on the build before the cheaper QR
//! bookkeeping and line search of README "Flight computer") against starting from the
//! last step's roles and taking the first step from its dual with the line search generalized to
//! roles that are not the dual's (README "Flight computer"): 1 360 more instructions in
//! the median step on the Cortex-M4F (the start's positions are formed every step), and
//! a slower hover in `cargo bench -p sim-cli --bench fbw_step` (4.2–5.5 µs against one
//! run of 1.9 µs; there this start takes 2.2 iterations a step, the block-pivoting
//! allocator's start from the last roles 1.0), but the largest step of the checked PIL
//! flight 39 240 against 44 440 instructions and of the headwind transition 45 640
//! against 50 600.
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
//! and the start, a feasible point (without the warm start from the last dual next step).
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
#[cfg(not(feature = "f32"))]
const MULTIPLIER_TOLERANCE: Real = 1.0e-10;
/// Relative tolerance on the Lagrange multipliers in single precision: about 16 ulp of
/// the multiplier's terms. With the multipliers taken from the dual (module header) the
/// value does not matter on the eVTOL's transition in the loop (`tiltsim pil`): 1e-5,
/// 1e-6, 1e-7 and 1e-10 gave the same figures (instructions per step, difference from
/// the double-precision flight).
#[cfg(feature = "f32")]
const MULTIPLIER_TOLERANCE: Real = 1.0e-6;

/// The loss of precision `ε r²` (`r` the largest diagonal entry of the last subproblem's
/// factor, about `σ_max(Ã)`) from which a converged solution is checked against holding
/// every actuator, by the costs formed directly: `2⁻¹⁶`, 10 times below the smallest
/// at which a single-precision solution was seen to cost more than the hold (1.6e-4, in
/// random problems of `tests/allocation_wls.rs`). In double precision `r ≥ 2.6e5`.
const UNRESOLVED: Real = 1.0 / 65_536.0;

/// The coordinate-descent sweeps that end a step whose precision is `UNRESOLVED`: in
/// single precision, on requests four times out of reach, 1, 2, 3 and 5 sweeps leave
/// the cost at most 1.2e-2, 6.3e-4, 1.0e-4 and 1.0e-5 (relative) above the optimum's,
/// against 9.2e-2 without (300 random 6 × 24 problems of `tests/allocation_wls.rs`).
const POLISH_SWEEPS: usize = 3;

/// Whether every step ends with those sweeps: in the single-precision build, where the
/// measure of [`UNRESOLVED`] misses some steps that stop short (on the same problems 8.2e-2
/// above the optimum's cost with the sweeps only where it flags, 1.0e-4 with them on every
/// step); in double precision only where it flags.
const POLISH_ALWAYS: bool = cfg!(feature = "f32");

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
            // Neither side NaN here (`pos` finite, `step` ≥ 0, the limits not NaN): plain
            // comparisons instead of NaN-tolerant `max`/`min`.
            let (below, above) = (pos - step, pos + step);
            let lo = if below > pmin { below } else { pmin };
            let hi = if above < pmax { above } else { pmax };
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
    /// All multipliers non-negative: the commands solve the problem (or, where a step
    /// stalls in the dual's rounding, optimal to that rounding; module header).
    Converged,
    /// The iteration cap was reached: the commands are feasible (the last iterate, the
    /// start or the hold, whichever cost least), but not necessarily optimal.
    IterationCap,
    /// The subproblem or the multipliers overflowed in floating point (values near
    /// `f64::MAX`); the commands are the start, a feasible point.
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
    last_dual: [Real; M],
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
            last_dual: [Real::NAN; M],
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
        self.last_dual = [Real::NAN; M];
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
        self.allocate_about(b, request, &SVector::zeros(), limits, dt_s)
    }

    /// [`Self::allocate`] for a model linearized about `origin`: the request is
    /// `v = request_increment + B origin`, and the iteration works on `u − origin`
    /// (module header), so that `B origin` (in a tilt-rotor, large rotor moments that
    /// cancel) is never formed. A non-finite `origin` entry counts as 0. The outputs are
    /// those of [`Self::allocate`] with that `v`, except `achieved` and `unachieved`,
    /// which are increments too (`B (u − origin)` and `request_increment` less it).
    pub fn allocate_about(
        &mut self,
        b: &SMatrix<Real, M, N>,
        request_increment: &SVector<Real, M>,
        origin: &SVector<Real, N>,
        limits: &ActuatorLimits<N>,
        dt_s: Real,
    ) -> Allocation<M, N> {
        let request = request_increment;
        let o: [Real; N] = core::array::from_fn(|i| {
            if origin[i].is_finite() {
                origin[i]
            } else {
                0.0
            }
        });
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
        // Every actuator held at its position (limited to its bounds), always feasible.
        let mut u_hold = [0.0 as Real; N];
        let mut pref = [0.0 as Real; N];
        let mut roles = [ActuatorRole::Free; N];
        let mut movable = [false; N];
        // The movable actuators' indices, in order (the loops of the iteration run over
        // them rather than over all N).
        let mut moving = [0_usize; N];
        let mut nm = 0;
        let mut side = [0_i8; N];
        let mut column_ok = [true; N];
        for i in 0..N {
            // Every entry finite: `x · 0` is 0 for finite `x`, NaN otherwise (one
            // comparison per column rather than one per entry).
            let mut zero = 0.0 as Real;
            for j in 0..M {
                zero += b[(j, i)] * 0.0;
            }
            column_ok[i] = zero == 0.0;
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
            let held = within(hold, lo, hi);
            u_hold[i] = held;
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
            moving[nm] = i;
            nm += 1;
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
                    u[i] = within(start, lo, hi);
                }
            }
        }

        // Increments from the origin: `δu = u − o`, bounds and preferred positions
        // likewise; the target is the request increment less the actuators that do not
        // move in this step.
        let (bound_lo, bound_hi, u_start) = (lower, upper, u);
        let mut target = v;
        for i in 0..N {
            if column_ok[i] && !movable[i] {
                for j in 0..M {
                    target[j] -= b[(j, i)] * (u[i] - o[i]);
                }
            }
        }
        for i in 0..N {
            lower[i] -= o[i];
            upper[i] -= o[i];
            pref[i] -= o[i];
            u[i] -= o[i];
            u_hold[i] -= o[i];
        }

        // Damped Newton on the dual (module header).
        let columns = &ScaledColumns::new(b, &w_v, w_u, gamma, self.sqrt_gamma, &movable);
        let factors = &mut PrefixFactors::<M, N>::new();
        let mut residual_at_preferred = [0.0 as Real; M];
        for j in 0..M {
            residual_at_preferred[j] = w_v[j] * target[j];
        }
        for i in 0..N {
            if movable[i] {
                for j in 0..M {
                    residual_at_preferred[j] -= columns.weighted[i][j] * pref[i];
                }
            }
        }
        let moving = &moving[..nm.min(N)];
        // The multiplier of actuator `i` held on a bound, and its tolerance, with the
        // free subproblem solved: the weighted request residual is then
        // `W_v (B u − v) = −w` (the dual), so the gradient is
        // `g_i = −Σ_j w_v,j b_ji w_j + γ w_u,i² (u_i − u_pref,i)`, without the
        // cancellation of forming `B u − v`.
        let multiplier = |i: usize, u_i: Real, s: i8, dual: &[Real; M]| {
            let wu2 = columns.penalty[i];
            let mut g = wu2 * (u_i - pref[i]);
            let mut scale = wu2 * (u_i.abs() + pref[i].abs());
            for j in 0..M {
                let t = columns.weighted[i][j] * dual[j];
                g -= t;
                scale += t.abs();
            }
            let lambda = if s < 0 { g } else { -g };
            (lambda, MULTIPLIER_TOLERANCE * scale + Real::MIN_POSITIVE)
        };
        // Damped semismooth Newton on the dual (module header). `s_now` holds the unclamped
        // positions `s_k = u_pref + a_iᵀ w_k / p_i` of the dual iterate `w_k`; `u`, `side`
        // are `u(w_k)` and its roles. The start is the last step's dual where there is one
        // (the positions and roles it gives with this step's bounds), else the roles and
        // commands of the last step, whose first Newton step is then taken whole.
        // An unclamped position limited to actuator `i`'s bounds, and its role there.
        let new_role = |s: Real, i: usize| {
            if s <= lower[i] {
                (lower[i], -1)
            } else if s >= upper[i] {
                (upper[i], 1)
            } else {
                (s, 0)
            }
        };
        let mut dual_now: Option<[Real; M]> = None;
        let mut s_now = [0.0 as Real; N];
        if self.last_dual.iter().all(|w| w.is_finite()) {
            for &i in moving {
                let mut y = 0.0 as Real;
                for j in 0..M {
                    y += columns.scaled[i][j] * self.last_dual[j];
                }
                let s = pref[i] + columns.d_inv[i] * y;
                (u[i], side[i]) = new_role(s, i);
                s_now[i] = s;
            }
            dual_now = Some(self.last_dual);
        }
        let start = (u, side);
        let mut s_new = [0.0 as Real; N];
        let mut crossing = [0_usize; N];
        // Formed at the first line search (a step that converges in one iteration has none).
        let mut scratch: Option<LineSearchScratch<N>> = None;
        let mut iterations: u16 = 0;
        let mut status = AllocationStatus::IterationCap;
        let mut stalled = false;
        let mut free = [0_usize; N];
        while iterations < self.settings.max_iterations {
            iterations += 1;
            let mut nf = 0;
            // e = W_v (target − B_X u_X) − W_v B_F p_F: the residual at the preferred
            // position less the held actuators' moves from it.
            let mut e = residual_at_preferred;
            for &i in moving {
                if side[i] == 0 {
                    free[nf] = i;
                    nf += 1;
                } else {
                    let moved = u[i] - pref[i];
                    for j in 0..M {
                        e[j] -= columns.weighted[i][j] * moved;
                    }
                }
            }
            // The Newton point's unclamped positions `s(w_N)` (the free actuators' are the
            // subproblem's solution) and the optimality conditions: every free actuator
            // within its bounds, every held one's multiplier of the right sign. Those that
            // fail them are the ones whose roles change between `w_k` and `w_N`.
            let Some(dual) =
                Self::solve_free(columns, factors, &free[..nf], &side, &e, &pref, &mut s_new)
            else {
                status = AllocationStatus::Degenerate;
                break;
            };
            let (mut wrong, mut overflow) = (0_usize, false);
            for &i in moving {
                if side[i] == 0 {
                    if s_new[i] > upper[i] || s_new[i] < lower[i] {
                        crossing[wrong] = i;
                        wrong += 1;
                    }
                    continue;
                }
                let (lambda, tolerance) = multiplier(i, u[i], side[i], &dual);
                if !(lambda.is_finite() && tolerance.is_finite()) {
                    overflow = true;
                    break;
                }
                // `s = u − g / p` with the gradient `g` (`λ = ±g`).
                let g = if side[i] < 0 { lambda } else { -lambda };
                s_new[i] = u[i] - g * columns.d_inv[i] * columns.d_inv[i];
                if lambda < -tolerance {
                    crossing[wrong] = i;
                    wrong += 1;
                }
            }
            if overflow {
                status = AllocationStatus::Degenerate;
                break;
            }
            if wrong == 0 {
                for &i in &free[..nf] {
                    u[i] = s_new[i];
                }
                dual_now = Some(dual);
                status = AllocationStatus::Converged;
                break;
            }
            // The step along `d = w_N − w_k` that maximizes the dual; whole for the first
            // solve and wherever the dual still rises at the Newton point.
            let t = match dual_now {
                None => 1.0,
                Some(w0) => {
                    let line = Line {
                        s: &s_now,
                        s_new: &s_new,
                        side: &side,
                        u: &u,
                        lower: &lower,
                        upper: &upper,
                        penalty: &columns.penalty,
                    };
                    match line.step(
                        &factors.last,
                        &crossing[..wrong],
                        &w0,
                        &dual,
                        scratch.get_or_insert_with(LineSearchScratch::new),
                    ) {
                        Some(t) => t,
                        None => {
                            // No ascent left to resolve (rounding): optimal to rounding.
                            status = AllocationStatus::Converged;
                            stalled = true;
                            break;
                        }
                    }
                }
            };
            // The new iterate: `w_{k+1} = w_k + t d`, its unclamped positions, their
            // values limited to the bounds and the roles. A whole step changes only the
            // crossing actuators' roles (each of them: the conditions above).
            let mut changed = false;
            if t == 1.0 {
                s_now = s_new;
                for &i in &crossing[..wrong] {
                    let (position, role) = new_role(s_now[i], i);
                    changed |= role != side[i];
                    (u[i], side[i]) = (position, role);
                }
            } else {
                for &i in moving {
                    let s = s_now[i] + t * (s_new[i] - s_now[i]);
                    let (position, role) = new_role(s, i);
                    changed |= role != side[i];
                    (u[i], side[i], s_now[i]) = (position, role, s);
                }
            }
            // The roles unchanged, or the dual moved by no more than its rounding: in
            // exact arithmetic the dual rises at every step and neither happens; with its
            // rounding (single precision at the thrust limit, README "Flight computer")
            // the roles alternate about one dual point, which is optimal to rounding.
            let mut dual_moved = true;
            let mut w_next = dual;
            if let Some(w0) = dual_now {
                let (mut step, mut size) = (0.0 as Real, 0.0 as Real);
                for j in 0..M {
                    w_next[j] = w0[j] + t * (dual[j] - w0[j]);
                    let (moved, at) = ((w_next[j] - w0[j]).abs(), w_next[j].abs());
                    if moved > step {
                        step = moved;
                    }
                    if at > size {
                        size = at;
                    }
                }
                dual_moved = step > 8.0 * Real::EPSILON * size;
            }
            dual_now = Some(w_next);
            if !changed || !dual_moved {
                status = AllocationStatus::Converged;
                stalled = true;
                break;
            }
        }
        // `R`'s largest diagonal entry `r` is about `σ_max(Ã)` (`r² ≤ σ_max² + 1 ≤ M r²`):
        // the free actuators come from the dual as `Ãᵀ w`, which keeps about `1 / (ε r²)`
        // of their digits (README "Flight computer": at the thrust limit in single
        // precision, none).
        let mut largest = 0.0 as Real;
        for (j, r_j) in factors.last.iter().enumerate() {
            if r_j[j] > largest {
                largest = r_j[j];
            }
        }
        let unresolved = !(largest * largest * Real::EPSILON < UNRESOLVED);
        if status != AllocationStatus::Converged || stalled {
            // Stopped before the optimum (the cap, or a stall the dual's rounding makes):
            // the last iterate, feasible, or the start if that costs less, both costs
            // formed directly; after an overflow, the start. Then the hold instead if it
            // costs less still: neither the start from the last step's dual nor, where the
            // precision does not resolve the dual, the last iterate need cost less.
            if status == AllocationStatus::Degenerate {
                (u, side) = start;
            } else {
                let [mut cost, first] =
                    columns.costs(&w_v, &target, moving, &pref, &[&u, &start.0]);
                if !(cost < first) {
                    (u, side, cost) = (start.0, start.1, first);
                }
                let [hold] = columns.costs(&w_v, &target, moving, &pref, &[&u_hold]);
                if hold < cost {
                    (u, side) = (u_hold, [0; N]);
                }
            }
        } else if unresolved {
            // Converged where the subproblem's solution may have no digits left (its
            // conditions met by a point that costs more than holding): the hold if it
            // costs less, formed directly.
            let [hold, solved] = columns.costs(&w_v, &target, moving, &pref, &[&u_hold, &u]);
            if hold < solved {
                (u, side) = (u_hold, [0; N]);
            }
        }
        if (unresolved || POLISH_ALWAYS) && status != AllocationStatus::Degenerate {
            // Where the precision does not resolve the dual, coordinate descent on the cost
            // itself from the point chosen (module header): each actuator in turn to the
            // minimum along its own axis within its bounds, the residual kept up to date.
            let mut r = [0.0 as Real; M];
            for j in 0..M {
                r[j] = -w_v[j] * target[j];
            }
            for &i in moving {
                for j in 0..M {
                    r[j] += columns.weighted[i][j] * u[i];
                }
            }
            for _ in 0..POLISH_SWEEPS {
                for &i in moving {
                    let (a, p) = (&columns.weighted[i], columns.penalty[i]);
                    let (mut g, mut h) = (p * (u[i] - pref[i]), p);
                    for j in 0..M {
                        g += a[j] * r[j];
                        h += a[j] * a[j];
                    }
                    let step = g / h;
                    if !step.is_finite() {
                        continue;
                    }
                    let (x, role) = new_role(u[i] - step, i);
                    let d = x - u[i];
                    if d != 0.0 {
                        for j in 0..M {
                            r[j] += a[j] * d;
                        }
                        (u[i], side[i]) = (x, role);
                    }
                }
            }
        }
        self.last_dual = match (status, dual_now) {
            (AllocationStatus::Degenerate, _) | (_, None) => [Real::NAN; M],
            (_, Some(w)) => w,
        };
        // Outputs.
        let mut command = SVector::<Real, N>::zeros();
        let (lower, upper) = (bound_lo, bound_hi);
        for i in 0..N {
            // On a bound exactly on it (the increments are rounded, the bound is not).
            let c = match side[i] {
                -1 if movable[i] => lower[i],
                1 if movable[i] => upper[i],
                _ if movable[i] => within(o[i] + u[i], lower[i], upper[i]),
                _ => within(u_start[i], lower[i], upper[i]),
            };
            command[i] = if c.is_finite() {
                c
            } else {
                status = AllocationStatus::Degenerate;
                within(0.0, lower[i], upper[i])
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
        for i in 0..N {
            if column_ok[i] {
                let moved = command[i] - o[i];
                for j in 0..M {
                    achieved[j] += b[(j, i)] * moved;
                }
            }
        }
        let mut unachieved = SVector::<Real, M>::zeros();
        for j in 0..M {
            unachieved[j] = if ignored_axes[j] {
                0.0
            } else {
                request[j] - achieved[j]
            };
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

    /// Least-squares solution over the free actuators `free` (module header), in
    /// its dual form: with `A = W_v B_F`, `D = √γ W_u,F`, `x = p + D⁻¹ y` and
    /// `c = W_v (target − B_X u_X)` (the held actuators `X` at their bounds),
    ///
    /// ```text
    /// min ‖A x − c‖² + ‖D (x − p)‖²  ⇔  min ‖Ã y − e‖² + ‖y‖²,  Ã = A D⁻¹, e = c − A p
    /// y = Ãᵀ w,  (Ã Ãᵀ + I) w = e  ⇔  w = argmin ‖K w − f‖,  K = [Ãᵀ; I_M], f = [0; e]
    /// ```
    ///
    /// `K` is QR-factorized by Givens rotations of its `n_F` rows `Ãᵀ` into the identity
    /// (which is already triangular; [`PrefixFactors`]): `O(n_F M²)` instead of the
    /// primal's `O(M n_F²)`, with the same condition number (`√(1 + σ_max(Ã)²)`) and no
    /// normal equations. With `K = Q R`, `Kᵀ f = e` gives `Rᵀ (Qᵀ f) = e`, so `w` follows
    /// from `R` and `e` (formed by the caller) by two triangular solves. The solution
    /// goes to the free actuators' places of `solution`, the dual `w` is returned;
    /// `None` if anything overflowed.
    fn solve_free(
        columns: &ScaledColumns<M, N>,
        factors: &mut PrefixFactors<M, N>,
        free: &[usize],
        side: &[i8; N],
        e: &[Real; M],
        pref: &[Real; N],
        solution: &mut [Real; N],
    ) -> Option<[Real; M]> {
        let r = factors.factor(columns, free, side);
        // Rᵀ z = e (z = Q₁ᵀ f, since Kᵀ f = e), then R w = z.
        let mut z = [0.0 as Real; M];
        for j in 0..M {
            let mut acc = e[j];
            for k in 0..j {
                acc -= r[k][j] * z[k];
            }
            z[j] = acc / r[j][j];
        }
        let mut w = [0.0 as Real; M];
        for j in (0..M).rev() {
            let mut acc = z[j];
            for k in (j + 1)..M {
                acc -= r[j][k] * w[k];
            }
            w[j] = acc / r[j][j];
        }
        // x = p + D⁻¹ Ãᵀ w, written at the free actuators' places of `solution`. Every
        // entry finite: `v · 0` is 0 for finite `v`, NaN otherwise.
        let mut zero = 0.0 as Real;
        for &i in free {
            let row = &columns.scaled[i];
            let mut y = 0.0 as Real;
            for j in 0..M {
                y += row[j] * w[j];
            }
            let x = pref[i] + columns.d_inv[i] * y;
            solution[i] = x;
            zero += x * 0.0;
        }
        for v in &w {
            zero += v * 0.0;
        }
        if zero == 0.0 {
            Some(w)
        } else {
            None
        }
    }
}

/// Scratch of [`Line::step`], formed at the first line search of an allocation step: the
/// crossings (an actuator entering or leaving the inside of its bounds along the step)
/// in time order, as (time, event) pairs so that the insertion sort moves one entry per
/// shift (README "Flight computer": 47 720 → 46 560 instructions in the largest step of
/// the checked PIL flight).
struct LineSearchScratch<const N: usize> {
    crossings: [[Crossing; 2]; N],
}

/// A crossing of [`Line::step`]: its time on the line and the actuator's place in
/// `crossing` times 2, plus 1 when it enters the inside of its bounds.
#[derive(Clone, Copy)]
struct Crossing {
    t: Real,
    event: u16,
}

impl<const N: usize> LineSearchScratch<N> {
    fn new() -> Self {
        Self {
            crossings: [[Crossing { t: 0.0, event: 0 }; 2]; N],
        }
    }
}

/// The dual's line from `w_k` to the Newton point `w_N`: the actuators' unclamped
/// positions at both ends (`s_i(t) = s_i + t (s_new,i − s_i)`), their roles and positions
/// at `w_k`, their bounds and `p_i = γ w_u,i²`.
struct Line<'a, const N: usize> {
    s: &'a [Real; N],
    s_new: &'a [Real; N],
    side: &'a [i8; N],
    u: &'a [Real; N],
    lower: &'a [Real; N],
    upper: &'a [Real; N],
    penalty: &'a [Real; N],
}

impl<const N: usize> Line<'_, N> {
    /// The step `t ∈ (0, 1]` along `d = w_N − w_k` that maximizes the dual (module
    /// header): the root of its derivative
    /// `φ'(t) = (1 − t) q − Σ_i p_i Δs_i (u_i(t) − u_i^L(t))`, with `u_i(t)` the
    /// unclamped position limited to the bounds and `u_i^L(t)` the linear model's (free
    /// actuators unclamped, held ones on their bounds), `q = dᵀd + Σ_F p_i Δs_i²` over
    /// the free set `F` of `w_k`: `p_i Δs_i² = (ã_iᵀ d)²` with `ã_i` the row of `Ãᵀ`, so
    /// `q = ‖R d‖²` with the free subproblem's factor `r` (`RᵀR = Ã_F Ã_Fᵀ + I`), `M²/2`
    /// products instead of a pass over the free actuators. Only the actuators whose
    /// roles differ at the two ends (`crossing`) add to the sum.
    /// `φ'(1) ≥ 0`: the whole step. Otherwise `φ'` is linear between the crossings, its
    /// slope `−(dᵀd + Σ p_i Δs_i²)` over the actuators strictly inside their bounds;
    /// the crossings are sorted and walked until `φ'` changes sign. `None` if the
    /// direction is not one of ascent (rounding).
    fn step<const M: usize>(
        &self,
        r: &[[Real; M]; M],
        crossing: &[usize],
        w0: &[Real; M],
        w_newton: &[Real; M],
        scratch: &mut LineSearchScratch<N>,
    ) -> Option<Real> {
        let ds = |i: usize| self.s_new[i] - self.s[i];
        let mut at_one = 0.0 as Real;
        for &i in crossing {
            let x = self.s_new[i];
            let linear = if self.side[i] == 0 { x } else { self.u[i] };
            at_one -= self.penalty[i] * ds(i) * (within(x, self.lower[i], self.upper[i]) - linear);
        }
        if !(at_one < 0.0) {
            return Some(1.0);
        }
        let mut d = [0.0 as Real; M];
        for j in 0..M {
            d[j] = w_newton[j] - w0[j];
        }
        let mut q = 0.0 as Real;
        for j in 0..M {
            let mut rd = 0.0 as Real;
            for k in j..M {
                rd += r[j][k] * d[k];
            }
            q += rd * rd;
        }
        if !(q > 0.0 && q.is_finite()) {
            return None;
        }
        // The crossings in [0, 1), insertion-sorted (after the earlier and equal ones).
        let sorted = scratch.crossings.as_flattened_mut();
        let mut count = 0;
        for (c, &i) in crossing.iter().enumerate() {
            let d = ds(i);
            if d == 0.0 {
                continue;
            }
            let (t_lo, t_hi) = (
                (self.lower[i] - self.s[i]) / d,
                (self.upper[i] - self.s[i]) / d,
            );
            let (enter, leave) = if d > 0.0 { (t_lo, t_hi) } else { (t_hi, t_lo) };
            let inside = self.side[i] == 0;
            for (t, event, happens) in [
                (enter, 2 * c + 1, !inside && enter >= 0.0),
                (leave, 2 * c, inside || enter >= 0.0),
            ] {
                if happens && (0.0..1.0).contains(&t) && count < sorted.len() {
                    let mut at = count;
                    while at > 0 && sorted[at - 1].t > t {
                        sorted[at] = sorted[at - 1];
                        at -= 1;
                    }
                    sorted[at] = Crossing {
                        t,
                        event: event as u16,
                    };
                    count += 1;
                }
            }
        }
        let (mut t_a, mut f_a, mut curvature) = (0.0 as Real, q, q);
        for &Crossing { t: t_k, event } in &sorted[..count] {
            let f_b = f_a - curvature * (t_k - t_a);
            if !(f_b > 0.0) {
                break;
            }
            let c = usize::from(event) / 2;
            let Some(&i) = crossing.get(c) else { break };
            let change = self.penalty[i] * ds(i) * ds(i);
            curvature += if event % 2 == 1 { change } else { -change };
            (t_a, f_a) = (t_k, f_b);
        }
        // The root on the last piece reached.
        let t = t_a + f_a / curvature;
        if t.is_finite() && t > 0.0 {
            Some(if t < 1.0 { t } else { 1.0 })
        } else {
            None
        }
    }
}

/// The movable actuators' columns of the subproblem, formed once per step: `W_v b_i`,
/// `d_i⁻¹ = 1 / (√γ w_u,i)`, the rows `W_v b_i d_i⁻¹` of `Ãᵀ` (0 for the others) and the
/// secondary objective's weights `γ w_u,i²`.
struct ScaledColumns<const M: usize, const N: usize> {
    weighted: [[Real; M]; N],
    d_inv: [Real; N],
    scaled: [[Real; M]; N],
    penalty: [Real; N],
}

impl<const M: usize, const N: usize> ScaledColumns<M, N> {
    /// The WLS costs `‖W_v (B x − v')‖² + Σ_i p_i (x_i − x_pref,i)²` of `points` over the
    /// `moving` actuators, formed directly in one pass over the columns (each point's in
    /// the same order however many are asked for).
    fn costs<const K: usize>(
        &self,
        w_v: &[Real; M],
        target: &[Real; M],
        moving: &[usize],
        pref: &[Real; N],
        points: &[&[Real; N]; K],
    ) -> [Real; K] {
        let mut residual = [[0.0 as Real; M]; K];
        for r in &mut residual {
            for j in 0..M {
                r[j] = -w_v[j] * target[j];
            }
        }
        let mut cost = [0.0 as Real; K];
        for &i in moving {
            let (a, p) = (&self.weighted[i], self.penalty[i]);
            for k in 0..K {
                for j in 0..M {
                    residual[k][j] += a[j] * points[k][i];
                }
                let d = points[k][i] - pref[i];
                cost[k] += p * d * d;
            }
        }
        for k in 0..K {
            for j in 0..M {
                cost[k] += residual[k][j] * residual[k][j];
            }
        }
        cost
    }

    /// Each entry written once (0 for the actuators that do not move; a zeroed array
    /// filled in afterwards cost 1 000 more instructions a step on the Cortex-M4F).
    fn new(
        b: &SMatrix<Real, M, N>,
        w_v: &[Real; M],
        w_u: &SVector<Real, N>,
        gamma: Real,
        sqrt_gamma: Real,
        movable: &[bool; N],
    ) -> Self {
        let d_inv: [Real; N] = core::array::from_fn(|i| {
            if movable[i] {
                1.0 / (sqrt_gamma * w_u[i])
            } else {
                0.0
            }
        });
        let weighted: [[Real; M]; N] = core::array::from_fn(|i| {
            if movable[i] {
                core::array::from_fn(|j| w_v[j] * b[(j, i)])
            } else {
                [0.0; M]
            }
        });
        let scaled = core::array::from_fn(|i| core::array::from_fn(|j| weighted[i][j] * d_inv[i]));
        let penalty = core::array::from_fn(|i| gamma * w_u[i] * w_u[i]);
        Self {
            weighted,
            d_inv,
            scaled,
            penalty,
        }
    }
}

/// Rows of the free set between two saved factors of [`PrefixFactors`]. On the eVTOL's
/// transition in the loop on the Cortex-M4F (`scripts/run-firmware-pil`) 8 gave the
/// smallest largest FBW step of 2, 4, 6, 8 and 12 (75 760 instructions; 79 680, 76 680,
/// 78 920, 85 320), its median 120 above the lowest (12's 28 160): saving more often
/// costs more copying than the rows it saves, less often reuses fewer rows.
const ROWS_PER_SAVED_FACTOR: usize = 8;
/// Factors saved at most (rows beyond `ROWS_PER_SAVED_FACTOR · SAVED_FACTORS` are
/// factored again every iteration).
const SAVED_FACTORS: usize = 3;

/// The triangular factor `R` of `K = [Ãᵀ; I]` of the last free set factored in this
/// step, with the order its rows were rotated in and the factors saved after every
/// [`ROWS_PER_SAVED_FACTOR`] of them. The next free set keeps the rows before the first
/// one it no longer has: the QR starts from the last factor saved within them (from the
/// whole last factor where no row left), rotates in the later rows it keeps, in their
/// order, and then the rows that joined. Rows may be rotated in in any order (`R` is the
/// same up to rounding), so actuators that join go last: an iteration that only frees
/// actuators rotates in just those, whatever their indices.
struct PrefixFactors<const M: usize, const N: usize> {
    rows: [usize; N],
    count: usize,
    member: [bool; N],
    saved: [[[Real; M]; M]; SAVED_FACTORS],
    last: [[Real; M]; M],
}

impl<const M: usize, const N: usize> PrefixFactors<M, N> {
    fn new() -> Self {
        Self {
            rows: [usize::MAX; N],
            count: 0,
            member: [false; N],
            saved: [[[0.0; M]; M]; SAVED_FACTORS],
            last: identity(),
        }
    }

    /// `R` of the free actuators `free` (upper triangular, positive diagonal), whose
    /// roles are `side` (0: free): the saved factor of the rows kept from the last call
    /// reused, the others rotated into it by Givens rotations.
    fn factor(
        &mut self,
        columns: &ScaledColumns<M, N>,
        free: &[usize],
        side: &[i8; N],
    ) -> &[[Real; M]; M] {
        let count = self.count.min(N);
        let is_free = |i: usize| side.get(i) == Some(&0);
        let kept = self.rows[..count]
            .iter()
            .take_while(|&&i| is_free(i))
            .count();
        let start = if kept == count {
            count
        } else {
            let reused = (kept / ROWS_PER_SAVED_FACTOR).min(SAVED_FACTORS);
            self.last = match reused.checked_sub(1).and_then(|k| self.saved.get(k)) {
                Some(r) => *r,
                None => identity(),
            };
            reused * ROWS_PER_SAVED_FACTOR
        };
        // The new order, in place: the rows up to `start`, the later rows kept, those
        // that joined.
        let mut n = start;
        for c in start..count {
            let i = self.rows[c];
            if is_free(i) {
                self.rows[n] = i;
                n += 1;
            } else if let Some(m) = self.member.get_mut(i) {
                *m = false;
            }
        }
        for &i in free {
            if let Some(m) = self.member.get_mut(i) {
                if !*m && n < N {
                    *m = true;
                    self.rows[n] = i;
                    n += 1;
                }
            }
        }
        for c in start..n {
            let Some(mut row) = columns.scaled.get(self.rows[c]).copied() else {
                continue;
            };
            rotate_row_into(&mut self.last, &mut row);
            if (c + 1) % ROWS_PER_SAVED_FACTOR == 0 {
                if let Some(slot) = self.saved.get_mut((c + 1) / ROWS_PER_SAVED_FACTOR - 1) {
                    *slot = self.last;
                }
            }
        }
        self.count = n;
        &self.last
    }
}

/// The `M × M` identity.
fn identity<const M: usize>() -> [[Real; M]; M] {
    let mut identity = [[0.0 as Real; M]; M];
    for (j, r_j) in identity.iter_mut().enumerate() {
        r_j[j] = 1.0;
    }
    identity
}

/// `x` limited to `[lo, hi]` for bounds known ordered and not NaN (the step bounds of
/// [`ActuatorLimits::step_bounds`] and their increments): two comparisons instead of
/// [`clamp`]'s NaN-tolerant `max`/`min` (about 22 instructions on the Cortex-M4F, whose
/// FPU has no `vmaxnm`). A NaN `x` gives `lo`, as [`clamp`] does.
#[inline(always)]
fn within(x: Real, lo: Real, hi: Real) -> Real {
    if x >= lo {
        if x <= hi {
            x
        } else {
            hi
        }
    } else {
        lo
    }
}

/// One Givens rotation of `row` into row `j` of the upper triangular `r`, eliminating
/// `row[j]`; nothing if it is 0. `√(r² + a²)` directly (the FPU's square root); `hypot`
/// where the squares overflow. Constant `j` (the unrolled calls of
/// [`rotate_row_into`]) lets the compiler unroll the row update.
#[inline(always)]
fn rotate_at<const M: usize>(j: usize, r: &mut [[Real; M]; M], row: &mut [Real; M]) {
    let a = row[j];
    if a == 0.0 {
        return;
    }
    let r_jj = r[j][j];
    let squares = r_jj * r_jj + a * a;
    // `r_jj ≥ 1` (the rows are rotated into the identity), so the squares cannot
    // underflow.
    let h = if squares < Real::INFINITY {
        crate::math::sqrt(squares)
    } else {
        crate::math::hypot(r_jj, a)
    };
    let inverse = 1.0 / h;
    let (cs, sn) = (r_jj * inverse, a * inverse);
    r[j][j] = h;
    for k in (j + 1)..M {
        let (x, y) = (r[j][k], row[k]);
        r[j][k] = cs * x + sn * y;
        row[k] = cs * y - sn * x;
    }
}

/// Rotates `row` into the upper triangular `r` by Givens rotations, column by column:
/// the QR update of [`PrefixFactors::factor`]. Unrolled for up to 8 virtual controls.
#[inline(always)]
fn rotate_row_into<const M: usize>(r: &mut [[Real; M]; M], row: &mut [Real; M]) {
    macro_rules! unrolled {
        ($($j:literal)*) => {$(
            if $j < M {
                rotate_at($j, r, row);
            }
        )*};
    }
    unrolled!(0 1 2 3 4 5 6 7);
    for j in 8..M {
        rotate_at(j, r, row);
    }
}
