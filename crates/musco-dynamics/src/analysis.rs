//! Path length and moment arm at a given pose, as OpenSim's
//! `GeometryPath::getLength` and `MomentArmSolver` compute them.
//!
//! The moment arm about coordinate c is r = ξᵀ·τ(T = 1), where τ is the
//! generalised force a unit tension along the path produces (Jᵀf plus the
//! MovingPathPoint terms) and ξ the coupling vector: u = e_c projected onto
//! the velocity constraints and scaled so that u_c = 1.

use crate::constraints::project_speeds;
use crate::data::Data;
use crate::kinematics::{fwd_position, fwd_velocity};
use crate::path::{apply_tension, eval_path};
use crate::rnea::body_forces_to_generalized;
use crate::spatial::Force;
use musco_model::Model;

fn set_pose(model: &Model, data: &mut Data, q: &[f64]) {
    data.q.copy_from_slice(q);
    data.u.iter_mut().for_each(|u| *u = 0.0);
    fwd_position(model, data);
    fwd_velocity(model, data);
}

/// Path length [m] of muscle `m` at coordinates `q` (speeds zero).
pub fn muscle_length(model: &Model, data: &mut Data, m: usize, q: &[f64]) -> f64 {
    set_pose(model, data, q);
    eval_path(model, data, m);
    data.mtu_length[m]
}

/// Moment arm [m or dimensionless] of muscle `m` about coordinate `c` at `q`.
pub fn moment_arm(model: &Model, data: &mut Data, m: usize, c: usize, q: &[f64]) -> f64 {
    let nq = model.nq();
    // Coupling vector from the velocity constraints.
    data.q.copy_from_slice(q);
    data.u.iter_mut().for_each(|u| *u = 0.0);
    data.u[c] = 1.0;
    project_speeds(model, data, Some(c));
    let uc = data.u[c];
    let mut xi = data.u.clone();
    xi.iter_mut().for_each(|x| *x /= uc);
    set_pose(model, data, q);
    eval_path(model, data, m);
    data.body_f.iter_mut().for_each(|f| *f = Force::ZERO);
    data.tau.iter_mut().for_each(|t| *t = 0.0);
    apply_tension(data, m, 1.0);
    let mut gen = vec![0.0; nq];
    body_forces_to_generalized(model, data, &mut gen);
    (0..nq).map(|k| xi[k] * (gen[k] + data.tau[k])).sum()
}
