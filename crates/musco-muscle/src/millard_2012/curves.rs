//! The Millard 2012 muscle curves, built from their OpenSim properties exactly
//! as `OpenSim/Common/SmoothSegmentedFunctionFactory.cpp` and the curve classes
//! in `OpenSim/Actuators/` (`ActiveForceLengthCurve`, `ForceVelocityCurve`,
//! `ForceVelocityInverseCurve`, `FiberForceLengthCurve`,
//! `TendonForceLengthCurve`) do.
//!
//! Property defaults are OpenSim's `constructProperties()` values. Optional
//! properties are `Option<f64>`: `None` is a blank XML element. Optional
//! properties must be all set or all blank; when all blank the curve uses
//! OpenSim's "fitted" defaults (see each struct).

use super::smooth_segmented_function::{corner_control_points, SmoothSegmentedFunction};

/// OpenSim's `SmoothSegmentedFunctionFactory::scaleCurviness`: maps a user
/// curviness in [0, 1] to the Bézier corner parameter in [0.1, 0.9].
#[inline]
pub fn scale_curviness(curviness: f64) -> f64 {
    0.1 + 0.8 * curviness
}

fn corner(
    p0: (f64, f64, f64),
    p1: (f64, f64, f64),
    c: f64,
) -> Result<([f64; 6], [f64; 6]), String> {
    corner_control_points(p0.0, p0.1, p0.2, p1.0, p1.1, p1.2, c)
}

fn unzip<const N: usize>(pts: [([f64; 6], [f64; 6]); N]) -> ([[f64; 6]; N], [[f64; 6]; N]) {
    (pts.map(|p| p.0), pts.map(|p| p.1))
}

// ---------------------------------------------------------------------------
// Active force-length
// ---------------------------------------------------------------------------

/// `ActiveForceLengthCurve` properties. The curve is built with the plateau
/// end fixed at a normalized fibre length of 1 and a curviness of 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveForceLengthCurveParams {
    /// Default `0.47 − 0.0259`.
    pub min_norm_active_fiber_length: f64,
    /// Default 0.73.
    pub transition_norm_fiber_length: f64,
    /// Default 1.8123.
    pub max_norm_active_fiber_length: f64,
    /// Default 0.8616.
    pub shallow_ascending_slope: f64,
    /// Default 0.1 (Millard2012EquilibriumMuscle overrides it, see its docs).
    pub minimum_value: f64,
}

impl Default for ActiveForceLengthCurveParams {
    fn default() -> Self {
        ActiveForceLengthCurveParams {
            min_norm_active_fiber_length: 0.47 - 0.0259,
            transition_norm_fiber_length: 0.73,
            max_norm_active_fiber_length: 1.8123,
            shallow_ascending_slope: 0.8616,
            minimum_value: 0.1,
        }
    }
}

impl ActiveForceLengthCurveParams {
    /// `createFiberActiveForceLengthCurve(x0, x1, 1.0, x3, ylow, dydx, 1.0)`.
    pub fn build(&self) -> Result<SmoothSegmentedFunction, String> {
        fiber_active_force_length_curve(
            self.min_norm_active_fiber_length,
            self.transition_norm_fiber_length,
            1.0,
            self.max_norm_active_fiber_length,
            self.minimum_value,
            self.shallow_ascending_slope,
            1.0,
        )
    }
}

