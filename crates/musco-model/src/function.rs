//! Scalar functions of one variable used by OpenSim models: joint spatial
//! transforms, moving path points and coordinate couplers.
//!
//! Each function gives its value and first and second derivatives, because
//! velocities need f′ and the bias accelerations need f″ (checked against
//! finite differences in the tests).

/// One of OpenSim's `Function` subclasses that musco supports.
#[derive(Clone, Debug, PartialEq)]
pub enum Function {
    /// `Constant`: f(x) = value.
    Constant(f64),
    /// `LinearFunction` with coefficients [slope, intercept].
    Linear { slope: f64, intercept: f64 },
    /// `PolynomialFunction` with coefficients from the highest power down.
    Polynomial(Vec<f64>),
    /// `SimmSpline`: SIMM's natural cubic spline, linear outside the knots.
    SimmSpline(SimmSpline),
    /// `MultiplierFunction`: scale · f(x).
    Multiplier { scale: f64, function: Box<Function> },
}

impl Function {
    /// f(x).
    pub fn value(&self, x: f64) -> f64 {
        match self {
            Function::Constant(v) => *v,
            Function::Linear { slope, intercept } => slope * x + intercept,
            Function::Polynomial(c) => c.iter().fold(0.0, |acc, &ci| acc * x + ci),
            Function::SimmSpline(s) => s.value(x),
            Function::Multiplier { scale, function } => scale * function.value(x),
        }
    }
    /// df/dx.
    pub fn d1(&self, x: f64) -> f64 {
        match self {
            Function::Constant(_) => 0.0,
            Function::Linear { slope, .. } => *slope,
            Function::Polynomial(c) => {
                let n = c.len();
                let mut acc = 0.0;
                for (i, &ci) in c.iter().enumerate().take(n.saturating_sub(1)) {
                    let p = (n - 1 - i) as f64;
                    acc = acc * x + p * ci;
                }
                acc
            }
            Function::SimmSpline(s) => s.d1(x),
            Function::Multiplier { scale, function } => scale * function.d1(x),
        }
    }
    /// d²f/dx².
    pub fn d2(&self, x: f64) -> f64 {
        match self {
            Function::Constant(_) | Function::Linear { .. } => 0.0,
            Function::Polynomial(c) => {
                let n = c.len();
                let mut acc = 0.0;
                for (i, &ci) in c.iter().enumerate().take(n.saturating_sub(2)) {
                    let p = (n - 1 - i) as f64;
                    acc = acc * x + p * (p - 1.0) * ci;
                }
                acc
            }
            Function::SimmSpline(s) => s.d2(x),
            Function::Multiplier { scale, function } => scale * function.d2(x),
        }
    }
    /// True when the function is the constant zero (an unused transform axis).
    pub fn is_zero_constant(&self) -> bool {
        matches!(self, Function::Constant(v) if *v == 0.0)
    }
    /// True when the function does not depend on its argument.
    pub fn is_constant(&self) -> bool {
        match self {
            Function::Constant(_) => true,
            Function::Multiplier { function, .. } => function.is_constant(),
            _ => false,
        }
    }
}

/// OpenSim's `SimmSpline`: a cubic spline through (x, y) whose end
/// conditions take the third derivative at each end from divided
/// differences (SIMM's `calc_natural_cubic_coefficients`), extended linearly
/// outside [x₀, xₙ₋₁] with the end slopes.
#[derive(Clone, Debug, PartialEq)]
pub struct SimmSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

/// Smallest knot spacing the coefficient computation uses (SIMM's TINY_NUMBER).
const TINY_NUMBER: f64 = 1e-7;
/// Distance within which an abscissa counts as an end knot (SIMM's ROUNDOFF_ERROR).
const ROUNDOFF_ERROR: f64 = 2e-13;

