//! The stitched (quasi-LPV) plant of METHODS §4.1–4.2: tables of trimmed linear models
//! ([`crate::stitch_table`]) interpolated on the scheduling parameters, with the nonlinear
//! 6-DOF equations of motion around them.
//!
//! State (`n_x + 3` scalars): the table's states — `u, v, w` body velocity [m/s],
//! `p, q, r` body rate [rad/s], `φ, θ, ψ` 3-2-1 Euler angles \[rad\], then the higher-order
//! states in the table's units — followed by the NED position `north, east, down` \[m\]
//! (altitude = −down). Input: the table's `n_u` inputs.
//!
//! Evaluation ([`StitchedPlant::derivative`]), METHODS §4.1 steps 1–7:
//! 1. scheduling values ρ: airspeed `V = √(u² + w²)`, altitude `−down`, the external
//!    parameters set with [`StitchedPlant::set_external`]; the trim vector
//!    `z_trim = [x_trim; u_trim]` is interpolated at ρ, the matrices `[A B]` at ρ_f, the same
//!    point with the low-pass filtered airspeed `V_f = ω_c/(s + ω_c) V` (ω_c = 0.2 rad/s);
//!    multilinear interpolation in the grid cell found by binary search on each axis,
//!    linear extrapolation outside the grid (counted per axis, [`Extrapolation`]);
//! 2. `Δx = x − x_trim`, `Δu = u − u_trim`;
//! 3. `ż = [A B] [Δx; Δu]`: rigid-body accelerations (rows 0–5) and the higher-order
//!    rates (rows 9…);
//! 4. perturbation loads `ΔF = m ż₀…₂`, `ΔM = J ż₃…₅`;
//! 5. trim forces `(mg sin θ_t, −mg cos θ_t sin φ_t, −mg cos θ_t cos φ_t)` from the
//!    interpolated trim angles; trim moments are zero;
//! 6. gravity with the current angles `mg (−sin θ, cos θ sin φ, cos θ cos φ)`;
//! 7. the nonlinear rigid-body equations `v̇ = F/m − ω × v`, `ω̇ = J⁻¹ (M − ω × J ω)`,
//!    the Euler-angle kinematics `φ̇ = p + tan θ (q sin φ + r cos φ)`,
//!    `θ̇ = q cos φ − r sin φ`, `ψ̇ = (q sin φ + r cos φ)/cos θ` (rows 6–8 of A are not
//!    used), and `ṗos_n = C_nb v`.
//!
//! The filter is advanced once per integration step with its exact discretization for
//! a speed held over the step, `V_f ← V + (V_f − V) e^{−ω_c h}`
//! ([`StitchedPlant::begin_step`]), and the matrices are blended there, once per step, into
//! the caller's workspace: every stage of a Runge–Kutta step sees the same `[A B]` (this
//! is what makes the filter useful — short-term motion sees constant derivatives — and it
//! divides the cost of a step by about the number of stages). Corners of zero weight
//! (a parameter exactly on a grid line) are skipped.
//!
//! No allocation: the blended matrix and the vectors live in a workspace slice of
//! [`workspace_len`] f64 that the caller lends. Nothing panics: size mismatches are a
//! [`PlantError`].
use crate::stitch_table::{AxisKind, Table, MAX_AXES, RIGID_STATES};
use libm::{cos, exp, sin, sqrt, tan};
use nalgebra::{Matrix3, Vector3};

/// Cut-off of the airspeed filter for the matrices [rad/s] (METHODS §4.2).
pub const DEFAULT_FILTER_OMEGA_RADPS: f64 = 0.2;
/// Most corners of a grid cell.
pub const MAX_CORNERS: usize = 1 << MAX_AXES;

/// The f64 of workspace a plant over `table` needs: the blended `[A B]`, the partial
/// blends over the external axes (one per corner of the state axes, see
/// [`StitchedPlant::begin_step`]) and three vectors.
pub fn workspace_len(table: &Table<'_>) -> usize {
    let (n_x, n_z) = (table.n_x(), table.n_x() + table.n_u());
    n_x * n_z * (1 + partial_count(table)) + 2 * n_z + n_x
}

