//! Integrator statistics of the arm26 benchmark case.
use musco_dynamics::{ControlTable, Plant, RkMersonSettings};
use musco_model::Model;
use std::sync::Arc;

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| "models/Arm26/arm26.osim".into());
    let acc: f64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(1e-6);
    let model = Arc::new(Model::from_osim_file(&path).unwrap());
    let ctrl: Vec<f64> = model.actuators.iter().map(|a| if model.actuator_name(*a).starts_with("TRI") { 0.1 } else { 1.0 }).collect();
    let mut p = Plant::new(model.clone(), RkMersonSettings { accuracy: acc, ..Default::default() }, ControlTable::constant(&ctrl)).unwrap();
    p.equilibrate().unwrap();
    let t0 = std::time::Instant::now();
    for k in 1..=100 {
        p.advance_to(k as f64 * 0.01).unwrap();
    }
    let el = t0.elapsed();
    println!("{:?} evals {} steps {:?} time {:?} per eval {:?}", p.data.q, p.data.n_evaluations, p.integrator.stats, el, el / p.data.n_evaluations as u32);
}