/// Five-corner active force-length curve through `(x0, ylow)`, the shallow
/// ascending limb from `x1`, the peak `(x2, 1)` and `(x3, ylow)`.
pub fn fiber_active_force_length_curve(
    x0: f64,
    x1: f64,
    x2: f64,
    x3: f64,
    ylow: f64,
    dydx: f64,
    curviness: f64,
) -> Result<SmoothSegmentedFunction, String> {
    let root_eps = f64::EPSILON.sqrt();
    if !(x0 >= 0.0 && x1 > x0 + root_eps && x2 > x1 + root_eps && x3 > x2 + root_eps) {
        return Err(format!(
            "ActiveForceLengthCurve: must have 0 <= min_norm_active_fiber_length ({x0}) < \
             transition_norm_fiber_length ({x1}) < 1 < max_norm_active_fiber_length ({x3})"
        ));
    }
    if !(ylow >= 0.0) {
        return Err(format!(
            "ActiveForceLengthCurve: minimum_value ({ylow}) must be >= 0"
        ));
    }
    let dydx_upper = (1.0 - ylow) / (x2 - x1);
    if !(dydx >= 0.0 && dydx < dydx_upper) {
        return Err(format!(
            "ActiveForceLengthCurve: shallow_ascending_slope ({dydx}) must be >= 0 and < {dydx_upper}"
        ));
    }
    if !(0.0..=1.0).contains(&curviness) {
        return Err("ActiveForceLengthCurve: curviness must be between 0 and 1".into());
    }
    let c = scale_curviness(curviness);

    // Shoulder of the plateau.
    let x_delta = 0.05 * x2;
    let xs = x2 - x_delta;
    // Steep ascending limb.
    let (y0, dydx0) = (0.0, 0.0);
    let y1 = 1.0 - dydx * (xs - x1);
    let dydx01 = 1.25 * (y1 - y0) / (x1 - x0);
    let x01 = x0 + 0.5 * (x1 - x0);
    let y01 = y0 + 0.5 * (y1 - y0);
    // Shallow ascending limb.
    let x1s = x1 + 0.5 * (xs - x1);
    let y1s = y1 + 0.5 * (1.0 - y1);
    let dydx1s = dydx;
    // Peak and descending limb.
    let (y2, dydx2) = (1.0, 0.0);
    let (y3, dydx3) = (0.0, 0.0);
    let x23 = (x2 + x_delta) + 0.5 * (x3 - (x2 + x_delta));
    let y23 = y2 + 0.5 * (y3 - y2);
    let dydx23 = (y3 - y2) / ((x3 - x_delta) - (x2 + x_delta));

    let (px, py) = unzip([
        corner((x0, ylow, dydx0), (x01, y01, dydx01), c)?,
        corner((x01, y01, dydx01), (x1s, y1s, dydx1s), c)?,
        corner((x1s, y1s, dydx1s), (x2, y2, dydx2), c)?,
        corner((x2, y2, dydx2), (x23, y23, dydx23), c)?,
        corner((x23, y23, dydx23), (x3, ylow, dydx3), c)?,
    ]);
    SmoothSegmentedFunction::new(&px, &py, x0, x3, ylow, ylow, 0.0, 0.0)
}

// ---------------------------------------------------------------------------
// Force-velocity and its inverse
// ---------------------------------------------------------------------------

/// `ForceVelocityCurve` / `ForceVelocityInverseCurve` properties (both
/// classes have the same property set; defaults are `ForceVelocityCurve`'s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceVelocityCurveParams {
    /// Default 0.
    pub concentric_slope_at_vmax: f64,
    /// Default 0.25.
    pub concentric_slope_near_vmax: f64,
    /// Default 5.
    pub isometric_slope: f64,
    /// Default 0.
    pub eccentric_slope_at_vmax: f64,
    /// Default 0.15.
    pub eccentric_slope_near_vmax: f64,
    /// Default 1.4.
    pub max_eccentric_velocity_force_multiplier: f64,
    /// Default 0.6.
    pub concentric_curviness: f64,
    /// Default 0.9.
    pub eccentric_curviness: f64,
}

impl Default for ForceVelocityCurveParams {
    fn default() -> Self {
        ForceVelocityCurveParams {
            concentric_slope_at_vmax: 0.0,
            concentric_slope_near_vmax: 0.25,
            isometric_slope: 5.0,
            eccentric_slope_at_vmax: 0.0,
            eccentric_slope_near_vmax: 0.15,
            max_eccentric_velocity_force_multiplier: 1.4,
            concentric_curviness: 0.6,
            eccentric_curviness: 0.9,
        }
    }
}

/// The four corners shared by the force-velocity curve and its inverse:
/// `(-1, 0)`, `(-0.9, ·)`, `(0, 1)`, `(0.9, ·)`, `(1, fmaxE)`.
/// Control points `(x, y)` of a four-segment curve.
type ControlPoints4 = ([[f64; 6]; 4], [[f64; 6]; 4]);

