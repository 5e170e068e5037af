//! Compares `compute_path` with OpenSim 4.6 on the data written by
//! `tests/data/gen_wrap_reference.py` (arm26 grid, Rajagopal2016 random
//! poses, synthetic sphere/ellipsoid/cylinder cases).
//!
//! Every evaluation is replayed in OpenSim's order with one persistent
//! `WrapCache` per path, as OpenSim keeps its previous-wrap history in the
//! model.

use std::collections::HashMap;

use musco_wrap::*;

mod common;
use common::*;

#[derive(Default)]
struct Stats {
    cases: usize,
    same_outcome: usize,
    wrapped_cases: usize,
    max_len_err: f64,
    max_len_err_at: String,
    max_tangent_err: f64,
    both_nan: usize,
    mismatched: Vec<String>,
    over_1e9: Vec<String>,
}

fn run(tag: &str, fresh_cache: bool) -> Stats {
    let muscles = load_model(tag);
    let mut caches: Vec<WrapCache> = muscles.iter().map(|m| WrapCache::new(m.wraps.len())).collect();
    let mut frames: HashMap<String, Pose> = HashMap::new();
    let mut frame_ids: HashMap<String, usize> = HashMap::new();
    frame_ids.insert("ground".into(), 0);
    frames.insert("ground".into(), Pose::IDENTITY);
    let mut out = WrappedPath::with_capacity(16, 4);
    let mut st = Stats::default();
    let by_name: HashMap<String, usize> = muscles.iter().enumerate().map(|(i, m)| (m.name.clone(), i)).collect();

    for line in read(&format!("{tag}_states.csv")).lines() {
        let c: Vec<&str> = line.split(',').collect();
        match c[0] {
            "state" => {}
            "frame" => {
                frames.insert(c[2].into(), pose_from(&c[3..15]));
                let n = frame_ids.len();
                frame_ids.entry(c[2].into()).or_insert(n);
            }
            "path" => {
                let k = by_name[c[2]];
                let m = &muscles[k];
                let osim_len = num(c[3]);
                let code = c[4];
                let (pts, specs, poses) = inputs(m, &frames, &frame_ids);
                if fresh_cache {
                    caches[k].reset();
                }
                let len = compute_path(&pts, pts.len(), &specs, &poses, &mut caches[k], &mut out);

                if std::env::var("WRAP_DEBUG").ok().as_deref() == Some(&format!("{tag},{},{}", c[1], m.name)) {
                    for p in &out.points {
                        println!("DEBUG {:?} {:?}", p.kind, p.position);
                    }
                    for w in &out.wraps {
                        println!("DEBUG wrap {w:?}");
                    }
                    println!("DEBUG passes {} len {len} osim {osim_len} osim pts {:?}", out.passes, &c[5..]);
                }
                let mine = common::code(&out);
                st.cases += 1;
                let both_nan = len.is_nan() && osim_len.is_nan();
                let err = if both_nan { 0.0 } else { (len - osim_len).abs() };
                let at = format!("{tag} state {} {} code {code} len {osim_len} mine {len} err {err:.3e}", c[1], m.name);
                if mine != code {
                    st.mismatched.push(format!("{at} (mine {mine})"));
                    continue;
                }
                st.same_outcome += 1;
                if both_nan {
                    st.both_nan += 1;
                }
                if code.contains('w') {
                    st.wrapped_cases += 1;
                }
                if err > st.max_len_err {
                    st.max_len_err = err;
                    st.max_len_err_at = at.clone();
                }
                if err > 1e-9 || err.is_nan() {
                    st.over_1e9.push(at.clone());
                }
                // tangent points (12 significant digits in the file)
                let tp: Vec<f64> = c[5..].iter().map(|x| num(x)).collect();
                let mut j = 0;
                for p in &out.points {
                    if let PointKind::Tangent { .. } = p.kind {
                        for a in 0..3 {
                            let e = (p.position[a] - tp[j + a]).abs();
                            if e > st.max_tangent_err {
                                st.max_tangent_err = e;
                            }
                        }
                        j += 3;
                    }
                }
            }
            t => panic!("row {t}"),
        }
    }
    st
}

fn report(tag: &str, st: &Stats) {
    println!(
        "[{tag}] cases {} same-outcome {} (wrapped {}, both NaN {}) mismatched {} | max |Δlength| {:.3e} m | max |Δtangent pt| {:.3e} m",
        st.cases,
        st.same_outcome,
        st.wrapped_cases,
        st.both_nan,
        st.mismatched.len(),
        st.max_len_err,
        st.max_tangent_err
    );
    println!("[{tag}] worst: {}", st.max_len_err_at);
    for m in st.mismatched.iter().take(20) {
        println!("[{tag}] outcome differs: {m}");
    }
    let mut per: HashMap<String, usize> = HashMap::new();
    for m in &st.over_1e9 {
        *per.entry(m.split(' ').nth(3).unwrap().to_string()).or_default() += 1;
    }
    println!("[{tag}] > 1e-9 per path: {per:?}");
    for m in st.over_1e9.iter().take(20) {
        println!("[{tag}] > 1e-9: {m}");
    }
}

#[test]
fn arm26_matches_opensim() {
    let st = run("arm26", false);
    report("arm26", &st);
    assert_eq!(st.cases, 625 * 6);
    assert!(st.mismatched.is_empty());
    assert!(st.over_1e9.is_empty());
}

#[test]
fn rajagopal_matches_opensim() {
    let st = run("rajagopal", false);
    report("rajagopal", &st);
    assert!(st.mismatched.is_empty());
    assert!(st.over_1e9.is_empty());
}

#[test]
fn synthetic_matches_opensim() {
    let st = run("synthetic", false);
    report("synthetic", &st);
    assert!(st.mismatched.is_empty());
    assert!(st.over_1e9.is_empty());
}

/// Without the history (a fresh cache for every evaluation) the results are
/// unchanged on these data: the previous-wrap fallback never triggers.
#[test]
fn history_does_not_matter_on_reference_data() {
    for tag in ["arm26", "rajagopal", "synthetic"] {
        let st = run(tag, true);
        report(&format!("{tag}/fresh-cache"), &st);
        assert!(st.mismatched.is_empty());
        assert!(st.over_1e9.is_empty());
    }
}
