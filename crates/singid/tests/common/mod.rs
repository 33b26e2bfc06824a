//! Numerical tools for the analysis tests, independent of the code under test: they use only the
//! robot's forward kinematics, its Jacobian and (to step onto the singular set) its Hessian, and
//! nalgebra's SVD rather than the faer SVD the analysis uses.
//!
//! - [`locate_singular`]: Newton steps on `σ_min` onto the singular set.
//! - [`line_displacement`]: `X(s) = ∫₀ˢ J(q(τ)) q'(τ) dτ` along `q(τ) = q₀ + τa + ½τ²b` by
//!   composite Gauss–Legendre quadrature. For position rows this is the displacement of the tool
//!   point; for angular rows it is the integrated angular velocity, the `d = ∫uᵀJ q̇` of
//!   THEORY.md §4–§6.
//! - [`fibre_displacement`]: the same integral along the fibre `U_rᵀJ(q) q' = 0` (THEORY.md §4),
//!   integrated with RK4.
//! - [`spherical_wrist_poses`]: the PUMA 560's and the paper's robot's arm-and-wrist
//!   singularities (corank 2 where `sin θ₄ = 0`).

pub mod cusp;
pub mod fibre;

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::{Frame, Robot};

/// A seeded generator.
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// The PUMA 560 on its elbow singularity `a₃s₃ + d₄c₃ = 0` and the paper's robot with
/// θ₃ = π/2, both with the given θ₄ and θ₅ = 0 (the other angles drawn from `rng`, PUMA first):
/// a spherical wrist at the tool point makes `det J = det J_arm · det J_wrist` vanish twice, and
/// the rank drops to 4 where `sin θ₄ = 0`.
pub fn spherical_wrist_poses(rng: &mut StdRng, theta4: f64) -> [(Robot, Vec<f64>); 2] {
    let elbow = (-0.4318_f64).atan2(0.0203);
    let puma = vec![
        rng.random_range(-2.0..2.0),
        rng.random_range(-1.5..1.5),
        elbow,
        theta4,
        0.0,
        0.3,
    ];
    let paper = vec![0.1, rng.random_range(-PI..PI), PI / 2.0, theta4, 0.0, -0.4];
    [
        (singid::catalog::puma560(), puma),
        (
            singid::catalog::paper(singid::catalog::PaperParams::default()).unwrap(),
            paper,
        ),
    ]
}

/// A uniformly random configuration inside the joint limits, `margin` (a fraction of the range)
/// away from either bound; ±π for an unlimited joint.
pub fn random_q(robot: &Robot, rng: &mut StdRng, margin: f64) -> Vec<f64> {
    robot
        .joints()
        .iter()
        .map(|joint| match joint.limits {
            Some(l) => {
                let pad = margin * (l.upper - l.lower);
                rng.random_range(l.lower + pad..=l.upper - pad)
            }
            None => rng.random_range(-PI..=PI),
        })
        .collect()
}

/// Whether `q` lies inside the joint limits.
pub fn within_limits(robot: &Robot, q: &[f64]) -> bool {
    robot
        .joints()
        .iter()
        .zip(q)
        .all(|(joint, &qi)| joint.limits.is_none_or(|l| l.lower <= qi && qi <= l.upper))
}

/// The task rows of the base-frame Jacobian at `q` (m × n).
pub fn task_jacobian(robot: &Robot, q: &[f64], rows: &[usize]) -> DMatrix<f64> {
    let j = robot.jacobian(q, Frame::Base).expect("valid q");
    DMatrix::from_fn(rows.len(), j.ncols(), |i, c| j[(rows[i], c)])
}

/// Singular values (descending) and singular vectors from nalgebra's SVD.
pub struct ThinSvd {
    /// Singular values `σ_1 ≥ … ≥ σ_m`.
    pub sigma: DVector<f64>,
    /// Left singular vectors (m × m).
    pub u: DMatrix<f64>,
    /// The first m right singular vectors (n × m).
    pub v: DMatrix<f64>,
}

/// nalgebra's SVD of a task Jacobian `j` (m × n, `m ≤ n`).
pub fn svd(j: &DMatrix<f64>) -> ThinSvd {
    assert!(
        j.nrows() <= j.ncols(),
        "tasks here never have more rows than joints"
    );
    let svd = j.clone().svd(true, true);
    ThinSvd {
        sigma: svd.singular_values,
        u: svd.u.expect("U computed"),
        v: svd.v_t.expect("V computed").transpose(),
    }
}

/// From `start`, Newton steps on `σ_m` (the m-th singular value of the task Jacobian):
/// `q ← q − σ_m g/‖g‖²` with `g_k = u_mᵀ (∂J/∂q_k) v_m`, each step at most 0.2 in norm, until
/// `σ_m < 1e-13 σ_1`. Returns `None` when it leaves the joint limits or does not converge in 60
/// steps.
pub fn locate_singular(robot: &Robot, rows: &[usize], start: &[f64]) -> Option<Vec<f64>> {
    let m = rows.len();
    let n = robot.dof();
    let mut q = start.to_vec();
    for _ in 0..60 {
        let j = task_jacobian(robot, &q, rows);
        let svd = svd(&j);
        let sigma = svd.sigma[m - 1];
        if sigma < 1e-13 * svd.sigma[0] {
            return Some(q);
        }
        let (um, vm) = (svd.u.column(m - 1), svd.v.column(m - 1));
        let h = robot.hessian(&q, Frame::Base).expect("valid q");
        let g = DVector::from_fn(n, |k, _| {
            (0..m)
                .map(|i| um[i] * (0..n).map(|c| h[k][(rows[i], c)] * vm[c]).sum::<f64>())
                .sum::<f64>()
        });
        let mut step = &g * (sigma / g.norm_squared());
        if step.norm() > 0.2 {
            step *= 0.2 / step.norm();
        }
        for (qi, si) in q.iter_mut().zip(step.iter()) {
            *qi -= si;
        }
        if !within_limits(robot, &q) {
            return None;
        }
    }
    None
}

