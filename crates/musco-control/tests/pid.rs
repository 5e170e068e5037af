//! PID: step responses, derivative filter and anti-windup against values
//! computed by hand from the difference equations in `pid.rs`.

use musco_control::{AntiWindup, ControlError, Pid, PidSettings};

fn pid(settings: PidSettings) -> Pid {
    Pid::new(settings).unwrap()
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} != {b}");
}

#[test]
fn pi_step_response_integrates_forward() {
    // kp = 1, ki = 10, h = 0.1, e = 1: I_k = ki·h·k = k, so u_k = 1 + k.
    let mut c = pid(PidSettings {
        kp: 1.0,
        ki: 10.0,
        ..Default::default()
    });
    for k in 0..5 {
        close(c.step(0.1, 1.0, 0.0).unwrap(), 1.0 + k as f64);
    }
    close(c.get_integral(), 5.0);
    c.reset();
    close(c.step(0.1, 1.0, 0.0).unwrap(), 1.0);
}

#[test]
fn derivative_acts_on_measurement_only() {
    let mut c = pid(PidSettings {
        kp: 0.0,
        kd: 0.5,
        ..Default::default()
    });
    // No kick at the first step nor on a setpoint step.
    close(c.step(0.1, 0.0, 0.0).unwrap(), 0.0);
    close(c.step(0.1, 1.0, 0.0).unwrap(), 0.0);
    // D = −kd·Δy/h: −0.5·0.1/0.1, then −0.5·0.2/0.1.
    close(c.step(0.1, 1.0, 0.1).unwrap(), -0.5);
    close(c.step(0.1, 1.0, 0.3).unwrap(), -1.0);
}

#[test]
fn derivative_filter_is_backward_euler_first_order() {
    // kd = 1, T_f = 0.1, h = 0.1, ramp y = 0.1·k: D_1 = −0.1/0.2 = −0.5,
    // D_2 = (0.1·(−0.5) − 0.1)/0.2 = −0.75, D_k → −kd·ẏ = −1.
    let mut c = pid(PidSettings {
        kp: 0.0,
        kd: 1.0,
        derivative_filter_time: 0.1,
        ..Default::default()
    });
    close(c.step(0.1, 0.0, 0.0).unwrap(), 0.0);
    close(c.step(0.1, 0.0, 0.1).unwrap(), -0.5);
    close(c.step(0.1, 0.0, 0.2).unwrap(), -0.75);
    let mut d = 0.0;
    for k in 3..60 {
        d = c.step(0.1, 0.0, 0.1 * k as f64).unwrap();
    }
    assert!((d + 1.0).abs() < 1e-12, "{d}");
}

#[test]
fn output_limits_clamp() {
    let mut c = pid(PidSettings {
        kp: 10.0,
        output_min: -1.0,
        output_max: 2.0,
        ..Default::default()
    });
    close(c.step(0.1, 1.0, 0.0).unwrap(), 2.0);
    close(c.step(0.1, -1.0, 0.0).unwrap(), -1.0);
    close(c.step(0.1, 0.05, 0.0).unwrap(), 0.5);
}

#[test]
fn clamping_freezes_the_integral_in_saturation() {
    // kp = 1, ki = 10, h = 0.1, u_max = 2, e = 1: v = 1, 2 (I → 1, 2), then
    // v = 3 > u_max with e > 0: I stays 2. Reversing (e = −1) gives
    // v = −1 + 2 = 1 at once; without anti-windup I = 4 keeps u at 2.
    let s = PidSettings {
        kp: 1.0,
        ki: 10.0,
        output_max: 2.0,
        ..Default::default()
    };
    let mut c = pid(s);
    let out: Vec<f64> = (0..4).map(|_| c.step(0.1, 1.0, 0.0).unwrap()).collect();
    assert_eq!(out, [1.0, 2.0, 2.0, 2.0]);
    close(c.get_integral(), 2.0);
    close(c.step(0.1, -1.0, 0.0).unwrap(), 1.0);
    close(c.get_integral(), 1.0);

    let mut w = pid(PidSettings {
        anti_windup: AntiWindup::None,
        ..s
    });
    for _ in 0..4 {
        w.step(0.1, 1.0, 0.0).unwrap();
    }
    close(w.get_integral(), 4.0);
    close(w.step(0.1, -1.0, 0.0).unwrap(), 2.0);
}

#[test]
fn clamping_integrates_when_the_error_leaves_saturation() {
    // Saturated low (v < u_min) with a positive error: integrate.
    let mut c = pid(PidSettings {
        kp: 1.0,
        ki: 1.0,
        output_min: 0.0,
        ..Default::default()
    });
    c.set_integral(-5.0);
    close(c.step(0.5, 1.0, 0.0).unwrap(), 0.0);
    close(c.get_integral(), -4.5);
}

#[test]
fn back_calculation_tracks_the_saturated_output() {
    // T_t = 0.5: I_{k+1} = I_k + ki·h·e + (h/T_t)(u − v):
    // v = 1, 2, 3, 3.8 and I = 1, 2, 2.8, 3.44; at steady state v − u = ki·T_t·e = 5.
    let mut c = pid(PidSettings {
        kp: 1.0,
        ki: 10.0,
        output_max: 2.0,
        anti_windup: AntiWindup::BackCalculation { tracking_time: 0.5 },
        ..Default::default()
    });
    let mut integrals = Vec::new();
    for _ in 0..4 {
        c.step(0.1, 1.0, 0.0).unwrap();
        integrals.push(c.get_integral());
    }
    for (a, b) in integrals.iter().zip([1.0, 2.0, 2.8, 3.44]) {
        close(*a, b);
    }
    for _ in 0..400 {
        c.step(0.1, 1.0, 0.0).unwrap();
    }
    close(c.get_integral(), 6.0);
}

#[test]
fn pi_loop_removes_steady_state_error() {
    // First-order plant ẏ = (u − y)/0.2 (exact discretisation), PI, limited output.
    let mut c = pid(PidSettings {
        kp: 2.0,
        ki: 5.0,
        kd: 0.05,
        derivative_filter_time: 0.01,
        output_min: -3.0,
        output_max: 3.0,
        ..Default::default()
    });
    let (h, tau) = (0.01, 0.2);
    let mut y: f64 = 0.0;
    for _ in 0..1000 {
        let u = c.step(h, 1.0, y).unwrap();
        y = u + (y - u) * (-h / tau).exp();
    }
    assert!((y - 1.0).abs() < 1e-6, "{y}");
}

#[test]
fn bad_settings_and_inputs_name_the_argument() {
    let e = Pid::new(PidSettings {
        output_min: 1.0,
        output_max: 1.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.argument(), Some("output_max"));
    let e = Pid::new(PidSettings {
        anti_windup: AntiWindup::BackCalculation { tracking_time: 0.0 },
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.argument(), Some("tracking_time"));
    let e = Pid::new(PidSettings {
        derivative_filter_time: -1.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.argument(), Some("derivative_filter_time"));
    let e = Pid::new(PidSettings {
        kp: f64::NAN,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.argument(), Some("kp"));
    let mut c = pid(PidSettings::default());
    assert_eq!(c.step(0.0, 1.0, 0.0).unwrap_err().argument(), Some("dt"));
    assert!(matches!(
        c.step(0.1, 1.0, f64::NAN),
        Err(ControlError::NotFinite {
            argument: "measurement",
            ..
        })
    ));
    // A rejected step leaves the state unchanged.
    close(c.step(0.1, 1.0, 0.0).unwrap(), 1.0);
}
