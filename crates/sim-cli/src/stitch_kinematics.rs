//! The Jacobian of the terms the stitched plant adds to the tables (METHODS §4.1 steps
//! 5–7): gravity with the current Euler angles, `−ω × v`, `−J⁻¹ (ω × J ω)` and the
//! Euler-angle kinematics, about a trim with `ω = 0`, over the nine rigid-body states
//! `u, v, w, p, q, r, φ, θ, ψ`.
//!
//! A table's A holds the stability derivatives only: building one from a full
//! linearization `A_full` stores `A_full − K` in the rigid-body rows (and zeros in the
//! Euler-angle rows, which the plant replaces with the kinematics); the plant's own
//! linearization at the anchor is then `A + K` again.
//!
//! At `ω = 0`: `∂(−ω × v)/∂ω = [v]ₓ`, the gyroscopic term is of second order, gravity
//! `g (−sin θ, cos θ sin φ, cos θ cos φ)` gives the φ and θ columns, and the kinematics
//! `φ̇ = p + tan θ (q sin φ + r cos φ)`, `θ̇ = q cos φ − r sin φ`,
//! `ψ̇ = (q sin φ + r cos φ)/cos θ` the Euler-angle rows.

/// `K` (row-major 9 × 9) at body velocity `v_b_mps`, roll `phi_rad`, pitch `theta_rad`.
pub fn kinematic_jacobian(
    v_b_mps: [f64; 3],
    phi_rad: f64,
    theta_rad: f64,
    g_mps2: f64,
) -> [[f64; 9]; 9] {
    let mut k = [[0.0; 9]; 9];
    let [u, v, w] = v_b_mps;
    // −ω × v = v × ω: rows u̇ v̇ ẇ, columns p q r: [v]ₓ.
    let skew = [[0.0, -w, v], [w, 0.0, -u], [-v, u, 0.0]];
    for i in 0..3 {
        for j in 0..3 {
            k[i][3 + j] = skew[i][j];
        }
    }
    let (sf, cf) = phi_rad.sin_cos();
    let (st, ct) = theta_rad.sin_cos();
    // Gravity.
    k[0][7] = -g_mps2 * ct;
    k[1][6] = g_mps2 * ct * cf;
    k[1][7] = -g_mps2 * st * sf;
    k[2][6] = -g_mps2 * ct * sf;
    k[2][7] = -g_mps2 * st * cf;
    // Euler kinematics.
    let tt = st / ct;
    k[6][3] = 1.0;
    k[6][4] = tt * sf;
    k[6][5] = tt * cf;
    k[7][4] = cf;
    k[7][5] = -sf;
    k[8][4] = sf / ct;
    k[8][5] = cf / ct;
    k
}
