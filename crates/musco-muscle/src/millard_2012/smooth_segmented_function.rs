//! C2-continuous curves made of quintic Bézier segments with linear
//! extrapolation, as OpenSim's `SmoothSegmentedFunction`
//! (`OpenSim/Common/SmoothSegmentedFunction.cpp`,
//! `OpenSim/Common/SegmentedQuinticBezierToolkit.cpp`) defines them.
//!
//! Each segment `i` is the parametric curve `(x_i(u), y_i(u))`, `u ∈ [0, 1]`,
//! with six control points per coordinate. Evaluating `y(x)` means finding the
//! segment whose x-range holds `x` (first segment `i` with
//! `X_i[0] <= x < X_i[5]`, or the last segment when `x` equals its end), then
//! solving `x_i(u) = x` for `u` by Newton's method to the absolute tolerance
//! `100·ε` that OpenSim uses, and evaluating `y`, `dy/dx = y'/x'` and
//! `d²y/dx² = (y''x' − y'x'')/x'³` at that `u`.
//!
//! Outside `[x0, x1]` the curve is the line through the end point with the end
//! slope; there the second derivative is exactly 0 (as in OpenSim). A NaN
//! argument yields NaN.
//!
//! As in OpenSim, the Newton solve for `u` is seeded by an interpolating
//! natural cubic spline of `u(x)` through 100 samples per segment (OpenSim
//! fits it with `SimTK::SplineFitter`, smoothing 0) and runs at most 20
//! clamped steps; if that fails (OpenSim throws) a bracketed
//! Newton/bisection takes over. The Bézier polynomials are evaluated in
//! Bernstein form (differences of control points for the derivatives), which
//! is slightly more accurate than OpenSim's expanded power form: second
//! derivatives close to a segment end can differ from OpenSim's by ~1e-9
//! there (OpenSim's rounding). Evaluation never allocates.

/// `SimTK::Eps`.
pub(crate) const EPS: f64 = f64::EPSILON;
/// `SimTK::SqrtEps`.
pub(crate) const SQRT_EPS: f64 = 1.490_116_119_384_765_6e-8;
/// `SimTK::SignificantReal` = `Eps^(7/8)`.
pub(crate) const SIGNIFICANT_REAL: f64 = 2.009_718_347_115_232_2e-14;

/// Absolute tolerance on `x(u) − x` for the inversion (OpenSim's `UTOL`).
const U_TOL: f64 = EPS * 1e2;
/// Newton iteration limit for the inversion (OpenSim's `MAXITER`).
const U_MAX_ITER: usize = 20;
/// Samples of `x(u)` per segment for the seed spline (OpenSim's
/// `NUM_SAMPLE_PTS`).
const N_SAMPLES: usize = 100;

/// Value and first two derivatives of a curve at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    pub value: f64,
    pub first_derivative: f64,
    pub second_derivative: f64,
}

#[derive(Clone, Debug)]
struct Segment {
    px: [f64; 6],
    py: [f64; 6],
    /// Knots `x(u_k)`, `u_k = k/(N_SAMPLES − 1)`, strictly increasing, of the
    /// natural cubic spline `u(x)` that seeds the inversion.
    x_knots: Vec<f64>,
    /// Second derivatives of that spline at the knots.
    u_second: Vec<f64>,
}
/// Bernstein basis of degree `N-1` at `u` (N = 6, 5 or 4).
#[inline]
fn bernstein5(u: f64) -> [f64; 6] {
    let v = 1.0 - u;
    let (u2, v2) = (u * u, v * v);
    let (u3, v3) = (u2 * u, v2 * v);
    [
        v3 * v2,
        5.0 * u * v2 * v2,
        10.0 * u2 * v3,
        10.0 * u3 * v2,
        5.0 * u2 * u2 * v,
        u3 * u2,
    ]
}

#[inline]
fn bezier_value(p: &[f64; 6], u: f64) -> f64 {
    let b = bernstein5(u);
    b[0] * p[0] + b[1] * p[1] + b[2] * p[2] + b[3] * p[3] + b[4] * p[4] + b[5] * p[5]
}

