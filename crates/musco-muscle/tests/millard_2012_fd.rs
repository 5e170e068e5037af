//! Finite-difference checks of the Millard 2012 curve derivatives and of the
//! analytic stiffnesses, plus consistency of the equilibrium solution with
//! the dynamics.

use musco_muscle::millard_2012::curves::{
    ActiveForceLengthCurveParams, FiberForceLengthCurveParams, ForceVelocityCurveParams,
    TendonForceLengthCurveParams,
};
use musco_muscle::millard_2012::smooth_segmented_function::SmoothSegmentedFunction;
use musco_muscle::millard_2012::{EquilibriumStatus, Millard2012, Millard2012Params};

fn curves() -> Vec<(&'static str, SmoothSegmentedFunction)> {
    let fv = ForceVelocityCurveParams::default();
    let fv_custom = ForceVelocityCurveParams {
        concentric_slope_at_vmax: 0.1,
        concentric_slope_near_vmax: 0.3,
        isometric_slope: 4.0,
        eccentric_slope_at_vmax: 0.05,
        eccentric_slope_near_vmax: 0.2,
        max_eccentric_velocity_force_multiplier: 1.6,
        concentric_curviness: 0.3,
        eccentric_curviness: 0.7,
    };
    let fv_inv = ForceVelocityCurveParams {
        concentric_slope_at_vmax: 0.125,
        eccentric_slope_at_vmax: 0.075,
        ..fv
    };
    vec![
        (
            "fal default",
            ActiveForceLengthCurveParams::default().build().unwrap(),
        ),
        (
            "fal rajagopal",
            ActiveForceLengthCurveParams {
                min_norm_active_fiber_length: 0.25,
                transition_norm_fiber_length: 0.77,
                max_norm_active_fiber_length: 1.9,
                shallow_ascending_slope: 0.75,
                minimum_value: 0.0,
            }
            .build()
            .unwrap(),
        ),
        ("fv default", fv.build().unwrap()),
        ("fv custom", fv_custom.build().unwrap()),
        ("fv_inv default", fv_inv.build_inverse().unwrap()),
        ("fv_inv custom", fv_custom.build_inverse().unwrap()),
        (
            "fpe default",
            FiberForceLengthCurveParams::default().build().unwrap(),
        ),
        (
            "fpe custom",
            FiberForceLengthCurveParams {
                strain_at_zero_force: 0.05,
                strain_at_one_norm_force: 0.65,
                stiffness_at_low_force: Some(0.3),
                stiffness_at_one_norm_force: Some(4.0),
                curviness: Some(0.6),
            }
            .build()
            .unwrap(),
        ),
        (
            "fse default",
            TendonForceLengthCurveParams::default().build().unwrap(),
        ),
        (
            "fse custom",
            TendonForceLengthCurveParams {
                strain_at_one_norm_force: 0.04,
                stiffness_at_one_norm_force: Some(40.0),
                norm_force_at_toe_end: Some(0.5),
                curviness: Some(0.7),
            }
            .build()
            .unwrap(),
        ),
    ]
}

/// Segment joints and domain ends of a curve.
fn joints(c: &SmoothSegmentedFunction) -> Vec<f64> {
    let mut j: Vec<f64> = (0..c.num_segments())
        .map(|i| c.control_points(i).0[0])
        .collect();
    j.push(c.domain().1);
    j
}

const STEPS: [f64; 4] = [1e-3, 1e-4, 1e-5, 1e-6];

/// Fourth-order central difference.
fn fd4(f: &dyn Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (8.0 * (f(x + h) - f(x - h)) - (f(x + 2.0 * h) - f(x - 2.0 * h))) / (12.0 * h)
}

