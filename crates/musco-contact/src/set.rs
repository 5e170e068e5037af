//! One `OpenSim::HuntCrossleyForce` element with several geometries: Simbody's
//! contact list (`GeneralContactSubsystem`) and the loop of
//! `HuntCrossleyForceImpl::calcForce`, with its early return.

use crate::hunt_crossley::{calc_hunt_crossley, HuntCrossleyContact, HuntCrossleyMaterial, HuntCrossleyParams};
use crate::math::{add, sub};
use crate::{check_positive, ContactForce, ContactStatus, Placement};

/// How the contacts of one force element are evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ContactLoopMode {
    /// Reproduce Simbody: walk the contacts in Simbody's order and stop at the
    /// first one whose normal force `f` is ≤ 0; it and every later contact of
    /// this force element contribute nothing in this evaluation.
    OpenSim,
    /// Every contact on its own; a contact with `f ≤ 0` contributes nothing
    /// and the others are unaffected.
    #[default]
    Independent,
}

/// Shape of one geometry of the set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SurfaceShape {
    /// `ContactHalfSpace`.
    HalfSpace,
    /// `ContactSphere` with its radius.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

/// One geometry of a `HuntCrossleyForce`: its shape and the material of the
/// `ContactParameters` that lists it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetSurface {
    /// Shape.
    pub shape: SurfaceShape,
    /// Material.
    pub material: HuntCrossleyMaterial,
}

/// Identifies one contact pair by positions in the surface list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ContactPair {
    /// Index of the half-space.
    pub halfspace: usize,
    /// Index of the sphere.
    pub sphere: usize,
}

/// What one evaluation of a set did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SetSummary {
    /// Half-space–sphere pairs that overlap (depth > 0): Simbody's contacts.
    pub contacts: usize,
    /// Contacts that produced a force.
    pub active: usize,
    /// Contacts with `f ≤ 0` (at most one in [`ContactLoopMode::OpenSim`]).
    pub non_positive: usize,
    /// Contacts skipped after the early return ([`ContactLoopMode::OpenSim`]).
    pub dropped: usize,
}

/// Caller-owned scratch for [`HuntCrossleySet::evaluate`] (sort order), so
/// that evaluations do not allocate.
#[derive(Clone, Debug)]
pub struct SetScratch {
    order: Vec<usize>,
    start: Vec<f64>,
}

/// The geometries of one `HuntCrossleyForce`, in OpenSim's order: the
/// `contact_parameters` in order, and within each its `geometry` list (this is
/// the order in which `HuntCrossleyForce::extendAddToSystem` adds them to
/// Simbody's contact set).
#[derive(Clone, Debug)]
pub struct HuntCrossleySet {
    surfaces: Vec<SetSurface>,
    /// Prepared pair constants, row-major `[halfspace][sphere]` over all
    /// surface indices (only half-space × sphere entries are `Some`).
    pairs: Vec<Option<HuntCrossleyContact>>,
    transition_velocity: f64,
}

impl HuntCrossleySet {
    /// Validates every surface (errors name `surfaces[i].field`) and prepares
    /// every half-space × sphere pair.
    pub fn new(surfaces: &[SetSurface], transition_velocity: f64) -> Result<Self, String> {
        check_positive("transition_velocity", transition_velocity)?;
        let n = surfaces.len();
        let mut pairs = vec![None; n * n];
        for (i, s) in surfaces.iter().enumerate() {
            if let SurfaceShape::Sphere { radius } = s.shape {
                check_positive("radius", radius).map_err(|e| format!("surfaces[{i}].{e}"))?;
            }
            s.material.validate().map_err(|e| format!("surfaces[{i}].{e}"))?;
        }
        for (h, hs) in surfaces.iter().enumerate() {
            if hs.shape != SurfaceShape::HalfSpace {
                continue;
            }
            for (s, sp) in surfaces.iter().enumerate() {
                if let SurfaceShape::Sphere { radius } = sp.shape {
                    let params = HuntCrossleyParams { radius, halfspace: hs.material, sphere: sp.material, transition_velocity };
                    let c = params.prepare().map_err(|e| format!("surfaces[{h}] with surfaces[{s}]: {e}"))?;
                    pairs[h * n + s] = Some(c);
                }
            }
        }
        Ok(Self { surfaces: surfaces.to_vec(), pairs, transition_velocity })
    }