/// d/du of the quintic Bézier: `5 Σ (p[i+1] − p[i]) b4_i(u)`.
#[inline]
fn bezier_d1(p: &[f64; 6], u: f64) -> f64 {
    let v = 1.0 - u;
    let (u2, v2) = (u * u, v * v);
    let b = [
        v2 * v2,
        4.0 * u * v2 * v,
        6.0 * u2 * v2,
        4.0 * u2 * u * v,
        u2 * u2,
    ];
    5.0 * (b[0] * (p[1] - p[0])
        + b[1] * (p[2] - p[1])
        + b[2] * (p[3] - p[2])
        + b[3] * (p[4] - p[3])
        + b[4] * (p[5] - p[4]))
}

/// d²/du² of the quintic Bézier: `20 Σ (p[i+2] − 2p[i+1] + p[i]) b3_i(u)`.
#[inline]
fn bezier_d2(p: &[f64; 6], u: f64) -> f64 {
    let v = 1.0 - u;
    let b = [v * v * v, 3.0 * u * v * v, 3.0 * u * u * v, u * u * u];
    20.0 * (b[0] * (p[2] - 2.0 * p[1] + p[0])
        + b[1] * (p[3] - 2.0 * p[2] + p[1])
        + b[2] * (p[4] - 2.0 * p[3] + p[2])
        + b[3] * (p[5] - 2.0 * p[4] + p[3]))
}

impl Segment {
    fn new(px: [f64; 6], py: [f64; 6]) -> Result<Self, String> {
        let n = N_SAMPLES;
        let x_knots: Vec<f64> = (0..n).map(|k| bezier_value(&px, knot_u(k))).collect();
        if x_knots.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(format!(
                "quintic Bezier segment with x control points {px:?} is not strictly increasing in x"
            ));
        }
        // Natural cubic spline through (x_k, u_k): solve the tridiagonal
        // system for the knot second derivatives (zero at both ends).
        let mut u_second = vec![0.0; n];
        let mut c_prime = vec![0.0; n];
        let mut d_prime = vec![0.0; n];
        for i in 1..n - 1 {
            let h0 = x_knots[i] - x_knots[i - 1];
            let h1 = x_knots[i + 1] - x_knots[i];
            let diag = 2.0 * (h0 + h1);
            let rhs = 6.0 * ((knot_u(i + 1) - knot_u(i)) / h1 - (knot_u(i) - knot_u(i - 1)) / h0);
            let denom = diag - h0 * c_prime[i - 1];
            c_prime[i] = h1 / denom;
            d_prime[i] = (rhs - h0 * d_prime[i - 1]) / denom;
        }
        for i in (1..n - 1).rev() {
            u_second[i] = d_prime[i] - c_prime[i] * u_second[i + 1];
        }
        Ok(Segment {
            px,
            py,
            x_knots,
            u_second,
        })
    }

    /// The seed spline `u(x)`.
    #[inline]
    fn spline_u(&self, x: f64) -> f64 {
        let xs = &self.x_knots;
        // Interval j with xs[j] <= x <= xs[j+1].
        let j = xs.partition_point(|&k| k <= x).clamp(1, xs.len() - 1) - 1;
        let h = xs[j + 1] - xs[j];
        let a = (xs[j + 1] - x) / h;
        let b = (x - xs[j]) / h;
        let (m0, m1) = (self.u_second[j], self.u_second[j + 1]);
        a * knot_u(j)
            + b * knot_u(j + 1)
            + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0
    }

    /// Solves `x(u) = x` for `u ∈ [0, 1]`; `x` must lie within the segment.
    ///
    /// As OpenSim's `calcU`: spline seed clamped to [0, 1], then Newton steps
    /// (clamped to [0, 1]) while `|x(u) − x| > 100ε`, at most 20. If that does
    /// not converge (OpenSim throws) a bracketed Newton/bisection takes over.
    #[inline]
    fn solve_u(&self, x: f64) -> f64 {
        let mut u = self.spline_u(x).clamp(0.0, 1.0);
        let mut f = bezier_value(&self.px, u) - x;
        let mut iter = 0;
        while f.abs() > U_TOL && iter < U_MAX_ITER {
            let df = bezier_d1(&self.px, u);
            if df.abs() > 0.0 {
                u = (u - f / df).clamp(0.0, 1.0);
                f = bezier_value(&self.px, u) - x;
            } else {
                break;
            }
            iter += 1;
        }
        if f.abs() <= U_TOL {
            u
        } else {
            self.solve_u_bracketed(x)
        }
    }

    #[cold]
    fn solve_u_bracketed(&self, x: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut u = 0.5;
        for _ in 0..200 {
            let f = bezier_value(&self.px, u) - x;
            if f.abs() <= U_TOL {
                break;
            }
            if f > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let mut next = u - f / bezier_d1(&self.px, u);
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if next == u {
                break;
            }
            u = next;
        }
        u
    }
}

