//! Integrator statistics of a forward simulation (default: the arm26 benchmark case).
//! Usage: arm26_stats [MODEL] [ACCURACY] [CONSTANT_CONTROL] [T_END]
use musco_dynamics::{ControlTable, Plant, RkMersonSettings};
use musco_model::Model;
use std::sync::Arc;

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| "models/Arm26/arm26.osim".into());
    let acc: f64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(1e-6);
    let model = Arc::new(Model::from_osim_file(&path).unwrap());
    let constant: Option<f64> = std::env::args().nth(3).map(|s| s.parse().unwrap());
    let t_end: f64 = std::env::args().nth(4).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let ctrl: Vec<f64> = model
        .actuators
        .iter()
        .map(|a| constant.unwrap_or(if model.actuator_name(*a).starts_with("TRI") { 0.1 } else { 1.0 }))
        .collect();
    let mut p = Plant::new(model.clone(), RkMersonSettings { accuracy: acc, ..Default::default() }, ControlTable::constant(&ctrl)).unwrap();
    p.equilibrate().unwrap();
    let t0 = std::time::Instant::now();
    let n = (t_end / 0.01).round() as usize;
    for k in 1..=n {
        p.advance_to(k as f64 * 0.01).unwrap();
    }
    let el = t0.elapsed();
    println!("{:?} evals {} steps {:?} time {:?} per eval {:?}", p.data.q, p.data.n_evaluations, p.integrator.stats, el, el / p.data.n_evaluations as u32);
}
