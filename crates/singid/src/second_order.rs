//! The second- and third-order terms at a singularity: `Θ`, `A`, `B`, `C` (THEORY.md §4) and the
//! mixed term `c` and cubic term `T₀` (§6).
//!
//! With `u` frozen at the singular configuration and `d = uᵀx` the task coordinate along it,
//! `d̈ = q̇ᵀ Θ q̇` where `Θ[k][j] = uᵀ ∂J_j/∂q_k`, and with `q̇ = M Ẏ + N q̇_s`,
//! `d̈ = q̇_sᵀ A q̇_s + B q̇_s + C`.

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

use crate::error::Error;
use crate::kinematics::{base_hessian, base_jacobian, hessian_column};
use crate::model::Robot;

/// Largest magnitude of a Jacobian or Hessian entry that the analysis takes. It squares them
/// (norms, `J Jᵀ`, the SVD's iterations), and the squares must stay far from overflow; lengths
/// this large are a model expressed in the wrong units.
pub const MAX_MAGNITUDE: f64 = 1e150;

/// Jacobian and Hessian of a robot at one configuration, in the base frame at the tool point,
/// with the task's rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Derivatives {
    /// Selected task rows of `[v; ω]`.
    pub rows: Vec<usize>,
    /// Full 6 × n Jacobian.
    pub jacobian6: Matrix6xX<f64>,
    /// Full Hessian, `hessian6[k] = ∂J/∂q_k` (6 × n each).
    pub hessian6: Vec<Matrix6xX<f64>>,
}

impl Derivatives {
    /// Computes J and H at `q` (already validated) for the given task rows.
    ///
    /// # Errors
    /// The errors of [`Robot::chain_state`]; [`Error::InvalidParameter`] when an entry of J or H
    /// exceeds [`MAX_MAGNITUDE`].
    pub(crate) fn new(robot: &Robot, q: &[f64], rows: Vec<usize>) -> crate::Result<Self> {
        let state = robot.chain_state(q)?;
        let jacobian6 = base_jacobian(robot, &state);
        let hessian6 = base_hessian(&jacobian6);
        let entries = || jacobian6.iter().chain(hessian6.iter().flatten());
        if !entries().all(|x| x.abs() <= MAX_MAGNITUDE) {
            let largest = entries().fold(
                0.0_f64,
                |m, x| if x.abs() > m || x.is_nan() { x.abs() } else { m },
            );
            return Err(Error::InvalidParameter {
                name: "scale".into(),
                reason: format!(
                    "the Jacobian or its derivative reaches {largest:e} at this configuration, above the \
                     {MAX_MAGNITUDE:e} the analysis can square (express lengths in larger units)"
                ),
            });
        }
        Ok(Self {
            rows,
            jacobian6,
            hessian6,
        })
    }

