//! The partition of the regular task rows `K` into `K_p` and `K_s`, and the matrices `M`, `N`.
//!
//! With `Uᵀ J = [K; L]` (K the r regular rows), choosing r columns of K that form an invertible
//! `K_p` splits the joint rates into primary `q̇_p` and secondary `q̇_s`; then
//! `q̇ = M Ẏ + N q̇_s` with `M = P [K_p⁻¹; 0]`, `N = P [−K_p⁻¹ K_s; I]` (THEORY.md §3).

use nalgebra::DMatrix;

use crate::error::{Error, Result};

/// How the secondary joints `q_s` are chosen.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum PartitionChoice {
    /// Column pivoting on K: the primary joints are picked greedily, each time the column of K
    /// with the largest component orthogonal to those already picked, which gives a well
    /// conditioned `K_p`.
    #[default]
    Auto,
    /// These joint indices (0-based) form `q_s`; the others form `q_p`. Their number must be
    /// `n − r`.
    Secondary(Vec<usize>),
}

/// A partition of the joints and the matrices it defines.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    /// Indices of the primary joints `q_p`, in the column order of `K_p`.
    pub primary: Vec<usize>,
    /// Indices of the secondary joints `q_s`, in the column order of `K_s` and of `q̇_s`.
    pub secondary: Vec<usize>,
    /// `K_p`: the primary columns of K (r × r).
    pub k_p: DMatrix<f64>,
    /// `K_s`: the secondary columns of K (r × (n − r)).
    pub k_s: DMatrix<f64>,
    /// `M` (n × r): joint rates that realise the regular task rates `Ẏ` with `q̇_s = 0`.
    pub m: DMatrix<f64>,
    /// `N` (n × (n − r)): joint rates per unit `q̇_s` that leave `Ẏ` at zero; spans the null
    /// space of J at a singularity. Column i has a 1 at joint `secondary[i]`.
    pub n: DMatrix<f64>,
    /// Reciprocal condition number of `K_p` (σ_min / σ_max).
    pub rcond: f64,
}

/// Under this reciprocal condition number a chosen `K_p` counts as singular: about eight digits
/// of the joint rates would be lost in `K_p⁻¹`.
pub const MIN_RCOND: f64 = 1e-8;

/// Entries of a scratch matrix kept on the stack (an 8 × 8 matrix, past any task's `K_p`).
const STACK_ENTRIES: usize = 64;

/// A scratch buffer of `len` zeros: on the stack up to [`STACK_ENTRIES`] entries, on the heap
/// past them.
struct Scratch {
    stack: [f64; STACK_ENTRIES],
    heap: Vec<f64>,
    len: usize,
}

impl Scratch {
    fn zeros(len: usize) -> Self {
        let heap = if len > STACK_ENTRIES {
            vec![0.0; len]
        } else {
            Vec::new()
        };
        Self {
            stack: [0.0; STACK_ENTRIES],
            heap,
            len,
        }
    }

    /// A copy of `a`'s entries, column-major.
    fn of(a: &DMatrix<f64>) -> Self {
        let mut s = Self::zeros(a.len());
        s.as_mut_slice().copy_from_slice(a.as_slice());
        s
    }

    fn as_slice(&self) -> &[f64] {
        if self.len > STACK_ENTRIES {
            &self.heap
        } else {
            &self.stack[..self.len]
        }
    }

    fn as_mut_slice(&mut self) -> &mut [f64] {
        if self.len > STACK_ENTRIES {
            &mut self.heap
        } else {
            &mut self.stack[..self.len]
        }
    }
}

/// `Σ a_i b_i`, summed in order from zero (nalgebra's `dot` on vectors of under eight entries).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |acc, (x, y)| acc + x * y)
}

/// `y ← a x + y`.
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Swaps rows `a` and `b` of the column-major `m` with columns of `rows` entries.
fn swap_rows(m: &mut [f64], rows: usize, a: usize, b: usize) {
    for col in m.chunks_exact_mut(rows) {
        col.swap(a, b);
    }
}