/// Partial blends kept: `2^(state axes)` when the table has an external axis, else 0.
fn partial_count(table: &Table<'_>) -> usize {
    let (mut n_state, mut n_ext) = (0, 0);
    for a in 0..table.n_axes() {
        match table.axis(a).map(|x| x.kind) {
            Some(AxisKind::External) => n_ext += 1,
            Some(_) => n_state += 1,
            None => {}
        }
    }
    if n_ext > 0 {
        1 << n_state
    } else {
        0
    }
}

/// `dst += w · src` with `src` little-endian f64 bytes.
#[inline]
fn axpy_bytes(dst: &mut [f64], w: f64, src: &[u8]) {
    for (d, c) in dst.iter_mut().zip(src.chunks_exact(8)) {
        let b: [u8; 8] = c.try_into().unwrap_or([0; 8]);
        *d += w * f64::from_le_bytes(b);
    }
}

/// `dst = Σ w_k src_k` over up to four sources in one pass (fewer: zero-padded).
fn blend_into(dst: &mut [f64], w: &[f64], src: &[&[f64]]) {
    match (w, src) {
        ([w0], [s0]) => {
            for (d, a) in dst.iter_mut().zip(*s0) {
                *d = w0 * a;
            }
        }
        ([w0, w1], [s0, s1]) => {
            for ((d, a), b) in dst.iter_mut().zip(*s0).zip(*s1) {
                *d = w0 * a + w1 * b;
            }
        }
        ([w0, w1, w2], [s0, s1, s2]) => {
            for (((d, a), b), c) in dst.iter_mut().zip(*s0).zip(*s1).zip(*s2) {
                *d = w0 * a + w1 * b + w2 * c;
            }
        }
        ([w0, w1, w2, w3], [s0, s1, s2, s3]) => {
            for ((((d, a), b), c), e) in dst.iter_mut().zip(*s0).zip(*s1).zip(*s2).zip(*s3) {
                *d = w0 * a + w1 * b + w2 * c + w3 * e;
            }
        }
        _ => {
            dst.fill(0.0);
            for (&wk, sk) in w.iter().zip(src) {
                axpy(dst, wk, sk);
            }
        }
    }
}

/// `dst += w · src`.
#[inline]
fn axpy(dst: &mut [f64], w: f64, src: &[f64]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d += w * s;
    }
}

/// Why the plant cannot be built or evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantError {
    /// The workspace is shorter than [`workspace_len`].
    Workspace {
        /// f64 needed.
        needed: usize,
        /// f64 given.
        got: usize,
    },
    /// A state, input or output slice has the wrong length.
    Length {
        /// Which slice.
        what: &'static str,
        /// Length needed.
        needed: usize,
        /// Length given.
        got: usize,
    },
    /// The table's inertia is not invertible.
    Inertia,
}

/// The grid cell and weights of one scheduling point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corners {
    /// Grid-point indices of the corners with non-zero weight.
    pub points: [usize; MAX_CORNERS],
    /// Their weights (summing to 1; negative when extrapolating).
    pub weights: [f64; MAX_CORNERS],
    /// Number of corners used.
    pub count: usize,
    /// Per axis: −1 below the grid, +1 above, 0 inside.
    pub outside: [i8; MAX_AXES],
}

/// The corners and weights of the multilinear interpolation at `rho` (module header).
pub fn corners(table: &Table<'_>, rho: &[f64; MAX_AXES]) -> Corners {
    let n = table.n_axes();
    let mut cell = [(0usize, 0.0f64); MAX_AXES];
    let mut strides = [0usize; MAX_AXES];
    let mut outside = [0i8; MAX_AXES];
    let mut stride = 1usize;
    for a in (0..n).rev() {
        if let Some(ax) = table.axis(a) {
            let (i, t) = ax.locate(rho[a]);
            cell[a] = (i, t);
            strides[a] = stride;
            stride = stride.saturating_mul(ax.len());
            let k = ax.len();
            if k > 0 && rho[a] < ax.value(0) {
                outside[a] = -1;
            } else if k > 0 && rho[a] > ax.value(k - 1) {
                outside[a] = 1;
            }
        }
    }
    let mut c = Corners {
        points: [0; MAX_CORNERS],
        weights: [0.0; MAX_CORNERS],
        count: 0,
        outside,
    };
    for bits in 0..(1usize << n) {
        let mut w = 1.0;
        let mut p = 0usize;
        for (a, &(i, t)) in cell.iter().enumerate().take(n) {
            let hi = bits >> a & 1 == 1;
            w *= if hi { t } else { 1.0 - t };
            p += (i + usize::from(hi)) * strides[a];
        }
        if w != 0.0 && c.count < MAX_CORNERS {
            c.points[c.count] = p;
            c.weights[c.count] = w;
            c.count += 1;
        }
    }
    c
}