/// Fourth-order central differences of value → d1 and d1 → d2 over the domain widened by
/// 20 % on each side, with errors scaled by the curve's largest |derivative|.
/// For d2, step sizes whose stencil straddles a segment joint are skipped: the curves are
/// only C2, so the third derivative jumps there (continuity at the joints is
/// checked by `curves_are_c2_at_joints`).
#[test]
fn curve_derivatives_match_finite_differences() {
    let mut worst = (0.0f64, 0.0f64);
    for (name, c) in curves() {
        let (x0, x1) = c.domain();
        let w = x1 - x0;
        let xs: Vec<f64> = (0..=400)
            .map(|i| x0 - 0.2 * w + 1.4 * w * i as f64 / 400.0)
            .collect();
        let js = joints(&c);
        let max_d1 = xs
            .iter()
            .map(|&x| c.eval(x).first_derivative.abs())
            .fold(0.0, f64::max);
        let max_d2 = xs
            .iter()
            .map(|&x| c.eval(x).second_derivative.abs())
            .fold(0.0, f64::max);
        let (mut e1, mut e2) = (0.0f64, 0.0f64);
        for &x in &xs {
            let p = c.eval(x);
            // Best of a few step sizes: the curvature of the inverse
            // force-velocity curve varies by orders of magnitude.
            let best = |f: &dyn Fn(f64) -> f64, d: f64, skip_joints: bool| {
                STEPS
                    .iter()
                    .map(|s| s * w)
                    .filter(|&h| !skip_joints || js.iter().all(|&j| (x - j).abs() > 2.0 * h))
                    .map(|h| (d - fd4(f, x, h)).abs())
                    .fold(f64::INFINITY, f64::min)
            };
            e1 = e1.max(best(&|x| c.value(x), p.first_derivative, false) / max_d1);
            let e = best(&|x| c.derivative(x, 1), p.second_derivative, true) / max_d2;
            if e.is_finite() {
                e2 = e2.max(e);
            }
        }
        println!("{name:16} domain [{x0:.4}, {x1:.4}]  d1 err {e1:.2e}  d2 err {e2:.2e}");
        assert!(e1 < 1e-8, "{name}: d1 vs FD {e1:e}");
        assert!(e2 < 1e-8, "{name}: d2 vs FD {e2:e}");
        worst = (worst.0.max(e1), worst.1.max(e2));
    }
    println!(
        "max FD error (scaled by max |derivative|): d1 {:.2e}, d2 {:.2e}",
        worst.0, worst.1
    );
}

/// The curves are C2 across segment joints and at the ends of the domain
/// (into the linear extrapolation): value, slope and curvature just left and
/// right of each joint agree up to what the next derivative explains.
#[test]
fn curves_are_c2_at_joints() {
    for (name, c) in curves() {
        let (x0, x1) = c.domain();
        let samples: Vec<_> = (0..=400)
            .map(|i| c.eval(x0 + (x1 - x0) * i as f64 / 400.0))
            .collect();
        let max_d1 = samples
            .iter()
            .map(|p| p.first_derivative.abs())
            .fold(1.0, f64::max);
        let max_d2 = samples
            .iter()
            .map(|p| p.second_derivative.abs())
            .fold(1.0, f64::max);
        for x in joints(&c) {
            let eps = 1e-9 * (1.0 + x.abs());
            let (a, b) = (c.eval(x - eps), c.eval(x + eps));
            let dv = (a.value - b.value).abs();
            let d1 = (a.first_derivative - b.first_derivative).abs();
            let d2 = (a.second_derivative - b.second_derivative).abs();
            assert!(
                dv <= 1e-12 + 3.0 * eps * max_d1,
                "{name} value jump {dv:e} at {x}"
            );
            assert!(
                d1 <= 1e-9 * max_d1 + 3.0 * eps * max_d2,
                "{name} slope jump {d1:e} at {x}"
            );
            assert!(d2 <= 1e-4 * max_d2, "{name} curvature jump {d2:e} at {x}");
        }
    }
}

