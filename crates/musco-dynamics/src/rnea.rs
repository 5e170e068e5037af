//! Recursive Newton–Euler inverse dynamics in ground Plücker coordinates:
//! τ = M(q)·q̈ + C(q,u)·u + g(q) − Sᵀ·F_ext.
//!
//! Gravity enters as a fictitious acceleration of ground, A₀ = (0, −g).
#![allow(non_snake_case)]

use crate::data::Data;
use crate::spatial::{Force, Motion};
use musco_model::Model;

/// Inverse dynamics at accelerations `qdd`, writing generalised forces into
/// `out` (nq). Uses `body_f` as external forces. Needs `fwd_velocity` and
/// `body_inertias`.
pub fn rnea(model: &Model, data: &mut Data, qdd: Option<&[f64]>, out_is_bias: bool) {
    data.body_a[0] = Motion::new(musco_model::Vec3::ZERO, -model.gravity);
    for (j, joint) in model.joints.iter().enumerate() {
        let mut a = data.body_a[joint.parent].add(&data.joint_c[j]);
        if let Some(qdd) = qdd {
            for &c in &joint.coords {
                a = a.add(&data.S[c].scale(qdd[c]));
            }
        }
        let b = joint.child;
        data.body_a[b] = a;
        let I = &data.body_inertia[b];
        let v = data.body_v[b];
        let f = I.mul_motion(&a).add(&v.cross_force(&I.mul_motion(&v))).sub(&data.body_f[b]);
        data.body_fnet[b] = f;
    }
    for b in data.body_fnet.iter_mut().take(1) {
        *b = Force::ZERO;
    }
    for joint in model.joints.iter().rev() {
        let f = data.body_fnet[joint.child];
        for &c in &joint.coords {
            let t = data.S[c].dot_force(&f);
            if out_is_bias {
                data.bias[c] = t;
            } else {
                data.tmp[c] = t;
            }
        }
        let p = joint.parent;
        data.body_fnet[p] = data.body_fnet[p].add(&f);
    }
}

/// Generalised forces Sᵀ·F of the external body forces `body_f` alone
/// (Jᵀf), accumulated over each joint's subtree, written into `out` (nq).
pub fn body_forces_to_generalized(model: &Model, data: &mut Data, out: &mut [f64]) {
    for (b, f) in data.body_fnet.iter_mut().enumerate() {
        *f = data.body_f[b];
    }
    for joint in model.joints.iter().rev() {
        let f = data.body_fnet[joint.child];
        for &c in &joint.coords {
            out[c] = data.S[c].dot_force(&f);
        }
        let p = joint.parent;
        data.body_fnet[p] = data.body_fnet[p].add(&f);
    }
}
