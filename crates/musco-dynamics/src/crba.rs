//! Composite-rigid-body algorithm for the joint-space mass matrix M(q).
//!
//! With composite inertias Iᶜ (each body plus its subtree) in ground
//! Plücker coordinates, M_jk = S_kᵀ·Iᶜ_b(j)·S_j for every coordinate k of
//! body b(j)'s joint or of an ancestor joint (Featherstone 2008, §6.2).
#![allow(non_snake_case)]

use crate::data::Data;
use crate::spatial::Inertia;
use musco_model::Model;

/// Fills `body_inertia` (ground-frame spatial inertias). Needs `fwd_position`.
pub fn body_inertias(model: &Model, data: &mut Data) {
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let R = data.body_r[b];
        let c = data.body_p[b] + R.mul_vec(body.com);
        let ic = R.mul_mat(&body.inertia).mul_mat(&R.transpose());
        data.body_inertia[b] = Inertia::from_body(body.mass, c, &ic);
    }
}

/// Fills `composite` and the mass matrix `M`. Needs `body_inertias`.
pub fn crba(model: &Model, data: &mut Data) {
    let nq = model.nq();
    for b in 0..model.bodies.len() {
        data.composite[b] = data.body_inertia[b];
    }
    for joint in model.joints.iter().rev() {
        let ic = data.composite[joint.child];
        data.composite[joint.parent] = data.composite[joint.parent].add(&ic);
    }
    data.M.iter_mut().for_each(|m| *m = 0.0);
    for (j, joint) in model.joints.iter().enumerate() {
        let ic = data.composite[joint.child];
        for &cj in &joint.coords {
            let F = ic.mul_motion(&data.S[cj]);
            // Up the chain from this joint to the root.
            let mut a = Some(j);
            while let Some(ja) = a {
                for &ck in &model.joints[ja].coords {
                    let v = data.S[ck].dot_force(&F);
                    data.M[cj * nq + ck] = v;
                    data.M[ck * nq + cj] = v;
                }
                a = model.body_joint[model.joints[ja].parent];
            }
        }
    }
}