/// How often, and how far, one scheduling parameter left the grid.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Extrapolation {
    /// Evaluations with the parameter outside the grid.
    pub count: u64,
    /// Lowest value seen outside (below the grid), or +∞.
    pub below_min: f64,
    /// Highest value seen outside (above the grid), or −∞.
    pub above_max: f64,
}

impl Extrapolation {
    const NONE: Self = Self {
        count: 0,
        below_min: f64::INFINITY,
        above_max: f64::NEG_INFINITY,
    };
}

/// The stitched plant (module header).
#[derive(Debug)]
pub struct StitchedPlant<'a, 'w> {
    table: Table<'a>,
    work: &'w mut [f64],
    /// Cut-off of the airspeed filter [rad/s].
    pub filter_omega_radps: f64,
    external: [f64; MAX_AXES],
    frozen: Option<[f64; MAX_AXES]>,
    v_filtered_mps: f64,
    j: Matrix3<f64>,
    j_inv: Matrix3<f64>,
    extrapolation: [Extrapolation; MAX_AXES],
    matrix_corners: usize,
    partial_key: Option<[(usize, u64); MAX_AXES]>,
}

impl<'a, 'w> StitchedPlant<'a, 'w> {
    /// A plant over `table`, with `work` (at least [`workspace_len`] f64) as its scratch.
    /// External parameters start at their axis's first grid value.
    pub fn new(table: Table<'a>, work: &'w mut [f64]) -> Result<Self, PlantError> {
        let needed = workspace_len(&table);
        if work.len() < needed {
            return Err(PlantError::Workspace {
                needed,
                got: work.len(),
            });
        }
        let [jxx, jyy, jzz, jxy, jxz, jyz] = table.inertia_kgm2;
        let j = Matrix3::new(jxx, jxy, jxz, jxy, jyy, jyz, jxz, jyz, jzz);
        let j_inv = j.try_inverse().ok_or(PlantError::Inertia)?;
        let mut external = [0.0; MAX_AXES];
        for (a, e) in external.iter_mut().enumerate() {
            if let Some(ax) = table.axis(a) {
                *e = ax.value(0);
            }
        }
        Ok(Self {
            table,
            work,
            filter_omega_radps: DEFAULT_FILTER_OMEGA_RADPS,
            external,
            frozen: None,
            v_filtered_mps: 0.0,
            j,
            j_inv,
            extrapolation: [Extrapolation::NONE; MAX_AXES],
            matrix_corners: 0,
            partial_key: None,
        })
    }