fn gait_like(damping: f64, rigid: bool) -> Millard2012 {
    Millard2012::new(Millard2012Params {
        max_isometric_force: 804.0,
        optimal_fiber_length: 0.173,
        tendon_slack_length: 0.089,
        pennation_angle_at_optimal: 0.40142573,
        fiber_damping: damping,
        ignore_tendon_compliance: rigid,
        ..Default::default()
    })
    .unwrap()
}

/// Fibre stiffness (dFm/dlce at fixed fv) and tendon stiffness against
/// finite differences of the rigid-tendon forces (zero path speed, so fv = 1)
/// and of the tendon curve.
#[test]
fn stiffnesses_match_finite_differences() {
    let m = gait_like(0.1, true);
    let p = *m.params();
    let mut worst = 0.0f64;
    for i in 0..40 {
        let lce = p.optimal_fiber_length * (0.55 + 1.1 * i as f64 / 40.0);
        // Path length that puts the fibre at lce with the tendon at slack length.
        let lmt = |l: f64| l * m.pennation_angle(l).cos() + p.tendon_slack_length;
        let h = 1e-7;
        let fm = |l: f64| m.calc_dynamics(0.0, 0.6, 0.0, lmt(l), 0.0).fiber_force;
        let out = m.calc_dynamics(0.0, 0.6, 0.0, lmt(lce), 0.0);
        assert!((out.fiber_length - lce).abs() < 1e-12);
        let fd = (fm(lce + h) - fm(lce - h)) / (2.0 * h);
        let e = (out.fiber_stiffness - fd).abs() / (p.max_isometric_force / p.optimal_fiber_length);
        worst = worst.max(e);
        assert!(
            e < 1e-6,
            "fiber stiffness at lce={lce}: {} vs FD {fd}",
            out.fiber_stiffness
        );
    }
    let m = gait_like(0.1, false);
    for i in 0..40 {
        let lce = p.optimal_fiber_length;
        let lt = p.tendon_slack_length * (1.0 + 0.06 * i as f64 / 40.0);
        let lmt = |t: f64| lce * m.pennation_angle(lce).cos() + t;
        let ft = |t: f64| m.calc_dynamics(0.0, 0.5, lce, lmt(t), 0.0).tendon_force;
        let h = 1e-8;
        let fd = (ft(lt + h) - ft(lt - h)) / (2.0 * h);
        let k = m
            .calc_dynamics(0.0, 0.5, lce, lmt(lt), 0.0)
            .tendon_stiffness;
        let e = (k - fd).abs() / (p.max_isometric_force / p.tendon_slack_length);
        worst = worst.max(e);
        assert!(e < 1e-6, "tendon stiffness at lt={lt}: {k} vs FD {fd}");
    }
    println!("max stiffness FD error (scaled): {worst:.2e}");
}

/// At the static equilibrium the fibre is at rest: the damped velocity solve
/// returns ~0 and the undamped one exactly fv = 1 (fv_inv(1) = 0).
#[test]
fn equilibrium_is_a_rest_state() {
    for (damping, name) in [(0.1, "damped"), (0.0, "undamped")] {
        let m = gait_like(damping, false);
        let p = *m.params();
        for a in [0.02, 0.3, 1.0] {
            for k in [0.0, 0.02, 0.05, 0.1] {
                let lmt = p.optimal_fiber_length * p.pennation_angle_at_optimal.cos()
                    + p.tendon_slack_length * (1.0 + k);
                let sol = m.equilibrium(a, lmt, 0.0).unwrap();
                assert_eq!(sol.status, EquilibriumStatus::Converged);
                let out = m.calc_dynamics(a, a, sol.fiber_length, lmt, 0.0);
                assert!((out.tendon_force - sol.tendon_force).abs() < 1e-9 * p.max_isometric_force);
                // Force error below the 1e-8·Fiso tolerance → tiny velocity.
                let v = out.normalized_fiber_velocity.abs();
                assert!(v < 1e-6, "{name} a={a} k={k}: dlceN = {v}");
            }
        }
    }
}
