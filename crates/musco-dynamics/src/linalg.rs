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
/// the joint-space inertia matrix for branched kinematic trees", IJRR 2005).
///
/// `perm[k]` is the coordinate of tree-ordered DOF k and `parent[k]` the
/// tree-ordered DOF it hangs from (`usize::MAX` for none), with
/// `parent[k] < k`. `l` (n×n, row-major, tree order) receives L in its lower
/// triangle along each DOF's ancestor chain. Returns false if M is not
/// positive definite.
pub fn ltl_factor(m: &[f64], l: &mut [f64], n: usize, perm: &[usize], parent: &[usize]) -> bool {
    for a in 0..n {
        // Only the ancestor chain of each DOF is needed.
        let mut b = a;
        loop {
            l[a * n + b] = m[perm[a] * n + perm[b]];
            b = parent[b];
            if b == usize::MAX {
                break;
            }
        }
    }
    for k in (0..n).rev() {
        let d = l[k * n + k];
        if !(d > 0.0) {
            return false;
        }
        let a = d.sqrt();
        l[k * n + k] = a;
        let mut i = parent[k];
        while i != usize::MAX {
            l[k * n + i] /= a;
            i = parent[i];
        }
        let mut i = parent[k];
        while i != usize::MAX {
            let lki = l[k * n + i];
            let mut j = i;
            while j != usize::MAX {
                l[i * n + j] -= lki * l[k * n + j];
                j = parent[j];
            }
            i = parent[i];
        }
    }
    true
}

/// Solves M·x = b with the factor of [`ltl_factor`]; `x` holds b in
/// coordinate order on entry and x on exit; `w` is scratch (n).
pub fn ltl_solve(l: &[f64], n: usize, perm: &[usize], parent: &[usize], x: &mut [f64], w: &mut [f64]) {
    for k in 0..n {
        w[k] = x[perm[k]];
    }
    // Lᵀ y = b, from the leaves up.
    for k in (0..n).rev() {
        w[k] /= l[k * n + k];
        let yk = w[k];
        let mut i = parent[k];
        while i != usize::MAX {
            w[i] -= l[k * n + i] * yk;
            i = parent[i];
        }
    }
    // L x = y, from the root down.
    for k in 0..n {
        let mut s = w[k];
        let mut i = parent[k];
        while i != usize::MAX {
            s -= l[k * n + i] * w[i];
            i = parent[i];
        }
        w[k] = s / l[k * n + k];
    }
    for k in 0..n {
        x[perm[k]] = w[k];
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
    fn ltl_solves_a_branched_tree_system() {
        // DOFs: 0 root, 1 and 2 children of 0, 3 child of 2; coordinates permuted.
        let parent = [usize::MAX, 0, 0, 2];
        let perm = [2, 0, 3, 1];
        let n = 4;
        // M built as JᵀJ-like SPD with the tree pattern (nonzero only for ancestor pairs).
        let mut mt = [[4.0, 1.0, 0.5, 0.2], [1.0, 3.0, 0.0, 0.0], [0.5, 0.0, 2.5, 0.3], [0.2, 0.0, 0.3, 1.5]];
        mt[1][2] = 0.0;
        let mut m = vec![0.0; 16];
        for a in 0..n {
            for b in 0..n {
                m[perm[a] * n + perm[b]] = mt[a][b];
            }
        }
        let mut l = vec![0.0; 16];
        assert!(ltl_factor(&m, &mut l, n, &perm, &parent));
        let b = [1.0, -2.0, 0.5, 3.0];
        let mut x = b;
        let mut w = [0.0; 4];
        ltl_solve(&l, n, &perm, &parent, &mut x, &mut w);
        for i in 0..n {
            let r: f64 = (0..n).map(|j| m[i * n + j] * x[j]).sum();
            assert!((r - b[i]).abs() < 1e-12, "row {i}: {r} vs {}", b[i]);
        }
    }
}