/// The Gram–Schmidt QR `K_p = K[:, order] = Q R` of `k` (r × n): `order` is `given` or, where it
/// is `None`, picked greedily (column pivoting: each time the column with the largest component
/// orthogonal to those already picked). Each new direction is removed twice (classical
/// Gram–Schmidt, twice orthogonalised) from the columns still to order. Returns `order` (r
/// entries) and `R` (r × r upper triangular, column-major); a column whose residual is zero
/// leaves a zero on R's diagonal.
fn gram_schmidt(k: &DMatrix<f64>, given: Option<&[usize]>) -> (Vec<usize>, Scratch) {
    if k.nrows() <= 6 {
        gram_schmidt_of::<6>(k, given)
    } else {
        gram_schmidt_of::<0>(k, given)
    }
}

/// [`gram_schmidt`] with K's columns stored `STRIDE` entries apart, zero-padded past row r
/// (`STRIDE ≥ r`; `0`: r apart). A constant stride lets the compiler unroll the columns' dot
/// products and updates; the padding adds zeros only, so the bits are those of stride r.
fn gram_schmidt_of<const STRIDE: usize>(k: &DMatrix<f64>, given: Option<&[usize]>) -> (Vec<usize>, Scratch) {
    let (r, n) = k.shape();
    let mut order = Vec::with_capacity(r);
    if r == 0 {
        return (order, Scratch::zeros(0));
    }
    let stride = if STRIDE == 0 { r } else { STRIDE };
    let mut residual_buf = Scratch::zeros(stride * n);
    let residual = residual_buf.as_mut_slice();
    for (c, col) in residual.chunks_exact_mut(stride).enumerate() {
        col[..r].copy_from_slice(k.column(c).as_slice());
    }
    // R's rows against every column of K (r × n, column-major): row i holds q_iᵀ k_c.
    let mut projections_buf = Scratch::zeros(r * n);
    let projections = projections_buf.as_mut_slice();
    let mut q_buf = Scratch::zeros(stride);
    let q = q_buf.as_mut_slice();
    for i in 0..r {
        let best = if let Some(given) = given {
            given[i]
        } else {
            let mut best = (usize::MAX, -1.0);
            for (c, col) in residual.chunks_exact(stride).enumerate() {
                if !order.contains(&c) {
                    let norm2 = dot(col, col);
                    if norm2 > best.1 {
                        best = (c, norm2);
                    }
                }
            }
            // A NaN norm is never the largest: take the first column left then.
            if best.0 == usize::MAX {
                (0..n).find(|c| !order.contains(c)).unwrap_or(0)
            } else {
                best.0
            }
        };
        order.push(best);
        let col = &residual[best * stride..(best + 1) * stride];
        let norm = dot(col, col).sqrt();
        projections[best * r + i] = norm;
        if norm == 0.0 {
            continue;
        }
        for (qi, x) in q.iter_mut().zip(col) {
            *qi = x / norm;
        }
        for _ in 0..2 {
            for (c, col) in residual.chunks_exact_mut(stride).enumerate() {
                if !order.contains(&c) {
                    let proj = dot(q, col);
                    axpy(col, -proj, q);
                    projections[c * r + i] += proj;
                }
            }
        }
    }
    let mut triangular = Scratch::zeros(r * r);
    // Column c of R: rows 0..=c of the projections of the c-th column ordered.
    for (c, &col) in order.iter().enumerate() {
        let len = c + 1;
        triangular.as_mut_slice()[c * r..][..len].copy_from_slice(&projections[col * r..][..len]);
    }
    (order, triangular)
}

/// `K_p⁻¹` (r × r, column-major) by LU with partial pivoting, nalgebra's `LU::try_inverse`
/// step for step; `None` where a pivot is zero.
fn inverse(k_p: &DMatrix<f64>) -> Option<Scratch> {
    match k_p.nrows() {
        5 => inverse_of::<5>(k_p),
        6 => inverse_of::<6>(k_p),
        _ => inverse_of::<0>(k_p),
    }
}

