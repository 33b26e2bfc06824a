//! The fibre oracle of THEORY.md §6–§7: which sides of a lost direction the tool reaches while
//! the regular task rows are held, read off the traced fibre. Built only from the robot's forward
//! kinematics, its base-frame Jacobian and nalgebra's SVD; nothing from singid's analysis.
//!
//! - [`TaskMap`]: the task as a map `f(q)` (tool point position, rotation vector of `R R₀ᵀ`),
//!   whose Jacobian at `q₀` equals the geometric Jacobian's task rows; evaluated for the fibre
//!   as a quadrature of that Jacobian ([`TaskMap::displacement`]), accurate relative to the
//!   displacement.
//! - [`Fibre`]: the task Jacobian's SVD frozen at `q₀`, split into regular directions `U_r`,
//!   lost directions `U_l` and an orthonormal null basis `Q`; [`Fibre::trace`] solves by Newton
//!   for the point `q(s)` with `U_rᵀ(f(q) − f(q₀)) = 0` and `Qᵀ(q − q₀) = s·x`.
//! - [`sides`] / [`sides_along`] / [`sides_over`]: the verdict from the signs of the lost
//!   component `d(s) = uᵀ(f(q(s)) − f(q₀))` at [`SIDE_STEPS`].
//! - [`cubic_coefficient`], [`second_order_lost`], [`quadratic_form`]: `κ`, `(xᵀA_k x)_k` and
//!   the matrix of `A_k` from the traced fibre by Richardson extrapolation.
//! - [`locate_cusp`]: Newton in two joints onto `det J = 0` and `A = 0`.
//!
//! Units: lengths in metres, angles in radians; `s` is the null coordinate (joint-space length
//! along the unit null direction).

#![allow(dead_code)]

use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, UnitQuaternion, Vector2, Vector3};
use singid::{Frame, Robot};

use super::{svd, task_jacobian};

/// The null coordinates at which [`sides_along`] reads `d(s)`.
pub const SIDE_STEPS: [f64; 4] = [-2e-2, -5e-3, 5e-3, 2e-2];

/// `|d| ≤ D_ZERO` (metres or radians) counts as no motion along `u`. The verdict reads `d`
/// with its linear term `s·d'(0)` removed (`d'(0) = uᵀJ(q₀)N`, about `σ_min(q₀)`, `1e-12 σ_1`
/// at a located singularity), which leaves rounding: about `1e-17` for arms of unit size.
pub const D_ZERO: f64 = 1e-12;

/// `|d| ≥ D_SIGNIFICANT` counts as a side reached. The weakest fold met, the PUMA 560's folded
/// elbow (`A_unit ≈ −7.4e-7`), gives `|d(5e-3)| ≈ 9e-12`.
pub const D_SIGNIFICANT: f64 = 2e-12;

/// `σ_min(q(s)) ≤ SIGMA_ZERO_RTOL · σ_1(q₀)` counts as still singular (a self-motion).
pub const SIGMA_ZERO_RTOL: f64 = 1e-9;

/// A traced point is on the fibre when its residual (task rows and null coordinate) is under
/// this (metres or radians).
pub const RESIDUAL_TOL: f64 = 1e-13;

const MAX_NEWTON_STEPS: usize = 40;

/// Rotation vector `φ` (radians, `|φ| ≤ π`) of a unit quaternion: `exp([φ]×)` is its rotation.
fn rotation_vector(rotation: &UnitQuaternion<f64>) -> Vector3<f64> {
    rotation.scaled_axis()
}

/// `J_l⁻¹(φ)`, the inverse left Jacobian of SO(3): `φ̇ = J_l⁻¹(φ) ω` for `R = exp([φ]×) R₀` and
/// the angular velocity `ω` of R in the base frame (`Ṙ Rᵀ = [ω]×`).
fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let k = phi.cross_matrix();
    // (1 − (θ/2) cot(θ/2)) / θ², by its series where the closed form cancels.
    let b = if theta < 1e-2 {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    };
    Matrix3::identity() - k * 0.5 + k * k * b
}

