//! The reachable cone's verdicts for two lost directions (THEORY.md §7) against an exact dual,
//! with nothing taken from singid but the verdict compared.
//!
//! For p ≥ 3 null coordinates the image `W = {(xᵀA₁x, xᵀA₂x) : |x| = 1}` of the unit sphere
//! under two quadratic forms is convex (Brickman's theorem). A unit lost direction `y` is then
//! reached, with the image exactly along it, where the largest `yᵀQ(x)` over the unit `x` with
//! `wᵀQ(x) = 0` (`w ⊥ y`) is positive, and by the convexity of `W` that largest value is
//!
//! ```text
//! c*(y) = min over t of λ_max(C + t B),   C = y₁A₁ + y₂A₂,  B = w₁A₁ + w₂A₂,
//! ```
//!
//! a convex function of the scalar `t` (−∞ where `B` is definite: no unit `x` has
//! `xᵀBx = 0`). The rule checked:
//! - `c*(y)` over 1e-2 of the forms' scale: `Inside`, with a null rate whose image has a cosine
//!   to `y` of at least `1 − 1e-9`;
//! - `c*` under −1e-3 of the scale at 21 directions spread over the 0.05 rad on either side of
//!   `y` (the cone is an angular sector, so none of it comes closer than 0.05 rad, a cosine
//!   under `1 − 1e-3`, unless it is narrower than the 0.005 rad between them): `Outside`;
//! - otherwise near the cone's boundary: not compared, counted.

#[allow(dead_code)]
#[path = "common/forms.rs"]
mod forms;

use forms::symmetric;
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::{ConeReach, ReachableCone};

/// `λ_max` of the symmetric `m`.
fn lambda_max(m: &DMatrix<f64>) -> f64 {
    m.clone().symmetric_eigenvalues().max()
}

/// `c*` of the direction at angle `angle`: `min_t λ_max(C + tB)` by golden section on the
/// bracket where the bounds `λ_min(C) + t λ_max(B)` (t > 0) and `λ_min(C) + t λ_min(B)` (t < 0)
/// stay under `λ_max(C)`, the value at `t = 0`.
fn dual(forms: &[DMatrix<f64>; 2], angle: f64) -> f64 {
    let (y, w) = ([angle.cos(), angle.sin()], [-angle.sin(), angle.cos()]);
    let c = &forms[0] * y[0] + &forms[1] * y[1];
    let b = &forms[0] * w[0] + &forms[1] * w[1];
    let (eig_b, eig_c) = (
        b.clone().symmetric_eigenvalues(),
        c.clone().symmetric_eigenvalues(),
    );
    if eig_b.min() > 0.0 || eig_b.max() < 0.0 {
        return f64::NEG_INFINITY;
    }
    let spread = eig_c.max() - eig_c.min();
    let (mut lo, mut hi) = (-spread / -eig_b.min(), spread / eig_b.max());
    let f = |t: f64| lambda_max(&(&c + &b * t));
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let (mut t1, mut t2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut f1, mut f2) = (f(t1), f(t2));
    for _ in 0..200 {
        if f1 <= f2 {
            hi = t2;
            (t2, f2) = (t1, f1);
            t1 = hi - ratio * (hi - lo);
            f1 = f(t1);
        } else {
            lo = t1;
            (t1, f1) = (t2, f2);
            t2 = lo + ratio * (hi - lo);
            f2 = f(t2);
        }
    }
    f1.min(f2).min(f(0.0))
}

#[test]
fn two_lost_directions_follow_the_dual_of_the_convex_image() {
    let mut rng = StdRng::seed_from_u64(0xC0_2E);
    let (mut inside, mut outside, mut boundary) = (0, 0, 0);
    for cone_index in 0..24 {
        let p = 3 + cone_index % 3;
        // Every third cone with a shifted first form, so that some cones are strict (inside a
        // half-plane) and some cover the plane.
        let shift = if cone_index % 3 == 0 { 1.5 } else { 0.0 };
        let forms = [
            symmetric(&mut rng, p) + DMatrix::identity(p, p) * shift,
            symmetric(&mut rng, p),
        ];
        let scale = forms.iter().map(DMatrix::norm_squared).sum::<f64>().sqrt();
        let cone = ReachableCone::new(
            DMatrix::identity(2, 2),
            DMatrix::identity(p, p),
            forms.to_vec(),
            1e-12,
        );
        for _ in 0..24 {
            let angle: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let y = DVector::from_vec(vec![angle.cos(), angle.sin()]);
            let value = dual(&forms, angle);
            let reach = cone.reach(&y);
            if value > 1e-2 * scale {
                inside += 1;
                let ConeReach::Inside { null_rate, curvature } = reach else {
                    panic!("cone {cone_index}, angle {angle}: c* = {value:.3e} > 0, but {reach:?}");
                };
                let image = cone.image(&null_rate);
                assert!(
                    image.dot(&y) / image.norm() >= 1.0 - 1e-9 && curvature > 0.0,
                    "cone {cone_index}, angle {angle}: image {image} against {y}"
                );
                // The image's size along y is at most the largest there is, c* (up to the
                // image's small component off y).
                assert!(curvature <= value + 1e-6 * scale, "{curvature} > c* = {value}");
            } else if (-10..=10).all(|i| dual(&forms, angle + f64::from(i) * 0.005) < -1e-3 * scale) {
                outside += 1;
                assert!(
                    matches!(reach, ConeReach::Outside { .. }),
                    "cone {cone_index}, angle {angle}: no direction of the cone within 0.05 rad, but \
                     {reach:?}"
                );
            } else {
                boundary += 1;
            }
        }
    }
    eprintln!("inside {inside}, outside {outside}, near the boundary {boundary}");
    // The rule decides most directions, and both ways.
    assert!(
        inside >= 100 && outside >= 100,
        "inside {inside}, outside {outside}"
    );
    assert!(boundary * 10 <= inside + outside, "{boundary} near the boundary");
}
