//! The task map's derivatives along one joint direction `x`, from the Jacobian's twist columns
//! alone, in O(n): `D²f(x, x)`, the Jacobian's derivative `J̇ = Σ_l x_l ∂J/∂q_l` and `D³f(x, x, x)`
//! (THEORY.md §6). `Derivatives` (any n) and the batch loop (stack arrays) both call them.
//!
//! The Hessian column `∂J_j/∂q_k` is `[ω_k × v_j; ω_k × ω_j]` for `k < j` and `[ω_j × v_k; 0]`
//! for `k ≥ j` (`kinematics::hessian_column`), bilinear in the two twists. Contracted with
//! `x_k x_j`, each of its two cases is a sum over one index of a prefix sum over the other, which
//! is what makes these O(n) instead of the O(n²) double sum (O(n³) for the third derivative).
//! Columns are given by an accessor `column(j) = (v_j, ω_j)` in the base frame at the tool point;
//! results are 6-vectors `[linear; angular]` over all six rows.

// Index loops mirror the sums they implement.
#![allow(clippy::needless_range_loop)]

use crate::batch::theta::{cross, dot3};

/// A twist column `(v, ω)`: linear rows, angular rows.
pub(crate) type Twist = ([f64; 3], [f64; 3]);

/// `y ← y + s·a`.
fn add_scaled(y: &mut [f64; 3], s: f64, a: &[f64; 3]) {
    for i in 0..3 {
        y[i] += s * a[i];
    }
}

/// `Σ_{k,j} x_k x_j h(a_k, b_j)` over `n` joints, `h` the Hessian-column formula applied to the
/// twists `a_k` (in the place of `∂/∂q_k`) and `b_j` (the column): `D²f(x, x)` for `a = b = J`,
/// and the two halves of the third derivative for `(J̇, J)` and `(J, J̇)`.
pub(crate) fn quadratic_form(
    n: usize,
    a: impl Fn(usize) -> Twist,
    b: impl Fn(usize) -> Twist,
    x: &[f64],
) -> [f64; 6] {
    let (mut linear, mut angular) = ([0.0; 3], [0.0; 3]);
    // k < j: x_j [A × v^b_j; A × ω^b_j] with A = Σ_{k<j} x_k ω^a_k.
    let mut a_before = [0.0; 3];
    // k ≥ j: x_k [B × v^a_k; 0] with B = Σ_{j≤k} x_j ω^b_j.
    let mut b_through = [0.0; 3];
    for j in 0..n {
        let (va, wa) = a(j);
        let (vb, wb) = b(j);
        add_scaled(&mut linear, x[j], &cross(&a_before, &vb));
        add_scaled(&mut angular, x[j], &cross(&a_before, &wb));
        add_scaled(&mut a_before, x[j], &wa);
        add_scaled(&mut b_through, x[j], &wb);
        add_scaled(&mut linear, x[j], &cross(&b_through, &va));
    }
    [
        linear[0], linear[1], linear[2], angular[0], angular[1], angular[2],
    ]
}

/// `D²f(x, x)` over the six rows: `Σ_k x_k (∂J/∂q_k) x`.
pub(crate) fn second(n: usize, column: impl Fn(usize) -> Twist, x: &[f64]) -> [f64; 6] {
    quadratic_form(n, &column, &column, x)
}

/// Column j of `J̇ = Σ_l x_l ∂J/∂q_l` for every `j < n`, through `put(j, column)`:
/// `[W_j × v_j + ω_j × V_j; W_j × ω_j]` with `W_j = Σ_{l<j} x_l ω_l`, `V_j = Σ_{l≥j} x_l v_l`.
pub(crate) fn jacobian_rate(
    n: usize,
    column: impl Fn(usize) -> Twist,
    x: &[f64],
    mut put: impl FnMut(usize, Twist),
) {
    let mut v_from = [0.0; 3];
    for l in 0..n {
        add_scaled(&mut v_from, x[l], &column(l).0);
    }
    let mut w_before = [0.0; 3];
    for j in 0..n {
        let (v, w) = column(j);
        let (a, b) = (cross(&w_before, &v), cross(&w, &v_from));
        put(j, ([a[0] + b[0], a[1] + b[1], a[2] + b[2]], cross(&w_before, &w)));
        add_scaled(&mut w_before, x[j], &w);
        add_scaled(&mut v_from, -x[j], &v);
    }
}

/// The twist's third derivative `(d/ds)² [J(q₀ + s x) x]` at `s = 0` over the six rows, given
/// `J̇` along `x` ([`jacobian_rate`]) through `rate(j)`: the Hessian formula on `(J̇, J)` and
/// `(J, J̇)`.
pub(crate) fn twist_third(
    n: usize,
    column: impl Fn(usize) -> Twist,
    rate: impl Fn(usize) -> Twist,
    x: &[f64],
) -> [f64; 6] {
    let first = quadratic_form(n, &rate, &column, x);
    let other = quadratic_form(n, &column, &rate, x);
    let mut out = [0.0; 6];
    for i in 0..6 {
        out[i] = first[i] + other[i];
    }
    out
}

