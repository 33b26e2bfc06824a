//! The task as a map of the joints, and the fibres of its regular rows (THEORY.md §6).
//!
//! "Feasible toward ±u" is judged with the regular rows held: on the fibre
//! `{q : Y(q) = Y(q₀)}`, `Y = U_rᵀ f`, the sides the tool reaches are the signs that
//! `d = uᵀ f` takes. Both need `f` itself, not only its derivatives: [`TaskMap`] is the tool
//! point's position and the rotation vector of `R(q) R(q₀)ᵀ`, restricted to the task rows, whose
//! Jacobian at `q₀` is the geometric Jacobian's rows. [`Fibre`] finds its points by Newton's
//! method; `verdict` traces the fibre to tell a self-motion; [`follow_self_motion`] walks a
//! curve of configurations with one tool pose.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Vector3};

use crate::error::Result;
use crate::model::Robot;

pub(crate) mod verdict;
mod walk;

pub(crate) use verdict::{analysis_verdict, AnalysisDirection, FibreVerdict};
pub use walk::{follow_self_motion, Reconfiguration};
pub(crate) use walk::{self_motion_sense, within_limits, OnStack};

/// The task map `f(q)`: rows (of `[p; φ]`) of the tool point's displacement `p(q) − p(q₀)`
/// and the rotation vector `φ(q) = log(R(q) R(q₀)ᵀ)`, both in the base frame, relative to the
/// pose at the reference configuration `q₀`. `f(q₀) = 0`, and `Df(q₀)` is the geometric
/// Jacobian's task rows. A task that drops angular rows is a map only in this form: the
/// integral of the twist along a path is not a function of `q`.
#[derive(Debug, Clone)]
pub struct TaskMap<'a> {
    robot: &'a Robot,
    rows: Vec<usize>,
    reference: Isometry3<f64>,
    /// The chain's extent `ℓ` at `q₀` ([`crate::ChainState::extent`]).
    extent: f64,
}

/// `[a]×`, the cross-product matrix.
fn hat(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The inverse left Jacobian of SO(3) at `φ`: `φ̇ = J_l⁻¹(φ) ω` for `R = exp([φ]×) R₀` turning
/// with base-frame angular velocity `ω`.
pub(crate) fn inverse_left_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let p = hat(phi);
    // (1/θ²)(1 − (θ/2) cot(θ/2)), with its series near 0.
    let coefficient = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else {
        (1.0 - 0.5 * theta / (0.5 * theta).tan()) / (theta * theta)
    };
    Matrix3::identity() - p * 0.5 + p * p * coefficient
}

impl<'a> TaskMap<'a> {
    /// The map of `robot` over the task `rows` (each in `0..6`), relative to the pose at `q0`.
    ///
    /// # Errors
    /// The errors of [`Robot::local_chain_state`] for a bad `q0`.
    pub fn new(robot: &'a Robot, rows: &[usize], q0: &[f64]) -> Result<Self> {
        let state = robot.local_chain_state(q0)?;
        Ok(Self {
            robot,
            rows: rows.to_vec(),
            reference: state.tool,
            extent: state.extent(),
        })
    }

    /// The chain's extent `ℓ` at `q₀` (metres, [`crate::ChainState::extent`]).
    pub(crate) fn extent(&self) -> f64 {
        self.extent
    }

    /// Six rows `[p(q) − p(q₀); φ(q)]` and the rotation vector `φ` for the tool pose `pose`.
    fn full_at(&self, pose: &Isometry3<f64>) -> ([f64; 6], Vector3<f64>) {
        let dp = pose.translation.vector - self.reference.translation.vector;
        let phi = (pose.rotation * self.reference.rotation.inverse()).scaled_axis();
        ([dp.x, dp.y, dp.z, phi.x, phi.y, phi.z], phi)
    }

