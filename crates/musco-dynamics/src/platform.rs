//! The moving support surface: a translation of everything fixed to ground
//! that touches the feet (contact half-spaces), prescribed in time.

use musco_model::Vec3;

/// A prescribed platform translation.
#[derive(Clone, Debug, PartialEq)]
pub enum PlatformMotion {
    /// Displacement `distance` [m] along the unit vector `direction`,
    /// starting at `start` [s] and lasting `duration` [s], with a velocity
    /// that rises and falls in half-cosine ramps of equal length around a
    /// constant `peak_velocity` [m/s] (velocity and acceleration continuous;
    /// needs distance/duration ≤ peak_velocity ≤ 2·distance/duration).
    SmoothRamp { direction: Vec3, distance: f64, duration: f64, peak_velocity: f64, start: f64 },
    /// Displacement [m] per axis tabulated in time, cubic Hermite
    /// interpolation with finite-difference slopes; held outside the table.
    Table { times: Vec<f64>, displacement: Vec<Vec3> },
}

impl PlatformMotion {
    /// Checks the parameters once, naming the bad field.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            PlatformMotion::SmoothRamp { direction, distance, duration, peak_velocity, start } => {
                if !((direction.norm() - 1.0).abs() < 1e-9) {
                    return Err(format!("platform.direction: must be a unit vector, got {:?}", direction.0));
                }
                if !(*duration > 0.0 && duration.is_finite() && start.is_finite() && distance.is_finite() && *distance >= 0.0) {
                    return Err("platform: distance must be ≥ 0, duration > 0, start finite".into());
                }
                let avg = distance / duration;
                if *distance > 0.0 && !(*peak_velocity >= avg * (1.0 - 1e-12) && *peak_velocity <= 2.0 * avg * (1.0 + 1e-12)) {
                    return Err(format!("platform.peak_velocity: must be in [{avg}, {}] for {distance} m over {duration} s, got {peak_velocity}", 2.0 * avg));
                }
                Ok(())
            }
            PlatformMotion::Table { times, displacement } => {
                if times.is_empty() || times.len() != displacement.len() {
                    return Err("platform: table needs as many displacements as times (≥ 1)".into());
                }
                if times.windows(2).any(|w| !(w[1] > w[0])) || times.iter().any(|t| !t.is_finite()) {
                    return Err("platform.times: must be finite and increasing".into());
                }
                if displacement.iter().any(|d| !d.is_finite()) {
                    return Err("platform.displacement: must be finite".into());
                }
                Ok(())
            }
        }
    }

    /// Position [m], velocity [m/s] and acceleration [m/s²] at time t.
    pub fn eval(&self, t: f64) -> (Vec3, Vec3, Vec3) {
        match self {
            PlatformMotion::SmoothRamp { direction, distance, duration, peak_velocity, start } => {
                let (x, v, a) = smooth_ramp(t - start, *distance, *duration, *peak_velocity);
                (*direction * x, *direction * v, *direction * a)
            }
            PlatformMotion::Table { times, displacement } => table(times, displacement, t),
        }
    }
}

/// Scalar ramp: ramps of length τ = T − D/V, half-cosine velocity.
fn smooth_ramp(t: f64, d: f64, tt: f64, vp: f64) -> (f64, f64, f64) {
    if d == 0.0 || t <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if t >= tt {
        return (d, 0.0, 0.0);
    }
    let tau = tt - d / vp;
    let pi = std::f64::consts::PI;
    if t < tau {
        // v = V/2 (1 − cos(π t/τ))
        let v = 0.5 * vp * (1.0 - (pi * t / tau).cos());
        let x = 0.5 * vp * (t - tau / pi * (pi * t / tau).sin());
        let a = 0.5 * vp * pi / tau * (pi * t / tau).sin();
        (x, v, a)
    } else if t <= tt - tau {
        (0.5 * vp * tau + vp * (t - tau), vp, 0.0)
    } else {
        // Mirror image of the first ramp.
        let s = tt - t;
        let v = 0.5 * vp * (1.0 - (pi * s / tau).cos());
        let x = d - 0.5 * vp * (s - tau / pi * (pi * s / tau).sin());
        let a = -0.5 * vp * pi / tau * (pi * s / tau).sin();
        (x, v, a)
    }
}