/// [`inverse`] for `k_p` of size `R × R`, or of any size where `R = 0`: the same operations in
/// the same order, with lengths the compiler knows.
#[inline]
fn inverse_of<const R: usize>(k_p: &DMatrix<f64>) -> Option<Scratch> {
    let r = if R == 0 { k_p.nrows() } else { R };
    if r == 0 {
        return Some(Scratch::zeros(0));
    }
    let mut lu_buf = Scratch::of(k_p);
    let lu = lu_buf.as_mut_slice();
    // The row swaps, applied to the identity as they are made: `P I`.
    let mut inv_buf = Scratch::zeros(r * r);
    let inv = inv_buf.as_mut_slice();
    for i in 0..r {
        inv[i * r + i] = 1.0;
    }
    for i in 0..r {
        // The first entry of largest magnitude on or under the diagonal.
        let column = &lu[i * r..(i + 1) * r];
        let mut piv = i;
        for row in i + 1..r {
            if column[row].abs() > column[piv].abs() {
                piv = row;
            }
        }
        let diag = column[piv];
        if diag == 0.0 {
            continue;
        }
        if piv != i {
            swap_rows(lu, r, i, piv);
            swap_rows(inv, r, i, piv);
        }
        let inv_diag = 1.0 / diag;
        let (left, right) = lu.split_at_mut((i + 1) * r);
        let multipliers = &mut left[i * r + i + 1..];
        for x in multipliers.iter_mut() {
            *x *= inv_diag;
        }
        for col in right.chunks_exact_mut(r) {
            let pivot = col[i];
            axpy(&mut col[i + 1..], -pivot, multipliers);
        }
    }
    for b in inv.chunks_exact_mut(r) {
        // L y = b, L unit lower triangular.
        for i in 0..r.saturating_sub(1) {
            let coeff = b[i];
            axpy(&mut b[i + 1..], -coeff, &lu[i * r + i + 1..(i + 1) * r]);
        }
        // U x = y.
        for i in (0..r).rev() {
            let diag = lu[i * r + i];
            if diag == 0.0 {
                return None;
            }
            let coeff = b[i] / diag;
            b[i] = coeff;
            axpy(&mut b[..i], -coeff, &lu[i * r..i * r + i]);
        }
    }
    Some(inv_buf)
}