    /// `f` over the task rows for the tool pose `pose`.
    fn rows_of(&self, pose: &Isometry3<f64>) -> DVector<f64> {
        let (full, _) = self.full_at(pose);
        DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&r| full[r]))
    }

    /// `f(q)` (length m).
    ///
    /// # Errors
    /// The errors of [`Robot::local_chain_state`].
    pub fn value(&self, q: &[f64]) -> Result<DVector<f64>> {
        Ok(self.rows_of(&self.robot.local_chain_state(q)?.tool))
    }

    /// `f(q)` and `Df(q)` (m × n): the geometric Jacobian's rows, the angular ones turned by
    /// `J_l⁻¹(φ)`.
    ///
    /// # Errors
    /// The errors of [`Robot::local_chain_state`].
    pub fn value_and_jacobian(&self, q: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>)> {
        // One pass down the chain for both.
        let state = self.robot.local_chain_state(q)?;
        let (full, phi) = self.full_at(&state.tool);
        let mut j6 = crate::kinematics::base_jacobian(self.robot, &state);
        let turned = inverse_left_jacobian(&phi) * j6.fixed_rows::<3>(3);
        j6.fixed_rows_mut::<3>(3).copy_from(&turned);
        let value = DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&r| full[r]));
        let jac = DMatrix::from_fn(self.rows.len(), j6.ncols(), |i, c| j6[(self.rows[i], c)]);
        Ok((value, jac))
    }
}

/// Newton's iterations at most, and the residual (relative to the task's scale) at which they
/// stop.
pub(crate) const NEWTON_STEPS: usize = 30;

/// Revolute angles of larger magnitude (eight turns) are walked reduced to `(−π, π]`: the
/// spacing of the floats there (`1.4e-14` at 64 rad, `1.5e-11` at 1e5, `1e284` at 1e300)
/// approaches and then swallows the walk's Newton corrections, and at huge angles its steps.
pub(crate) const WALKED_ANGLE: f64 = 16.0 * std::f64::consts::PI;

/// The revolute angle `theta` as the fibre walks it: reduced to `(−π, π]` (`atan2` of its sine
/// and cosine, the same rotation to rounding) beyond [`WALKED_ANGLE`], unchanged otherwise.
pub(crate) fn walked_angle(theta: f64) -> f64 {
    if theta.abs() > WALKED_ANGLE && theta.is_finite() {
        let (sin, cos) = theta.sin_cos();
        sin.atan2(cos)
    } else {
        theta
    }
}
pub(crate) const NEWTON_RTOL: f64 = 1e-14;

/// Newton's residual floor for a chain of extent `ℓ`, relative to `ℓ`: the positions, and so
/// the task map's differences, carry a rounding of a few `ε ℓ` ([`crate::analysis::rounding_level`]).
pub(crate) const NEWTON_POSITION_RTOL: f64 = 16.0 * f64::EPSILON;

/// The residual at which Newton's method on a fibre stops: `NEWTON_RTOL σ₁`, or the rounding of
/// the positions `NEWTON_POSITION_RTOL ℓ` where the chain lies far from the base origin.
pub(crate) fn newton_floor(sigma_max: f64, extent: f64) -> f64 {
    (NEWTON_RTOL * sigma_max.max(f64::MIN_POSITIVE)).max(NEWTON_POSITION_RTOL * extent)
}

/// The fibre `{q : H f(q) = 0}` of the held rows `H f` (`H`: r × m, orthonormal rows) through
/// `q₀`, parametrised by the coordinates `Cᵀ(q − q₀)` along `p = n − r` orthonormal columns `C`
/// (the null basis of `H·Df(q₀)`).
#[derive(Debug, Clone)]
pub struct Fibre<'a> {
    map: TaskMap<'a>,
    held: DMatrix<f64>,
    coordinates: DMatrix<f64>,
    q0: DVector<f64>,
    scale: f64,
}

impl<'a> Fibre<'a> {
    /// The fibre of `map` through `q0` with the rows `held` (r × m) held and `coordinates`
    /// (n × (n − r)) as its parameters; `scale` is the task's length scale (for example `σ_1`),
    /// against which Newton's residual is judged.
    #[must_use]
    pub fn new(
        map: TaskMap<'a>,
        held: DMatrix<f64>,
        coordinates: DMatrix<f64>,
        q0: &[f64],
        scale: f64,
    ) -> Self {
        Self {
            map,
            held,
            coordinates,
            q0: DVector::from_column_slice(q0),
            scale,
        }
    }

