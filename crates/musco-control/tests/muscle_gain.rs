//! Muscle gain matrix: reproduces the generalised force with agonists only,
//! and equals the static-optimisation solution on one coordinate.

#![allow(clippy::needless_range_loop)]

use musco_control::{MuscleGainMatrix, StaticOptimizationSettings, StaticOptimizer};

// One coordinate, four muscles: three flexors (r > 0), one extensor.
const R: [f64; 4] = [0.04, 0.02, -0.03, 0.05];
const F0: [f64; 4] = [1000.0, 3000.0, 2000.0, 500.0];

fn gains() -> MuscleGainMatrix {
    MuscleGainMatrix::new(1, 4, &R, &F0, &[0.0; 4], &[1.0; 4]).unwrap()
}

fn torque(e: &[f64]) -> f64 {
    (0..4).map(|i| R[i] * F0[i] * e[i]).sum()
}

#[test]
fn agonists_reproduce_the_generalised_force() {
    let mut g = gains();
    for y in [30.0, -20.0, 0.0] {
        let e = g.apply(&[y]).unwrap().to_vec();
        assert!((torque(&e) - y).abs() < 1e-12, "y = {y}: {e:?}");
        for i in 0..4 {
            if R[i] * y < 0.0 {
                assert_eq!(e[i], 0.0, "antagonist {i} must not be excited");
            }
        }
    }
    // e_i ∝ F0_i·r_i among agonists.
    let e = g.apply(&[30.0]).unwrap();
    assert!((e[1] / e[0] - (0.02 * 3000.0) / (0.04 * 1000.0)).abs() < 1e-12);
    // Saturation clamps at the excitation range.
    assert_eq!(g.apply(&[1e6]).unwrap(), [1.0, 1.0, 0.0, 1.0]);
}

#[test]
fn equals_static_optimisation_on_one_coordinate() {
    let mut g = gains();
    let mut settings = StaticOptimizationSettings::new(1, 4);
    settings.reserve_optimal_force.clear();
    let mut so = StaticOptimizer::new(settings).unwrap();
    for y in [40.0, -25.0] {
        let e = g.apply(&[y]).unwrap().to_vec();
        let s = so.solve(&[y], &R, &F0, &[0.0; 4]).unwrap();
        for i in 0..4 {
            assert!(
                (e[i] - s.activations[i]).abs() < 1e-7,
                "y = {y} muscle {i}: {} vs {}",
                e[i],
                s.activations[i]
            );
        }
    }
}

#[test]
fn coordinate_without_agonist_is_ignored_and_errors_name_the_argument() {
    let mut g = MuscleGainMatrix::new(
        2,
        2,
        &[0.05, 0.02, 0.0, 0.0],
        &[100.0, 200.0],
        &[0.0; 2],
        &[1.0; 2],
    )
    .unwrap();
    assert_eq!(g.apply(&[0.0, 50.0]).unwrap(), [0.0, 0.0]);
    assert_eq!(g.apply(&[0.0]).unwrap_err().argument(), Some("y"));
    let e = MuscleGainMatrix::new(1, 2, &[0.05, 0.02], &[100.0, -1.0], &[0.0; 2], &[1.0; 2])
        .unwrap_err();
    assert_eq!(e.argument(), Some("max_isometric_force"));
    let e = MuscleGainMatrix::new(1, 2, &[0.05], &[100.0, 1.0], &[0.0; 2], &[1.0; 2]).unwrap_err();
    assert_eq!(e.argument(), Some("moment_arms"));
}