/// The task as a map relative to `q₀`: rows `rows` (a subset of `0..6`, in the order given) of
/// `[p(q) − p(q₀); log(R(q) R(q₀)ᵀ)]`, `p` the tool point and `R` the tool orientation, both in
/// the base frame. `f(q₀) = 0`, and its Jacobian at `q₀` is the geometric Jacobian's rows.
pub struct TaskMap<'a> {
    robot: &'a Robot,
    rows: Vec<usize>,
    q0: DVector<f64>,
    p0: Vector3<f64>,
    r0_inverse: UnitQuaternion<f64>,
}

impl<'a> TaskMap<'a> {
    /// The map of task rows `rows` relative to the configuration `q0`.
    pub fn new(robot: &'a Robot, rows: &[usize], q0: &[f64]) -> Self {
        let pose = robot.fk(q0).expect("valid q0");
        Self {
            robot,
            rows: rows.to_vec(),
            q0: DVector::from_column_slice(q0),
            p0: pose.translation.vector,
            r0_inverse: pose.rotation.inverse(),
        }
    }

    /// The robot.
    pub fn robot(&self) -> &'a Robot {
        self.robot
    }

    /// The task rows.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// `f(q)` (length m); `None` where the kinematics fail (non-finite q).
    pub fn value(&self, q: &[f64]) -> Option<DVector<f64>> {
        let pose = self.robot.fk(q).ok()?;
        let p = pose.translation.vector - self.p0;
        let phi = rotation_vector(&(pose.rotation * self.r0_inverse));
        Some(DVector::from_iterator(
            self.rows.len(),
            self.rows.iter().map(|&r| if r < 3 { p[r] } else { phi[r - 3] }),
        ))
    }

    /// `f(q) = ∫₀¹ ∂f/∂q(q₀ + τΔ) Δ dτ` with `Δ = q − q₀`, by 5-point Gauss–Legendre on 4
    /// panels: the value of [`TaskMap::value`], but with rounding relative to the displacement
    /// (about `ε‖J‖‖Δ‖`) instead of to the tool's distance from the base (`ε‖p‖`, about `1e-15`
    /// for arms of unit size), which limits a cubic fit of `d`. The integrand is a smooth
    /// function of τ; for `‖Δ‖ ≤ 0.1` the quadrature error is far below rounding.
    pub fn displacement(&self, q: &[f64]) -> Option<DVector<f64>> {
        const PANELS: usize = 4;
        let delta = DVector::from_column_slice(q) - &self.q0;
        let mut total = DVector::zeros(self.rows.len());
        let h = 1.0 / PANELS as f64;
        for p in 0..PANELS {
            let mid = (p as f64 + 0.5) * h;
            for (x, w) in super::GAUSS {
                let at = &self.q0 + &delta * (mid + 0.5 * h * x);
                total += self.jacobian(at.as_slice())? * &delta * (0.5 * h * w);
            }
        }
        Some(total)
    }

    /// `∂f/∂q` at q (m × n): the linear rows of the base-frame Jacobian and `J_l⁻¹(φ) J_ω` for
    /// the rotation-vector rows.
    pub fn jacobian(&self, q: &[f64]) -> Option<DMatrix<f64>> {
        let pose = self.robot.fk(q).ok()?;
        let phi = rotation_vector(&(pose.rotation * self.r0_inverse));
        let j = self.robot.jacobian(q, Frame::Base).ok()?;
        let angular = left_jacobian_inverse(&phi) * j.fixed_rows::<3>(3);
        Some(DMatrix::from_fn(self.rows.len(), j.ncols(), |i, c| {
            let r = self.rows[i];
            if r < 3 {
                j[(r, c)]
            } else {
                angular[(r - 3, c)]
            }
        }))
    }
}

/// One point of a traced fibre.
#[derive(Debug, Clone)]
pub struct FibrePoint {
    /// The configuration `q(s)` (n).
    pub q: DVector<f64>,
    /// The lost components `U_lᵀ(f(q(s)) − f(q₀))` (k = m − r), metres or radians.
    pub lost: DVector<f64>,
    /// Smallest singular value of the geometric task Jacobian at `q(s)`.
    pub sigma_min: f64,
    /// Norm of the Newton residual at `q(s)`.
    pub residual: f64,
}

impl FibrePoint {
    /// `d(s) = uᵀ(f(q(s)) − f(q₀))`, the first lost component.
    pub fn d(&self) -> f64 {
        self.lost[0]
    }
}

