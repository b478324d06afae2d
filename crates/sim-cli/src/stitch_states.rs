//! The states and inputs of a stitched-model table built for an aircraft, and where each
//! sits in the nonlinear model's linearization ([`fdm_core::linearize`]): the rigid-body
//! states `u, v, w, p, q, r, φ, θ, ψ` ([`RIGID_NAMES`]), then the speeds of the rotors in
//! use [rev/s], the tilts of the tilting rotors \[rad\] and the surface positions \[rad\];
//! the inputs are the rotor speed commands [rev/s], the tilt commands of the tilting
//! rotors \[rad\] and the surface commands \[rad\]. The builder ([`crate::stitch_build`])
//! fills tables in this order and a scenario's stitched plant ([`crate::scenario_file`])
//! checks a table's names against it.
//!
//! The tilts are states so that the plant answers a differential tilt — at hover the
//! strongest yaw control there is (on the eVTOL 11–61 N·m/rad per rotor against
//! 0.02–0.07 N·m per rev/s of rotor speed) — while the collective tilt schedules the
//! table: the stitched plant in the loop ([`crate::sil_run`]) sets the table's `tilt_deg`
//! axis to the mean tilt of the tilting rotors, where every tilt's trim is that mean, so
//! only the tilts' differences from it act through the table's matrices.
use crate::aircraft_file::Aircraft;
use crate::stitch_file::RIGID_NAMES;
use crate::trim_presets::tilting_mask;
use fdm_core::tiltrotor::MAX_ROTORS;

/// Index maps from the table's states and inputs into the linear model's.
pub struct StateMap {
    /// Linear-state index of each table state.
    pub states: Vec<usize>,
    /// Linear-input index of each table input.
    pub inputs: Vec<usize>,
    /// Table state names and units.
    pub state_names: Vec<(String, String)>,
    /// Table input names and units.
    pub input_names: Vec<(String, String)>,
}

/// The table's states and inputs for aircraft `a` ([module header](self)).
pub fn state_map(a: &Aircraft) -> StateMap {
    let n_r = a.model.rotors_used();
    let n_s = a.model.surface_count();
    let mut states: Vec<usize> = (0..9).collect();
    let mut state_names: Vec<(String, String)> = RIGID_NAMES
        .iter()
        .map(|(n, u)| (n.to_string(), u.to_string()))
        .collect();
    let mut inputs = Vec::new();
    let mut input_names = Vec::new();
    for i in 0..n_r {
        states.push(12 + i);
        state_names.push((format!("rotor_speed[{i}]"), "rev/s".into()));
        inputs.push(i);
        input_names.push((format!("rotor_speed_cmd[{i}]"), "rev/s".into()));
    }
    let tilting = tilting_mask(a);
    for i in (0..n_r).filter(|&i| tilting >> i & 1 == 1) {
        states.push(12 + MAX_ROTORS + i);
        state_names.push((format!("tilt[{i}]"), "rad".into()));
        inputs.push(MAX_ROTORS + i);
        input_names.push((format!("tilt_cmd[{i}]"), "rad".into()));
    }
    for j in 0..n_s {
        states.push(12 + 2 * MAX_ROTORS + j);
        state_names.push((format!("surface[{j}]"), "rad".into()));
        inputs.push(2 * MAX_ROTORS + j);
        input_names.push((format!("surface_cmd[{j}]"), "rad".into()));
    }
    StateMap {
        states,
        inputs,
        state_names,
        input_names,
    }
}
