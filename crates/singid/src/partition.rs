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

/// Column pivoting: the `r` columns of `k` (r × n) picked greedily by largest residual norm.
fn pivot_columns(k: &DMatrix<f64>) -> Vec<usize> {
    let (r, n) = k.shape();
    let mut residual = k.clone();
    let mut chosen = Vec::with_capacity(r);
    for _ in 0..r {
        let (best, _) = (0..n)
            .filter(|c| !chosen.contains(c))
            .map(|c| (c, residual.column(c).norm_squared()))
            .fold((usize::MAX, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        chosen.push(best);
        let norm = residual.column(best).norm();
        if norm == 0.0 {
            continue;
        }
        let q = residual.column(best) / norm;
        // Twice-orthogonalised Gram–Schmidt: remove the new direction from every column.
        for _ in 0..2 {
            for c in 0..n {
                let proj = q.dot(&residual.column(c));
                let mut col = residual.column_mut(c);
                col.axpy(-proj, &q, 1.0);
            }
        }
    }
    chosen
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
        let primary: Vec<usize> = match choice {
            PartitionChoice::Auto => pivot_columns(k),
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
                (0..n).filter(|j| !secondary.contains(j)).collect()
            }
        };
        let secondary: Vec<usize> = match choice {
            PartitionChoice::Secondary(s) => s.clone(),
            PartitionChoice::Auto => (0..n).filter(|j| !primary.contains(j)).collect(),
        };
        let k_p = k.select_columns(&primary);
        let k_s = k.select_columns(&secondary);
        let rcond = if r == 0 {
            1.0
        } else {
            let (max, min) = crate::svd::singular_value_range(&k_p).unwrap_or_else(|| {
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
        let lu = k_p.clone().lu();
        let k_p_inv = lu.try_inverse().ok_or(Error::SingularPartition { rcond })?;
        // As column dot products: nalgebra's general product of dynamic matrices packs them
        // for a large-matrix kernel.
        let kpinv_ks = k_p_inv.transpose().tr_mul(&k_s);
        let mut m = DMatrix::zeros(n, r);
        let mut nmat = DMatrix::zeros(n, n - r);
        for (row, &joint) in primary.iter().enumerate() {
            m.row_mut(joint).copy_from(&k_p_inv.row(row));
            nmat.row_mut(joint).copy_from(&(-kpinv_ks.row(row)));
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
