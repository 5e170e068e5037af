//! Whole-model batches of the per-frame quantities of static optimisation
//! and inverse dynamics, so that one frame is a few native calls: the
//! moment-arm matrix, every muscle's rigid-tendon active force, the
//! generalised forces a motion requires under applied loads, and the
//! generalised forces of individual loads (Jᵀ); the moment-arm matrix is
//! `musco_dynamics::analysis::moment_arm_matrix`. Each reuses the model's
//! `Data` and musco-dynamics' kinematics, path, RNEA and moment-arm code;
//! the results are those of the one-muscle / one-pair functions, computed
//! with one position (and velocity) pass per call.

use musco_dynamics::crba::body_inertias;
use musco_dynamics::kinematics::{fwd_position, fwd_velocity};
use musco_dynamics::path::eval_path;
use musco_dynamics::rnea::{body_forces_to_generalized, rnea};
use musco_dynamics::spatial::Force;
use musco_dynamics::Data;
use musco_model::{Model, MuscleModel, Vec3};

/// A force `force` [N] applied at `point` and a couple `torque` [N·m] on
/// body `body`; force, torque and (unless given in the body) point in
/// ground axes.
#[derive(Clone, Copy, Debug)]
pub struct Load {
    pub body: usize,
    pub force: Vec3,
    pub point: Vec3,
    pub torque: Vec3,
}

/// The spatial force of `load` with its point in ground.
fn spatial(load: &Load, point_in_ground: Vec3) -> Force {
    let f = Force::at_point(point_in_ground, load.force);
    Force { n: f.n + load.torque, f: f.f }
}

/// Rigid-tendon active fibre force along the tendon of every muscle at
/// (q, u) and `activation` (see `NativeModel::rigid_tendon_active_fiber_force`).
/// Err(muscle index, message) for a muscle that is not a Thelen2003Muscle
/// or whose force–velocity inverse does not converge.
pub fn rigid_tendon_active_fiber_forces(model: &Model, data: &mut Data, q: &[f64], u: &[f64], activation: f64, out: &mut [f64]) -> Result<(), (usize, String)> {
    data.q.copy_from_slice(q);
    data.u.copy_from_slice(u);
    fwd_position(model, data);
    fwd_velocity(model, data);
    for (m, muscle) in model.muscles.iter().enumerate() {
        let MuscleModel::Thelen2003(t) = &muscle.model else {
            return Err((m, "is not a Thelen2003Muscle; only Thelen2003Muscle is supported".into()));
        };
        eval_path(model, data, m);
        out[m] = crate::rigid_tendon_active_fiber_force_thelen(t.params(), activation, data.mtu_length[m], data.mtu_speed[m]).map_err(|e| (m, e))?;
    }
    Ok(())
}

/// Generalised forces τ (nq) that produce accelerations `udot` at (q, u)
/// with gravity and the `loads` (points in ground) applied:
/// τ = M·u̇ + C(q,u)·u + g(q) − Σ Jᵀ·load. Only these loads act: muscles,
/// actuators, contact and other force elements of the model are left out.
pub fn inverse_dynamics(model: &Model, data: &mut Data, q: &[f64], u: &[f64], udot: &[f64], loads: &[Load], out: &mut [f64]) {
    data.q.copy_from_slice(q);
    data.u.copy_from_slice(u);
    fwd_position(model, data);
    fwd_velocity(model, data);
    body_inertias(model, data);
    data.body_f.iter_mut().for_each(|f| *f = Force::ZERO);
    for l in loads {
        data.body_f[l.body] = data.body_f[l.body].add(&spatial(l, l.point));
    }
    rnea(model, data, Some(udot), false);
    out.copy_from_slice(&data.tmp);
}

/// Generalised force (Jᵀ·load, nq) of each load at `q`, row-major
/// (loads.len() × nq); points in the load's body frame if
/// `points_in_body`, else in ground.
pub fn load_generalized_forces(model: &Model, data: &mut Data, q: &[f64], loads: &[Load], points_in_body: bool, out: &mut [f64]) {
    let nq = model.nq();
    data.q.copy_from_slice(q);
    fwd_position(model, data);
    for (i, l) in loads.iter().enumerate() {
        let p = if points_in_body { data.body_p[l.body] + data.body_r[l.body].mul_vec(l.point) } else { l.point };
        data.body_f.iter_mut().for_each(|f| *f = Force::ZERO);
        data.body_f[l.body] = spatial(l, p);
        body_forces_to_generalized(model, data, &mut out[i * nq..(i + 1) * nq]);
    }
}
