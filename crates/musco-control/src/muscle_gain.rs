//! Muscle gain matrix: a fixed map from a controller's generalised-force-like
//! output `y` (nq, e.g. PID torques [N·m]) to muscle excitations `e` (nm).
//!
//! With reference moment arms `R̄` (nq×nm, e.g. at the nominal pose) and
//! maximum isometric forces `F0`, let `b_ji = R̄_ji·F0_i` be the generalised
//! force of muscle `i` on coordinate `j` at full activation. For each
//! coordinate the *agonists* of a positive `y_j` are the muscles with
//! `b_ji > 0`, those of a negative `y_j` the muscles with `b_ji < 0`, and
//!
//! ```text
//! e_i = clamp( Σ_j G^{sign y_j}_ij · y_j ,  e_min,i, e_max,i )
//! G⁺_ij = max(b_ji, 0) / D⁺_j,   D⁺_j = Σ_k max(b_jk, 0)²
//! G⁻_ij = min(b_ji, 0) / D⁻_j,   D⁻_j = Σ_k min(b_jk, 0)²
//! ```
//!
//! (a column with `D = 0`, no agonist, is zero: that direction of `y_j` is
//! ignored). Why this choice: for one coordinate with the muscles' force
//! `e_i·F0_i` at the reference moment arms, `G^± y_j` is the minimum of
//! `Σ e_i²` among excitations of the agonists that produce exactly `y_j`
//! (`Σ_i b_ji·e_i = y_j`), i.e. the static-optimisation solution of
//! [`crate::static_optimization`] with `F_active = F0`, no passive force and
//! no bound active. It needs no solve per step, excites stronger muscles
//! more (`e_i ∝ F0_i·|r_i|`) and never asks a muscle to push (antagonists get
//! 0). It is exact for uni-articular muscles away from saturation; a
//! bi-articular muscle sums its shares of both coordinates, so the
//! generalised forces then deviate from `y` (use the static optimiser when
//! that matters).

use crate::error::{check_finite, check_setting, ControlError};

/// The constant map `y ↦ e` described in the module documentation.
#[derive(Debug, Clone)]
pub struct MuscleGainMatrix {
    /// Coordinates nq.
    nq: usize,
    /// Muscles nm.
    nm: usize,
    /// G⁺ [1/(N·m) or 1/N] (nm×nq, row-major).
    g_pos: Vec<f64>,
    /// G⁻ [1/(N·m) or 1/N] (nm×nq, row-major).
    g_neg: Vec<f64>,
    /// e_min (nm).
    excitation_min: Vec<f64>,
    /// e_max (nm).
    excitation_max: Vec<f64>,
    /// The last output e (nm).
    excitation: Vec<f64>,
}

impl MuscleGainMatrix {
    /// Builds G⁺ and G⁻ from reference `moment_arms` R̄ [m or −] (nq×nm,
    /// row-major: coordinate j, muscle i at `j·nm + i`), maximum isometric
    /// forces `max_isometric_force` F0 [N] (nm, ≥ 0) and the excitation
    /// range [`excitation_min`, `excitation_max`] (nm each).
    pub fn new(
        nq: usize,
        nm: usize,
        moment_arms: &[f64],
        max_isometric_force: &[f64],
        excitation_min: &[f64],
        excitation_max: &[f64],
    ) -> Result<Self, ControlError> {
        check_finite("moment_arms", moment_arms, nq * nm)?;
        check_finite("max_isometric_force", max_isometric_force, nm)?;
        check_finite("excitation_min", excitation_min, nm)?;
        check_finite("excitation_max", excitation_max, nm)?;
        for i in 0..nm {
            check_setting(
                &format!("max_isometric_force[{i}]"),
                max_isometric_force[i],
                max_isometric_force[i] >= 0.0,
                "must be >= 0",
            )?;
            check_setting(
                &format!("excitation_max[{i}]"),
                excitation_max[i],
                excitation_max[i] > excitation_min[i],
                "must be > excitation_min",
            )?;
        }
        let mut g_pos = vec![0.0; nm * nq];
        let mut g_neg = vec![0.0; nm * nq];
        for j in 0..nq {
            let b = |i: usize| moment_arms[j * nm + i] * max_isometric_force[i];
            let d_pos: f64 = (0..nm).map(|i| b(i).max(0.0).powi(2)).sum();
            let d_neg: f64 = (0..nm).map(|i| b(i).min(0.0).powi(2)).sum();
            for i in 0..nm {
                if d_pos > 0.0 {
                    g_pos[i * nq + j] = b(i).max(0.0) / d_pos;
                }
                if d_neg > 0.0 {
                    g_neg[i * nq + j] = b(i).min(0.0) / d_neg;
                }
            }
        }
        Ok(MuscleGainMatrix {
            nq,
            nm,
            g_pos,
            g_neg,
            excitation_min: excitation_min.to_vec(),
            excitation_max: excitation_max.to_vec(),
            excitation: vec![0.0; nm],
        })
    }

    /// Number of coordinates nq.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of muscles nm.
    pub fn nm(&self) -> usize {
        self.nm
    }

    /// G⁺ (nm×nq, row-major), used for positive y_j.
    pub fn get_gains_positive(&self) -> &[f64] {
        &self.g_pos
    }

    /// G⁻ (nm×nq, row-major), used for negative y_j.
    pub fn get_gains_negative(&self) -> &[f64] {
        &self.g_neg
    }

    /// Excitations e (nm) for the generalised forces `y` (nq, finite).
    /// Does not allocate.
    pub fn apply(&mut self, y: &[f64]) -> Result<&[f64], ControlError> {
        check_finite("y", y, self.nq)?;
        for i in 0..self.nm {
            let (pos, neg) = (
                &self.g_pos[i * self.nq..(i + 1) * self.nq],
                &self.g_neg[i * self.nq..(i + 1) * self.nq],
            );
            let mut e = 0.0;
            for j in 0..self.nq {
                e += if y[j] > 0.0 { pos[j] } else { neg[j] } * y[j];
            }
            self.excitation[i] = e.clamp(self.excitation_min[i], self.excitation_max[i]);
        }
        Ok(&self.excitation)
    }
}