fn force_velocity_corners(p: &ForceVelocityCurveParams) -> Result<ControlPoints4, String> {
    let c_c = scale_curviness(p.concentric_curviness);
    let c_e = scale_curviness(p.eccentric_curviness);
    let (dydx_c, dydx_near_c) = (p.concentric_slope_at_vmax, p.concentric_slope_near_vmax);
    let (dydx_e, dydx_near_e) = (p.eccentric_slope_at_vmax, p.eccentric_slope_near_vmax);
    let dydx_iso = p.isometric_slope;

    let (x_c, y_c) = (-1.0, 0.0);
    let x_near_c = -0.9;
    let y_near_c = y_c + 0.5 * dydx_near_c * (x_near_c - x_c) + 0.5 * dydx_c * (x_near_c - x_c);
    let (x_iso, y_iso) = (0.0, 1.0);
    let (x_e, y_e) = (1.0, p.max_eccentric_velocity_force_multiplier);
    let x_near_e = 0.9;
    let y_near_e = y_e + 0.5 * dydx_near_e * (x_near_e - x_e) + 0.5 * dydx_e * (x_near_e - x_e);

    Ok(unzip([
        corner((x_c, y_c, dydx_c), (x_near_c, y_near_c, dydx_near_c), c_c)?,
        corner(
            (x_near_c, y_near_c, dydx_near_c),
            (x_iso, y_iso, dydx_iso),
            c_c,
        )?,
        corner(
            (x_iso, y_iso, dydx_iso),
            (x_near_e, y_near_e, dydx_near_e),
            c_e,
        )?,
        corner((x_near_e, y_near_e, dydx_near_e), (x_e, y_e, dydx_e), c_e)?,
    ]))
}

impl ForceVelocityCurveParams {
    /// `createFiberForceVelocityCurve`: normalized fibre velocity in
    /// [-1, 1] → force multiplier in [0, fmaxE].
    pub fn build(&self) -> Result<SmoothSegmentedFunction, String> {
        let p = self;
        let fmax_e = p.max_eccentric_velocity_force_multiplier;
        let name = "ForceVelocityCurve";
        if !(fmax_e > 1.0) {
            return Err(format!(
                "{name}: max_eccentric_velocity_force_multiplier ({fmax_e}) must be > 1"
            ));
        }
        if !(p.concentric_slope_at_vmax >= 0.0 && p.concentric_slope_at_vmax < 1.0) {
            return Err(format!(
                "{name}: concentric_slope_at_vmax must be >= 0 and < 1"
            ));
        }
        if !(p.concentric_slope_near_vmax > p.concentric_slope_at_vmax
            && p.concentric_slope_near_vmax <= 1.0)
        {
            return Err(format!(
                "{name}: concentric_slope_near_vmax must be > concentric_slope_at_vmax and <= 1"
            ));
        }
        if !(p.isometric_slope > 1.0) {
            return Err(format!("{name}: isometric_slope must be > 1"));
        }
        if !(p.eccentric_slope_at_vmax >= 0.0 && p.eccentric_slope_at_vmax < fmax_e - 1.0) {
            return Err(format!(
                "{name}: eccentric_slope_at_vmax must be >= 0 and < {}",
                fmax_e - 1.0
            ));
        }
        if !(p.eccentric_slope_near_vmax >= p.eccentric_slope_at_vmax
            && p.eccentric_slope_near_vmax < fmax_e - 1.0)
        {
            return Err(format!(
                "{name}: eccentric_slope_near_vmax must be >= eccentric_slope_at_vmax and < {}",
                fmax_e - 1.0
            ));
        }
        check_curviness(name, "concentric_curviness", p.concentric_curviness)?;
        check_curviness(name, "eccentric_curviness", p.eccentric_curviness)?;
        let (px, py) = force_velocity_corners(p)?;
        SmoothSegmentedFunction::new(
            &px,
            &py,
            -1.0,
            1.0,
            0.0,
            fmax_e,
            p.concentric_slope_at_vmax,
            p.eccentric_slope_at_vmax,
        )
    }

