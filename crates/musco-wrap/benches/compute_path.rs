//! Replays the arm26 reference poses (`tests/data/arm26_states.csv`, 25×25
//! grid, all 6 muscles, OpenSim's order, one persistent `WrapCache` per
//! path) through `compute_path` and prints the time per path evaluation.
//!
//! `cargo bench -p musco-wrap` (plain std timing, no harness). Optional
//! arguments: a data-set tag (`arm26` default, `rajagopal`, `synthetic`)
//! and a path name to time alone.

use std::collections::HashMap;
use std::hint::black_box;
use std::time::Instant;

use musco_wrap::*;

#[path = "../tests/common/mod.rs"]
mod common;
use common::*;

struct Eval {
    muscle: usize,
    pts: Vec<PathPointInput>,
    specs: Vec<PathWrapSpec>,
    poses: Vec<Pose>,
}

fn load(tag: &str) -> (Vec<Muscle>, Vec<Eval>) {
    let muscles = load_model(tag);
    let by_name: HashMap<String, usize> = muscles.iter().enumerate().map(|(i, m)| (m.name.clone(), i)).collect();
    let mut frames: HashMap<String, Pose> = HashMap::new();
    let mut frame_ids: HashMap<String, usize> = HashMap::new();
    frame_ids.insert("ground".into(), 0);
    frames.insert("ground".into(), Pose::IDENTITY);
    let mut evals = Vec::new();
    for line in read(&format!("{tag}_states.csv")).lines() {
        let c: Vec<&str> = line.split(',').collect();
        match c[0] {
            "frame" => {
                frames.insert(c[2].into(), pose_from(&c[3..15]));
                let n = frame_ids.len();
                frame_ids.entry(c[2].into()).or_insert(n);
            }
            "path" => {
                let k = by_name[c[2]];
                let (pts, specs, poses) = inputs(&muscles[k], &frames, &frame_ids);
                evals.push(Eval { muscle: k, pts, specs, poses });
            }
            _ => {}
        }
    }
    (muscles, evals)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let tag = args.first().cloned().unwrap_or_else(|| "arm26".into());
    let only = args.get(1).cloned();
    let (muscles, evals) = load(&tag);
    let nm = muscles.len();
    let mut out = WrappedPath::with_capacity(32, 4);
    let rounds = if tag == "arm26" { 30 } else { 10 };
    println!("{tag}: {} path evaluations, best of {rounds} rounds", evals.len());
    // Each path has its own WrapCache, so each path's evaluations are replayed
    // in OpenSim's order on their own (timed as one batch: no per-call
    // timer overhead).
    let mut per_pose = 0.0;
    let mut checksum = 0.0;
    for (k, m) in muscles.iter().enumerate() {
        if only.as_ref().is_some_and(|o| *o != m.name) {
            continue;
        }
        let mine: Vec<&Eval> = evals.iter().filter(|e| e.muscle == k).collect();
        let mut best = f64::INFINITY;
        for _ in 0..rounds {
            let mut cache = WrapCache::new(m.wraps.len());
            let t = Instant::now();
            for e in &mine {
                let len = compute_path(black_box(&e.pts), e.pts.len(), &e.specs, &e.poses, &mut cache, &mut out);
                checksum += black_box(len);
            }
            best = best.min(t.elapsed().as_secs_f64());
        }
        let ns = best * 1e9 / mine.len() as f64;
        per_pose += ns;
        println!("  {:<12} {:>9.1} ns / evaluation ({} evaluations, {} wraps)", m.name, ns, mine.len(), m.wraps.len());
    }
    println!("  all {nm} paths of one pose: {per_pose:.1} ns; mean {:.1} ns / path evaluation", per_pose / nm as f64);
    println!("  (checksum {checksum:.6})");
}
