//! The way out of a genuinely two-sided point (THEORY.md §6 and §11, `A = 0`, `κ ≠ 0`: a cusp
//! of the singular surface): along the fibre of the regular rows `q(s) = q₀ + s n + ½ s² w₀`
//! the lost component is `d(s) ≈ κ s³/6`, so `ḋ = ½ κ s² ṡ` and both signs of `u` are open:
//! the sign of `ṡ` that gives the commanded sign of `ḋ` is `sign(κ δ)`, `δ = uᵀv`, on either
//! side of the cusp.
//!
//! The servo follows that curve across steps: the null direction is re-read at every step (the
//! fibre's tangent, its sign kept by continuity), and the parameter `s` walked so far sets the
//! null speed `|ṡ| = min(ρ, 2|δ|/(|κ| s²))`, `ρ = (2|δ|/(|κ| τ²))^{1/3}`: from rest the tool's
//! speed along the command reaches `|δ|` at the ramp time τ and then stays there, until the
//! fold's second-order motion (where `A ≈ κ s` has grown) and at the band's edge the
//! first-order solution take over. `κ` is read on the stack for chains of up to 7 joints
//! ([`Cubic`]); the walk's vectors are the servo's, allocated once.

use nalgebra::DVector;

use crate::error::Result;
use crate::model::Robot;
use crate::second_order::{kappa_tolerance, Derivatives, ThirdOrder};
use crate::svd::Svd;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A cusp being left: its cubic coefficient, the frame it was measured in, and where it is.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct CuspWalk {
    /// `κ` for the lost direction `lost` and the fibre tangent `tangent`.
    kappa: f64,
    /// The lost direction `u` (unit, length m) of the previous step; its sign is carried by
    /// continuity so that `κ`'s sign keeps its meaning.
    lost: Vec<f64>,
    /// The fibre's unit tangent (length n) of the previous step, its sign carried likewise.
    tangent: Vec<f64>,
    /// The configuration of the cusp (length n).
    start: Vec<f64>,
    /// The fibre's unit tangent there: `s = n₀ᵀ(q − q₀)` to second order along the fibre.
    start_tangent: Vec<f64>,
}

impl CuspWalk {
    /// An idle walk whose vectors hold a task of up to 6 rows and `n` joints without
    /// reallocating.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            kappa: 0.0,
            lost: Vec::with_capacity(6),
            tangent: Vec::with_capacity(n),
            start: Vec::with_capacity(n),
            start_tangent: Vec::with_capacity(n),
        }
    }

    /// Starts the walk at `q` along the unit null direction `dir` (length n) with the cubic
    /// reading `cubic` for a task of `m` rows, and returns `true`; or returns `false`, leaving
    /// it as it was, where `κ` is under its tolerance ([`kappa_tolerance`] of `zero`, the
    /// servo's zero of `A`): not a cusp (a self-motion, or undecided at third order). Within
    /// the capacity of [`CuspWalk::with_capacity`] it allocates nothing.
    pub fn begin(&mut self, cubic: &Cubic, m: usize, q: &[f64], dir: &[f64], zero: f64) -> bool {
        if cubic.kappa.abs() <= kappa_tolerance(zero, cubic.w0_norm) {
            return false;
        }
        self.kappa = cubic.kappa;
        for (v, x) in [
            (&mut self.lost, &cubic.lost[..m]),
            (&mut self.start, q),
            (&mut self.start_tangent, dir),
            (&mut self.tangent, dir),
        ] {
            v.clear();
            v.extend_from_slice(x);
        }
        true
    }

    /// The signed null speed along `dir` (a null direction, length n, either sign) for the
    /// command `v` (length m) at `q`, where the lost direction is `u` (length m, either sign):
    /// the sign gives `ḋ` the sign of the command's lost component, the size follows the
    /// module's schedule for the ramp time `ramp`, at most `cap`.
    pub fn speed_along(&mut self, q: &[f64], u: &[f64], dir: &[f64], v: &[f64], ramp: f64, cap: f64) -> f64 {
        let u_sign = if dot(u, &self.lost) < 0.0 { -1.0 } else { 1.0 };
        for (l, x) in self.lost.iter_mut().zip(u) {
            *l = x * u_sign;
        }
        let length = dot(dir, dir).sqrt();
        let t_sign = if dot(dir, &self.tangent) < 0.0 { -1.0 } else { 1.0 };
        for (t, x) in self.tangent.iter_mut().zip(dir) {
            *t = x * t_sign / length;
        }
        let delta = dot(&self.lost, v);
        let s: f64 = q
            .iter()
            .zip(&self.start)
            .zip(&self.start_tangent)
            .map(|((x, x0), t)| (x - x0) * t)
            .sum();
        let kappa = self.kappa.abs();
        let from_rest = (2.0 * delta.abs() / (kappa * ramp * ramp)).cbrt();
        let steady = 2.0 * delta.abs() / (kappa * s * s);
        (self.kappa * delta).signum() * t_sign * from_rest.min(steady).min(cap)
    }
}

/// The cubic coefficient read at a configuration where `A` vanishes: `κ` along a unit null
/// direction, the norm of the fibre's curvature `w₀` there, and the lost direction `u`
/// (length m, in the first entries) it was measured with.
#[derive(Debug, Clone, Copy)]
pub(super) struct Cubic {
    pub kappa: f64,
    pub w0_norm: f64,
    pub lost: [f64; 6],
}

/// The cubic reading at `q` along `dir` (length n, normalised here) on dynamic matrices: `κ`
/// from [`ThirdOrder`] with the lost direction and the regular rows of the SVD at `q`; with
/// the unit direction it was read along. The servo's stack step reads the same on stack arrays
/// for chains of up to 7 joints.
///
/// # Errors
/// The errors of the kinematics and of the SVD.
pub(super) fn dynamic_cubic(
    robot: &Robot,
    rows: &[usize],
    q: &[f64],
    dir: &[f64],
) -> Result<(Cubic, DVector<f64>)> {
    let (m, n) = (rows.len(), robot.dof());
    let derivatives = Derivatives::new(robot, q, rows.to_vec())?;
    let svd = Svd::new(&derivatives.jacobian())?;
    let u = svd.u.column(m - 1).into_owned();
    let u_r = svd.u.columns(0, m - 1).into_owned();
    // K = U_rᵀJ = Σ_r V_rᵀ: M = V_r Σ_r⁻¹ solves K M = I, and V's last columns span K's null
    // space.
    let mut partition_m = svd.v.columns(0, m - 1).into_owned();
    for (mut column, sigma) in partition_m.column_iter_mut().zip(svd.sigma.iter()) {
        column /= *sigma;
    }
    let null_basis = svd.v.columns(m - 1, n - m + 1).into_owned();
    let theta = derivatives.theta(&u);
    let third = ThirdOrder::new(
        &derivatives,
        &u,
        &u_r,
        (&partition_m, &null_basis),
        &theta,
        DVector::from_column_slice(dir).normalize(),
    );
    let mut lost = [0.0; 6];
    lost[..m].copy_from_slice(u.as_slice());
    let cubic = Cubic {
        kappa: third.kappa,
        w0_norm: third.w0.norm(),
        lost,
    };
    Ok((cubic, third.direction))
}
