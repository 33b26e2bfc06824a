//! The second- and third-order terms at a singularity: `Θ`, `A`, `B`, `C` (THEORY.md §4) and the
//! mixed term `c` and cubic term `T₀` (§6) of the task map.
//!
//! With `u` frozen at the singular configuration and `d = uᵀx` the task coordinate along it,
//! `d̈ = q̇ᵀ Θ q̇` where `Θ[k][j] = uᵀ ∂J_j/∂q_k`, and with `q̇ = M Ẏ + N q̇_s`,
//! `d̈ = q̇_sᵀ A q̇_s + B q̇_s + C`.

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

use crate::directional::{self, Twist};
use crate::error::Error;
use crate::kinematics::{base_hessian, base_jacobian};
use crate::model::Robot;

/// Largest magnitude of a Jacobian or Hessian entry that the analysis takes. It squares them
/// (norms, `J Jᵀ`, the SVD's iterations), and the squares must stay far from overflow; lengths
/// this large are a model expressed in the wrong units.
pub const MAX_MAGNITUDE: f64 = 1e150;

/// Column j of a 6 × n matrix of twists as `(v, ω)`.
fn twist_of(m: &Matrix6xX<f64>, j: usize) -> Twist {
    let c = m.column(j);
    ([c[0], c[1], c[2]], [c[3], c[4], c[5]])
}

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
    /// The chain's extent `ℓ` (metres, [`ChainState::extent`]).
    ///
    /// [`ChainState::extent`]: crate::ChainState::extent
    pub extent: f64,
}

