//! Documented OpenSim behaviours of Millard2012EquilibriumMuscle, one test
//! each (the reference tests cover them numerically too).

use musco_muscle::millard_2012::{DynamicsStatus, Millard2012, Millard2012Params};

fn muscle(f: impl FnOnce(&mut Millard2012Params)) -> Millard2012 {
    let mut p = Millard2012Params {
        pennation_angle_at_optimal: 0.3,
        ..Default::default()
    };
    f(&mut p);
    Millard2012::new(p).unwrap()
}

fn err_of(f: impl FnOnce(&mut Millard2012Params)) -> String {
    let mut p = Millard2012Params::default();
    f(&mut p);
    p.validate().unwrap_err()
}

#[test]
fn excitation_is_not_clamped() {
    let m = muscle(|_| {});
    let a = 0.4;
    for u in [1.5, -0.3, 0.0] {
        let out = m.calc_dynamics(u, a, 0.1, 0.29, 0.0);
        let tau = if u > a {
            0.01 * (0.5 + 1.5 * a)
        } else {
            0.04 / (0.5 + 1.5 * a)
        };
        assert_eq!(out.activation_dot, (u - a) / tau);
    }
}

#[test]
fn activation_is_clamped() {
    let m = muscle(|_| {});
    assert_eq!(m.calc_dynamics(0.5, -1.0, 0.1, 0.29, 0.0).activation, 0.01);
    assert_eq!(m.calc_dynamics(0.5, 3.0, 0.1, 0.29, 0.0).activation, 1.0);
    // With activation dynamics ignored the activation is the excitation,
    // clamped with the activation sub-model's default minimum (0.01), not
    // minimum_activation.
    let m = muscle(|p| {
        p.ignore_activation_dynamics = true;
        p.minimum_activation = 0.0;
        p.min_control = 0.0;
    });
    let out = m.calc_dynamics(0.003, 0.7, 0.1, 0.29, 0.0);
    assert_eq!(out.activation, 0.01);
    assert_eq!(out.activation_dot, 0.0);
    assert!(!m.has_activation_state());
}

#[test]
fn small_damping_selects_classic_model() {
    let m = muscle(|p| p.fiber_damping = 0.0005);
    assert!(!m.uses_fiber_damping());
    assert_eq!(m.fiber_damping(), 0.0);
    // Classic model adjustments.
    assert_eq!(m.active_force_length_params().minimum_value, 0.1);
    assert_eq!(m.force_velocity_params().concentric_slope_at_vmax, 0.125);
    assert_eq!(m.force_velocity_params().eccentric_slope_at_vmax, 0.075);
    // Damped (and rigid) model adjustments.
    let m = muscle(|p| {
        p.ignore_tendon_compliance = true;
        p.fiber_damping = 0.0;
        p.active_force_length_curve.minimum_value = 0.3;
        p.force_velocity_curve.concentric_slope_at_vmax = 0.1;
    });
    assert_eq!(m.active_force_length_params().minimum_value, 0.0);
    assert_eq!(m.force_velocity_params().concentric_slope_at_vmax, 0.0);
}

#[test]
fn fiber_clamped_at_minimum_length() {
    let m = muscle(|_| {});
    let lmin = m.minimum_fiber_length();
    // Slack tendon: the fibre would shorten, so its state is clamped.
    let out = m.calc_dynamics(0.5, 0.5, 0.2 * lmin, 0.15, -0.3);
    assert_eq!(out.fiber_length, lmin);
    assert!(out.fiber_state_clamped);
    assert_eq!(out.fiber_length_dot, 0.0);
    assert_eq!(out.force_velocity_multiplier, 1.0);
    assert_eq!(out.tendon_velocity, -0.3);
    assert_eq!(out.fiber_force, 0.0);
    assert_eq!(out.fiber_stiffness, 0.0);
}

