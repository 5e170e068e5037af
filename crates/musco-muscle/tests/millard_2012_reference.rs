//! Millard2012EquilibriumMuscle against reference values computed by OpenSim
//! 4.6 (`tests/data/gen_millard_reference.py`).
//!
//! Errors are measured as `|rust − opensim| / max(|opensim|, scale)`, with
//! `scale` the natural unit of the quantity (1 for normalized curves and
//! multipliers, Fiso for forces, optimal fibre length for lengths, ...), so
//! they are relative errors except near zero.

use musco_muscle::millard_2012::curves::{
    ActiveForceLengthCurveParams, FiberForceLengthCurveParams, ForceVelocityCurveParams,
    TendonForceLengthCurveParams,
};
use musco_muscle::millard_2012::{DynamicsStatus, Millard2012, Millard2012Params};
use std::collections::HashMap;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/");

struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn load(name: &str) -> Table {
        let text = std::fs::read_to_string(format!("{DATA}{name}"))
            .unwrap_or_else(|e| panic!("reading {name}: {e}"));
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_owned)
            .collect();
        let rows = lines
            .filter(|l| !l.is_empty())
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect();
        Table { header, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

fn opt(s: &str) -> Option<f64> {
    if s.is_empty() {
        None
    } else {
        Some(num(s))
    }
}

fn load_params() -> HashMap<String, Millard2012Params> {
    let t = Table::load("millard_params.csv");
    let mut out = HashMap::new();
    for r in &t.rows {
        let g = |n: &str| r[t.col(n)].as_str();
        let f = |n: &str| num(g(n));
        let b = |n: &str| g(n) == "1";
        let p = Millard2012Params {
            max_isometric_force: f("max_isometric_force"),
            optimal_fiber_length: f("optimal_fiber_length"),
            tendon_slack_length: f("tendon_slack_length"),
            pennation_angle_at_optimal: f("pennation_angle_at_optimal"),
            max_contraction_velocity: f("max_contraction_velocity"),
            ignore_tendon_compliance: b("ignore_tendon_compliance"),
            ignore_activation_dynamics: b("ignore_activation_dynamics"),
            fiber_damping: f("fiber_damping"),
            default_activation: f("default_activation"),
            default_fiber_length: f("default_fiber_length"),
            activation_time_constant: f("activation_time_constant"),
            deactivation_time_constant: f("deactivation_time_constant"),
            minimum_activation: f("minimum_activation"),
            maximum_pennation_angle: f("maximum_pennation_angle"),
            min_control: f("min_control"),
            max_control: f("max_control"),
            active_force_length_curve: ActiveForceLengthCurveParams {
                min_norm_active_fiber_length: f("fal.min_norm_active_fiber_length"),
                transition_norm_fiber_length: f("fal.transition_norm_fiber_length"),
                max_norm_active_fiber_length: f("fal.max_norm_active_fiber_length"),
                shallow_ascending_slope: f("fal.shallow_ascending_slope"),
                minimum_value: f("fal.minimum_value"),
            },
            force_velocity_curve: ForceVelocityCurveParams {
                concentric_slope_at_vmax: f("fv.concentric_slope_at_vmax"),
                concentric_slope_near_vmax: f("fv.concentric_slope_near_vmax"),
                isometric_slope: f("fv.isometric_slope"),
                eccentric_slope_at_vmax: f("fv.eccentric_slope_at_vmax"),
                eccentric_slope_near_vmax: f("fv.eccentric_slope_near_vmax"),
                max_eccentric_velocity_force_multiplier: f(
                    "fv.max_eccentric_velocity_force_multiplier",
                ),
                concentric_curviness: f("fv.concentric_curviness"),
                eccentric_curviness: f("fv.eccentric_curviness"),
            },
            fiber_force_length_curve: FiberForceLengthCurveParams {
                strain_at_zero_force: f("fpe.strain_at_zero_force"),
                strain_at_one_norm_force: f("fpe.strain_at_one_norm_force"),
                stiffness_at_low_force: opt(g("fpe.stiffness_at_low_force")),
                stiffness_at_one_norm_force: opt(g("fpe.stiffness_at_one_norm_force")),
                curviness: opt(g("fpe.curviness")),
            },
            tendon_force_length_curve: TendonForceLengthCurveParams {
                strain_at_one_norm_force: f("fse.strain_at_one_norm_force"),
                stiffness_at_one_norm_force: opt(g("fse.stiffness_at_one_norm_force")),
                norm_force_at_toe_end: opt(g("fse.norm_force_at_toe_end")),
                curviness: opt(g("fse.curviness")),
            },
        };
        out.insert(g("case").to_owned(), p);
    }
    out
}

fn load_models() -> HashMap<String, Millard2012> {
    load_params()
        .into_iter()
        .map(|(k, p)| {
            let m = Millard2012::new(p).unwrap_or_else(|e| panic!("{k}: {e}"));
            (k, m)
        })
        .collect()
}

/// Scaled error; equal infinities (and both-NaN) count as 0.
fn err(r: f64, o: f64, scale: f64) -> f64 {
    if r == o || (r.is_nan() && o.is_nan()) {
        return 0.0;
    }
    (r - o).abs() / o.abs().max(scale)
}

#[derive(Default)]
struct MaxErr {
    worst: HashMap<String, (f64, String)>,
}

impl MaxErr {
    fn add(&mut self, key: &str, e: f64, ctx: impl FnOnce() -> String) {
        let entry = self
            .worst
            .entry(key.to_owned())
            .or_insert((0.0, String::new()));
        if e > entry.0 || e.is_nan() {
            *entry = (e, ctx());
        }
    }
    fn report_and_check(&self, title: &str, tol: f64) {
        self.report_and_check_with(title, |_| tol)
    }
    fn report_and_check_with(&self, title: &str, tol_of: impl Fn(&str) -> f64) {
        let mut keys: Vec<_> = self.worst.keys().collect();
        keys.sort();
        println!("{title}: max scaled error per quantity");
        let mut failures = vec![];
        for k in keys {
            let (e, ctx) = &self.worst[k];
            println!("  {k:32} {e:.3e}   {ctx}");
            let tol = tol_of(k);
            if e.is_nan() || *e > tol {
                failures.push(format!("{k}: {e:e} > {tol:e} at {ctx}"));
            }
        }
        assert!(
            failures.is_empty(),
            "{title}: errors above tolerance:\n{}",
            failures.join("\n")
        );
    }
}

#[test]
fn curves_match_opensim() {
    let models = load_models();
    let sets = Table::load("millard_curve_sets.csv");
    let mut curve_cases: HashMap<String, (String, Vec<String>)> = HashMap::new();
    for r in &sets.rows {
        curve_cases.insert(
            r[0].clone(),
            (r[1].clone(), r[2].split(';').map(str::to_owned).collect()),
        );
    }
    let t = Table::load("millard_curves.csv");
    let mut me = MaxErr::default();
    let mut n = 0;
    for r in &t.rows {
        let (curve, cases) = &curve_cases[&r[0]];
        let (x, v, d1, d2) = (num(&r[1]), num(&r[2]), num(&r[3]), num(&r[4]));
        for case in cases {
            let m = &models[case];
            let c = match curve.as_str() {
                "fal" => m.active_force_length_curve(),
                "fv" => m.force_velocity_curve(),
                "fv_inv" => m.force_velocity_inverse_curve(),
                "fpe" => m.fiber_force_length_curve(),
                "fse" => m.tendon_force_length_curve(),
                other => panic!("unknown curve {other}"),
            };
            let p = c.eval(x);
            let ctx = || format!("{case} {curve} x={x}");
            me.add(&format!("{curve} value"), err(p.value, v, 1.0), ctx);
            me.add(
                &format!("{curve} d1"),
                err(p.first_derivative, d1, 1.0),
                ctx,
            );
            me.add(
                &format!("{curve} d2"),
                err(p.second_derivative, d2, 1.0),
                ctx,
            );
            // The specialised evaluators agree with eval().
            assert_eq!(c.value(x), p.value);
            assert_eq!(c.value_and_derivative(x), (p.value, p.first_derivative));
            n += 1;
        }
    }
    println!("{n} curve points compared");
    // Second derivatives within ~1e-9 of a segment end, where d2 is a small
    // difference of large terms, differ by up to ~5e-9 (absolute): there
    // OpenSim's expanded-polynomial evaluation of x''(u), y''(u) carries
    // ~1e-13 absolute rounding, amplified by 1/x'(u)^3. At tendon x =
    // 1.037121211121212 (tug_right) a 50-digit evaluation gives
    // 1.5511619e-4; musco 1.5511617e-4, OpenSim 1.5511383e-4.
    me.report_and_check_with("curves", |k| if k.ends_with("d2") { 1e-8 } else { 1e-10 });
}

#[test]
fn dynamics_match_opensim() {
    let models = load_models();
    let t = Table::load("millard_dynamics.csv");
    let mut me = MaxErr::default();
    let mut coverage: HashMap<&str, usize> = HashMap::new();
    let mut n = 0;
    for r in &t.rows {
        let g = |c: &str| r[t.col(c)].as_str();
        let case = g("case");
        let m = &models[case];
        let p = m.params();
        let (u, a, lce) = (
            num(g("excitation")),
            num(g("activation_in")),
            num(g("fiber_length_in")),
        );
        let (lmt, vmt) = (num(g("mtu_length")), num(g("mtu_speed")));
        let out = m.calc_dynamics(u, a, lce, lmt, vmt);
        let ctx = || format!("{case} u={u} a={a} lce={lce} lmt={lmt} vmt={vmt}");
        if g("ok") != "1" {
            assert_ne!(out.status, DynamicsStatus::Ok, "OpenSim threw: {}", ctx());
            continue;
        }
        assert_eq!(out.status, DynamicsStatus::Ok, "{}", ctx());
        n += 1;
        let branch = if p.ignore_tendon_compliance {
            if out.tendon_length < p.tendon_slack_length {
                "rigid, slack tendon"
            } else {
                "rigid"
            }
        } else if m.uses_fiber_damping() {
            "elastic, damped"
        } else {
            "elastic, undamped"
        };
        *coverage.entry(branch).or_insert(0) += 1;
        if out.fiber_state_clamped {
            *coverage.entry("fiber state clamped").or_insert(0) += 1;
        }
        if p.ignore_activation_dynamics {
            *coverage
                .entry("activation = clamped excitation")
                .or_insert(0) += 1;
        }
        if !(0.0..=1.0).contains(&u) || u < p.min_control {
            *coverage
                .entry("excitation outside [min_control, 1]")
                .or_insert(0) += 1;
        }
        let fiso = p.max_isometric_force;
        let ofl = p.optimal_fiber_length;
        let vel = ofl * p.max_contraction_velocity;
        let checks: [(&str, f64, f64); 23] = [
            ("activation", out.activation, 1.0),
            ("activation_dot", out.activation_dot, 1.0),
            ("fiber_length", out.fiber_length, ofl),
            ("fiber_length_dot", out.fiber_length_dot, vel),
            ("fiber_velocity", out.fiber_velocity, vel),
            (
                "normalized_fiber_velocity",
                out.normalized_fiber_velocity,
                1.0,
            ),
            (
                "fiber_velocity_along_tendon",
                out.fiber_velocity_along_tendon,
                vel,
            ),
            ("pennation_angle", out.pennation_angle, 1.0),
            (
                "pennation_angular_velocity",
                out.pennation_angular_velocity,
                vel / ofl,
            ),
            ("tendon_length", out.tendon_length, ofl),
            ("tendon_velocity", out.tendon_velocity, vel),
            (
                "active_force_length_multiplier",
                out.active_force_length_multiplier,
                1.0,
            ),
            (
                "passive_force_multiplier",
                out.passive_force_multiplier,
                1.0,
            ),
            (
                "force_velocity_multiplier",
                out.force_velocity_multiplier,
                1.0,
            ),
            ("tendon_force", out.tendon_force, fiso),
            ("fiber_force", out.fiber_force, fiso),
            (
                "fiber_force_along_tendon",
                out.fiber_force_along_tendon,
                fiso,
            ),
            ("active_fiber_force", out.active_fiber_force, fiso),
            (
                "passive_fiber_elastic_force",
                out.passive_fiber_elastic_force,
                fiso,
            ),
            (
                "passive_fiber_damping_force",
                out.passive_fiber_damping_force,
                fiso,
            ),
            ("fiber_stiffness", out.fiber_stiffness, fiso / ofl),
            (
                "fiber_stiffness_along_tendon",
                out.fiber_stiffness_along_tendon,
                fiso / ofl,
            ),
            ("tendon_stiffness", out.tendon_stiffness, fiso / ofl),
        ];
        for (name, value, scale) in checks {
            let s = g(name);
            if s.is_empty() {
                // No such state in OpenSim: musco reports 0.
                assert_eq!(value, 0.0, "{name} {}", ctx());
                continue;
            }
            me.add(name, err(value, num(s), scale), ctx);
        }
    }
    println!("{n} dynamics points compared; coverage: {coverage:?}");
    for branch in [
        "rigid",
        "rigid, slack tendon",
        "elastic, damped",
        "elastic, undamped",
        "fiber state clamped",
        "activation = clamped excitation",
        "excitation outside [min_control, 1]",
    ] {
        assert!(
            coverage.get(branch).copied().unwrap_or(0) > 0,
            "no reference point for {branch}"
        );
    }
    me.report_and_check("dynamics", 1e-10);
}

#[test]
fn equilibrium_matches_opensim() {
    let models = load_models();
    let t = Table::load("millard_equilibrium.csv");
    let mut me = MaxErr::default();
    let mut statuses: HashMap<String, usize> = HashMap::new();
    let mut n = 0;
    for r in &t.rows {
        let case = r[0].as_str();
        let m = &models[case];
        let (a, lmt, vmt) = (num(&r[1]), num(&r[2]), num(&r[3]));
        let res = m.equilibrium_fiber_length(a, lmt, vmt);
        if let Ok(sol) = m.equilibrium(a, lmt, vmt) {
            *statuses.entry(format!("{:?}", sol.status)).or_insert(0) += 1;
        }
        let ctx = || format!("{case} a={a} lmt={lmt} vmt={vmt}");
        match r[4].as_str() {
            "ok" => {
                let lce = res.unwrap_or_else(|e| panic!("{}: {e}", ctx()));
                me.add(
                    "fiber_length",
                    err(lce, num(&r[5]), m.params().optimal_fiber_length),
                    ctx,
                );
                // Speed has no effect (static solution).
                assert_eq!(m.equilibrium_fiber_length(a, lmt, 0.0).unwrap(), lce);
                n += 1;
            }
            "equilibrium_error" => assert!(res.is_err(), "OpenSim failed: {}", ctx()),
            other => println!("skipping {other} row {}", ctx()),
        }
    }
    println!("{n} equilibrium points compared; statuses: {statuses:?}");
    assert!(statuses.contains_key("FiberAtLowerBound"));
    me.report_and_check("equilibrium", 1e-10);
}

#[test]
fn calc_derivatives_is_calc_dynamics_bit_for_bit() {
    let models = load_models();
    let t = Table::load("millard_dynamics.csv");
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    let mut n = 0;
    let mut check = |m: &Millard2012, u: f64, a: f64, lce: f64, lmt: f64, vmt: f64| {
        let full = m.calc_dynamics(u, a, lce, lmt, vmt);
        let lean = m.calc_derivatives(u, a, lce, lmt, vmt);
        let ctx = || format!("u={u} a={a} lce={lce} lmt={lmt} vmt={vmt}");
        assert_eq!(lean.status, full.status, "{}", ctx());
        assert!(same(lean.activation_dot, full.activation_dot), "{}", ctx());
        assert!(
            same(lean.fiber_length_dot, full.fiber_length_dot),
            "{}",
            ctx()
        );
        assert!(same(lean.tendon_force, full.tendon_force), "{}", ctx());
        assert!(same(lean.fiber_velocity, full.fiber_velocity), "{}", ctx());
        n += 1;
    };
    for r in &t.rows {
        let g = |c: &str| num(&r[t.col(c)]);
        check(
            &models[r[t.col("case")].as_str()],
            g("excitation"),
            g("activation_in"),
            g("fiber_length_in"),
            g("mtu_length"),
            g("mtu_speed"),
        );
    }
    // A spread of states per model, including clamped and slack ones.
    let mut names: Vec<&String> = models.keys().collect();
    names.sort();
    for name in names {
        let m = &models[name];
        let p = m.params();
        let (ofl, tsl) = (p.optimal_fiber_length, p.tendon_slack_length);
        let vmax = ofl * p.max_contraction_velocity;
        for i in 0..400 {
            let s = |k: u32| ((i as f64 + 0.5) * (0.618_033_988_749_895 * k as f64)).fract();
            let lce = ofl * (0.2 + 1.8 * s(1));
            let lmt = lce * (0.7 + 0.3 * s(2)) + tsl * (0.97 + 0.1 * s(3));
            check(
                m,
                1.2 * s(4) - 0.1,
                1.2 * s(5) - 0.1,
                lce,
                lmt,
                vmax * (2.0 * s(6) - 1.0),
            );
        }
    }
    assert!(n > 8000, "{n}");
}