#[inline]
fn knot_u(k: usize) -> f64 {
    k as f64 / (N_SAMPLES - 1) as f64
}

/// A smooth segmented function built once from its control points.
#[derive(Clone, Debug)]
pub struct SmoothSegmentedFunction {
    segments: Vec<Segment>,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    dydx0: f64,
    dydx1: f64,
}

impl SmoothSegmentedFunction {
    /// Builds the function from per-segment x and y control points and the
    /// end points/slopes used for linear extrapolation (the arguments of
    /// OpenSim's `SmoothSegmentedFunction` constructor).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ctrl_x: &[[f64; 6]],
        ctrl_y: &[[f64; 6]],
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        dydx0: f64,
        dydx1: f64,
    ) -> Result<Self, String> {
        if ctrl_x.is_empty() || ctrl_x.len() != ctrl_y.len() {
            return Err(format!(
                "SmoothSegmentedFunction needs the same nonzero number of x and y segments \
                 (got {} and {})",
                ctrl_x.len(),
                ctrl_y.len()
            ));
        }
        let segments = ctrl_x
            .iter()
            .zip(ctrl_y)
            .map(|(px, py)| Segment::new(*px, *py))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(SmoothSegmentedFunction {
            segments,
            x0,
            x1,
            y0,
            y1,
            dydx0,
            dydx1,
        })
    }

    /// `(x0, x1)`: the x-range covered by the Bézier segments.
    pub fn domain(&self) -> (f64, f64) {
        (self.x0, self.x1)
    }

    /// Number of quintic Bézier segments.
    pub fn num_segments(&self) -> usize {
        self.segments.len()
    }

    /// Control points `(x, y)` of segment `i`.
    pub fn control_points(&self, i: usize) -> (&[f64; 6], &[f64; 6]) {
        (&self.segments[i].px, &self.segments[i].py)
    }

    /// Locates the segment and its parameter `u` for an interior `x`
    /// (`x0 <= x <= x1`); `None` if no segment holds `x`.
    #[inline]
    fn locate(&self, x: f64) -> Option<(&Segment, f64)> {
        let seg = match self.segments.iter().find(|s| x >= s.px[0] && x < s.px[5]) {
            Some(s) => s,
            None => {
                let last = self.segments.last()?;
                if x == last.px[5] {
                    last
                } else {
                    return None;
                }
            }
        };
        Some((seg, seg.solve_u(x)))
    }

    /// Value, first and second derivative at `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> CurvePoint {
        if x < self.x0 {
            return CurvePoint {
                value: self.y0 + self.dydx0 * (x - self.x0),
                first_derivative: self.dydx0,
                second_derivative: 0.0,
            };
        }
        if x > self.x1 {
            return CurvePoint {
                value: self.y1 + self.dydx1 * (x - self.x1),
                first_derivative: self.dydx1,
                second_derivative: 0.0,
            };
        }
        match self.locate(x) {
            Some((seg, u)) => {
                let dxdu = bezier_d1(&seg.px, u);
                let dydu = bezier_d1(&seg.py, u);
                let d2xdu2 = bezier_d2(&seg.px, u);
                let d2ydu2 = bezier_d2(&seg.py, u);
                CurvePoint {
                    value: bezier_value(&seg.py, u),
                    first_derivative: dydu / dxdu,
                    second_derivative: (d2ydu2 * dxdu - dydu * d2xdu2) / (dxdu * dxdu * dxdu),
                }
            }
            None => CurvePoint {
                value: f64::NAN,
                first_derivative: f64::NAN,
                second_derivative: f64::NAN,
            },
        }
    }

    /// Value at `x`.
    #[inline]
    pub fn value(&self, x: f64) -> f64 {
        if x < self.x0 {
            return self.y0 + self.dydx0 * (x - self.x0);
        }
        if x > self.x1 {
            return self.y1 + self.dydx1 * (x - self.x1);
        }
        match self.locate(x) {
            Some((seg, u)) => bezier_value(&seg.py, u),
            None => f64::NAN,
        }
    }

    /// Value and first derivative at `x` (OpenSim's
    /// `calcValueAndFirstDerivative`).
    #[inline]
    pub fn value_and_derivative(&self, x: f64) -> (f64, f64) {
        if x < self.x0 {
            return (self.y0 + self.dydx0 * (x - self.x0), self.dydx0);
        }
        if x > self.x1 {
            return (self.y1 + self.dydx1 * (x - self.x1), self.dydx1);
        }
        match self.locate(x) {
            Some((seg, u)) => (
                bezier_value(&seg.py, u),
                bezier_d1(&seg.py, u) / bezier_d1(&seg.px, u),
            ),
            None => (f64::NAN, f64::NAN),
        }
    }

    /// Derivative of order 0, 1 or 2 at `x` (NaN for other orders).
    #[inline]
    pub fn derivative(&self, x: f64, order: usize) -> f64 {
        match order {
            0 => self.value(x),
            1 => self.value_and_derivative(x).1,
            2 => self.eval(x).second_derivative,
            _ => f64::NAN,
        }
    }
}