/// The fibre of the regular task rows through `q₀`, with the SVD of the task Jacobian frozen
/// at `q₀`.
pub struct Fibre<'a> {
    map: TaskMap<'a>,
    q0: DVector<f64>,
    /// Singular values of the task Jacobian at `q₀`, descending (m).
    pub sigma: DVector<f64>,
    /// Rank r: the number of `σ_i > rank_rtol · σ_1`.
    pub rank: usize,
    /// Regular left singular vectors `U_r` (m × r).
    pub regular: DMatrix<f64>,
    /// Lost left singular vectors `U_l` (m × (m − r)); for corank 1, `u`.
    pub lost: DMatrix<f64>,
    /// Orthonormal null basis `Q` of the task Jacobian at `q₀` (n × (n − r)); for `n = m` and
    /// corank 1, the unit null vector `N`.
    pub null: DMatrix<f64>,
}

impl<'a> Fibre<'a> {
    /// The split at `q0` of the task rows `rows`, with rank tolerance `rank_rtol · σ_1`.
    /// Panics unless `m ≤ n` and the rank is below m.
    pub fn new(robot: &'a Robot, rows: &[usize], q0: &[f64], rank_rtol: f64) -> Self {
        let j = task_jacobian(robot, q0, rows);
        let (m, n) = j.shape();
        let thin = svd(&j);
        let rank = thin
            .sigma
            .iter()
            .filter(|&&s| s > rank_rtol * thin.sigma[0])
            .count();
        assert!(rank < m, "q0 is not singular: σ = {}", thin.sigma.transpose());
        // The full right basis from the SVD of J padded with zero rows to n × n.
        let mut square = DMatrix::zeros(n, n);
        square.rows_mut(0, m).copy_from(&j);
        let full = square.svd(false, true);
        let v = full.v_t.expect("V computed").transpose();
        Self {
            map: TaskMap::new(robot, rows, q0),
            q0: DVector::from_column_slice(q0),
            regular: thin.u.columns(0, rank).into_owned(),
            lost: thin.u.columns(rank, m - rank).into_owned(),
            null: v.columns(rank, n - rank).into_owned(),
            sigma: thin.sigma,
            rank,
        }
    }

    /// `m − r`.
    pub fn corank(&self) -> usize {
        self.lost.ncols()
    }

    /// The singular configuration `q₀`.
    pub fn q0(&self) -> &DVector<f64> {
        &self.q0
    }

    /// The task map relative to `q₀`.
    pub fn map(&self) -> &TaskMap<'a> {
        &self.map
    }

    /// Flips the first lost direction `u` so that `uᵀ reference ≥ 0` (reference of length m);
    /// returns `|uᵀ reference| / ‖reference‖`, 1 when both name the same line.
    pub fn orient(&mut self, reference: &DVector<f64>) -> f64 {
        let dot = self.lost.column(0).dot(reference);
        if dot < 0.0 {
            self.lost.column_mut(0).neg_mut();
        }
        dot.abs() / reference.norm()
    }

    /// Residual `[U_rᵀ f(q); Qᵀ(q − q₀) − target]` and its Jacobian `[U_rᵀ ∂f/∂q; Qᵀ]` (n × n).
    fn system(&self, q: &DVector<f64>, target: &DVector<f64>) -> Option<(DVector<f64>, DMatrix<f64>)> {
        let (n, r) = (self.q0.len(), self.rank);
        let f = self.map.displacement(q.as_slice())?;
        let jf = self.map.jacobian(q.as_slice())?;
        let mut residual = DVector::zeros(n);
        residual
            .rows_mut(0, r)
            .copy_from(&(self.regular.transpose() * &f));
        residual
            .rows_mut(r, n - r)
            .copy_from(&(self.null.transpose() * (q - &self.q0) - target));
        let mut g = DMatrix::zeros(n, n);
        g.rows_mut(0, r).copy_from(&(self.regular.transpose() * &jf));
        g.rows_mut(r, n - r).copy_from(&self.null.transpose());
        Some((residual, g))
    }

    /// The fibre point with null coordinate `Qᵀ(q − q₀) = s·x` (`x` of length `n − r`, a unit
    /// vector for `s` to be a length), by Newton from `q₀ + sQx` until the step stalls at
    /// rounding, `f` evaluated by [`TaskMap::displacement`]; `None` if Newton fails or ends with
    /// a residual above [`RESIDUAL_TOL`]. Meant for `|s| ≤ 0.1`.
    pub fn trace(&self, x: &DVector<f64>, s: f64) -> Option<FibrePoint> {
        assert_eq!(x.len(), self.null.ncols(), "x lives in the null space");
        let target = x * s;
        let mut q = &self.q0 + &self.null * &target;
        let mut previous = f64::INFINITY;
        for _ in 0..MAX_NEWTON_STEPS {
            let (residual, g) = self.system(&q, &target)?;
            let step = g.lu().solve(&residual)?;
            let size = step.norm();
            if !size.is_finite() {
                return None;
            }
            q -= step;
            // Quadratic convergence ends at rounding, where steps stop shrinking.
            if size <= 1e-15 || (size <= 1e-12 && size >= 0.5 * previous) {
                break;
            }
            previous = size;
        }
        let (residual, _) = self.system(&q, &target)?;
        let residual = residual.norm();
        if residual > RESIDUAL_TOL {
            return None;
        }
        let lost = self.lost.transpose() * self.map.displacement(q.as_slice())?;
        let rows = self.map.rows();
        let sigma = svd(&task_jacobian(self.map.robot(), q.as_slice(), rows)).sigma;
        Some(FibrePoint {
            sigma_min: sigma[rows.len() - 1],
            q,
            lost,
            residual,
        })
    }

    /// `d'(0) = uᵀ J(q₀) Q x` (u the first lost direction): the linear term of `d` along the
    /// null rate `Qx`, zero at an exact singularity.
    pub fn slope(&self, x: &DVector<f64>) -> f64 {
        let j = task_jacobian(self.map.robot(), self.q0.as_slice(), self.map.rows());
        self.lost.column(0).dot(&(j * (&self.null * x)))
    }

    /// The unit null coordinate of a non-redundant corank-1 fibre.
    fn unit_x(&self) -> DVector<f64> {
        assert_eq!(self.null.ncols(), 1, "n = m and corank 1");
        DVector::from_element(1, 1.0)
    }
}