fn table(times: &[f64], d: &[Vec3], t: f64) -> (Vec3, Vec3, Vec3) {
    let n = times.len();
    if n == 1 || t <= times[0] {
        return (d[0], Vec3::ZERO, Vec3::ZERO);
    }
    if t >= times[n - 1] {
        return (d[n - 1], Vec3::ZERO, Vec3::ZERO);
    }
    let k = times.partition_point(|&x| x <= t).saturating_sub(1).min(n - 2);
    let slope = |i: usize| -> Vec3 {
        if i == 0 || i == n - 1 {
            Vec3::ZERO
        } else {
            (d[i + 1] - d[i - 1]) * (1.0 / (times[i + 1] - times[i - 1]))
        }
    };
    let h = times[k + 1] - times[k];
    let s = (t - times[k]) / h;
    let (m0, m1) = (slope(k) * h, slope(k + 1) * h);
    let (p0, p1) = (d[k], d[k + 1]);
    let h00 = 2.0 * s * s * s - 3.0 * s * s + 1.0;
    let h10 = s * s * s - 2.0 * s * s + s;
    let h01 = -2.0 * s * s * s + 3.0 * s * s;
    let h11 = s * s * s - s * s;
    let x = p0 * h00 + m0 * h10 + p1 * h01 + m1 * h11;
    let dh00 = 6.0 * s * s - 6.0 * s;
    let dh10 = 3.0 * s * s - 4.0 * s + 1.0;
    let dh01 = -6.0 * s * s + 6.0 * s;
    let dh11 = 3.0 * s * s - 2.0 * s;
    let v = (p0 * dh00 + m0 * dh10 + p1 * dh01 + m1 * dh11) * (1.0 / h);
    let a = (p0 * (12.0 * s - 6.0) + m0 * (6.0 * s - 4.0) + p1 * (-12.0 * s + 6.0) + m1 * (6.0 * s - 2.0)) * (1.0 / (h * h));
    (x, v, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_ramp_reaches_distance_with_peak_velocity_and_derivatives_agree() {
        let m = PlatformMotion::SmoothRamp { direction: Vec3::new(-1.0, 0.0, 0.0), distance: 0.075, duration: 0.55, peak_velocity: 0.18, start: 0.1 };
        m.validate().unwrap();
        let (x, _, _) = m.eval(10.0);
        assert!((x.x() + 0.075).abs() < 1e-15);
        let mut vmax: f64 = 0.0;
        let h = 1e-6;
        for i in 0..2000 {
            let t = 0.05 + 0.7 * i as f64 / 2000.0;
            let (x0, v0, a0) = m.eval(t);
            let (xp, vp, _) = m.eval(t + h);
            let (xm, vm, _) = m.eval(t - h);
            assert!(((xp - xm) * (0.5 / h) - v0).norm() < 1e-8);
            assert!(((vp - vm) * (0.5 / h) - a0).norm() < 1e-5);
            vmax = vmax.max(v0.norm());
            let _ = x0;
        }
        assert!((vmax - 0.18).abs() < 1e-9);
    }

    #[test]
    fn table_interpolates_and_holds() {
        let m = PlatformMotion::Table { times: vec![0.0, 0.5, 1.0], displacement: vec![Vec3::ZERO, Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.06, 0.0, 0.0)] };
        m.validate().unwrap();
        assert!((m.eval(0.5).0.x() - 0.05).abs() < 1e-15);
        assert!((m.eval(2.0).0.x() - 0.06).abs() < 1e-15);
        let h = 1e-6;
        let t = 0.3;
        let fd = (m.eval(t + h).0 - m.eval(t - h).0) * (0.5 / h);
        assert!((fd - m.eval(t).1).norm() < 1e-8);
    }
}
