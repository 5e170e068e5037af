//! Shared loaders for the OpenSim reference data (tests/data/*.csv).
#![allow(dead_code)]

use std::collections::HashMap;

use musco_wrap::*;

pub struct Muscle {
    pub name: String,
    pub points: Vec<(String, Vec3)>,
    /// (frame, spec, pose of the wrap object in its frame)
    pub wraps: Vec<(String, PathWrapSpec, Pose)>,
}

pub fn num(s: &str) -> f64 {
    s.parse::<f64>().unwrap_or_else(|_| panic!("bad number {s:?}"))
}

pub fn pose_from(cols: &[&str]) -> Pose {
    let v: Vec<f64> = cols.iter().map(|c| num(c)).collect();
    Pose {
        rotation: [[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]],
        origin: [v[9], v[10], v[11]],
    }
}

pub fn read(name: &str) -> String {
    let p = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

pub fn load_model(tag: &str) -> Vec<Muscle> {
    let mut muscles: Vec<Muscle> = Vec::new();
    let mut objects: HashMap<String, usize> = HashMap::new();
    for line in read(&format!("{tag}_model.csv")).lines() {
        let c: Vec<&str> = line.split(',').collect();
        match c[0] {
            "muscle" => muscles.push(Muscle { name: c[1].into(), points: vec![], wraps: vec![] }),
            "point" => {
                let m = muscles.last_mut().unwrap();
                m.points.push((c[3].into(), [num(c[4]), num(c[5]), num(c[6])]));
            }
            "wrap" => {
                let m = muscles.last_mut().unwrap();
                let d = [num(c[6]), num(c[7]), num(c[8])];
                let geometry = match c[5] {
                    "cylinder" => WrapGeometry::Cylinder { radius: d[0], length: d[1] },
                    "sphere" => WrapGeometry::Sphere { radius: d[0] },
                    "ellipsoid" => WrapGeometry::Ellipsoid { dimensions: d },
                    t => panic!("type {t}"),
                };
                let n = objects.len();
                let object_id = *objects.entry(c[3].to_string()).or_insert(n);
                let spec = PathWrapSpec {
                    surface: WrapSurface {
                        geometry,
                        quadrant: Quadrant::parse(c[9]).unwrap(),
                        active: c[13] == "1",
                    },
                    object_id,
                    body: 1000 + object_id, // replaced by the frame's index below
                    method: WrapMethod::parse(c[10]).unwrap(),
                    range: [c[11].parse().unwrap(), c[12].parse().unwrap()],
                };
                m.wraps.push((c[4].into(), spec, pose_from(&c[14..26])));
            }
            t => panic!("row {t}"),
        }
    }
    muscles
}


/// Inputs of `compute_path` for muscle `m` given the frames' poses.
pub fn inputs(
    m: &Muscle,
    frames: &HashMap<String, Pose>,
    frame_ids: &HashMap<String, usize>,
) -> (Vec<PathPointInput>, Vec<PathWrapSpec>, Vec<Pose>) {
    let pts = m
        .points
        .iter()
        .enumerate()
        .map(|(i, (fr, loc))| PathPointInput { position: frames[fr].to_ground(*loc), body: frame_ids[fr], set_index: i })
        .collect();
    let specs = m.wraps.iter().map(|(fr, s, _)| PathWrapSpec { body: frame_ids[fr], ..*s }).collect();
    let poses = m.wraps.iter().map(|(fr, _, x)| frames[fr].compose(x)).collect();
    (pts, specs, poses)
}

/// Path code as written by the generator ("0|w1a|w1b|1").
pub fn code(out: &WrappedPath) -> String {
    out.points
        .iter()
        .map(|p| match p.kind {
            PointKind::Path(i) => i.to_string(),
            PointKind::Tangent { wrap, second } => format!("w{wrap}{}", if second { "b" } else { "a" }),
        })
        .collect::<Vec<_>>()
        .join("|")
}