    /// The task map.
    #[must_use]
    pub fn map(&self) -> &TaskMap<'a> {
        &self.map
    }

    /// The point `q` of the fibre with `Cᵀ(q − q₀) = offset` (length n − r), by Newton's method
    /// from `q₀ + C·offset`; `None` when it does not converge (the fibre is not a smooth
    /// manifold there, or the offset is too large).
    #[must_use]
    pub fn point(&self, offset: &DVector<f64>) -> Option<DVector<f64>> {
        self.point_from(offset, None)
    }

    /// [`Fibre::point`] with Newton's method started at `start` (default `q₀ + C·offset`).
    #[must_use]
    pub fn point_from(&self, offset: &DVector<f64>, start: Option<DVector<f64>>) -> Option<DVector<f64>> {
        let n = self.q0.len();
        let r = self.held.nrows();
        let mut q = start.unwrap_or_else(|| &self.q0 + &self.coordinates * offset);
        let mut system = DMatrix::zeros(n, n);
        system.rows_mut(r, n - r).copy_from(&self.coordinates.transpose());
        let floor = newton_floor(self.scale, self.map.extent);
        let mut previous = f64::INFINITY;
        for _ in 0..NEWTON_STEPS {
            let (value, jac) = self.map.value_and_jacobian(q.as_slice()).ok()?;
            let mut residual = DVector::zeros(n);
            residual.rows_mut(0, r).copy_from(&(&self.held * value));
            let along = self.coordinates.transpose() * (&q - &self.q0) - offset;
            residual.rows_mut(r, n - r).copy_from(&along);
            let size = residual.amax();
            if size <= floor {
                return Some(q);
            }
            // Quadratic convergence stalls at rounding: accept a residual that stopped falling
            // within a hundred times the floor.
            if size >= previous && size <= 100.0 * floor {
                return Some(q);
            }
            previous = size;
            system.rows_mut(0, r).copy_from(&(&self.held * jac));
            let step = system.clone().lu().solve(&residual)?;
            q -= step;
            if !q.iter().all(|x| x.is_finite()) {
                return None;
            }
        }
        None
    }
}

/// Offsets along the fibre at which the self-motion test of `analyze` reads `d` and `σ_min`
/// (joint units: radians, metres): the outer ones of the fibre checks of THEORY.md §6, where a
/// higher-order term that is not a self-motion is largest against the tolerances.
pub const SELF_MOTION_OFFSETS: [f64; 2] = [-2e-2, 2e-2];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog;

    /// `D³f` along a straight line by central differences of the map, against
    /// [`crate::second_order::Derivatives::map_third_order`], on a task that drops angular rows.
    #[test]
    fn map_third_order_matches_differences_of_the_map() {
        let robot = catalog::ur5();
        let q0 = [0.3, -1.1, 0.7, 0.4, 1.1, 0.2];
        for rows in [
            vec![0, 1, 2, 3, 4],
            vec![0, 2, 4],
            vec![3, 4],
            vec![0, 1, 2, 3, 4, 5],
        ] {
            let map = TaskMap::new(&robot, &rows, &q0).unwrap();
            let dir = DVector::from_vec(vec![0.2, -0.5, 0.3, 0.6, -0.1, 0.4]).normalize();
            let u = DVector::from_fn(rows.len(), |i, _| (i as f64 + 1.0).sin()).normalize();
            let h = 1e-2;
            let d = |s: f64| {
                let q: Vec<f64> = q0.iter().zip(dir.iter()).map(|(a, b)| a + s * b).collect();
                u.dot(&map.value(&q).unwrap())
            };
            let third = |h: f64| (d(2.0 * h) - 2.0 * d(h) + 2.0 * d(-h) - d(-2.0 * h)) / (2.0 * h * h * h);
            // Richardson on the O(h²) error.
            let fd = (4.0 * third(h / 2.0) - third(h)) / 3.0;
            let derivatives = crate::second_order::Derivatives::new(&robot, &q0, rows.clone()).unwrap();
            let analytic = derivatives.map_third_order(&u, &dir);
            assert!(
                (fd - analytic).abs() <= 1e-6 * (1.0 + analytic.abs()),
                "rows {rows:?}: differences {fd}, analytic {analytic}"
            );
        }
    }
}