    /// The table.
    pub fn table(&self) -> &Table<'a> {
        &self.table
    }

    /// Length of the plant state (`n_x + 3`).
    pub fn state_len(&self) -> usize {
        self.table.n_x() + 3
    }

    /// Sets the value of an external scheduling parameter (axis `a`, its own unit).
    pub fn set_external(&mut self, a: usize, value: f64) {
        if let Some(e) = self.external.get_mut(a) {
            *e = value;
        }
    }

    /// Holds every scheduling parameter (trim data and matrices) at `rho` (for linear
    /// analysis at a frozen point), or releases them with `None`.
    pub fn freeze(&mut self, rho: Option<[f64; MAX_AXES]>) {
        self.frozen = rho;
    }

    /// The filtered airspeed [m/s].
    pub fn filtered_airspeed_mps(&self) -> f64 {
        self.v_filtered_mps
    }

    /// How each scheduling parameter left the grid so far.
    pub fn extrapolation(&self) -> &[Extrapolation; MAX_AXES] {
        &self.extrapolation
    }

    /// Corners blended into the current matrices.
    pub fn matrix_corners(&self) -> usize {
        self.matrix_corners
    }

    fn check_state(&self, x: &[f64]) -> Result<(), PlantError> {
        if x.len() != self.state_len() {
            return Err(PlantError::Length {
                what: "state",
                needed: self.state_len(),
                got: x.len(),
            });
        }
        Ok(())
    }

    fn rho(&self, x: &[f64], v_mps: f64) -> [f64; MAX_AXES] {
        if let Some(r) = self.frozen {
            return r;
        }
        let n_x = self.table.n_x();
        let mut rho = self.external;
        for (a, r) in rho.iter_mut().enumerate() {
            if let Some(ax) = self.table.axis(a) {
                match ax.kind {
                    AxisKind::Airspeed => *r = v_mps,
                    AxisKind::Altitude => *r = -x.get(n_x + 2).copied().unwrap_or(0.0),
                    AxisKind::External => {}
                }
            }
        }
        rho
    }

    /// Starts the filter at the airspeed of `x` and blends the matrices there.
    pub fn reset(&mut self, x: &[f64]) -> Result<(), PlantError> {
        self.check_state(x)?;
        self.v_filtered_mps = airspeed(x);
        self.blend(x);
        Ok(())
    }

    /// Blends the matrices for a step starting at `x` with the filtered airspeed, then
    /// advances the filter over the step `h_s` (module header).
    pub fn begin_step(&mut self, x: &[f64], h_s: f64) -> Result<(), PlantError> {
        self.check_state(x)?;
        self.blend(x);
        let v = airspeed(x);
        let decay = exp(-self.filter_omega_radps * h_s.max(0.0));
        self.v_filtered_mps = v + (self.v_filtered_mps - v) * decay;
        Ok(())
    }

    /// `[A B]` at the filtered point, into the workspace.
    ///
    /// Without external axes: the sum over the cell's corners. With them: the corners
    /// are first reduced over the external axes into one partial blend per corner of the
    /// state axes (airspeed, altitude), kept while the external values and the state
    /// axes' cell stay the same, and the step blends only those partials — the same sum
    /// in a different order, `2^(state axes)` matrices per step instead of `2^nρ`.
    fn blend(&mut self, x: &[f64]) {
        let rho = self.rho(x, self.v_filtered_mps);
        let n_x = self.table.n_x();
        let len = n_x * (n_x + self.table.n_u());
        let n_part = partial_count(&self.table);
        if n_part == 0 {
            let c = corners(&self.table, &rho);
            let Some(ab) = self.work.get_mut(..len) else {
                return;
            };
            ab.fill(0.0);
            for k in 0..c.count {
                axpy_bytes(ab, c.weights[k], self.table.ab_bytes(c.points[k]));
            }
            self.matrix_corners = c.count;
            return;
        }
        // Cells and weights per axis; the key of the partial blends.
        let n = self.table.n_axes();
        let mut cell = [(0usize, 0.0f64); MAX_AXES];
        let mut key = [(0usize, 0u64); MAX_AXES];
        let mut is_ext = [false; MAX_AXES];
        let mut strides = [0usize; MAX_AXES];
        let mut stride = 1usize;
        for a in (0..n).rev() {
            if let Some(ax) = self.table.axis(a) {
                cell[a] = ax.locate(rho[a]);
                is_ext[a] = ax.kind == AxisKind::External;
                key[a] = (cell[a].0, if is_ext[a] { cell[a].1.to_bits() } else { 0 });
                strides[a] = stride;
                stride = stride.saturating_mul(ax.len());
            }
        }
        let (ab, rest) = self.work.split_at_mut(len);
        let Some(parts) = rest.get_mut(..len * n_part) else {
            return;
        };
        let state_axes: [usize; MAX_AXES] = {
            let mut s = [0; MAX_AXES];
            let mut k = 0;
            for (a, &e) in is_ext.iter().enumerate().take(n) {
                if !e {
                    s[k] = a;
                    k += 1;
                }
            }
            s
        };
        let n_state = n_part.trailing_zeros() as usize;
        if self.partial_key != Some(key) {
            // Rebuild: partial s = Σ over the external corners e of w_e A(s, e).
            for (sbits, part) in parts.chunks_exact_mut(len).enumerate() {
                part.fill(0.0);
                for ebits in 0..(1usize << n) {
                    // Only corners whose state-axis bits are those of `sbits`.
                    let mut w = 1.0;
                    let mut p = 0usize;
                    let mut skip = false;
                    let mut si = 0;
                    for a in 0..n {
                        let hi = if is_ext[a] {
                            ebits >> a & 1 == 1
                        } else {
                            let h = sbits >> si & 1 == 1;
                            si += 1;
                            if (ebits >> a & 1 == 1) != h {
                                skip = true;
                            }
                            h
                        };
                        if is_ext[a] {
                            let t = cell[a].1;
                            w *= if hi { t } else { 1.0 - t };
                        }
                        p += (cell[a].0 + usize::from(hi)) * strides[a];
                    }
                    if !skip && w != 0.0 {
                        axpy_bytes(part, w, self.table.ab_bytes(p));
                    }
                }
            }
            self.partial_key = Some(key);
        }
        // One pass over `ab` with every partial of non-zero weight (at most four).
        let mut ws = [0.0f64; 4];
        let mut ps: [&[f64]; 4] = [&[]; 4];
        let mut used = 0;
        for (sbits, part) in parts.chunks_exact(len).enumerate() {
            let mut w = 1.0;
            for (si, &a) in state_axes.iter().enumerate().take(n_state) {
                let t = cell[a].1;
                w *= if sbits >> si & 1 == 1 { t } else { 1.0 - t };
            }
            if w != 0.0 && used < 4 {
                ws[used] = w;
                ps[used] = part;
                used += 1;
            }
        }
        blend_into(ab, &ws[..used], &ps[..used]);
        self.matrix_corners = used;
    }

    /// `ẋ` at `(x, u)` into `x_dot` (module header, steps 1–7).
    pub fn derivative(
        &mut self,
        x: &[f64],
        u: &[f64],
        x_dot: &mut [f64],
    ) -> Result<(), PlantError> {
        self.check_state(x)?;
        let (n_x, n_u) = (self.table.n_x(), self.table.n_u());
        let n_z = n_x + n_u;
        if u.len() != n_u {
            return Err(PlantError::Length {
                what: "input",
                needed: n_u,
                got: u.len(),
            });
        }
        if x_dot.len() != x.len() {
            return Err(PlantError::Length {
                what: "state rate",
                needed: x.len(),
                got: x_dot.len(),
            });
        }
        // 1. Scheduling and trim data.
        let v_air = airspeed(x);
        let rho = self.rho(x, v_air);
        let c = corners(&self.table, &rho);
        for (a, e) in self.extrapolation.iter_mut().enumerate() {
            match c.outside[a] {
                -1 => {
                    e.count += 1;
                    e.below_min = e.below_min.min(rho[a]);
                }
                1 => {
                    e.count += 1;
                    e.above_max = e.above_max.max(rho[a]);
                }
                _ => {}
            }
        }
        let n_part = partial_count(&self.table);
        let (ab, rest) = self.work.split_at_mut(n_x * n_z);
        let rest = &mut rest[n_x * n_z * n_part..];
        let (z_trim, rest) = rest.split_at_mut(n_z);
        let (dz, rest) = rest.split_at_mut(n_z);
        let zdot = &mut rest[..n_x];
        z_trim.fill(0.0);
        for k in 0..c.count {
            axpy_bytes(z_trim, c.weights[k], self.table.trim_bytes(c.points[k]));
        }
        // 2. Perturbations.
        for (j, d) in dz.iter_mut().enumerate() {
            let now = if j < n_x { x[j] } else { u[j - n_x] };
            *d = now - z_trim[j];
        }
        // 3. ż = [A B] Δz, column by column (axpy).
        zdot.fill(0.0);
        for (col, &s) in ab.chunks_exact(n_x).zip(dz.iter()) {
            if s != 0.0 {
                axpy(zdot, s, col);
            }
        }
        // 4.–7. Loads and the nonlinear rigid-body equations.
        let g = self.table.gravity_mps2;
        let v = Vector3::new(x[0], x[1], x[2]);
        let w = Vector3::new(x[3], x[4], x[5]);
        let (phi, theta, psi) = (x[6], x[7], x[8]);
        let (phi_t, theta_t) = (z_trim[6], z_trim[7]);
        // Per unit mass: ΔF/m = ż₀…₂; trim force and gravity over m.
        let a_lin = Vector3::new(zdot[0], zdot[1], zdot[2]);
        let a_trim = g * Vector3::new(
            sin(theta_t),
            -cos(theta_t) * sin(phi_t),
            -cos(theta_t) * cos(phi_t),
        );
        let a_grav = g * Vector3::new(-sin(theta), cos(theta) * sin(phi), cos(theta) * cos(phi));
        let v_dot = a_lin + a_trim + a_grav - w.cross(&v);
        // ω̇ = J⁻¹ (J ż₃…₅ − ω × J ω) = ż₃…₅ − J⁻¹ (ω × J ω).
        let w_dot = Vector3::new(zdot[3], zdot[4], zdot[5]) - self.j_inv * w.cross(&(self.j * w));
        let (sp, cp) = (sin(phi), cos(phi));
        let ct = cos(theta);
        let ct = if ct.abs() < 1e-9 {
            1e-9f64.copysign(ct)
        } else {
            ct
        };
        let qr = x[4] * sp + x[5] * cp;
        for i in 0..3 {
            x_dot[i] = v_dot[i];
            x_dot[3 + i] = w_dot[i];
        }
        x_dot[6] = x[3] + tan(theta) * qr;
        x_dot[7] = x[4] * cp - x[5] * sp;
        x_dot[8] = qr / ct;
        x_dot[RIGID_STATES..n_x].copy_from_slice(&zdot[RIGID_STATES..n_x]);
        let c_nb = euler_dcm(phi, theta, psi);
        let pos_dot = c_nb * v;
        x_dot[n_x..n_x + 3].copy_from_slice(pos_dot.as_slice());
        Ok(())
    }

    /// One classical Runge–Kutta step of `h_s` from `x` (in place) with input `u`;
    /// `scratch` holds at least `4 (n_x + 3)` f64.
    pub fn rk4_step(
        &mut self,
        x: &mut [f64],
        u: &[f64],
        h_s: f64,
        scratch: &mut [f64],
    ) -> Result<(), PlantError> {
        let n = self.state_len();
        self.check_state(x)?;
        if scratch.len() < 4 * n {
            return Err(PlantError::Length {
                what: "scratch",
                needed: 4 * n,
                got: scratch.len(),
            });
        }
        self.begin_step(x, h_s)?;
        let (k, rest) = scratch.split_at_mut(n);
        let (acc, rest) = rest.split_at_mut(n);
        let (xs, _) = rest.split_at_mut(n);
        // Stage 1.
        self.derivative(x, u, k)?;
        for i in 0..n {
            acc[i] = k[i];
            xs[i] = x[i] + 0.5 * h_s * k[i];
        }
        // Stage 2.
        self.derivative(xs, u, k)?;
        for i in 0..n {
            acc[i] += 2.0 * k[i];
            xs[i] = x[i] + 0.5 * h_s * k[i];
        }
        // Stage 3.
        self.derivative(xs, u, k)?;
        for i in 0..n {
            acc[i] += 2.0 * k[i];
            xs[i] = x[i] + h_s * k[i];
        }
        // Stage 4.
        self.derivative(xs, u, k)?;
        for i in 0..n {
            x[i] += h_s / 6.0 * (acc[i] + k[i]);
        }
        Ok(())
    }

    /// The whole-vehicle inertia the plant uses [kg m²].
    pub fn inertia(&self) -> Matrix3<f64> {
        self.j
    }
}

/// `V = √(u² + w²)` of a plant state (METHODS §4.2; 0 for a short slice).
pub fn airspeed(x: &[f64]) -> f64 {
    match (x.first(), x.get(2)) {
        (Some(u), Some(w)) => sqrt(u * u + w * w),
        _ => 0.0,
    }
}

/// `C_nb` of 3-2-1 Euler angles (body to NED).
pub fn euler_dcm(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let (sf, cf) = (sin(phi), cos(phi));
    let (st, ctt) = (sin(theta), cos(theta));
    let (ss, cs) = (sin(psi), cos(psi));
    Matrix3::new(
        ctt * cs,
        sf * st * cs - cf * ss,
        cf * st * cs + sf * ss,
        ctt * ss,
        sf * st * ss + cf * cs,
        cf * st * ss - sf * cs,
        -st,
        sf * ctt,
        cf * ctt,
    )
}