    /// `createFiberForceVelocityInverseCurve`: the same Bézier corners with
    /// x and y swapped (force multiplier → normalized fibre velocity), with
    /// end slopes `1/concentric_slope_at_vmax` and `1/eccentric_slope_at_vmax`
    /// (which must therefore be > 0).
    pub fn build_inverse(&self) -> Result<SmoothSegmentedFunction, String> {
        let p = self;
        let fmax_e = p.max_eccentric_velocity_force_multiplier;
        let name = "ForceVelocityInverseCurve";
        let sig = super::smooth_segmented_function::SIGNIFICANT_REAL;
        if !(fmax_e > 1.0) {
            return Err(format!(
                "{name}: max_eccentric_velocity_force_multiplier ({fmax_e}) must be > 1"
            ));
        }
        if !(p.concentric_slope_at_vmax > sig && p.concentric_slope_at_vmax < 1.0) {
            return Err(format!(
                "{name}: concentric_slope_at_vmax must be > 0 and < 1"
            ));
        }
        if !(p.concentric_slope_near_vmax > p.concentric_slope_at_vmax
            && p.concentric_slope_near_vmax < 1.0)
        {
            return Err(format!(
                "{name}: concentric_slope_near_vmax must be > concentric_slope_at_vmax and < 1"
            ));
        }
        if !(p.isometric_slope > 1.0) {
            return Err(format!("{name}: isometric_slope must be > 1"));
        }
        if !(p.eccentric_slope_at_vmax > sig && p.eccentric_slope_at_vmax < fmax_e - 1.0) {
            return Err(format!(
                "{name}: eccentric_slope_at_vmax must be > 0 and < {}",
                fmax_e - 1.0
            ));
        }
        if !(p.eccentric_slope_near_vmax >= p.eccentric_slope_at_vmax
            && p.eccentric_slope_near_vmax < fmax_e - 1.0)
        {
            return Err(format!(
                "{name}: eccentric_slope_near_vmax must be >= eccentric_slope_at_vmax and < {}",
                fmax_e - 1.0
            ));
        }
        check_curviness(name, "concentric_curviness", p.concentric_curviness)?;
        check_curviness(name, "eccentric_curviness", p.eccentric_curviness)?;
        let (px, py) = force_velocity_corners(p)?;
        SmoothSegmentedFunction::new(
            &py,
            &px,
            0.0,
            fmax_e,
            -1.0,
            1.0,
            1.0 / p.concentric_slope_at_vmax,
            1.0 / p.eccentric_slope_at_vmax,
        )
    }
}

fn check_curviness(curve: &str, field: &str, v: f64) -> Result<(), String> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(format!("{curve}: {field} ({v}) must be between 0 and 1"))
    }
}

// ---------------------------------------------------------------------------
// Passive fibre force-length
// ---------------------------------------------------------------------------

/// `FiberForceLengthCurve` properties. When the three optional properties
/// are blank, OpenSim uses `stiffness_at_one_norm_force = 2/(e1 − e0)`,
/// `stiffness_at_low_force = 0.2`, `curviness = 0.75`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiberForceLengthCurveParams {
    /// `e0`, default 0.
    pub strain_at_zero_force: f64,
    /// `e1`, default 0.7.
    pub strain_at_one_norm_force: f64,
    pub stiffness_at_low_force: Option<f64>,
    pub stiffness_at_one_norm_force: Option<f64>,
    pub curviness: Option<f64>,
}

impl Default for FiberForceLengthCurveParams {
    fn default() -> Self {
        FiberForceLengthCurveParams {
            strain_at_zero_force: 0.0,
            strain_at_one_norm_force: 0.7,
            stiffness_at_low_force: None,
            stiffness_at_one_norm_force: None,
            curviness: None,
        }
    }
}

/// Optional fibre force-length parameters actually used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiberForceLengthInUse {
    pub stiffness_at_low_force: f64,
    pub stiffness_at_one_norm_force: f64,
    pub curviness: f64,
}