#[test]
fn rigid_tendon_follows_the_path() {
    let m = muscle(|p| p.ignore_tendon_compliance = true);
    assert!(!m.has_fiber_length_state());
    let p = *m.params();
    let lce = 0.09;
    let h = p.optimal_fiber_length * p.pennation_angle_at_optimal.sin();
    let lmt = (lce * lce - h * h).sqrt() + p.tendon_slack_length;
    let out = m.calc_dynamics(0.5, 0.5, 123.0, lmt, 0.2);
    assert!((out.fiber_length - lce).abs() < 1e-15);
    assert_eq!(out.fiber_length_dot, 0.0);
    assert_eq!(out.fiber_velocity, 0.2 * out.pennation_angle.cos());
    assert_eq!(out.tendon_stiffness, f64::INFINITY);
    // Slack: no fibre velocity.
    let out = m.calc_dynamics(0.5, 0.5, 0.0, 0.1, 0.2);
    assert!(out.tendon_length < p.tendon_slack_length);
    assert_eq!(out.fiber_velocity, 0.0);
    assert_eq!(out.status, DynamicsStatus::Ok);
}

#[test]
fn validation_names_the_property() {
    assert!(err_of(|p| p.max_isometric_force = 0.0).contains("max_isometric_force"));
    assert!(err_of(|p| p.pennation_angle_at_optimal = 2.0).contains("pennation_angle_at_optimal"));
    assert!(err_of(|p| p.maximum_pennation_angle = -0.1).contains("maximum_pennation_angle"));
    assert!(err_of(|p| p.activation_time_constant = 0.0).contains("activation_time_constant"));
    assert!(err_of(|p| p.minimum_activation = -0.1).contains("minimum_activation"));
    assert!(err_of(|p| p.min_control = 0.0).contains("min_control"));
    assert!(err_of(|p| {
        p.fiber_damping = 0.0;
        p.minimum_activation = 0.005;
        p.min_control = 0.005;
    })
    .contains("minimum_activation"));
    assert!(err_of(|p| p.fiber_force_length_curve.curviness = Some(0.5))
        .contains("fiber_force_length_curve"));
    assert!(
        err_of(|p| p.tendon_force_length_curve.strain_at_one_norm_force = -0.1)
            .contains("tendon_force_length_curve")
    );
    assert!(
        err_of(|p| p.force_velocity_curve.concentric_slope_near_vmax = 0.0)
            .contains("concentric_slope_near_vmax")
    );
    assert!(
        err_of(|p| p.active_force_length_curve.transition_norm_fiber_length = 1.2)
            .contains("active_force_length_curve")
    );
    // With activation dynamics ignored the activation-model checks do not run.
    assert!(Millard2012Params {
        ignore_activation_dynamics: true,
        activation_time_constant: 0.0,
        ..Default::default()
    }
    .validate()
    .is_ok());
}

#[test]
fn equilibrium_ignores_speed_and_reports_lower_bound() {
    let m = muscle(|_| {});
    let a = m.equilibrium(0.3, 0.3, 0.0).unwrap();
    let b = m.equilibrium(0.3, 0.3, 2.0).unwrap();
    assert_eq!(a, b);
    // Damped model, slack tendon: fal = fpe = 0 at the minimum length, so the
    // force error vanishes there (converged).
    let low = m.equilibrium(0.3, 0.05, 0.0).unwrap();
    assert_eq!(low.fiber_length, m.minimum_fiber_length());
    assert_eq!(
        low.status,
        musco_muscle::millard_2012::EquilibriumStatus::Converged
    );
    // Classic model: fal >= 0.1, the fibre pulls against a slack tendon and
    // the solve stops at the bound.
    let m = muscle(|p| p.fiber_damping = 0.0);
    let low = m.equilibrium(0.3, 0.05, 0.0).unwrap();
    assert_eq!(low.fiber_length, m.minimum_fiber_length());
    assert_eq!(
        low.status,
        musco_muscle::millard_2012::EquilibriumStatus::FiberAtLowerBound
    );
}