impl Derivatives {
    /// Computes J and H at `q` (already validated) for the given task rows.
    ///
    /// # Errors
    /// The errors of [`Robot::local_chain_state`]; [`Error::InvalidParameter`] when an entry of J or H
    /// exceeds [`MAX_MAGNITUDE`].
    pub(crate) fn new(robot: &Robot, q: &[f64], rows: Vec<usize>) -> crate::Result<Self> {
        let state = robot.local_chain_state(q)?;
        let jacobian6 = base_jacobian(robot, &state);
        let hessian6 = base_hessian(&jacobian6);
        // Over the contiguous storage: nalgebra's matrix iterators carry a stride per entry.
        let entries = || {
            jacobian6
                .as_slice()
                .iter()
                .chain(hessian6.iter().flat_map(nalgebra::Matrix::as_slice))
        };
        let bounded = |m: &Matrix6xX<f64>| m.as_slice().iter().all(|x| x.abs() <= MAX_MAGNITUDE);
        if !(bounded(&jacobian6) && hessian6.iter().all(bounded)) {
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
            extent: state.extent(),
        })
    }

    /// The rounding level `ρ` of the kinematics here ([`crate::analysis::rounding_level`]).
    #[must_use]
    pub fn rounding_level(&self) -> f64 {
        crate::analysis::rounding_level(self.jacobian6.norm(), self.extent)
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

    /// The Jacobian's column j as a twist `(v, ω)`.
    fn twist(&self, j: usize) -> Twist {
        twist_of(&self.jacobian6, j)
    }

    /// `J̇ = Σ_l n_l ∂J/∂q_l` (6 × n), from J's columns in O(n) ([`crate::directional`]).
    fn jacobian_rate(&self, dir: &DVector<f64>) -> Matrix6xX<f64> {
        let n = self.jacobian6.ncols();
        let mut rate = Matrix6xX::zeros(n);
        directional::jacobian_rate(
            n,
            |j| self.twist(j),
            dir.as_slice(),
            |j, (v, w)| {
                let mut c = rate.column_mut(j);
                for i in 0..3 {
                    c[i] = v[i];
                    c[i + 3] = w[i];
                }
            },
        );
        rate
    }

    /// `D²f(n, n)` over all six rows: `Σ_k n_k (∂J/∂q_k) n`, the second derivative of the pose
    /// map along the straight joint path `q₀ + s n` (position rows: the tool point's
    /// acceleration; angular rows: `ω̇`, which is the rotation vector's second derivative where
    /// it starts at zero). From J's columns in O(n), by prefix sums.
    #[must_use]
    pub fn second_derivative6(&self, dir: &DVector<f64>) -> Vector6<f64> {
        Vector6::from(directional::second(
            self.jacobian6.ncols(),
            |j| self.twist(j),
            dir.as_slice(),
        ))
    }

    /// `T₀ = uᵀ D³f(n, n, n)` for the task *map* `f` of [`crate::fibre::TaskMap`] (tool point
    /// position, rotation vector of `R R₀ᵀ`): the twist's third derivative
    /// ([`Derivatives::third_order`]) plus `½ u_ω · (ω̇ × ω)` with `ω = J_ω n` and
    /// `ω̇ = D²f(n, n)` over the three angular rows. The correction is that of the rotation
    /// vector, `φ''' = ω'' + ½ ω' × ω` where `φ = 0`; it vanishes when the task holds all three
    /// angular rows (then `J_ω n = 0` at the singularity) or none.
    #[must_use]
    pub fn map_third_order(&self, u: &DVector<f64>, dir: &DVector<f64>) -> f64 {
        self.embed(u).dot(&self.map_third_derivative6(dir))
    }

    /// `D³f(n, n, n)` of the task map over all six rows (see [`Derivatives::map_third_order`],
    /// which is `u₆ ·` this): the twist's third derivative with `½ ω̇ × ω` added to the angular
    /// rows. From J's columns in O(n), by prefix sums.
    #[must_use]
    pub fn map_third_derivative6(&self, dir: &DVector<f64>) -> Vector6<f64> {
        let (n, rate) = (self.jacobian6.ncols(), self.jacobian_rate(dir));
        let rate = |j| twist_of(&rate, j);
        Vector6::from(directional::map_third(n, |j| self.twist(j), rate, dir.as_slice()))
    }

    /// The task rows of a 6-vector (length m).
    #[must_use]
    pub fn task_rows_of(&self, full: &Vector6<f64>) -> DVector<f64> {
        DVector::from_fn(self.rows.len(), |i, _| full[self.rows[i]])
    }

    /// The twist's `uᵀ (d/ds)² [J(q₀ + s n) n]` at `s = 0`, computed analytically: `T₀` of
    /// position rows (see [`Derivatives::map_third_order`] for angular ones). The Hessian formula is bilinear in the Jacobian's
    /// columns, so its derivative along `n` is the same formula applied to `(J̇, J)` and `(J, J̇)`
    /// with `J̇ = Σ_l n_l ∂J/∂q_l`.
    #[must_use]
    pub fn third_order(&self, u: &DVector<f64>, dir: &DVector<f64>) -> f64 {
        self.embed(u).dot(&self.third_derivative6(dir))
    }

    /// The twist's `(d/ds)² [J(q₀ + s n) n]` at `s = 0` over all six rows
    /// ([`Derivatives::third_order`] is `u₆ ·` this), in O(n) from J's columns.
    #[must_use]
    pub fn third_derivative6(&self, dir: &DVector<f64>) -> Vector6<f64> {
        let (n, rate) = (self.jacobian6.ncols(), self.jacobian_rate(dir));
        let rate = |j| twist_of(&rate, j);
        Vector6::from(directional::twist_third(
            n,
            |j| self.twist(j),
            rate,
            dir.as_slice(),
        ))
    }
}

/// The symmetric part `(Θ + Θᵀ)/2`; only it enters `d̈ = q̇ᵀ Θ q̇`.
#[must_use]
pub fn symmetric_part(theta: &DMatrix<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(theta.nrows(), theta.ncols(), |i, j| {
        (theta[(i, j)] + theta[(j, i)]) * 0.5
    })
}