/// What the traced fibre says about the sides of `u`.
#[allow(clippy::enum_variant_names)] // `BothSides` reads better than `Both`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sides {
    /// `d` has one sign (`+1.0` or `−1.0`, along the oriented `u`) on both sides of `s = 0`: a
    /// fold, feasible toward `sign·u` only.
    OneSide(f64),
    /// `d` changes sign with s: both sides reachable.
    BothSides,
    /// `|d| ≤ D_ZERO` at every step and `σ_min` stays at zero: a self-motion.
    Stationary,
    /// None of the above (a marginal case, or the steps are too large for the local terms).
    Unclear,
}

/// `d` and `σ_min` at [`SIDE_STEPS`] with the verdict.
#[derive(Debug, Clone, Copy)]
pub struct SidesReport {
    /// `d(s)` at each step (metres or radians), as traced.
    pub d: [f64; 4],
    /// `d'(0) = uᵀJ(q₀)x` for the null rate `Qx`: zero at an exact singularity.
    pub slope: f64,
    /// `σ_min` of the task Jacobian at `q(s)`.
    pub sigma_min: [f64; 4],
    /// The verdict.
    pub verdict: Sides,
}

/// The verdict from `d` (at [`SIDE_STEPS`], linear term removed) and `σ_min` along one fibre
/// curve, `sigma_1` the largest singular value at `q₀`.
fn verdict(d: &[f64; 4], sigma_min: &[f64; 4], sigma_1: f64) -> Sides {
    if d.iter().all(|v| v.abs() <= D_ZERO) && sigma_min.iter().all(|&s| s <= SIGMA_ZERO_RTOL * sigma_1) {
        return Sides::Stationary;
    }
    let significant = d.iter().all(|v| v.abs() >= D_SIGNIFICANT);
    // |d| grows outward on both sides, as a local power law does.
    let grows = d[0].abs() > d[1].abs() && d[3].abs() > d[2].abs();
    if !(significant && grows) {
        return Sides::Unclear;
    }
    let positive = d.map(|v| v > 0.0);
    if positive.iter().all(|&p| p == positive[0]) {
        Sides::OneSide(if positive[0] { 1.0 } else { -1.0 })
    } else if positive[0] == positive[1] && positive[2] == positive[3] && positive[0] != positive[2] {
        Sides::BothSides
    } else {
        Sides::Unclear
    }
}

