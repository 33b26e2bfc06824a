//! The reachable cone's verdicts for three lost directions (THEORY.md §7) against a dense
//! sampling of the null sphere, with nothing taken from singid but the verdict compared.
//!
//! For three forms the image of the unit sphere need not be convex, so there is no dual to
//! compare against; the second-order images `Q(x)` of 2·10⁵ unit null rates on three null
//! coordinates (spaced about 8e-3 rad apart; 5e-2 rad on four) bound the cone's largest cosine
//! with a direction from below. The rule checked, for each direction:
//! - `Inside`: the null rate returned reaches it (its image, computed here, has a cosine of at
//!   least `1 − 1e-9`);
//! - `Outside`: no sample with a substantial image (over 1e-3 of the forms' scale) comes closer
//!   than the outside cosine `1 − 1e-5`, and Newton's method on `WᵀQ(x) = 0` (`W` a basis of
//!   `y⊥`; written here, minimum-norm steps in the sphere's tangent coordinates) from the 100
//!   samples of largest cosine finds no null rate whose substantial image lies along `y`.
//!
//! On four null coordinates `Q` has zeros on the sphere, near which the images fan out over
//! every direction at small `|Q|`: cone 47 of the second test has directions reached only at
//! `|Q|` of 2–5e-3 of the scale, which the ascents from random starts missed (even 96 of them)
//! until the search also started beside the zeros.

#[path = "common/forms.rs"]
mod forms;

use forms::{symmetric, unit};
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::SeedableRng;
use singid::{ConeReach, ReachableCone};

/// `Q(x)` for the forms `forms`.
fn image_of(forms: &[DMatrix<f64>], x: &DVector<f64>) -> DVector<f64> {
    DVector::from_iterator(forms.len(), forms.iter().map(|a| x.dot(&(a * x))))
}

/// Newton's method on `Wᵀ Q(x) = 0`, `|x| = 1`, for three forms from the unit `start`
/// (minimum-norm steps in the sphere's tangent space): the converged `x` (residual under 1e-13
/// of `scale`) whose image is substantial and along `+y`, or `None`.
fn solve_along(
    forms: &[DMatrix<f64>],
    y: &DVector<f64>,
    start: &DVector<f64>,
    scale: f64,
) -> Option<DVector<f64>> {
    // W: an orthonormal basis of y⊥, from the SVD of y's projector.
    let projector = DMatrix::identity(3, 3) - y * y.transpose();
    let w = projector.svd(true, false).u?.columns(0, 2).into_owned();
    let mut x = start.clone();
    for _ in 0..40 {
        let residual = w.transpose() * image_of(forms, &x);
        if residual.norm() <= 1e-13 * scale {
            let image = image_of(forms, &x);
            return (image.norm() >= 1e-3 * scale && image.dot(y) > 0.0).then_some(x);
        }
        // The tangent basis T at x, and the 2 × 2 Jacobian Wᵀ · 2[A_i x]ᵀ · T.
        let p = x.len();
        let tangent = (DMatrix::identity(p, p) - &x * x.transpose())
            .svd(true, false)
            .u?
            .columns(0, p - 1)
            .into_owned();
        let gradients = DMatrix::from_fn(3, p, |i, c| 2.0 * (&forms[i] * &x)[c]);
        let jacobian = w.transpose() * gradients * &tangent;
        let step = jacobian.svd(true, true).solve(&residual, 0.0).ok()?;
        x = (&x - tangent * step).normalize();
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    None
}

/// Checks the verdicts on 64 random cones of three forms on `p` null coordinates, 16 directions
/// each; returns the counts inside, outside and undecided.
fn check(p: usize, seed: u64) -> (usize, usize, usize) {
    let mut rng = StdRng::seed_from_u64(seed);
    let samples: Vec<DVector<f64>> = (0..200_000).map(|_| unit(&mut rng, p)).collect();
    let (mut inside, mut outside, mut undecided) = (0, 0, 0);
    let mut wrong = Vec::new();
    for cone_index in 0..64 {
        // Every other cone with a shifted first form, so that some cones are strict (inside a
        // half-space) and some are not.
        let shift = if cone_index % 2 == 0 { 1.2 } else { 0.0 };
        let forms = vec![
            symmetric(&mut rng, p) + DMatrix::identity(p, p) * shift,
            symmetric(&mut rng, p),
            symmetric(&mut rng, p),
        ];
        let scale = forms.iter().map(DMatrix::norm_squared).sum::<f64>().sqrt();
        let cone = ReachableCone::new(
            DMatrix::identity(3, 3),
            DMatrix::identity(p, p),
            forms.clone(),
            1e-12,
        );
        // The substantial images of the samples, as unit vectors.
        let images: Vec<(&DVector<f64>, DVector<f64>)> = samples
            .iter()
            .map(|x| (x, image_of(&forms, x)))
            .filter(|(_, image)| image.norm() >= 1e-3 * scale)
            .map(|(x, image)| (x, image.normalize()))
            .collect();
        for _ in 0..16 {
            let y = unit(&mut rng, 3);
            let mut cosines: Vec<(f64, &DVector<f64>)> =
                images.iter().map(|(x, image)| (image.dot(&y), *x)).collect();
            cosines.sort_by(|a, b| b.0.total_cmp(&a.0));
            let sampled = cosines[0].0;
            let solution = cosines[..100]
                .iter()
                .find_map(|(_, x)| solve_along(&forms, &y, x, scale));
            match cone.reach(&y) {
                ConeReach::Inside { null_rate, .. } => {
                    inside += 1;
                    let image = image_of(&forms, &null_rate);
                    if image.dot(&y) / image.norm() < 1.0 - 1e-9 {
                        wrong.push(format!(
                            "cone {cone_index}: inside, but the image {image} is off {y}"
                        ));
                    }
                }
                ConeReach::Outside { best_cosine } => {
                    outside += 1;
                    if sampled >= 1.0 - 1e-5 {
                        wrong.push(format!(
                            "cone {cone_index}: outside (best cosine {best_cosine}), but a sample meets {y} \
                             at {sampled}"
                        ));
                    } else if let Some(x) = solution {
                        wrong.push(format!(
                            "cone {cone_index}: outside (best cosine {best_cosine}), but {x} reaches {y}"
                        ));
                    }
                }
                ConeReach::Undecided => undecided += 1,
            }
        }
    }
    eprintln!("p = {p}: inside {inside}, outside {outside}, undecided {undecided}");
    assert!(
        wrong.is_empty(),
        "{} wrong verdicts:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
    (inside, outside, undecided)
}

#[test]
fn three_lost_directions_on_three_null_coordinates_agree_with_a_dense_sampling() {
    let (inside, outside, _) = check(3, 0x0003_C04E);
    // The directions fall both ways.
    assert!(
        inside >= 200 && outside >= 200,
        "inside {inside}, outside {outside}"
    );
}

#[test]
fn three_lost_directions_on_four_null_coordinates_agree_with_a_dense_sampling() {
    let (inside, outside, _) = check(4, 0x0004_C04E);
    assert!(
        inside >= 200 && outside >= 200,
        "inside {inside}, outside {outside}"
    );
}
