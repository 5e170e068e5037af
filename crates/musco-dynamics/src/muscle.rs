//! Muscle state derivatives and tendon forces, dispatched to the muscle
//! model of each muscle (`musco_muscle`).

use crate::data::Data;
use musco_model::{Model, MuscleModel};

/// Whether muscle `m` has an activation state.
pub fn has_activation_state(model: &Model, m: usize) -> bool {
    match &model.muscles[m].model {
        MuscleModel::Thelen2003(_) => true,
        MuscleModel::Millard2012(mm) => mm.has_activation_state(),
    }
}

/// Whether muscle `m` has a fibre-length state.
pub fn has_fiber_state(model: &Model, m: usize) -> bool {
    match &model.muscles[m].model {
        MuscleModel::Thelen2003(_) => true,
        MuscleModel::Millard2012(mm) => mm.has_fiber_length_state(),
    }
}

/// Fills `tendon_force`, `fiber_velocity`, `activation_dot` and
/// `fiber_length_dot` of muscle `m` from its state, its excitation and the
/// path length and speed. Needs `eval_path`.
pub fn muscle_dynamics(model: &Model, data: &mut Data, m: usize, excitation: f64) {
    match &model.muscles[m].model {
        MuscleModel::Thelen2003(p) => {
            let o = p.calc_derivatives(excitation, data.activation[m], data.fiber_length[m], data.mtu_length[m], data.mtu_speed[m]);
            data.tendon_force[m] = o.tendon_force;
            data.fiber_velocity[m] = o.fiber_velocity;
            data.activation_dot[m] = o.activation_dot;
            data.fiber_length_dot[m] = o.fiber_length_dot;
        }
        MuscleModel::Millard2012(mm) => {
            let o = mm.calc_derivatives(excitation, data.activation[m], data.fiber_length[m], data.mtu_length[m], data.mtu_speed[m]);
            data.tendon_force[m] = o.tendon_force;
            data.fiber_velocity[m] = o.fiber_velocity;
            data.activation_dot[m] = o.activation_dot;
            data.fiber_length_dot[m] = o.fiber_length_dot;
            if !matches!(o.status, musco_muscle::millard_2012::DynamicsStatus::Ok) {
                data.tendon_force[m] = f64::NAN;
            }
        }
    }
}

/// Fibre length at which muscle `m` is in equilibrium with its tendon at the
/// current path length and speed (OpenSim's `computeInitialFiberEquilibrium`).
pub fn equilibrium(model: &Model, data: &Data, m: usize) -> Result<f64, String> {
    match &model.muscles[m].model {
        MuscleModel::Thelen2003(p) => p.equilibrium_fiber_length(data.activation[m], data.mtu_length[m], data.mtu_speed[m])
            .map_err(|e| format!("{e:?}")),
        MuscleModel::Millard2012(mm) => {
            mm.equilibrium_fiber_length(data.activation[m], data.mtu_length[m], data.mtu_speed[m]).map_err(|e| format!("{e:?}"))
        }
    }
}