impl FiberForceLengthCurveParams {
    /// Resolves the optional properties (`ensureCurveUpToDate`).
    pub fn in_use(&self) -> Result<FiberForceLengthInUse, String> {
        match (self.stiffness_at_low_force, self.stiffness_at_one_norm_force, self.curviness) {
            (Some(k_low), Some(k_iso), Some(c)) => Ok(FiberForceLengthInUse {
                stiffness_at_low_force: k_low,
                stiffness_at_one_norm_force: k_iso,
                curviness: c,
            }),
            (None, None, None) => Ok(FiberForceLengthInUse {
                stiffness_at_low_force: 0.2,
                stiffness_at_one_norm_force: 2.0
                    / (self.strain_at_one_norm_force - self.strain_at_zero_force),
                curviness: 0.75,
            }),
            _ => Err("FiberForceLengthCurve: optional properties stiffness_at_low_force, \
                      stiffness_at_one_norm_force and curviness must either all be set or all be empty"
                .into()),
        }
    }

    pub fn build(&self) -> Result<SmoothSegmentedFunction, String> {
        let u = self.in_use()?;
        fiber_force_length_curve(
            self.strain_at_zero_force,
            self.strain_at_one_norm_force,
            u.stiffness_at_low_force,
            u.stiffness_at_one_norm_force,
            u.curviness,
        )
    }
}

/// `createFiberForceLengthCurve(eZero, eIso, kLow, kIso, curviness)`: two
/// corners, from `(1+eZero, 0)` through a low-force point to `(1+eIso, 1)`.
pub fn fiber_force_length_curve(
    e_zero: f64,
    e_iso: f64,
    k_low: f64,
    k_iso: f64,
    curviness: f64,
) -> Result<SmoothSegmentedFunction, String> {
    let name = "FiberForceLengthCurve";
    if !(e_iso > e_zero) {
        return Err(format!(
            "{name}: strain_at_one_norm_force ({e_iso}) must be > strain_at_zero_force ({e_zero})"
        ));
    }
    if !(k_iso > 1.0 / (e_iso - e_zero)) {
        return Err(format!(
            "{name}: stiffness_at_one_norm_force ({k_iso}) must be > 1/(e1-e0) ({})",
            1.0 / (e_iso - e_zero)
        ));
    }
    if !(k_low > 0.0 && k_low < 1.0 / (e_iso - e_zero)) {
        return Err(format!(
            "{name}: stiffness_at_low_force ({k_low}) must be > 0 and < 1/(e1-e0) ({})",
            1.0 / (e_iso - e_zero)
        ));
    }
    check_curviness(name, "curviness", curviness)?;
    let c = scale_curviness(curviness);
    let (x_zero, y_zero) = (1.0 + e_zero, 0.0);
    let (x_iso, y_iso) = (1.0 + e_iso, 1.0);
    let delta_x = f64::min(0.1 * (1.0 / k_iso), 0.1 * (x_iso - x_zero));
    let x_low = x_zero + delta_x;
    let x_foot = x_zero + 0.5 * (x_low - x_zero);
    let y_foot = 0.0;
    let y_low = y_foot + k_low * (x_low - x_foot);
    let (px, py) = unzip([
        corner((x_zero, y_zero, 0.0), (x_low, y_low, k_low), c)?,
        corner((x_low, y_low, k_low), (x_iso, y_iso, k_iso), c)?,
    ]);
    SmoothSegmentedFunction::new(&px, &py, x_zero, x_iso, y_zero, y_iso, 0.0, k_iso)
}

// ---------------------------------------------------------------------------
// Tendon force-length
// ---------------------------------------------------------------------------

/// `TendonForceLengthCurve` properties. When the three optional properties
/// are blank, OpenSim uses `stiffness_at_one_norm_force = 1.375/e0`,
/// `norm_force_at_toe_end = 2/3`, `curviness = 0.5`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TendonForceLengthCurveParams {
    /// `e0`, default 0.049.
    pub strain_at_one_norm_force: f64,
    pub stiffness_at_one_norm_force: Option<f64>,
    pub norm_force_at_toe_end: Option<f64>,
    pub curviness: Option<f64>,
}

impl Default for TendonForceLengthCurveParams {
    fn default() -> Self {
        TendonForceLengthCurveParams {
            strain_at_one_norm_force: 0.049,
            stiffness_at_one_norm_force: None,
            norm_force_at_toe_end: None,
            curviness: None,
        }
    }
}