/// `D³f(x, x, x)` of the task map (tool point position, rotation vector of `R R₀ᵀ`) over the six
/// rows: [`twist_third`] with `½ ω̇ × ω` added to the angular rows, `ω = J_ω x` and `ω̇` the
/// angular rows of `D²f(x, x)` (the rotation vector's `φ''' = ω'' + ½ ω' × ω` where `φ = 0`).
pub(crate) fn map_third(
    n: usize,
    column: impl Fn(usize) -> Twist,
    rate: impl Fn(usize) -> Twist,
    x: &[f64],
) -> [f64; 6] {
    let mut out = twist_third(n, &column, rate, x);
    let omega_dot = {
        let s = second(n, &column, x);
        [s[3], s[4], s[5]]
    };
    let mut omega = [0.0; 3];
    for j in 0..n {
        add_scaled(&mut omega, x[j], &column(j).1);
    }
    let correction = cross(&omega_dot, &omega);
    for i in 0..3 {
        out[3 + i] += 0.5 * correction[i];
    }
    out
}

/// `u₆ · y` for a 6-vector `y` and `u₆ = [uv; uw]`.
pub(crate) fn dot6(uv: &[f64; 3], uw: &[f64; 3], y: &[f64; 6]) -> f64 {
    dot3(uv, &[y[0], y[1], y[2]]) + dot3(uw, &[y[3], y[4], y[5]])
}

#[cfg(test)]
mod tests {
    use nalgebra::{DVector, Matrix6xX};

    use super::*;
    use crate::kinematics::hessian_column;

    /// Random twists, joint 2 prismatic (`ω = 0`).
    fn twists(n: usize, seed: u64) -> Matrix6xX<f64> {
        // A linear congruential sequence in [-1, 1).
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut jac = Matrix6xX::from_fn(n, |_, _| next());
        for i in 3..6 {
            jac[(i, 2)] = 0.0;
        }
        jac
    }

    fn col(jac: &Matrix6xX<f64>) -> impl Fn(usize) -> Twist + '_ {
        |j| {
            let c = jac.column(j);
            ([c[0], c[1], c[2]], [c[3], c[4], c[5]])
        }
    }

    /// The double sums these replace: `Σ_{k,j} x_k x_j h(a, k; b, j)` term by term.
    fn double_sum(a: &Matrix6xX<f64>, b: &Matrix6xX<f64>, x: &[f64]) -> [f64; 6] {
        let mut out = [0.0; 6];
        for k in 0..x.len() {
            for j in 0..x.len() {
                let (v, w) = hessian_column(a, k, b, j);
                for i in 0..3 {
                    out[i] += x[k] * x[j] * v[i];
                    out[i + 3] += x[k] * x[j] * w[i];
                }
            }
        }
        out
    }

    fn close(a: &[f64], b: &[f64], what: &str) {
        let scale = b.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-14 * scale, "{what}: {a:?} against {b:?}");
        }
    }

    /// The O(n) prefix sums against the term-by-term double sums of the Hessian formula, for
    /// several lengths with a prismatic joint, and `J̇` against `Σ_l x_l ∂J/∂q_l` column by column.
    #[test]
    fn prefix_sums_equal_the_double_sums() {
        for (n, seed) in [(3, 1), (6, 2), (7, 3), (12, 4)] {
            let jac = twists(n, seed);
            let x: Vec<f64> = twists(n, seed + 100).row(0).iter().copied().collect();
            close(&second(n, col(&jac), &x), &double_sum(&jac, &jac, &x), "D²f");
            let mut rate = Matrix6xX::zeros(n);
            jacobian_rate(n, col(&jac), &x, |j, (v, w)| {
                for i in 0..3 {
                    rate[(i, j)] = v[i];
                    rate[(i + 3, j)] = w[i];
                }
            });
            let mut expected = Matrix6xX::zeros(n);
            for j in 0..n {
                for l in 0..n {
                    let (v, w) = hessian_column(&jac, l, &jac, j);
                    for i in 0..3 {
                        expected[(i, j)] += x[l] * v[i];
                        expected[(i + 3, j)] += x[l] * w[i];
                    }
                }
            }
            close(rate.as_slice(), expected.as_slice(), "J̇");
            let third = map_third(n, col(&jac), col(&rate), &x);
            let mut twist = double_sum(&rate, &jac, &x);
            let other = double_sum(&jac, &rate, &x);
            let xv = DVector::from_column_slice(&x);
            let omega = jac.fixed_rows::<3>(3) * &xv;
            let omega_dot = {
                let s = double_sum(&jac, &jac, &x);
                nalgebra::Vector3::new(s[3], s[4], s[5])
            };
            let correction = omega_dot.cross(&omega) * 0.5;
            for i in 0..6 {
                twist[i] += other[i];
            }
            for i in 0..3 {
                twist[i + 3] += correction[i];
            }
            close(&third, &twist, "D³f");
        }
    }
}