impl SimmSpline {
    /// Builds the spline; needs at least two knots with increasing x.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<SimmSpline, String> {
        if x.len() != y.len() {
            return Err(format!("x has {} values but y has {}", x.len(), y.len()));
        }
        if x.len() < 2 {
            return Err(format!("needs at least 2 points, got {}", x.len()));
        }
        if x.windows(2).any(|w| w[1] < w[0]) || x.iter().chain(y.iter()).any(|v| !v.is_finite()) {
            return Err("x must be finite and nondecreasing, y finite".into());
        }
        let (b, c, d) = spline_coefficients(&x, &y);
        Ok(SimmSpline { x, y, b, c, d })
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Index k of the interval [x_k, x_{k+1}] holding `a` (a strictly inside the range).
    fn interval(&self, a: f64) -> usize {
        let n = self.x.len();
        if n < 3 {
            return 0;
        }
        let (mut lo, mut hi) = (0usize, n);
        loop {
            let k = (lo + hi) / 2;
            if a < self.x[k] {
                hi = k;
            } else if a > self.x[k + 1] {
                lo = k;
            } else {
                return k;
            }
        }
    }

    pub fn value(&self, a: f64) -> f64 {
        let n = self.x.len();
        if a < self.x[0] {
            return self.y[0] + (a - self.x[0]) * self.b[0];
        } else if a > self.x[n - 1] {
            return self.y[n - 1] + (a - self.x[n - 1]) * self.b[n - 1];
        }
        if (a - self.x[0]).abs() <= ROUNDOFF_ERROR {
            return self.y[0];
        } else if (a - self.x[n - 1]).abs() <= ROUNDOFF_ERROR {
            return self.y[n - 1];
        }
        let k = self.interval(a);
        let dx = a - self.x[k];
        self.y[k] + dx * (self.b[k] + dx * (self.c[k] + dx * self.d[k]))
    }

    pub fn d1(&self, a: f64) -> f64 {
        let n = self.x.len();
        if a < self.x[0] || (a - self.x[0]).abs() <= ROUNDOFF_ERROR {
            return self.b[0];
        } else if a > self.x[n - 1] || (a - self.x[n - 1]).abs() <= ROUNDOFF_ERROR {
            return self.b[n - 1];
        }
        let k = self.interval(a);
        let dx = a - self.x[k];
        self.b[k] + dx * (2.0 * self.c[k] + 3.0 * dx * self.d[k])
    }

    pub fn d2(&self, a: f64) -> f64 {
        let n = self.x.len();
        if a < self.x[0] || a > self.x[n - 1] {
            return 0.0;
        }
        if (a - self.x[0]).abs() <= ROUNDOFF_ERROR {
            return 2.0 * self.c[0];
        } else if (a - self.x[n - 1]).abs() <= ROUNDOFF_ERROR {
            return 2.0 * self.c[n - 1];
        }
        let k = self.interval(a);
        let dx = a - self.x[k];
        2.0 * self.c[k] + 6.0 * dx * self.d[k]
    }
}

