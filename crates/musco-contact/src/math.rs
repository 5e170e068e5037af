//! Small fixed-size vector helpers (no allocation).

use crate::{Mat33, Vec3};

#[inline]
pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub(crate) fn scale(s: f64, a: Vec3) -> Vec3 {
    [s * a[0], s * a[1], s * a[2]]
}

#[inline]
pub(crate) fn neg(a: Vec3) -> Vec3 {
    [-a[0], -a[1], -a[2]]
}

#[inline]
pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline]
pub(crate) fn norm_sqr(a: Vec3) -> f64 {
    dot(a, a)
}

/// `R·v`.
#[inline]
pub(crate) fn mul(r: &Mat33, v: Vec3) -> Vec3 {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}

/// `Rᵀ·v`.
#[inline]
pub(crate) fn mul_t(r: &Mat33, v: Vec3) -> Vec3 {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

/// Column `j` of `R` (the frame's `j`-th axis expressed in the base frame).
#[inline]
pub(crate) fn col(r: &Mat33, j: usize) -> Vec3 {
    [r[0][j], r[1][j], r[2][j]]
}

/// `a / s`, element by element (SimTK `Vec::scalarDivide`).
#[inline]
pub(crate) fn div(a: Vec3, s: f64) -> Vec3 {
    [a[0] / s, a[1] / s, a[2] / s]
}
