//! Centre of mass of the whole model and its velocity.

use crate::data::Data;
use musco_model::{Model, Vec3};

/// Whole-body centre of mass [m] and its velocity [m/s] in ground.
/// Needs `fwd_position` and `fwd_velocity`.
pub fn center_of_mass(model: &Model, data: &Data) -> (Vec3, Vec3) {
    let mut m = 0.0;
    let mut p = Vec3::ZERO;
    let mut v = Vec3::ZERO;
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if body.mass == 0.0 {
            continue;
        }
        let c = data.body_p[b] + data.body_r[b].mul_vec(body.com);
        m += body.mass;
        p += c * body.mass;
        v += data.body_v[b].point_velocity(c) * body.mass;
    }
    if m > 0.0 {
        (p * (1.0 / m), v * (1.0 / m))
    } else {
        (Vec3::ZERO, Vec3::ZERO)
    }
}
