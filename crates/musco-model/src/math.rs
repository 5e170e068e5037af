//! Small fixed-size linear algebra: 3-vectors, 3×3 matrices and rigid transforms.
//!
//! Plain `Copy` structs over `f64` arrays so that kernels stay allocation-free
//! and the compiler can keep everything in registers.

use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// A 3-vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3(pub [f64; 3]);

impl Vec3 {
    pub const ZERO: Vec3 = Vec3([0.0; 3]);
    #[inline]
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3([x, y, z])
    }
    #[inline]
    pub fn dot(self, o: Vec3) -> f64 {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    #[inline]
    pub fn cross(self, o: Vec3) -> Vec3 {
        let [a, b, c] = self.0;
        let [x, y, z] = o.0;
        Vec3([b * z - c * y, c * x - a * z, a * y - b * x])
    }
    #[inline]
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }
    #[inline]
    pub fn norm_squared(self) -> f64 {
        self.dot(self)
    }
    /// Unit vector along `self`; NaN for the zero vector.
    #[inline]
    pub fn normalize(self) -> Vec3 {
        self * (1.0 / self.norm())
    }
    #[inline]
    pub fn x(self) -> f64 {
        self.0[0]
    }
    #[inline]
    pub fn y(self) -> f64 {
        self.0[1]
    }
    #[inline]
    pub fn z(self) -> f64 {
        self.0[2]
    }
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

impl Index<usize> for Vec3 {
    type Output = f64;
    #[inline]
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}
impl IndexMut<usize> for Vec3 {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.0[i]
    }
}
impl Add for Vec3 {
    type Output = Vec3;
    #[inline]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    #[inline]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl AddAssign for Vec3 {
    #[inline]
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}
impl SubAssign for Vec3 {
    #[inline]
    fn sub_assign(&mut self, o: Vec3) {
        *self = *self - o;
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    #[inline]
    fn neg(self) -> Vec3 {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    #[inline]
    fn mul(self, s: f64) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
}
impl Mul<Vec3> for f64 {
    type Output = Vec3;
    #[inline]
    fn mul(self, v: Vec3) -> Vec3 {
        v * self
    }
}

/// A 3×3 matrix stored by rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat33(pub [[f64; 3]; 3]);

impl Default for Mat33 {
    fn default() -> Self {
        Mat33::IDENTITY
    }
}

impl Mat33 {
    pub const IDENTITY: Mat33 = Mat33([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    pub const ZERO: Mat33 = Mat33([[0.0; 3]; 3]);

    /// Matrix whose columns are `a`, `b`, `c`.
    pub fn from_cols(a: Vec3, b: Vec3, c: Vec3) -> Mat33 {
        Mat33([[a[0], b[0], c[0]], [a[1], b[1], c[1]], [a[2], b[2], c[2]]])
    }
    #[inline]
    pub fn col(&self, j: usize) -> Vec3 {
        Vec3([self.0[0][j], self.0[1][j], self.0[2][j]])
    }
    #[inline]
    pub fn transpose(&self) -> Mat33 {
        let m = &self.0;
        Mat33([[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]])
    }
    #[inline]
    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3([
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ])
    }
    /// `selfᵀ v` without forming the transpose.
    #[inline]
    pub fn tmul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3([
            m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
        ])
    }
    #[inline]
    pub fn mul_mat(&self, o: &Mat33) -> Mat33 {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.0[i][0] * o.0[0][j] + self.0[i][1] * o.0[1][j] + self.0[i][2] * o.0[2][j];
            }
        }
        Mat33(r)
    }
    pub fn add(&self, o: &Mat33) -> Mat33 {
        let mut r = self.0;
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] += o.0[i][j];
            }
        }
        Mat33(r)
    }
    pub fn scale(&self, s: f64) -> Mat33 {
        let mut r = self.0;
        for row in r.iter_mut() {
            for v in row.iter_mut() {
                *v *= s;
            }
        }
        Mat33(r)
    }
    /// Rotation by `angle` [rad] about the unit vector `axis` (Rodrigues).
    pub fn from_axis_angle(axis: Vec3, angle: f64) -> Mat33 {
        let (s, c) = angle.sin_cos();
        let t = 1.0 - c;
        let [x, y, z] = axis.0;
        Mat33([
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
        ])
    }
    /// Body-fixed X-Y-Z rotation sequence, as OpenSim's `orientation` and
    /// `xyz_body_rotation` properties define it: R = Rx(a)·Ry(b)·Rz(c).
    pub fn from_body_fixed_xyz(angles: Vec3) -> Mat33 {
        let rx = Mat33::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), angles[0]);
        let ry = Mat33::from_axis_angle(Vec3::new(0.0, 1.0, 0.0), angles[1]);
        let rz = Mat33::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), angles[2]);
        rx.mul_mat(&ry).mul_mat(&rz)
    }
    /// Symmetric inertia matrix from OpenSim's [Ixx Iyy Izz Ixy Ixz Iyz].
    pub fn from_inertia6(i: [f64; 6]) -> Mat33 {
        Mat33([[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]])
    }
    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|v| v.is_finite())
    }
}

/// A rigid transform X_AB: rotation `r` (R_AB) and origin `p` (p_AB, in A).
/// Maps B coordinates to A: `x_a = r·x_b + p`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Transform {
    pub r: Mat33,
    pub p: Vec3,
}

impl Transform {
    pub const IDENTITY: Transform = Transform { r: Mat33::IDENTITY, p: Vec3::ZERO };

    pub fn new(r: Mat33, p: Vec3) -> Self {
        Transform { r, p }
    }
    /// X_AC = X_AB · X_BC.
    #[inline]
    pub fn compose(&self, o: &Transform) -> Transform {
        Transform { r: self.r.mul_mat(&o.r), p: self.p + self.r.mul_vec(o.p) }
    }
    #[inline]
    pub fn inverse(&self) -> Transform {
        let rt = self.r.transpose();
        Transform { r: rt, p: -rt.mul_vec(self.p) }
    }
    /// Station `x_b` expressed in A.
    #[inline]
    pub fn apply(&self, x_b: Vec3) -> Vec3 {
        self.p + self.r.mul_vec(x_b)
    }
}
