//! The eigen-decomposition of a small symmetric matrix in caller-given storage (a stack array
//! for the servo's corank-1 band on chains of up to 7 joints, the reachable cone's search
//! vectors at corank ≥ 2): cyclic Jacobi rotations.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

/// Sweeps after which the cyclic Jacobi method stops (it converges quadratically: a 7 × 7
/// matrix takes 6 to 8).
const MAX_SWEEPS: usize = 50;

/// Diagonalises the symmetric `p × p` matrix `a` (column-major, entry `(i, j)` at `a[j·p + i]`,
/// only its first `p²` entries used) in place by cyclic Jacobi rotations: on return its
/// diagonal holds the eigenvalues (unsorted) and the columns of `x` (same layout) the
/// orthonormal eigenvectors, `a_in = X diag(λ) Xᵀ`. Entries under `ε·max|a|` are first set to
/// zero (as [`crate::analysis::symmetric_eigen`] does), so that rounding-level couplings do not
/// rotate the basis. Backward stable: the eigenvalues are exact to `O(ε‖a‖)`.
pub(crate) fn symmetric_eigen_in_place(a: &mut [f64], x: &mut [f64], p: usize) {
    let (a, x) = (&mut a[..p * p], &mut x[..p * p]);
    let amax = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let floor = f64::EPSILON * amax;
    for v in a.iter_mut() {
        if v.abs() < floor {
            *v = 0.0;
        }
    }
    x.fill(0.0);
    for i in 0..p {
        x[i * p + i] = 1.0;
    }
    // Off-diagonal entries under ε·max|a| (compared, not squared: no underflow at tiny
    // scales): every eigenvalue is then its diagonal entry to within p·ε·max|a|.
    let done = f64::EPSILON * amax;
    for _ in 0..MAX_SWEEPS {
        let off = (0..p)
            .flat_map(|j| (0..j).map(move |i| (i, j)))
            .fold(0.0_f64, |m, (i, j)| m.max(a[j * p + i].abs()));
        if off.is_nan() || off <= done {
            break;
        }
        for j in 1..p {
            for i in 0..j {
                rotate(a, x, p, i, j);
            }
        }
    }
}

/// One Jacobi rotation `a ← Pᵀ a P`, `x ← x P` in the plane `(i, j)` (`i < j`) that zeroes
/// `a_ij`.
fn rotate(a: &mut [f64], x: &mut [f64], p: usize, i: usize, j: usize) {
    let aij = a[j * p + i];
    if aij == 0.0 {
        return;
    }
    let theta = (a[j * p + j] - a[i * p + i]) / (2.0 * aij);
    // t = tan φ, the smaller root of t² + 2θt − 1 = 0; for huge θ, 1/(2θ) (θ² would overflow).
    let t = if theta.abs() > 1e150 {
        0.5 / theta
    } else {
        theta.signum() / (theta.abs() + theta.mul_add(theta, 1.0).sqrt())
    };
    let c = 1.0 / t.mul_add(t, 1.0).sqrt();
    let s = t * c;
    // Columns i and j of a P.
    for k in 0..p {
        let (aki, akj) = (a[i * p + k], a[j * p + k]);
        a[i * p + k] = c * aki - s * akj;
        a[j * p + k] = s * aki + c * akj;
    }
    // Rows i and j of Pᵀ (a P).
    for k in 0..p {
        let (aik, ajk) = (a[k * p + i], a[k * p + j]);
        a[k * p + i] = c * aik - s * ajk;
        a[k * p + j] = s * aik + c * ajk;
    }
    a[j * p + i] = 0.0;
    a[i * p + j] = 0.0;
    for k in 0..p {
        let (xki, xkj) = (x[i * p + k], x[j * p + k]);
        x[i * p + k] = c * xki - s * xkj;
        x[j * p + k] = s * xki + c * xkj;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn random() -> impl FnMut() -> f64 {
        crate::servo::tests::uniform(987_654_321_u64)
    }

    /// The stack decomposition of `m` against nalgebra's `symmetric_eigen`: the same sorted
    /// eigenvalues, and eigenvectors orthonormal with `m x = λ x` (for repeated eigenvalues the
    /// vectors are only determined up to a rotation of their eigenspace, so they are checked by
    /// their residual, not compared entry by entry).
    fn check(m: &DMatrix<f64>, what: &str) {
        let p = m.nrows();
        let mut a = [0.0; 49];
        a[..p * p].copy_from_slice(m.as_slice());
        let mut x = [0.0; 49];
        symmetric_eigen_in_place(&mut a, &mut x, p);
        let scale = m.amax().max(f64::MIN_POSITIVE);
        let mut ours: Vec<f64> = (0..p).map(|i| a[i * p + i]).collect();
        let mut theirs: Vec<f64> = m.clone().symmetric_eigen().eigenvalues.iter().copied().collect();
        ours.sort_by(f64::total_cmp);
        theirs.sort_by(f64::total_cmp);
        for (l, r) in ours.iter().zip(&theirs) {
            assert!(
                (l - r).abs() <= 1e-13 * scale,
                "{what} p {p}: {ours:?} vs {theirs:?}"
            );
        }
        for i in 0..p {
            for j in 0..p {
                if i != j {
                    assert!(
                        a[j * p + i].abs() <= f64::EPSILON * scale,
                        "{what} p {p}: off-diagonal left"
                    );
                }
            }
        }
        let xm = DMatrix::from_column_slice(p, p, &x[..p * p]);
        assert!(
            (xm.transpose() * &xm - DMatrix::identity(p, p)).amax() < 1e-14,
            "{what} p {p}"
        );
        for i in 0..p {
            let residual = m * xm.column(i) - xm.column(i) * a[i * p + i];
            assert!(
                residual.amax() <= 1e-13 * scale,
                "{what} p {p}: residual {residual}"
            );
        }
    }

    #[test]
    fn jacobi_agrees_with_nalgebra_on_random_matrices() {
        let mut next = random();
        for p in 1..=7 {
            for _ in 0..50 {
                let b = DMatrix::from_fn(p, p, |_, _| next());
                check(&(&b + b.transpose()), "random");
            }
        }
    }

    #[test]
    fn jacobi_handles_repeated_eigenvalues_and_zero() {
        let mut next = random();
        for p in 1..=7 {
            check(&DMatrix::zeros(p, p), "zero");
            check(&DMatrix::identity(p, p), "identity");
            // Q diag(λ) Qᵀ with λ repeated (two pairs, the rest zero), Q a random rotation.
            let q = DMatrix::from_fn(p, p, |_, _| next()).qr().q();
            let lambda: Vec<f64> = (0..p)
                .map(|i| match i {
                    0 | 1 => 2.0,
                    2 | 3 => -0.5,
                    _ => 0.0,
                })
                .collect();
            let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(lambda));
            let m = &q * d * q.transpose();
            check(&((&m + m.transpose()) * 0.5), "repeated");
            // Rank one, every other eigenvalue zero.
            let w = DMatrix::from_fn(p, 1, |_, _| next());
            check(&(&w * w.transpose()), "rank one");
        }
        // Scales far from 1.
        let b = DMatrix::from_fn(5, 5, |_, _| next());
        check(&((&b + b.transpose()) * 1e-200), "tiny");
        check(&((&b + b.transpose()) * 1e200), "huge");
    }
}
