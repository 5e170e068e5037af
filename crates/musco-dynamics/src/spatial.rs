//! Spatial (6-D) vectors and inertias in ground-frame Plücker coordinates.
//!
//! Motion vectors are V = (ω, v_O): angular velocity and the velocity of the
//! body point instantaneously at the ground origin. Force vectors are
//! F = (n_O, f): moment about the ground origin and resultant force.
//! In these coordinates velocities of a chain simply add, and the
//! Newton–Euler equation of a body is F = I·A + V ×* (I·V) (Featherstone,
//! *Rigid Body Dynamics Algorithms*, 2008, ch. 2).

use musco_model::{Mat33, Vec3};

/// A spatial motion vector (ω, v_O).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub w: Vec3,
    pub v: Vec3,
}

/// A spatial force vector (n_O, f).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub n: Vec3,
    pub f: Vec3,
}

impl Motion {
    pub const ZERO: Motion = Motion { w: Vec3::ZERO, v: Vec3::ZERO };
    #[inline]
    pub fn new(w: Vec3, v: Vec3) -> Self {
        Motion { w, v }
    }
    /// Velocity of the body point at `p` (ground).
    #[inline]
    pub fn point_velocity(&self, p: Vec3) -> Vec3 {
        self.v + self.w.cross(p)
    }
    /// Motion cross product self × m.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { w: self.w.cross(m.w), v: self.w.cross(m.v) + self.v.cross(m.w) }
    }
    /// Force cross product self ×* f.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { n: self.w.cross(f.n) + self.v.cross(f.f), f: self.w.cross(f.f) }
    }
    /// Power pairing ⟨f, m⟩ = n·ω + f·v.
    #[inline]
    pub fn dot_force(&self, f: &Force) -> f64 {
        self.w.dot(f.n) + self.v.dot(f.f)
    }
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion { w: self.w * s, v: self.v * s }
    }
    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion { w: self.w + o.w, v: self.v + o.v }
    }
}

impl Force {
    pub const ZERO: Force = Force { n: Vec3::ZERO, f: Vec3::ZERO };
    /// The spatial force of a point force `f` applied at `p` (ground).
    #[inline]
    pub fn at_point(p: Vec3, f: Vec3) -> Force {
        Force { n: p.cross(f), f }
    }
    #[inline]
    pub fn add(&self, o: &Force) -> Force {
        Force { n: self.n + o.n, f: self.f + o.f }
    }
    #[inline]
    pub fn sub(&self, o: &Force) -> Force {
        Force { n: self.n - o.n, f: self.f - o.f }
    }
}

/// Spatial inertia about the ground origin: mass m, first moment h = m·c
/// and rotational inertia Ī about the ground origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub m: f64,
    pub h: Vec3,
    pub ibar: Mat33,
}

impl Default for Inertia {
    fn default() -> Self {
        Inertia::ZERO
    }
}

impl Inertia {
    pub const ZERO: Inertia = Inertia { m: 0.0, h: Vec3::ZERO, ibar: Mat33::ZERO };

    /// Inertia of a body of mass `m` with centre of mass at `c` (ground) and
    /// central inertia `ic` (ground axes).
    pub fn from_body(m: f64, c: Vec3, ic: &Mat33) -> Inertia {
        let cc = c.norm_squared();
        let mut ibar = *ic;
        for i in 0..3 {
            for j in 0..3 {
                let d = if i == j { cc } else { 0.0 };
                ibar.0[i][j] += m * (d - c[i] * c[j]);
            }
        }
        Inertia { m, h: c * m, ibar }
    }
    /// I·V.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force { n: self.ibar.mul_vec(v.w) + self.h.cross(v.v), f: v.v * self.m - self.h.cross(v.w) }
    }
    #[inline]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia { m: self.m + o.m, h: self.h + o.h, ibar: self.ibar.add(&o.ibar) }
    }
}