/// Optional tendon force-length parameters actually used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TendonForceLengthInUse {
    pub stiffness_at_one_norm_force: f64,
    pub norm_force_at_toe_end: f64,
    pub curviness: f64,
}

impl TendonForceLengthCurveParams {
    /// Resolves the optional properties (`ensureCurveUpToDate`).
    pub fn in_use(&self) -> Result<TendonForceLengthInUse, String> {
        match (
            self.stiffness_at_one_norm_force,
            self.norm_force_at_toe_end,
            self.curviness,
        ) {
            (Some(k), Some(f), Some(c)) => Ok(TendonForceLengthInUse {
                stiffness_at_one_norm_force: k,
                norm_force_at_toe_end: f,
                curviness: c,
            }),
            (None, None, None) => Ok(TendonForceLengthInUse {
                stiffness_at_one_norm_force: 1.375 / self.strain_at_one_norm_force,
                norm_force_at_toe_end: 2.0 / 3.0,
                curviness: 0.5,
            }),
            _ => Err(
                "TendonForceLengthCurve: optional properties stiffness_at_one_norm_force, \
                      norm_force_at_toe_end and curviness must either all be set or all be empty"
                    .into(),
            ),
        }
    }

    pub fn build(&self) -> Result<SmoothSegmentedFunction, String> {
        let u = self.in_use()?;
        tendon_force_length_curve(
            self.strain_at_one_norm_force,
            u.stiffness_at_one_norm_force,
            u.norm_force_at_toe_end,
            u.curviness,
        )
    }
}

/// `createTendonForceLengthCurve(eIso, kIso, fToe, curviness)`: two corners
/// from `(1, 0)` to the end of the toe region `(xToe, fToe)`, linear (slope
/// `kIso`) beyond.
pub fn tendon_force_length_curve(
    e_iso: f64,
    k_iso: f64,
    f_toe: f64,
    curviness: f64,
) -> Result<SmoothSegmentedFunction, String> {
    let name = "TendonForceLengthCurve";
    if !(e_iso > 0.0) {
        return Err(format!(
            "{name}: strain_at_one_norm_force ({e_iso}) must be > 0"
        ));
    }
    if !(f_toe > 0.0 && f_toe < 1.0) {
        return Err(format!(
            "{name}: norm_force_at_toe_end ({f_toe}) must be > 0 and < 1"
        ));
    }
    if !(k_iso > 1.0 / e_iso) {
        return Err(format!(
            "{name}: stiffness_at_one_norm_force ({k_iso}) must be > 1/strain_at_one_norm_force ({})",
            1.0 / e_iso
        ));
    }
    check_curviness(name, "curviness", curviness)?;
    let c = scale_curviness(curviness);
    let (x0, y0, dydx0) = (1.0, 0.0, 0.0);
    let (x_iso, y_iso) = (1.0 + e_iso, 1.0);
    let y_toe = f_toe;
    let x_toe = (y_toe - 1.0) / k_iso + x_iso;
    // The toe's asymptote meets the x axis right of the origin.
    let x_foot = 1.0 + (x_toe - 1.0) / 10.0;
    let y_foot = 0.0;
    let y_toe_mid = y_toe * 0.5;
    let x_toe_mid = (y_toe_mid - y_iso) / k_iso + x_iso;
    let dydx_toe_mid = (y_toe_mid - y_foot) / (x_toe_mid - x_foot);
    let x_toe_ctrl = x_foot + 0.5 * (x_toe_mid - x_foot);
    let y_toe_ctrl = y_foot + dydx_toe_mid * (x_toe_ctrl - x_foot);
    let (px, py) = unzip([
        corner((x0, y0, dydx0), (x_toe_ctrl, y_toe_ctrl, dydx_toe_mid), c)?,
        corner(
            (x_toe_ctrl, y_toe_ctrl, dydx_toe_mid),
            (x_toe, y_toe, k_iso),
            c,
        )?,
    ]);
    SmoothSegmentedFunction::new(&px, &py, x0, x_toe, y0, y_toe, dydx0, k_iso)
}