/// Nodes and weights of 5-point Gauss–Legendre quadrature on `[-1, 1]`.
const GAUSS: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// `X(s) = ∫₀ˢ J(q(τ)) q'(τ) dτ` (task rows) along `q(τ) = q₀ + τa + ½τ²b`, by 5-point
/// Gauss–Legendre on 4 panels (exact for polynomials of degree 9 per panel; the integrand is a
/// trigonometric polynomial in τ, so the error is far below rounding for `|s| ≤ 0.1`).
pub fn line_displacement(
    robot: &Robot,
    rows: &[usize],
    q0: &[f64],
    a: &DVector<f64>,
    b: &DVector<f64>,
    s: f64,
) -> DVector<f64> {
    const PANELS: usize = 4;
    let mut total = DVector::zeros(rows.len());
    let h = s / PANELS as f64;
    for p in 0..PANELS {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in GAUSS {
            let tau = mid + 0.5 * h * x;
            let q: Vec<f64> = (0..q0.len())
                .map(|i| q0[i] + tau * a[i] + 0.5 * tau * tau * b[i])
                .collect();
            let rate = a + b * tau;
            total += task_jacobian(robot, &q, rows) * rate * (0.5 * h * w);
        }
    }
    total
}

/// The unit null vector `x` of the `(n−1) × n` matrix `m` with `rᵀx > 0`, from the square system
/// `[m; rᵀ] x = e_n`: a smooth function of `m` wherever `rᵀx ≠ 0`, so it never flips sign along a
/// curve that stays close to `r`.
fn null_direction(m: &DMatrix<f64>, r: &DVector<f64>) -> DVector<f64> {
    let n = m.ncols();
    let mut square = DMatrix::zeros(n, n);
    square.rows_mut(0, n - 1).copy_from(m);
    square.row_mut(n - 1).copy_from(&r.transpose());
    let mut rhs = DVector::zeros(n);
    rhs[n - 1] = 1.0;
    square.lu().solve(&rhs).expect("rank n - 1").normalize()
}

/// Integrates the fibre of the regular task rows through the singular configuration `q0`
/// (non-redundant robots, `n = m`): with `u_r` the first `m−1` left singular vectors at `q0`,
/// `q'(s)` is the unit null vector of `u_rᵀ J(q(s))` on the side of `start` (the null direction
/// at `s = 0`; |s| stays small enough that `q'` never turns away from it by 90°).
/// Returns `X(s) = ∫₀ˢ J(q) q' ds` (task rows), by RK4 with `steps` steps.
pub fn fibre_displacement(
    robot: &Robot,
    rows: &[usize],
    u_r: &DMatrix<f64>,
    q0: &[f64],
    start: &DVector<f64>,
    s: f64,
    steps: usize,
) -> DVector<f64> {
    let reference = start.normalize();
    // The right-hand side: (q', X') at q.
    let rhs = |q: &DVector<f64>| -> (DVector<f64>, DVector<f64>) {
        let j = task_jacobian(robot, q.as_slice(), rows);
        let dq = null_direction(&(u_r.transpose() * &j), &reference);
        let dx = &j * &dq;
        (dq, dx)
    };
    let h = s / steps as f64;
    let mut q = DVector::from_column_slice(q0);
    let mut x = DVector::zeros(rows.len());
    for _ in 0..steps {
        let (k1q, k1x) = rhs(&q);
        let (k2q, k2x) = rhs(&(&q + &k1q * (0.5 * h)));
        let (k3q, k3x) = rhs(&(&q + &k2q * (0.5 * h)));
        let (k4q, k4x) = rhs(&(&q + &k3q * h));
        q += (k1q + &k2q * 2.0 + &k3q * 2.0 + k4q) * (h / 6.0);
        x += (k1x + &k2x * 2.0 + &k3x * 2.0 + k4x) * (h / 6.0);
    }
    x
}

/// Richardson extrapolation of a quantity with error `c·s²`, from its values at `s` and `s/2`.
pub fn richardson(at_s: f64, at_half: f64) -> f64 {
    (4.0 * at_half - at_s) / 3.0
}

/// Two levels of Richardson extrapolation of a quantity with error `c₂s² + c₄s⁴`, from its
/// values at `s`, `s/2` and `s/4`; the result is off by `O(s⁶)`.
pub fn richardson2(at_s: f64, at_half: f64, at_quarter: f64) -> f64 {
    (16.0 * richardson(at_half, at_quarter) - richardson(at_s, at_half)) / 15.0
}