    /// The task Jacobian (m × n).
    #[must_use]
    pub fn jacobian(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.rows.len(), self.jacobian6.ncols(), |i, j| {
            self.jacobian6[(self.rows[i], j)]
        })
    }

    /// A task-space vector (length m) as a 6-vector with zeros in the unselected rows.
    fn embed(&self, u: &DVector<f64>) -> Vector6<f64> {
        let mut out = Vector6::zeros();
        for (i, &r) in self.rows.iter().enumerate() {
            out[r] = u[i];
        }
        out
    }

    /// `Θ` (n × n) for the task direction `u` (length m): `Θ[k][j] = uᵀ ∂J_j/∂q_k`.
    #[must_use]
    pub fn theta(&self, u: &DVector<f64>) -> DMatrix<f64> {
        let u6 = self.embed(u);
        let n = self.jacobian6.ncols();
        DMatrix::from_fn(n, n, |k, j| u6.dot(&self.hessian6[k].column(j)))
    }

    /// Scale of the second derivatives of the task: the largest Frobenius norm of a task-row
    /// Hessian slice `∂J/∂q_k`. Tolerances on `A`, `c` and `T₀` are relative to it.
    #[must_use]
    pub fn hessian_scale(&self) -> f64 {
        self.hessian6
            .iter()
            .map(|h| {
                self.rows
                    .iter()
                    .map(|&r| h.row(r).norm_squared())
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
    }

    /// `T₀ = uᵀ D³f(n, n, n)`: the third derivative of `d` along the straight joint path
    /// `q₀ + s n`, computed analytically. The Hessian formula is bilinear in the Jacobian's
    /// columns, so its derivative along `n` is the same formula applied to `(J̇, J)` and `(J, J̇)`
    /// with `J̇ = Σ_l n_l ∂J/∂q_l`.
    #[must_use]
    pub fn third_order(&self, u: &DVector<f64>, dir: &DVector<f64>) -> f64 {
        let u6 = self.embed(u);
        let n = self.jacobian6.ncols();
        let mut jdot = Matrix6xX::zeros(n);
        for (l, h) in self.hessian6.iter().enumerate() {
            jdot += h * dir[l];
        }
        let mut total = 0.0;
        for k in 0..n {
            for j in 0..n {
                let weight = dir[k] * dir[j];
                if weight == 0.0 {
                    continue;
                }
                let (v1, w1) = hessian_column(&jdot, k, &self.jacobian6, j);
                let (v2, w2) = hessian_column(&self.jacobian6, k, &jdot, j);
                let v = v1 + v2;
                let w = w1 + w2;
                total += weight * (u6.fixed_rows::<3>(0).dot(&v) + u6.fixed_rows::<3>(3).dot(&w));
            }
        }
        total
    }
}

/// The symmetric part `(Θ + Θᵀ)/2`; only it enters `d̈ = q̇ᵀ Θ q̇`.
#[must_use]
pub fn symmetric_part(theta: &DMatrix<f64>) -> DMatrix<f64> {
    (theta + theta.transpose()) * 0.5
}

/// `A = Nᵀ Θ N`, symmetrised ((n − r) square).
#[must_use]
pub fn quadratic_coefficient(n: &DMatrix<f64>, theta: &DMatrix<f64>) -> DMatrix<f64> {
    n.transpose() * symmetric_part(theta) * n
}

/// `B = Ẏᵀ Mᵀ (Θ + Θᵀ) N` (a row of length n − r, returned as a vector).
#[must_use]
pub fn linear_coefficient(
    m: &DMatrix<f64>,
    n: &DMatrix<f64>,
    theta: &DMatrix<f64>,
    ydot: &DVector<f64>,
) -> DVector<f64> {
    let sum = theta + theta.transpose();
    (n.transpose() * sum.transpose() * (m * ydot)).into_owned()
}

/// `C = Ẏᵀ Mᵀ Θ M Ẏ`.
#[must_use]
pub fn constant_coefficient(m: &DMatrix<f64>, theta: &DMatrix<f64>, ydot: &DVector<f64>) -> f64 {
    let qdot = m * ydot;
    qdot.dot(&(theta.transpose() * &qdot))
}

/// The mixed term `c` of §6 for the unit null direction `dir`: along `q₀ + s·dir + ½s²w`,
/// `d''' = T₀ + 3 cᵀw` with `c = (Θ + 2Θᵀ) dir / 3`.
///
/// For tasks of position rows `Θ` is symmetric and this is THEORY.md's `c = Θ_sym N`; for rows
/// of angular velocity `Θ` is not symmetric (the Lie bracket of the joint twists) and the exact
/// third derivative of `d = ∫uᵀJ q̇ dt` weighs `Θ` and `Θᵀ` as written here.
#[must_use]
pub fn mixed_coefficient(theta: &DMatrix<f64>, dir: &DVector<f64>) -> DVector<f64> {
    (theta * dir + theta.transpose() * dir * 2.0) / 3.0
}