/// `A = Nᵀ Θ N`, symmetrised ((n − r) square).
#[must_use]
pub fn quadratic_coefficient(n: &DMatrix<f64>, theta: &DMatrix<f64>) -> DMatrix<f64> {
    // Products as column dot products (`tr_mul`; the symmetric part is its own transpose):
    // nalgebra's general product of dynamic matrices packs them for a large-matrix kernel.
    n.tr_mul(&symmetric_part(theta).tr_mul(n))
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

/// The mixed term `c = Θ_sym n` of §6 for the unit null direction `n`: `c = uᵀ D²f(n, ·)` for
/// the task map `f` ([`crate::fibre::TaskMap`]), whose second derivative is the symmetric part
/// of the geometric Hessian's quadratic form, for position rows and rotation-vector rows alike.
#[must_use]
pub fn mixed_coefficient(theta: &DMatrix<f64>, dir: &DVector<f64>) -> DVector<f64> {
    (theta * dir + theta.tr_mul(dir)) * 0.5
}

/// The third-order terms of §6 along one unit null direction where `A` vanishes, the regular
/// rows held: `d(s) = ½ A s² + (1/6) κ s³ + O(s⁴)` on the fibre
/// `q(s) = q₀ + s n + ½ s² w₀ + O(s³)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ThirdOrder {
    /// The unit null direction `n` (length n, canonical sign).
    pub direction: DVector<f64>,
    /// `c = Θ_sym n` (length n), the mixed term of the task map.
    pub c: DVector<f64>,
    /// `T₀ = uᵀ D³f(n, n, n)` of the task map.
    pub t0: f64,
    /// The fibre's curvature, the minimum-norm solution `w₀` of `K w₀ = −Y_NN` (length n),
    /// `Y_NN = U_rᵀ D²f(n, n)`: it holds the regular rows at second order. (Any other solution
    /// differs by a null vector `x`, which changes `κ` by `3 cᵀx`, zero where `A` vanishes on
    /// the null space; the minimum-norm one is the partition-free choice.)
    pub w0: DVector<f64>,
    /// `κ = T₀ + 3 cᵀw₀`, the cubic coefficient of `d` on the fibre.
    pub kappa: f64,
    /// The fibre's third-order term, the minimum-norm `w₁` with
    /// `K w₁ = −U_rᵀ (D³f(n, n, n) + 3 D²f(n, w₀))` (length n):
    /// with it the regular rows are held at third order as well; it does not change `κ`
    /// (`uᵀJ = 0`).
    pub w1: DVector<f64>,
}

/// The tolerance under which `κ = T₀ + 3cᵀw₀` counts as zero, from the zero tolerance of `A`,
/// `c` and `T₀`: `c` is only known to within that tolerance, so `3cᵀw₀` to within
/// `3 zero_tolerance·|w₀|`.
#[must_use]
pub fn kappa_tolerance(zero_tolerance: f64, w0_norm: f64) -> f64 {
    zero_tolerance * (1.0 + 3.0 * w0_norm)
}

impl ThirdOrder {
    /// The tolerance under which this `κ` counts as zero ([`kappa_tolerance`]).
    #[must_use]
    pub fn kappa_tolerance(&self, zero_tolerance: f64) -> f64 {
        kappa_tolerance(zero_tolerance, self.w0.norm())
    }

    /// The terms along `dir` for the lost direction `u` (length m), the regular left singular
    /// vectors `u_r` (m × r), the partition's `M` (n × r, `K M = I`), the orthonormal null
    /// basis `null_basis` of K and `Θ` for `u`.
    #[must_use]
    pub fn new(
        derivatives: &Derivatives,
        u: &DVector<f64>,
        u_r: &DMatrix<f64>,
        (m, null_basis): (&DMatrix<f64>, &DMatrix<f64>),
        theta: &DMatrix<f64>,
        dir: DVector<f64>,
    ) -> Self {
        // −K⁺ y: M's solution with its null-space part removed.
        let min_norm = |y: DVector<f64>| {
            let w = -(m * y);
            &w - null_basis * null_basis.tr_mul(&w)
        };
        let c = mixed_coefficient(theta, &dir);
        // D³f(n, n, n) over the six rows, once: T₀ is u's row of it, w₁ needs the task rows.
        let third6 = derivatives.map_third_derivative6(&dir);
        let t0 = derivatives.embed(u).dot(&third6);
        let y_nn = u_r.tr_mul(&derivatives.task_rows_of(&derivatives.second_derivative6(&dir)));
        let w0 = min_norm(y_nn);
        let kappa = t0 + 3.0 * c.dot(&w0);
        // D³f(n, n, n) over the task rows, and D²f(n, w₀) by polarisation of D²f(x, x).
        let cubic = derivatives.task_rows_of(&third6);
        let mixed = (derivatives.second_derivative6(&(&dir + &w0))
            - derivatives.second_derivative6(&(&dir - &w0)))
            * 0.25;
        let w1 = min_norm(u_r.tr_mul(&(cubic + derivatives.task_rows_of(&mixed) * 3.0)));
        Self {
            direction: dir,
            c,
            t0,
            w0,
            kappa,
            w1,
        }
    }
}
