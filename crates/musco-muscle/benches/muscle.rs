//! Timing of the muscle models (plain std timing, no harness):
//! `cargo bench -p musco-muscle --bench muscle`.
//!
//! For each case a fixed, deterministic spread of states (activation,
//! excitation, fibre length, path length and speed covering the active range
//! of the curves, shortening and lengthening) is evaluated in a loop of
//! independent calls; the fastest pass is reported in ns per call.

use musco_muscle::millard_2012::{Millard2012, Millard2012Params};
use musco_muscle::thelen_2003::{self, Thelen2003Params};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Deterministic uniform numbers in [0, 1) (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// `(excitation, activation, fiber_length, mtu_length, mtu_speed)`.
type State = (f64, f64, f64, f64, f64);

/// States with the fibre between 0.5 and 1.6 optimal lengths, the tendon
/// between slack and 5 % strain (some slack for the rigid tendon), fibre
/// speeds up to ±0.5 vmax.
fn states(ofl: f64, tsl: f64, penn: f64, vmax: f64, n: usize) -> Vec<State> {
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let h = ofl * penn.sin();
    (0..n)
        .map(|_| {
            let lce = ofl * r.range(0.5, 1.6);
            let lce_at = (lce * lce - h * h).max(0.0).sqrt();
            let tl = tsl * r.range(0.995, 1.05);
            let vmt = ofl * vmax * r.range(-0.5, 0.5);
            (r.range(0.0, 1.0), r.range(0.01, 1.0), lce, lce_at + tl, vmt)
        })
        .collect()
}

/// Time per call (ns) of `f` over `items`: the fastest of many short passes
/// (each pass over all items takes well under a millisecond, so the minimum
/// filters out interference from other processes).
fn time<T>(items: &[T], mut f: impl FnMut(&T) -> f64) -> f64 {
    let mut acc = 0.0;
    let mut best = f64::INFINITY;
    let t0 = Instant::now();
    let mut passes = 0;
    while passes < 100 || (t0.elapsed() < Duration::from_millis(300) && passes < 20_000) {
        let t = Instant::now();
        for it in items {
            acc += f(black_box(it));
        }
        best = best.min(t.elapsed().as_nanos() as f64 / items.len() as f64);
        passes += 1;
    }
    black_box(acc);
    best
}

fn report(name: &str, ns: f64) {
    println!("{name:44} {ns:8.1} ns/call");
}

fn main() {
    const N: usize = 1024;

    // ---- Thelen 2003
    for (label, penn) in [("thelen", 0.0), ("thelen pennated", 0.3)] {
        let p = Thelen2003Params {
            pennation_angle_at_optimal: penn,
            ..Default::default()
        };
        let s = states(p.optimal_fiber_length, p.tendon_slack_length, penn, 10.0, N);
        report(
            &format!("{label}: calc_dynamics"),
            time(&s, |&(u, a, l, lmt, vmt)| {
                let o = thelen_2003::calc_dynamics(&p, u, a, l, lmt, vmt);
                o.activation_dot + o.fiber_length_dot + o.tendon_force
            }),
        );
        report(
            &format!("{label}: calc_derivatives"),
            time(&s, |&(u, a, l, lmt, vmt)| {
                let d = thelen_2003::calc_derivatives(&p, u, a, l, lmt, vmt);
                d.activation_dot + d.fiber_length_dot + d.tendon_force
            }),
        );
        let t = thelen_2003::Thelen2003::new(p).unwrap();
        report(
            &format!("{label}: Thelen2003::calc_dynamics"),
            time(&s, |&(u, a, l, lmt, vmt)| {
                let o = t.calc_dynamics(u, a, l, lmt, vmt);
                o.activation_dot + o.fiber_length_dot + o.tendon_force
            }),
        );
        report(
            &format!("{label}: Thelen2003::calc_derivatives"),
            time(&s, |&(u, a, l, lmt, vmt)| {
                let d = t.calc_derivatives(u, a, l, lmt, vmt);
                d.activation_dot + d.fiber_length_dot + d.tendon_force
            }),
        );
        report(
            &format!("{label}: equilibrium_fiber_length"),
            time(&s[..256], |&(_, a, _, lmt, vmt)| {
                thelen_2003::equilibrium_fiber_length(&p, a, lmt, vmt).unwrap_or(0.0)
            }),
        );
    }

    // ---- Millard 2012
    for (label, damping, rigid) in [
        ("millard damped", 0.1, false),
        ("millard undamped", 0.0, false),
        ("millard rigid", 0.1, true),
    ] {
        for penn in [0.0, 0.3] {
            let label = if penn > 0.0 {
                format!("{label} pennated")
            } else {
                label.to_owned()
            };
            let m = Millard2012::new(Millard2012Params {
                fiber_damping: damping,
                ignore_tendon_compliance: rigid,
                pennation_angle_at_optimal: penn,
                ..Default::default()
            })
            .unwrap();
            let p = *m.params();
            let s = states(p.optimal_fiber_length, p.tendon_slack_length, penn, 10.0, N);
            report(
                &format!("{label}: calc_dynamics"),
                time(&s, |&(u, a, l, lmt, vmt)| {
                    let o = m.calc_dynamics(u, a, l, lmt, vmt);
                    o.activation_dot + o.fiber_length_dot + o.tendon_force
                }),
            );
            report(
                &format!("{label}: calc_derivatives"),
                time(&s, |&(u, a, l, lmt, vmt)| {
                    let d = m.calc_derivatives(u, a, l, lmt, vmt);
                    d.activation_dot + d.fiber_length_dot + d.tendon_force
                }),
            );
            report(
                &format!("{label}: equilibrium_fiber_length"),
                time(&s[..256], |&(_, a, _, lmt, vmt)| {
                    m.equilibrium_fiber_length(a, lmt, vmt).unwrap_or(0.0)
                }),
            );
        }
    }

    // ---- curve evaluation
    let m = Millard2012::new(Millard2012Params::default()).unwrap();
    let mut r = Rng(7);
    let xs: Vec<f64> = (0..N).map(|_| r.range(0.5, 1.6)).collect();
    let fal = m.active_force_length_curve();
    report("curve fal: value", time(&xs, |&x| fal.value(x)));
    report(
        "curve fal: value_and_derivative",
        time(&xs, |&x| {
            let (v, d) = fal.value_and_derivative(x);
            v + d
        }),
    );
    report(
        "curve fal: eval",
        time(&xs, |&x| {
            let c = fal.eval(x);
            c.value + c.first_derivative + c.second_derivative
        }),
    );
}