impl Partition {
    /// Splits the columns of `k` (r × n, rank r) and builds `M` and `N`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when a forced choice has the wrong number of joints, repeats
    /// one or names one out of range; [`Error::SingularPartition`] when `K_p` is singular
    /// (reciprocal condition under [`MIN_RCOND`]).
    pub fn new(k: &DMatrix<f64>, choice: &PartitionChoice) -> Result<Self> {
        let (r, n) = k.shape();
        // The primary joints in K_p's column order, where the choice fixes them.
        let forced: Option<Vec<usize>> = match choice {
            PartitionChoice::Auto => None,
            PartitionChoice::Secondary(secondary) => {
                if secondary.len() != n - r {
                    return Err(Error::InvalidParameter {
                        name: "partition".into(),
                        reason: format!(
                            "{} secondary joints given, but this configuration needs n - r = {}",
                            secondary.len(),
                            n - r
                        ),
                    });
                }
                for (i, &s) in secondary.iter().enumerate() {
                    if s >= n {
                        return Err(Error::InvalidParameter {
                            name: "partition".into(),
                            reason: format!("joint index {s} is out of range for {n} joints"),
                        });
                    }
                    if secondary[..i].contains(&s) {
                        return Err(Error::InvalidParameter {
                            name: "partition".into(),
                            reason: format!("joint index {s} is given twice"),
                        });
                    }
                }
                Some((0..n).filter(|j| !secondary.contains(j)).collect())
            }
        };
        // K_p = Q R: its singular values are R's.
        let (primary, triangular) = gram_schmidt(k, forced.as_deref());
        let secondary: Vec<usize> = match choice {
            PartitionChoice::Secondary(s) => s.clone(),
            PartitionChoice::Auto => (0..n).filter(|j| !primary.contains(j)).collect(),
        };
        let k_p = k.select_columns(&primary);
        let k_s = k.select_columns(&secondary);
        let rcond = if r == 0 {
            1.0
        } else {
            let (max, min) = crate::svd::triangular_singular_value_range(triangular.as_slice(), r)
                .unwrap_or_else(|| {
                    let s = k_p.singular_values();
                    (s.max(), s.min())
                });
            if max > 0.0 {
                min / max
            } else {
                0.0
            }
        };
        if rcond.is_nan() || rcond < MIN_RCOND {
            return Err(Error::SingularPartition { rcond });
        }
        let k_p_inv = inverse(&k_p).ok_or(Error::SingularPartition { rcond })?;
        let k_p_inv = k_p_inv.as_slice();
        let mut m = DMatrix::zeros(n, r);
        let mut nmat = DMatrix::zeros(n, n - r);
        for (row, &joint) in primary.iter().enumerate() {
            for c in 0..r {
                m[(joint, c)] = k_p_inv[c * r + row];
            }
            // −(K_p⁻¹ K_s) row by row, each entry a row of K_p⁻¹ on a column of K_s.
            for (col, k_s_col) in k_s.column_iter().enumerate() {
                let sum = (0..r).fold(0.0, |acc, l| acc + k_p_inv[l * r + row] * k_s_col[l]);
                nmat[(joint, col)] = -sum;
            }
        }
        for (col, &joint) in secondary.iter().enumerate() {
            nmat[(joint, col)] = 1.0;
        }
        Ok(Self {
            primary,
            secondary,
            k_p,
            k_s,
            m,
            n: nmat,
            rcond,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::float_cmp)]
    fn m_and_n_invert_k() {
        let k = DMatrix::from_row_slice(2, 4, &[1.0, 2.0, 0.5, -1.0, 0.0, 1.0, 3.0, 2.0]);
        for choice in [PartitionChoice::Auto, PartitionChoice::Secondary(vec![0, 3])] {
            let p = Partition::new(&k, &choice).unwrap();
            // K M = I and K N = 0, whatever the choice.
            assert!((&k * &p.m - DMatrix::identity(2, 2)).norm() < 1e-14);
            assert!((&k * &p.n).norm() < 1e-14);
            for (i, &s) in p.secondary.iter().enumerate() {
                assert_eq!(p.n[(s, i)], 1.0);
            }
        }
    }

    #[test]
    fn m_and_n_invert_a_k_past_the_stack_scratch() {
        // 5 × 14: K and its residual (70 entries) take the heap scratch, K_p the stack one.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let k = DMatrix::from_fn(5, 14, |_, _| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        });
        let p = Partition::new(&k, &PartitionChoice::Auto).unwrap();
        assert_eq!(p.m.shape(), (14, 5));
        assert_eq!(p.n.shape(), (14, 9));
        assert!((&k * &p.m - DMatrix::identity(5, 5)).norm() < 1e-12);
        assert!((&k * &p.n).norm() < 1e-12);
        // K_p⁻¹ is nalgebra's LU inverse, bit for bit.
        let reference = p.k_p.clone().lu().try_inverse().unwrap();
        for (row, &joint) in p.primary.iter().enumerate() {
            for c in 0..5 {
                assert_eq!(p.m[(joint, c)].to_bits(), reference[(row, c)].to_bits());
            }
        }
    }

    /// The reciprocal condition from the Gram–Schmidt R is nalgebra's `σ_min/σ_max` of `K_p`, for
    /// the pivoted and the given orders, on stack and heap sizes.
    #[test]
    fn rcond_is_that_of_k_p() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (r, n) in [(1, 2), (2, 4), (3, 3), (5, 6), (6, 7), (7, 9), (5, 14)] {
            let mut k = DMatrix::from_fn(r, n, |_, _| next());
            if r > 2 {
                // Two nearly dependent columns: K_p is ill conditioned where both are primary.
                let column = k.column(0) + k.column(2) * 1e-3;
                k.set_column(2, &column);
            }
            let secondary: Vec<usize> = (r..n).collect();
            for choice in [PartitionChoice::Auto, PartitionChoice::Secondary(secondary)] {
                let p = Partition::new(&k, &choice).unwrap_or_else(|e| panic!("{r} × {n} {choice:?}: {e}"));
                let s = p.k_p.singular_values();
                let reference = s.min() / s.max();
                assert!(
                    (p.rcond - reference).abs() <= 1e-14,
                    "{r} × {n} {choice:?}: {} against {reference}",
                    p.rcond
                );
            }
        }
    }

    #[test]
    fn pivoting_avoids_a_zero_column() {
        let k = DMatrix::from_row_slice(2, 3, &[0.0, 1.0, 1.0, 0.0, 1.0, -1.0]);
        let p = Partition::new(&k, &PartitionChoice::Auto).unwrap();
        assert_eq!(p.secondary, vec![0]);
    }

    #[test]
    fn forced_singular_partition_is_an_error() {
        let k = DMatrix::from_row_slice(2, 3, &[0.0, 1.0, 1.0, 0.0, 1.0, -1.0]);
        let err = Partition::new(&k, &PartitionChoice::Secondary(vec![1])).unwrap_err();
        assert!(matches!(err, Error::SingularPartition { .. }), "{err}");
        let err = Partition::new(&k, &PartitionChoice::Secondary(vec![0, 1])).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
    }
}