    /// Number of geometries.
    pub fn len(&self) -> usize {
        self.surfaces.len()
    }
    /// True if there are no geometries.
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty()
    }
    /// The geometries.
    pub fn surfaces(&self) -> &[SetSurface] {
        &self.surfaces
    }
    /// `transition_velocity`.
    pub fn transition_velocity(&self) -> f64 {
        self.transition_velocity
    }
    /// Prepared constants of one pair (`None` unless half-space × sphere).
    pub fn pair(&self, halfspace: usize, sphere: usize) -> Option<&HuntCrossleyContact> {
        self.pairs.get(halfspace * self.len() + sphere).and_then(|p| p.as_ref())
    }
    /// Scratch sized for this set.
    pub fn scratch(&self) -> SetScratch {
        SetScratch { order: vec![0; self.len()], start: vec![0.0; self.len()] }
    }

    /// Simbody's order of the geometries (`GeneralContactSubsystem::
    /// realizeSubsystemDynamicsImpl` sweep-and-prune): axis = the one with the
    /// largest Σ|centreᵢ − mean| over all geometries (bounding-sphere centres:
    /// a half-space's frame origin, a sphere's centre; ties → x before y before
    /// z as in `var[0] > var[1] ? 0 : 1; if (var[2] > var[axis]) axis = 2`),
    /// then sorted by `centre[axis] − bounding radius` (−∞ for a half-space,
    /// whose bounding radius is ∞). Ties keep the list order, which is what
    /// `std::sort` (insertion sort below 17 elements) does; beyond 16
    /// geometries libstdc++'s introsort may order exact ties differently.
    pub fn simbody_order<'s>(&self, placements: &[Placement], scratch: &'s mut SetScratch) -> &'s [usize] {
        let n = self.len();
        assert!(placements.len() == n, "placements: {} given for {} surfaces", placements.len(), n);
        assert!(scratch.order.len() == n && scratch.start.len() == n, "scratch: not made for this set");
        if n == 0 {
            return &scratch.order[..0];
        }
        let mut sum = [0.0; 3];
        for p in placements {
            sum = add(sum, p.pose.origin);
        }
        // SimTK `mean(Vector_<Vec3>)`: sum / size.
        let mean = sum.map(|x| x / n as f64);
        let mut var = [0.0; 3];
        for p in placements {
            let d = sub(p.pose.origin, mean);
            var = add(var, [d[0].abs(), d[1].abs(), d[2].abs()]);
        }
        let mut axis = if var[0] > var[1] { 0 } else { 1 };
        if var[2] > var[axis] {
            axis = 2;
        }
        for (i, ((o, st), (surf, pl))) in
            scratch.order.iter_mut().zip(scratch.start.iter_mut()).zip(self.surfaces.iter().zip(placements)).enumerate()
        {
            *o = i;
            *st = match surf.shape {
                SurfaceShape::HalfSpace => f64::NEG_INFINITY,
                SurfaceShape::Sphere { radius } => pl.pose.origin[axis] - radius,
            };
        }
        // Stable insertion sort by start (strict <).
        for i in 1..n {
            let idx = scratch.order[i];
            let key = scratch.start[idx];
            let mut j = i;
            while j > 0 && key < scratch.start[scratch.order[j - 1]] {
                scratch.order[j] = scratch.order[j - 1];
                j -= 1;
            }
            scratch.order[j] = idx;
        }
        &scratch.order
    }

    /// Evaluate every half-space–sphere contact of the set and hand each
    /// overlapping pair (depth > 0) to `on_contact`, in evaluation order. In
    /// [`ContactLoopMode::OpenSim`] the order is Simbody's (for each half-space
    /// in sorted order, each sphere in sorted order, see
    /// [`Self::simbody_order`]) and, after the first contact with `f ≤ 0`,
    /// the remaining ones are reported with [`ContactStatus::Dropped`] and
    /// zero force. In [`ContactLoopMode::Independent`] the order is the list
    /// order (half-spaces outer, spheres inner) and nothing is dropped.
    ///
    /// `placements[i]` is surface `i`'s pose in ground (a sphere's origin is
    /// its centre) and its body's motion. Sphere–sphere pairs (which Simbody
    /// would also test, after all half-space contacts) are not evaluated.
    /// No allocation.
    pub fn evaluate<F: FnMut(ContactPair, &ContactForce)>(
        &self,
        mode: ContactLoopMode,
        placements: &[Placement],
        scratch: &mut SetScratch,
        mut on_contact: F,
    ) -> SetSummary {
        let n = self.len();
        assert!(placements.len() == n, "placements: {} given for {} surfaces", placements.len(), n);
        let mut summary = SetSummary::default();
        let mut stopped = false;
        let mut visit = |h: usize, s: usize, summary: &mut SetSummary| {
            let Some(c) = self.pairs[h * n + s].as_ref() else { return };
            let mut cf = calc_hunt_crossley(c, &placements[h], &placements[s]);
            if cf.status == ContactStatus::Separated {
                return;
            }
            summary.contacts += 1;
            if stopped {
                cf = cf.dropped();
                summary.dropped += 1;
            } else if cf.status == ContactStatus::NonPositiveForce {
                summary.non_positive += 1;
                if mode == ContactLoopMode::OpenSim {
                    stopped = true;
                }
            } else {
                summary.active += 1;
            }
            on_contact(ContactPair { halfspace: h, sphere: s }, &cf);
        };
        match mode {
            ContactLoopMode::OpenSim => {
                let order = self.simbody_order(placements, scratch);
                for (a, &h) in order.iter().enumerate() {
                    if self.surfaces[h].shape != SurfaceShape::HalfSpace {
                        continue;
                    }
                    for &s in &order[a + 1..] {
                        visit(h, s, &mut summary);
                    }
                }
            }
            ContactLoopMode::Independent => {
                for h in 0..n {
                    if self.surfaces[h].shape != SurfaceShape::HalfSpace {
                        continue;
                    }
                    for s in 0..n {
                        visit(h, s, &mut summary);
                    }
                }
            }
        }
        summary
    }
}
