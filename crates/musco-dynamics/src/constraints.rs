//! Holonomic constraints: coordinate couplers (q_d = s·f(q_i)), locked
//! coordinates (q = q_lock) and prescribed coordinates (q = f(t)).
//!
//! Accelerations: M·q̈ = τ − Gᵀλ with G·q̈ = b, solved through the Schur
//! complement (G·M⁻¹·Gᵀ)·λ = G·M⁻¹·τ − b. Drift is removed after each
//! step by least-squares projection of q and u onto the constraint
//! manifold, as Simbody's `projectQ`/`projectU` do with unit weights.
#![allow(non_snake_case)]

use crate::data::Data;
use crate::linalg::{cholesky, cholesky_solve};
use musco_model::Model;

/// Number of constraint rows of a model.
pub fn n_rows(model: &Model) -> usize {
    model.couplers.len() + model.coordinates.iter().filter(|c| c.locked || c.prescribed.is_some()).count()
}

/// Row i of G and its acceleration right-hand side b, and the position
/// error; calls `row(i, coord, coefficient)` for each nonzero.
fn for_each_row(model: &Model, data: &Data, mut row: impl FnMut(usize, &[(usize, f64)], f64, f64, f64)) {
    let mut i = 0;
    for c in &model.couplers {
        let x = data.q[c.independent];
        let f1 = c.scale * c.function.d1(x);
        let f2 = c.scale * c.function.d2(x);
        let perr = c.scale * c.function.value(x) - data.q[c.dependent];
        let ud = data.u[c.independent];
        // g = s f(q_i) − q_d;  ġ = s f′ u_i − u_d;  g̈ = G q̈ + s f″ u_i².
        row(i, &[(c.independent, f1), (c.dependent, -1.0)], -f2 * ud * ud, perr, f1 * ud - data.u[c.dependent]);
        i += 1;
    }
    for (ci, coord) in model.coordinates.iter().enumerate() {
        if let Some(f) = &coord.prescribed {
            let t = data.t;
            row(i, &[(ci, 1.0)], f.d2(t), data.q[ci] - f.value(t), data.u[ci] - f.d1(t));
            i += 1;
        } else if coord.locked {
            row(i, &[(ci, 1.0)], 0.0, data.q[ci] - data.locked_value[ci], data.u[ci]);
            i += 1;
        }
    }
}

/// Solves for q̈ given the factored mass matrix (`L`) and the right-hand
/// side τ − bias in `qdd`. Returns false if the constraints are singular.
pub fn solve_constrained(model: &Model, data: &mut Data) -> bool {
    let nq = model.nq();
    let nc = data.gb.len();
    data.L.solve(&mut data.qdd);
    if nc == 0 {
        return true;
    }
    fill_rows(model, data);
    // Y = M⁻¹ Gᵀ (column by column).
    for r in 0..nc {
        for k in 0..nq {
            data.tmp[k] = data.G[r * nq + k];
        }
        data.L.solve(&mut data.tmp);
        for k in 0..nq {
            data.Y[k * nc + r] = data.tmp[k];
        }
    }
    // GYG = G Y;  rhs = G q̈₀ − b.
    for r in 0..nc {
        for s in 0..nc {
            let mut acc = 0.0;
            for k in 0..nq {
                acc += data.G[r * nq + k] * data.Y[k * nc + s];
            }
            data.GYG[r * nc + s] = acc;
        }
        let mut acc = -data.gb[r];
        for k in 0..nq {
            acc += data.G[r * nq + k] * data.qdd[k];
        }
        data.lambda[r] = acc;
    }
    if !cholesky(&data.GYG, &mut data.LG, nc) {
        return false;
    }
    cholesky_solve(&data.LG, nc, &mut data.lambda);
    for k in 0..nq {
        let mut acc = 0.0;
        for r in 0..nc {
            acc += data.Y[k * nc + r] * data.lambda[r];
        }
        data.qdd[k] -= acc;
    }
    true
}

/// Fills G and b for the current (t, q, u).
pub fn fill_rows(model: &Model, data: &mut Data) {
    let nq = model.nq();
    let mut G = std::mem::take(&mut data.G);
    let mut gb = std::mem::take(&mut data.gb);
    G.iter_mut().for_each(|g| *g = 0.0);
    for_each_row(model, data, |i, nz, b, _, _| {
        for &(c, v) in nz {
            G[i * nq + c] += v;
        }
        gb[i] = b;
    });
    data.G = G;
    data.gb = gb;
}

/// Largest absolute position and velocity constraint errors.
pub fn errors(model: &Model, data: &Data) -> (f64, f64) {
    let (mut pe, mut ve) = (0.0f64, 0.0f64);
    for_each_row(model, data, |_, _, _, p, v| {
        pe = pe.max(p.abs());
        ve = ve.max(v.abs());
    });
    (pe, ve)
}

/// Projects q, then u, onto the constraint manifold (minimum-norm
/// corrections). Returns false if the Newton iteration on q fails.
pub fn project(model: &Model, data: &mut Data, tol: f64) -> bool {
    let nc = data.gb.len();
    if nc == 0 {
        return true;
    }
    for _ in 0..20 {
        let (pe, _) = errors(model, data);
        if pe <= tol {
            break;
        }
        correct(model, data, true);
    }
    let (pe, _) = errors(model, data);
    correct(model, data, false);
    pe <= tol.max(1e-12)
}

/// Projects u onto the velocity constraints (minimum-norm change). The
/// lock of coordinate `unlocked`, if any, is ignored (as OpenSim's
/// MomentArmSolver unlocks the coordinate it differentiates along).
pub fn project_speeds(model: &Model, data: &mut Data, unlocked: Option<usize>) {
    match unlocked {
        Some(c) if model.coordinates[c].locked => {
            let saved = data.locked_value[c];
            // A free coordinate has no lock row; emulate by a model without it.
            let mut m2 = model.clone();
            m2.coordinates[c].locked = false;
            let mut d2 = crate::data::Data::new(&m2);
            d2.q.copy_from_slice(&data.q);
            d2.u.copy_from_slice(&data.u);
            d2.t = data.t;
            correct(&m2, &mut d2, false);
            data.u.copy_from_slice(&d2.u);
            let _ = saved;
        }
        _ => {
            if !data.gb.is_empty() {
                correct(model, data, false);
            }
        }
    }
}

/// One minimum-norm correction x −= Gᵀ(GGᵀ)⁻¹·err of q (positions) or u.
fn correct(model: &Model, data: &mut Data, positions: bool) {
    let nq = model.nq();
    let nc = data.gb.len();
    fill_rows(model, data);
    let mut err = std::mem::take(&mut data.lambda);
    {
        let mut i = 0;
        for_each_row(model, data, |_, _, _, p, v| {
            err[i] = if positions { p } else { v };
            i += 1;
        });
    }
    // GGᵀ, factored into LG.
    for r in 0..nc {
        for s in 0..nc {
            let mut acc = 0.0;
            for k in 0..nq {
                acc += data.G[r * nq + k] * data.G[s * nq + k];
            }
            data.GYG[r * nc + s] = acc;
        }
    }
    if cholesky(&data.GYG, &mut data.LG, nc) {
        cholesky_solve(&data.LG, nc, &mut err);
        for k in 0..nq {
            let mut acc = 0.0;
            for r in 0..nc {
                acc += data.G[r * nq + k] * err[r];
            }
            if positions {
                data.q[k] -= acc;
            } else {
                data.u[k] -= acc;
            }
        }
    }
    data.lambda = err;
}