/// The sides reached along the fibre curve `Qᵀ(q − q₀) = s·x` (x a unit vector of length
/// `n − r`), lost direction `u` = the first column of `U_l`; `None` if a trace fails.
pub fn sides_along(fibre: &Fibre, x: &DVector<f64>) -> Option<SidesReport> {
    let slope = fibre.slope(x);
    let mut d = [0.0; 4];
    let mut sigma_min = [0.0; 4];
    for (i, &s) in SIDE_STEPS.iter().enumerate() {
        let point = fibre.trace(x, s)?;
        d[i] = point.d();
        sigma_min[i] = point.sigma_min;
    }
    let nonlinear = std::array::from_fn(|i| d[i] - SIDE_STEPS[i] * slope);
    Some(SidesReport {
        d,
        slope,
        sigma_min,
        verdict: verdict(&nonlinear, &sigma_min, fibre.sigma[0]),
    })
}

/// [`sides_along`] the unit null vector of a non-redundant corank-1 fibre.
pub fn sides(fibre: &Fibre) -> Option<SidesReport> {
    sides_along(fibre, &fibre.unit_x())
}

/// The union of [`sides_along`] over several null directions (a redundant arm's fibre is
/// `n − m + 1`-dimensional): both signs anywhere give [`Sides::BothSides`]; otherwise any
/// unclear direction gives [`Sides::Unclear`]; one sign everywhere gives [`Sides::OneSide`];
/// stationary everywhere, [`Sides::Stationary`]. `None` if a trace fails.
pub fn sides_over(fibre: &Fibre, directions: &[DVector<f64>]) -> Option<(Sides, Vec<SidesReport>)> {
    let reports = directions
        .iter()
        .map(|x| sides_along(fibre, x))
        .collect::<Option<Vec<_>>>()?;
    let signs: Vec<f64> = reports
        .iter()
        .filter_map(|r| match r.verdict {
            Sides::OneSide(sign) => Some(sign),
            _ => None,
        })
        .collect();
    let both = reports.iter().any(|r| r.verdict == Sides::BothSides)
        || (signs.contains(&1.0) && signs.contains(&-1.0));
    let verdict = if both {
        Sides::BothSides
    } else if reports.iter().all(|r| r.verdict == Sides::Stationary) {
        Sides::Stationary
    } else if signs.len() == reports.len() {
        Sides::OneSide(signs[0])
    } else {
        Sides::Unclear
    };
    Some((verdict, reports))
}

/// `κ` of `d(s) = ½As² + κs³/6 + O(s⁴)` on a non-redundant corank-1 fibre (unit N, oriented
/// u): `6(odd(s) − s·d'(0))/s³ = κ + O(s²)`, `odd(s) = ½(d(s) − d(−s))` and
/// `d'(0) = uᵀ ∂f/∂q(q₀) N` (rounding-size at a located singularity), extrapolated once over `s`
/// and `s/2`. Error `O(s⁴)`; `None` if a trace fails.
pub fn cubic_coefficient(fibre: &Fibre, s: f64) -> Option<f64> {
    let x = fibre.unit_x();
    let slope = fibre.slope(&x);
    let at = |s: f64| -> Option<f64> {
        let odd = 0.5 * (fibre.trace(&x, s)?.d() - fibre.trace(&x, -s)?.d());
        Some(6.0 * (odd - s * slope) / s.powi(3))
    };
    Some(super::richardson(at(s)?, at(0.5 * s)?))
}

/// `(xᵀA_k x)_k` over the lost directions (length k): `(l(s) + l(−s))/s²` for the lost
/// components `l(s)` on the fibre curve `Qᵀ(q − q₀) = s·x`, extrapolated once over `s` and
/// `s/2`. Error `O(s⁴)`; `None` if a trace fails.
pub fn second_order_lost(fibre: &Fibre, x: &DVector<f64>, s: f64) -> Option<DVector<f64>> {
    let at = |s: f64| -> Option<DVector<f64>> {
        Some((fibre.trace(x, s)?.lost + fibre.trace(x, -s)?.lost) / (s * s))
    };
    let (full, half) = (at(s)?, at(0.5 * s)?);
    Some((half * 4.0 - full) / 3.0)
}