/// Cubic coefficients (b, c, d) so that on [x_k, x_{k+1}]
/// y = y_k + b_k·dx + c_k·dx² + d_k·dx³ (Forsythe, Malcolm & Moler's
/// `spline` end conditions, as SIMM uses them).
fn spline_coefficients(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = x.len();
    let mut b = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    if n == 2 {
        let t = (x[1] - x[0]).max(TINY_NUMBER);
        let slope = (y[1] - y[0]) / t;
        b[0] = slope;
        b[1] = slope;
        return (b, c, d);
    }
    let nm1 = n - 1;
    let nm2 = n - 2;
    // Tridiagonal system: b diagonal, d off-diagonal, c right-hand side.
    d[0] = (x[1] - x[0]).max(TINY_NUMBER);
    c[1] = (y[1] - y[0]) / d[0];
    for i in 1..nm1 {
        d[i] = (x[i + 1] - x[i]).max(TINY_NUMBER);
        b[i] = 2.0 * (d[i - 1] + d[i]);
        c[i + 1] = (y[i + 1] - y[i]) / d[i];
        c[i] = c[i + 1] - c[i];
    }
    // End conditions: third derivatives matched to divided differences.
    b[0] = -d[0];
    b[nm1] = -d[nm2];
    c[0] = 0.0;
    c[nm1] = 0.0;
    if n > 3 {
        let d31 = (x[3] - x[1]).max(TINY_NUMBER);
        let d20 = (x[2] - x[0]).max(TINY_NUMBER);
        let d1 = (x[nm1] - x[n - 3]).max(TINY_NUMBER);
        let d2 = (x[nm2] - x[n - 4]).max(TINY_NUMBER);
        let d30 = (x[3] - x[0]).max(TINY_NUMBER);
        let d3 = (x[nm1] - x[n - 4]).max(TINY_NUMBER);
        c[0] = c[2] / d31 - c[1] / d20;
        c[nm1] = c[nm2] / d1 - c[n - 3] / d2;
        c[0] = c[0] * d[0] * d[0] / d30;
        c[nm1] = -c[nm1] * d[nm2] * d[nm2] / d3;
    }
    // Forward elimination, then back substitution.
    for i in 1..n {
        let t = d[i - 1] / b[i - 1];
        b[i] -= t * d[i - 1];
        c[i] -= t * c[i - 1];
    }
    c[nm1] /= b[nm1];
    for i in (0..nm1).rev() {
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
    }
    // Polynomial coefficients.
    b[nm1] = (y[nm1] - y[nm2]) / d[nm2] + d[nm2] * (c[nm2] + 2.0 * c[nm1]);
    for i in 0..nm1 {
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
        d[i] = (c[i + 1] - c[i]) / d[i];
        c[i] *= 3.0;
    }
    c[nm1] *= 3.0;
    d[nm1] = d[nm2];
    (b, c, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_check(f: &Function, xs: &[f64]) {
        for &x in xs {
            let h = 1e-6;
            let d1 = (f.value(x + h) - f.value(x - h)) / (2.0 * h);
            let d2 = (f.d1(x + h) - f.d1(x - h)) / (2.0 * h);
            assert!((d1 - f.d1(x)).abs() < 1e-6 * (1.0 + d1.abs()), "d1 at {x}: {d1} vs {}", f.d1(x));
            assert!((d2 - f.d2(x)).abs() < 1e-5 * (1.0 + d2.abs()), "d2 at {x}: {d2} vs {}", f.d2(x));
        }
    }

    #[test]
    #[allow(clippy::approx_constant)] // gait2392's knee abscissae (±120°, 60°, ... rounded to 6 digits as the .osim has them)
    fn simm_spline_interpolates_and_derivatives_match_finite_differences() {
        let x = vec![-2.0944, -1.74533, -1.39626, -1.0472, -0.698132, -0.349066, -0.174533, 0.197344, 0.337395, 0.490178, 1.52146, 2.0944];
        let y = vec![-0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031, -0.005227, -0.005435, -0.005574, -0.005435, -0.00525];
        let s = SimmSpline::new(x.clone(), y.clone()).unwrap();
        for (xi, yi) in x.iter().zip(&y) {
            assert!((s.value(*xi) - yi).abs() < 1e-12);
        }
        let f = Function::SimmSpline(s);
        let xs: Vec<f64> = (0..200).map(|i| -2.5 + 5.0 * (i as f64 + 0.37) / 200.0).collect();
        fd_check(&f, &xs);
        let m = Function::Multiplier { scale: 1.7, function: Box::new(f) };
        fd_check(&m, &xs);
    }

    #[test]
    fn polynomial_derivatives() {
        let p = Function::Polynomial(vec![0.5, -1.0, 2.0, 3.0]);
        assert!((p.value(2.0) - (0.5 * 8.0 - 4.0 + 4.0 + 3.0)).abs() < 1e-14);
        fd_check(&p, &[-1.0, 0.0, 0.3, 2.0]);
    }
}
