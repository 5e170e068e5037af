//! Velocity-level comparison with OpenSim 4.6 (tests/data/*_dyn.csv):
//! `lengthening_speed` vs `GeometryPath::getLengtheningSpeed`, and the
//! moment arms implied by `point_forces` (Σ F_i·J_i e_q with tension 1) vs
//! `GeometryPath::computeMomentArm` (which applies `addInEquivalentForces`,
//! i.e. `produceForces`, and multiplies by Jᵀ).

use std::collections::HashMap;

use musco_wrap::*;

mod common;
use common::*;

type Spatial = ([f64; 3], [f64; 3]);

fn point_velocity(frame: &Pose, vel: &Spatial, p: Vec3) -> Vec3 {
    let (w, v) = vel;
    let r = [p[0] - frame.origin[0], p[1] - frame.origin[1], p[2] - frame.origin[2]];
    [
        v[0] + w[1] * r[2] - w[2] * r[1],
        v[1] + w[2] * r[0] - w[0] * r[2],
        v[2] + w[0] * r[1] - w[1] * r[0],
    ]
}

fn spatial(c: &[&str]) -> Spatial {
    ([num(c[0]), num(c[1]), num(c[2])], [num(c[3]), num(c[4]), num(c[5])])
}

struct Block<'a> {
    frames: HashMap<String, Pose>,
    vel: HashMap<String, Spatial>,
    jac: HashMap<(String, String), Spatial>,
    dyn_rows: Vec<Vec<&'a str>>,
}

#[derive(Default, Debug)]
struct Errs {
    cases: usize,
    wrapped: usize,
    max_len: f64,
    max_speed: f64,
    max_ma: f64,
    ma_checked: usize,
    /// evaluations where OpenSim's cached tangent positions differ from the
    /// final tangent points (frozen in an earlier pass)
    frozen: usize,
}

fn run(tag: &str, jac_coords: &[&str]) -> Errs {
    let muscles = load_model(tag);
    let by_name: HashMap<String, usize> = muscles.iter().enumerate().map(|(i, m)| (m.name.clone(), i)).collect();
    let mut caches: Vec<WrapCache> = muscles.iter().map(|m| WrapCache::new(m.wraps.len())).collect();
    let text = read(&format!("{tag}_dyn.csv"));
    let mut blocks: Vec<Block> = Vec::new();
    for line in text.lines() {
        let c: Vec<&str> = line.split(',').collect();
        match c[0] {
            "state" => blocks.push(Block {
                frames: HashMap::from([("ground".to_string(), Pose::IDENTITY)]),
                vel: HashMap::from([("ground".to_string(), ([0.0; 3], [0.0; 3]))]),
                jac: HashMap::new(),
                dyn_rows: vec![],
            }),
            "frame" => {
                blocks.last_mut().unwrap().frames.insert(c[2].into(), pose_from(&c[3..15]));
            }
            "vel" => {
                blocks.last_mut().unwrap().vel.insert(c[2].into(), spatial(&c[3..9]));
            }
            "jac" => {
                blocks.last_mut().unwrap().jac.insert((c[2].into(), c[3].into()), spatial(&c[4..10]));
            }
            "dyn" => blocks.last_mut().unwrap().dyn_rows.push(c),
            t => panic!("row {t}"),
        }
    }

    let mut e = Errs::default();
    let mut out = WrappedPath::with_capacity(16, 4);
    let mut frame_ids: HashMap<String, usize> = HashMap::from([("ground".to_string(), 0)]);
    let mut dirs = vec![SegmentDirection { unit: [0.0; 3], length: 0.0, same_body: false }; 32];
    let mut forces = vec![[0.0; 3]; 32];
    for b in &blocks {
        let mut names: Vec<&String> = b.frames.keys().collect();
        names.sort();
        for n in names {
            let k = frame_ids.len();
            frame_ids.entry(n.clone()).or_insert(k);
        }
        let frame_of: HashMap<usize, String> = frame_ids.iter().map(|(k, v)| (*v, k.clone())).collect();
        for c in &b.dyn_rows {
            let k = by_name[c[2]];
            let m = &muscles[k];
            let (pts, specs, poses) = inputs(m, &b.frames, &frame_ids);
            let len = compute_path(&pts, pts.len(), &specs, &poses, &mut caches[k], &mut out);
            assert_eq!(code(&out), c[5], "{tag} state {} {}", c[1], m.name);
            e.cases += 1;
            if c[5].contains('w') {
                e.wrapped += 1;
            }
            e.max_len = e.max_len.max((len - num(c[3])).abs());
            if out.points.iter().any(|p| p.position != p.attachment) {
                e.frozen += 1;
            }

            // velocities of the points at their attachment locations
            let vel: Vec<Vec3> = out
                .points
                .iter()
                .map(|p| {
                    let fr = &frame_of[&p.body];
                    point_velocity(&b.frames[fr], &b.vel[fr], p.attachment)
                })
                .collect();
            let speed = lengthening_speed(&out.points, &vel);
            let err = (speed - num(c[4])).abs();
            assert!(err < 1e-9, "{tag} state {} {}: speed {speed} vs {} ", c[1], m.name, c[4]);
            e.max_speed = e.max_speed.max(err);

            let n = segment_directions(&out.points, &mut dirs);
            assert_eq!(n + 1, out.points.len());
            point_forces(&out.points, 1.0, &dirs, &mut forces);
            for (qi, q) in jac_coords.iter().enumerate() {
                let mut ma = 0.0;
                for (p, f) in out.points.iter().zip(&forces) {
                    let fr = &frame_of[&p.body];
                    let v = point_velocity(&b.frames[fr], &b.jac[&(q.to_string(), fr.clone())], p.attachment);
                    ma += f[0] * v[0] + f[1] * v[1] + f[2] * v[2];
                }
                let osim = num(c[6 + qi]);
                let err = (ma - osim).abs();
                assert!(err < 1e-9, "{tag} state {} {} {q}: moment arm {ma} vs {osim}", c[1], m.name);
                e.max_ma = e.max_ma.max(err);
                e.ma_checked += 1;
            }
        }
    }
    e
}

#[test]
fn arm26_speed_and_moment_arms_match_opensim() {
    let e = run("arm26", &["r_shoulder_elev", "r_elbow_flex"]);
    println!("[arm26 dyn] {e:?}");
    assert_eq!(e.cases, 40 * 6);
}

#[test]
fn rajagopal_speed_matches_opensim() {
    let e = run("rajagopal", &[]);
    println!("[rajagopal dyn] {e:?}");
    assert_eq!(e.cases, 30 * 21);
}