/// The symmetric `(n − r) × (n − r)` matrix of `x ↦ xᵀA_k x` for lost direction `k` in the
/// null basis `Q`, by polarisation of [`second_order_lost`] over the basis vectors (error
/// `O(s⁴)`); `None` if a trace fails.
pub fn quadratic_form(fibre: &Fibre, k: usize, s: f64) -> Option<DMatrix<f64>> {
    let dim = fibre.null.ncols();
    let unit = |i: usize| DVector::from_fn(dim, |r, _| if r == i { 1.0 } else { 0.0 });
    let form = |x: &DVector<f64>| second_order_lost(fibre, x, s).map(|l| l[k]);
    let mut m = DMatrix::zeros(dim, dim);
    for i in 0..dim {
        m[(i, i)] = form(&unit(i))?;
        for j in 0..i {
            let off = (form(&(unit(i) + unit(j)))? - form(&(unit(i) - unit(j)))?) / 4.0;
            m[(i, j)] = off;
            m[(j, i)] = off;
        }
    }
    Some(m)
}

/// `(det J, A)` at q for a square task (n = m), with `u`, `N` the singular vectors of `σ_min`
/// oriented along `u_ref`, `n_ref`, and `A = uᵀ D²f(N, N)`: the derivative of `∂f/∂q(q + tN) N`
/// at `t = 0` by central differences (h = 1e-3, 5e-4) and one Richardson level (error
/// `O(h⁴) ≈ 1e-12`, rounding about `1e-13` for arms of unit size).
fn det_and_a(
    robot: &Robot,
    rows: &[usize],
    q: &[f64],
    u_ref: &DVector<f64>,
    n_ref: &DVector<f64>,
) -> Option<Vector2<f64>> {
    let j = task_jacobian(robot, q, rows);
    let m = j.nrows();
    let thin = svd(&j);
    let mut u = thin.u.column(m - 1).into_owned();
    let mut nv = thin.v.column(m - 1).into_owned();
    if u.dot(u_ref) < 0.0 {
        u.neg_mut();
    }
    if nv.dot(n_ref) < 0.0 {
        nv.neg_mut();
    }
    let map = TaskMap::new(robot, rows, q);
    let q = DVector::from_column_slice(q);
    let derivative = |h: f64| -> Option<f64> {
        let plus = map.jacobian((&q + &nv * h).as_slice())? * &nv;
        let minus = map.jacobian((&q - &nv * h).as_slice())? * &nv;
        Some(u.dot(&(plus - minus)) / (2.0 * h))
    };
    let a = super::richardson(derivative(1e-3)?, derivative(5e-4)?);
    Some(Vector2::new(j.determinant(), a))
}

/// From `start`, Newton in the two joints `joints` (the others fixed) onto `det J = 0` and
/// `A = 0` for a square task (n = m): a cusp or an impostor of THEORY.md §6. The 2 × 2 Jacobian
/// is a central difference (step 1e-7). Returns `None` unless it converges within 40 steps to
/// `|det J| ≤ 1e-13` and `|A| ≤ 1e-10`.
pub fn locate_cusp(robot: &Robot, rows: &[usize], start: &[f64], joints: [usize; 2]) -> Option<Vec<f64>> {
    let thin = svd(&task_jacobian(robot, start, rows));
    let m = rows.len();
    let (u_ref, n_ref) = (
        thin.u.column(m - 1).into_owned(),
        thin.v.column(m - 1).into_owned(),
    );
    let eval = |q: &[f64]| det_and_a(robot, rows, q, &u_ref, &n_ref);
    let mut q = start.to_vec();
    for _ in 0..40 {
        let value = eval(&q)?;
        let mut jacobian = Matrix2::zeros();
        for (col, &k) in joints.iter().enumerate() {
            let h = 1e-7;
            let (mut plus, mut minus) = (q.clone(), q.clone());
            plus[k] += h;
            minus[k] -= h;
            jacobian.set_column(col, &((eval(&plus)? - eval(&minus)?) / (2.0 * h)));
        }
        let step = jacobian.lu().solve(&value)?;
        for (col, &k) in joints.iter().enumerate() {
            q[k] -= step[col];
        }
        if !step.norm().is_finite() {
            return None;
        }
        if step.norm() <= 1e-14 {
            break;
        }
    }
    let value = eval(&q)?;
    (value[0].abs() <= 1e-13 && value[1].abs() <= 1e-10).then_some(q)
}
