//! The kinematic Hessian on stack arrays, from the Jacobian's twist columns: its columns
//! `∂J_j/∂q_k` (the formula of `kinematics::hessian_column`), and its contraction
//! `Θ = u₆ · ∂J/∂q` with the Hessian's scale, as the batch loop and the servo's stack step take
//! them.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]
// Always inlined into the kernel, whose compile-time sizes then unroll every loop.
#![allow(clippy::inline_always)]

use nalgebra::SMatrix;

use super::small::{Mat, ZERO};

/// `a × b`.
#[inline(always)]
pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a · b`, summed in order.
#[inline(always)]
pub fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Twist columns `(v_j, ω_j)` of a 6 × N matrix.
pub struct Twists<const N: usize> {
    /// Linear rows of each column.
    pub v: [[f64; 3]; N],
    /// Angular rows of each column.
    pub w: [[f64; 3]; N],
}

impl<const N: usize> Twists<N> {
    /// The columns of `jac` (rows `[v; ω]`).
    #[inline(always)]
    pub fn from_jacobian(jac: &SMatrix<f64, 6, N>) -> Self {
        let mut v = [[0.0; 3]; N];
        let mut w = [[0.0; 3]; N];
        for j in 0..N {
            for r in 0..3 {
                v[j][r] = jac[(r, j)];
                w[j][r] = jac[(r + 3, j)];
            }
        }
        Self { v, w }
    }
}

/// Column j of `∂J/∂q_k` as `(linear, angular)` rows, from the twists `a_k = (v, ω)` and `b_j`
/// (the formula of `kinematics::hessian_column`): `[ω_a × v_b; ω_a × ω_b]` for `k < j`
/// (`before`), `[ω_b × v_a; 0]` for `k ≥ j`.
#[inline(always)]
fn column_of(
    (va, wa): (&[f64; 3], &[f64; 3]),
    (vb, wb): (&[f64; 3], &[f64; 3]),
    before: bool,
) -> ([f64; 3], [f64; 3]) {
    if before {
        (cross(wa, vb), cross(wa, wb))
    } else {
        (cross(wb, va), [0.0; 3])
    }
}

/// `Θ[k][j] = u₆ · ∂J_j/∂q_k` for the direction `u6` over the six rows, written through
/// `put(k, j, value)` for every `k, j < n`, and the Hessian's scale: the largest Frobenius norm
/// of a task-row slice `∂J/∂q_k`, the task rows being those where `in_task` is 1 (as
/// `Derivatives::hessian_scale`). `column(j)` gives the Jacobian's column j as `(v, ω)`.
#[inline(always)]
pub fn theta_with(
    n: usize,
    column: impl Fn(usize) -> ([f64; 3], [f64; 3]),
    u6: &[f64; 6],
    in_task: &[f64; 6],
    mut put: impl FnMut(usize, usize, f64),
) -> f64 {
    thetas_with(n, column, std::slice::from_ref(u6), in_task, |_, k, j, x| {
        put(k, j, x);
    })
}

/// [`theta_with`] for several directions at once, each Hessian column formed once:
/// `Θ_l[k][j] = u6s[l] · ∂J_j/∂q_k` through `put(l, k, j, value)`, and the Hessian's scale.
#[inline(always)]
pub fn thetas_with(
    n: usize,
    column: impl Fn(usize) -> ([f64; 3], [f64; 3]),
    u6s: &[[f64; 6]],
    in_task: &[f64; 6],
    mut put: impl FnMut(usize, usize, usize, f64),
) -> f64 {
    let mut scale2 = 0.0_f64;
    for k in 0..n {
        let (vk, wk) = column(k);
        let mut frob = 0.0;
        for j in 0..n {
            let (vj, wj) = column(j);
            let (hv, hw) = column_of((&vk, &wk), (&vj, &wj), k < j);
            for (l, u6) in u6s.iter().enumerate() {
                let uv = [u6[0], u6[1], u6[2]];
                let uw = [u6[3], u6[4], u6[5]];
                put(l, k, j, dot3(&hv, &uv) + dot3(&hw, &uw));
            }
            for r in 0..3 {
                frob += in_task[r] * hv[r] * hv[r] + in_task[r + 3] * hw[r] * hw[r];
            }
        }
        scale2 = scale2.max(frob);
    }
    scale2.sqrt()
}

/// [`theta_with`] for the twists `tw` of an N-joint Jacobian: `Θ` (N × N) and the scale.
#[inline(always)]
pub fn theta_and_scale<const N: usize>(tw: &Twists<N>, u6: &[f64; 6], in_task: &[f64; 6]) -> (Mat, f64) {
    let mut theta: Mat = ZERO;
    let scale = theta_with(N, |j| (tw.v[j], tw.w[j]), u6, in_task, |k, j, x| theta[k][j] = x);
    (theta, scale)
}