/// Control points of a C-shaped quintic Bézier corner joining
/// `(x0, y0)` (slope `dydx0`) to `(x1, y1)` (slope `dydx1`); OpenSim's
/// `SegmentedQuinticBezierToolkit::calcQuinticBezierCornerControlPoints`.
///
/// The two end tangents are intersected at `(xC, yC)` (their midpoint in x
/// when the slopes differ by at most `sqrt(ε)`); the interior control points
/// sit a fraction `curviness` of the way from each end point toward that
/// corner, each repeated twice.
pub fn corner_control_points(
    x0: f64,
    y0: f64,
    dydx0: f64,
    x1: f64,
    y1: f64,
    dydx1: f64,
    curviness: f64,
) -> Result<([f64; 6], [f64; 6]), String> {
    if !(0.0..=1.0).contains(&curviness) {
        return Err("quintic Bezier corner: curviness must be between 0.0 and 1.0".into());
    }
    let xc = if (dydx0 - dydx1).abs() > SQRT_EPS {
        (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
    } else {
        (x1 + x0) / 2.0
    };
    let yc = (xc - x1) * dydx1 + y1;

    // The end points must be farther apart than either is from the corner,
    // otherwise the segment would be S-shaped.
    let (dx0, dy0) = (xc - x0, yc - y0);
    let (dx1, dy1) = (xc - x1, yc - y1);
    let a = dx0 * dx0 + dy0 * dy0;
    let b = dx1 * dx1 + dy1 * dy1;
    let c = (x1 - x0) * (x1 - x0) + (y1 - y0) * (y1 - y0);
    if !(c > a && c > b) {
        return Err(format!(
            "quintic Bezier corner from ({x0}, {y0}, slope {dydx0}) to ({x1}, {y1}, slope {dydx1}): \
             the tangent intersection is not consistent with a C-shaped corner"
        ));
    }
    let x0m = x0 + curviness * dx0;
    let y0m = y0 + curviness * dy0;
    let x1m = x1 + curviness * dx1;
    let y1m = y1 + curviness * dy1;
    Ok(([x0, x0m, x0m, x1m, x1m, x1], [y0, y0m, y0m, y1m, y1m, y1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_real_matches_definition() {
        assert_eq!(SIGNIFICANT_REAL, EPS.powf(0.875));
        assert_eq!(SQRT_EPS, EPS.sqrt());
    }

    #[test]
    fn single_corner_interpolates_end_points() {
        let (px, py) = corner_control_points(0.0, 0.0, 0.0, 1.0, 1.0, 3.0, 0.5).unwrap();
        let f = SmoothSegmentedFunction::new(&[px], &[py], 0.0, 1.0, 0.0, 1.0, 0.0, 3.0).unwrap();
        assert_eq!(f.value(0.0), 0.0);
        assert!((f.value(1.0) - 1.0).abs() < 1e-15);
        assert!((f.eval(1.0).first_derivative - 3.0).abs() < 1e-12);
        assert_eq!(f.value(2.0), 4.0);
        assert_eq!(f.eval(-1.0).second_derivative, 0.0);
        assert!(f.value(f64::NAN).is_nan());
    }
}
