//! Stretch reflex against a direct evaluation of
//! e_i(t) = clamp(e_ff + kp·(l_ref − l_CE(t−Δ) − l_SE) − kd·v_CE(t−Δ), e_min, e_max).

#![allow(clippy::needless_range_loop)]

mod common;

use common::Rng;
use musco_control::{StretchReflex, StretchReflexSettings};

fn settings(rng: &mut Rng, nm: usize) -> StretchReflexSettings {
    let mut s = StretchReflexSettings::new(nm, 0.001);
    for i in 0..nm {
        s.kp[i] = rng.range(0.0, 40.0);
        s.kd[i] = rng.range(0.0, 2.0);
        s.tendon_length[i] = rng.range(0.05, 0.3);
        s.excitation_min[i] = rng.range(0.0, 0.05);
        s.excitation_max[i] = rng.range(0.8, 1.0);
    }
    s
}

#[test]
fn reflex_matches_the_formula_with_the_delayed_state() {
    let nm = 7;
    let mut rng = Rng(11);
    let s = settings(&mut rng, nm);
    assert_eq!(s.delay, 0.025);
    let mut reflex = StretchReflex::new(s.clone()).unwrap();
    let delay_steps = reflex.delay_steps();
    assert_eq!(delay_steps, 25);
    let mut history: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let (mut saw_low, mut saw_high, mut saw_inside) = (false, false, false);
    for k in 0..300usize {
        let t = k as f64 * 0.001;
        let e_ff: Vec<f64> = (0..nm)
            .map(|i| 0.1 + 0.05 * (3.0 * t + i as f64).sin())
            .collect();
        let l_ref: Vec<f64> = (0..nm)
            .map(|i| s.tendon_length[i] + 0.1 + 0.01 * (2.0 * t).cos())
            .collect();
        let l_ce: Vec<f64> = (0..nm)
            .map(|i| 0.1 + 0.03 * (20.0 * t + i as f64).sin())
            .collect();
        let v_ce: Vec<f64> = (0..nm).map(|i| 0.6 * (20.0 * t + i as f64).cos()).collect();
        history.push((l_ce.clone(), v_ce.clone()));
        let e = reflex.step(&e_ff, &l_ref, &l_ce, &v_ce).unwrap().to_vec();
        // Before Δ has passed the delayed state is the first one measured.
        let (l_del, v_del) = &history[k.saturating_sub(delay_steps)];
        for i in 0..nm {
            let raw = e_ff[i]
                + s.kp[i] * (l_ref[i] - l_del[i] - s.tendon_length[i])
                + s.kd[i] * (-v_del[i]);
            let expected = raw.max(s.excitation_min[i]).min(s.excitation_max[i]);
            assert!(
                (e[i] - expected).abs() <= 1e-15,
                "step {k} muscle {i}: {} vs {expected}",
                e[i]
            );
            saw_low |= raw < s.excitation_min[i];
            saw_high |= raw > s.excitation_max[i];
            saw_inside |= raw > s.excitation_min[i] && raw < s.excitation_max[i];
        }
    }
    assert!(
        saw_low && saw_high && saw_inside,
        "the data must exercise both bounds and the inside"
    );
}

#[test]
fn prime_sets_the_history_and_reset_forgets_it() {
    let mut s = StretchReflexSettings::new(1, 0.005);
    s.kp[0] = 10.0;
    s.delay = 0.01;
    let mut reflex = StretchReflex::new(s).unwrap();
    reflex.prime(&[0.2], &[0.0]).unwrap();
    // l_ref − l_SE = 0.25: e = 10·(0.25 − 0.2) = 0.5 for two steps, then the measured 0.22.
    let e: Vec<f64> = (0..3)
        .map(|_| reflex.step(&[0.0], &[0.25], &[0.22], &[0.0]).unwrap()[0])
        .collect();
    assert!(
        (e[0] - 0.5).abs() < 1e-12 && (e[1] - 0.5).abs() < 1e-12 && (e[2] - 0.3).abs() < 1e-12,
        "{e:?}"
    );
    reflex.reset();
    assert!((reflex.step(&[0.0], &[0.25], &[0.24], &[0.0]).unwrap()[0] - 0.1).abs() < 1e-12);
}

#[test]
fn bad_settings_and_inputs_name_the_argument() {
    let mut s = StretchReflexSettings::new(2, 0.001);
    s.delay = 0.0255;
    assert_eq!(StretchReflex::new(s).unwrap_err().argument(), Some("delay"));
    let mut s = StretchReflexSettings::new(2, 0.001);
    s.excitation_max[1] = 0.0;
    assert_eq!(
        StretchReflex::new(s).unwrap_err().argument(),
        Some("excitation_max")
    );
    let mut s = StretchReflexSettings::new(2, 0.001);
    s.kd.pop();
    assert_eq!(StretchReflex::new(s).unwrap_err().argument(), Some("kd"));
    let mut r = StretchReflex::new(StretchReflexSettings::new(2, 0.001)).unwrap();
    assert_eq!(
        r.step(&[0.0; 2], &[0.0; 2], &[0.0; 3], &[0.0; 2])
            .unwrap_err()
            .argument(),
        Some("l_ce")
    );
    assert_eq!(
        r.step(&[0.0; 2], &[f64::NAN, 0.0], &[0.0; 2], &[0.0; 2])
            .unwrap_err()
            .argument(),
        Some("l_mtc_ref")
    );
}
