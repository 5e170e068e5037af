//! Dense Cholesky factorisation and solves for small symmetric positive
//! definite systems, in place, without allocation.

/// Factors the n×n row-major SPD matrix `a` into lower-triangular `l`
/// (a = l·lᵀ). Returns false if `a` is not positive definite.
pub fn cholesky(a: &[f64], l: &mut [f64], n: usize) -> bool {
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if !(s > 0.0) {
                    return false;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
        for j in i + 1..n {
            l[i * n + j] = 0.0;
        }
    }
    true
}

/// Solves l·lᵀ·x = b in place (x overwrites b).
pub fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Sparse factorisation of a joint-space inertia matrix of a kinematic
/// tree, M = LᵀL, without fill-in (Featherstone, "Efficient factorization of
/// the joint-space inertia matrix for branched kinematic trees", IJRR 2005),
/// with each row of L stored compressed along its DOF's ancestor chain so
/// that every update is a contiguous slice operation.
#[derive(Clone, Debug)]
pub struct TreeFactor {
    /// coordinate of each tree-ordered DOF
    pub perm: Vec<usize>,
    /// start of each DOF's row in `values` / `anc`
    offset: Vec<usize>,
    /// number of ancestors of each DOF
    depth: Vec<usize>,
    /// ancestors of each DOF, nearest first (tree indices), `depth[k]` entries at `offset[k] - k`
    anc: Vec<usize>,
    /// row k: [L_kk, L_k,anc0, L_k,anc1, ...]
    values: Vec<f64>,
    /// scratch (n)
    work: Vec<f64>,
}

impl TreeFactor {
    /// The factor's structure for a model (DOFs in tree order).
    pub fn new(model: &musco_model::Model) -> TreeFactor {
        let (perm, parent) = dof_tree(model);
        let n = perm.len();
        let mut depth = vec![0; n];
        let mut offset = vec![0; n];
        let mut anc = Vec::new();
        let mut total = 0;
        for k in 0..n {
            offset[k] = total;
            let mut i = parent[k];
            while i != usize::MAX {
                anc.push(i);
                depth[k] += 1;
                i = parent[i];
            }
            total += 1 + depth[k];
        }
        TreeFactor { perm, offset, depth, anc, values: vec![0.0; total], work: vec![0.0; n] }
    }

    #[inline]
    fn anc_of(&self, k: usize) -> &[usize] {
        let start = self.offset[k] - k;
        &self.anc[start..start + self.depth[k]]
    }

    /// Factors `m` (n×n, row-major, coordinate order). Returns false if M is
    /// not positive definite.
    pub fn factor(&mut self, m: &[f64]) -> bool {
        let n = self.perm.len();
        for k in 0..n {
            let o = self.offset[k];
            let pk = self.perm[k];
            self.values[o] = m[pk * n + pk];
            let start = self.offset[k] - k;
            for t in 0..self.depth[k] {
                let j = self.anc[start + t];
                self.values[o + 1 + t] = m[pk * n + self.perm[j]];
            }
        }
        for k in (0..n).rev() {
            let (o, d) = (self.offset[k], self.depth[k]);
            let dkk = self.values[o];
            if !(dkk > 0.0) {
                return false;
            }
            let a = dkk.sqrt();
            self.values[o] = a;
            let inv = 1.0 / a;
            for v in &mut self.values[o + 1..o + 1 + d] {
                *v *= inv;
            }
            let start = o - k;
            for idx in 0..d {
                let i = self.anc[start + idx];
                let oi = self.offset[i];
                let len = d - idx;
                // row_i[0..len] −= L_ki · row_k[1+idx ..= d]
                let (lo, hi) = self.values.split_at_mut(o);
                let rk = &hi[1 + idx..1 + d];
                let lki = rk[0];
                for (x, y) in lo[oi..oi + len].iter_mut().zip(rk) {
                    *x -= lki * y;
                }
            }
        }
        true
    }

    /// Solves M·x = b in place (b and x in coordinate order).
    pub fn solve(&mut self, x: &mut [f64]) {
        let n = self.perm.len();
        let mut w = std::mem::take(&mut self.work);
        for k in 0..n {
            w[k] = x[self.perm[k]];
        }
        // Lᵀ y = b, from the leaves up.
        for k in (0..n).rev() {
            let o = self.offset[k];
            w[k] /= self.values[o];
            let yk = w[k];
            for (t, &i) in self.anc_of(k).iter().enumerate() {
                w[i] -= self.values[o + 1 + t] * yk;
            }
        }
        // L x = y, from the root down.
        for k in 0..n {
            let o = self.offset[k];
            let mut acc = w[k];
            for (t, &i) in self.anc_of(k).iter().enumerate() {
                acc -= self.values[o + 1 + t] * w[i];
            }
            w[k] = acc / self.values[o];
        }
        for k in 0..n {
            x[self.perm[k]] = w[k];
        }
        self.work = w;
    }
}

/// Tree order of the DOFs of a model: (perm, parent) for [`ltl_factor`].
pub fn dof_tree(model: &musco_model::Model) -> (Vec<usize>, Vec<usize>) {
    let mut perm = Vec::with_capacity(model.nq());
    let mut parent = Vec::with_capacity(model.nq());
    // Last tree-ordered DOF of each body's joint chain (usize::MAX: none).
    let mut last = vec![usize::MAX; model.bodies.len()];
    for joint in &model.joints {
        let mut prev = last[joint.parent];
        for &c in &joint.coords {
            perm.push(c);
            parent.push(prev);
            prev = perm.len() - 1;
        }
        last[joint.child] = prev;
    }
    (perm, parent)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tree_factor_solves_the_mass_matrix_of_branched_models() {
        use crate::crba::{body_inertias, crba};
        use crate::kinematics::fwd_position;
        for rel in ["Leg6Dof9Musc/leg6dof9musc.osim", "Arm26/arm26.osim", "DoublePendulum/double_pendulum.osim"] {
            let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models").join(rel);
            let m = musco_model::Model::from_osim_file(&p).unwrap();
            let mut d = crate::Data::new(&m);
            for (i, q) in d.q.iter_mut().enumerate() {
                *q = 0.1 + 0.05 * i as f64;
            }
            fwd_position(&m, &mut d);
            body_inertias(&m, &mut d);
            crba(&m, &mut d);
            let n = m.nq();
            let mut f = TreeFactor::new(&m);
            assert!(f.factor(&d.M));
            let b: Vec<f64> = (0..n).map(|i| 1.0 - 0.3 * i as f64).collect();
            let mut x = b.clone();
            f.solve(&mut x);
            for i in 0..n {
                let r: f64 = (0..n).map(|j| d.M[i * n + j] * x[j]).sum();
                assert!((r - b[i]).abs() < 1e-10 * (1.0 + b[i].abs()), "{rel} row {i}: {r} vs {}", b[i]);
            }
            // Same answer as dense Cholesky.
            let mut l = vec![0.0; n * n];
            assert!(cholesky(&d.M, &mut l, n));
            let mut y = b.clone();
            cholesky_solve(&l, n, &mut y);
            for i in 0..n {
                assert!((x[i] - y[i]).abs() < 1e-9 * (1.0 + y[i].abs()));
            }
        }
    }
}
