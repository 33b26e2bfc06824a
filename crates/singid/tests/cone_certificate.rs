//! Certificates that a lost direction lies outside the reachable cone (THEORY.md §7), checked
//! here with nothing taken from singid but the functional: for every certified direction `y`
//! of random cones, the functional `λ` separates (`λ_min(Σ λ_i A_i) ≥ 0` by nalgebra's
//! eigenvalues, `λᵀy ≤ −5e-3 |λ|`), a sampling of the null sphere finds no image within the
//! outside cosine `1 − 1e-5` of `y`, and the search calls `y` outside. For two forms on three or
//! more null coordinates the image is convex (Brickman's theorem), so every direction clearly
//! outside (a best cosine under `1 − 1e-3`) has a certificate, and the search for one finds it.

#[path = "common/forms.rs"]
mod forms;

use forms::{symmetric, unit};
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::SeedableRng;
use singid::{ConeReach, ReachableCone};

/// The largest cosine with `y` of the images of `samples` random unit null rates.
fn sampled_cosine(forms: &[DMatrix<f64>], y: &DVector<f64>, samples: usize, rng: &mut StdRng) -> f64 {
    let p = forms[0].nrows();
    (0..samples)
        .map(|_| {
            let x = unit(rng, p);
            let image = DVector::from_iterator(forms.len(), forms.iter().map(|a| x.dot(&(a * &x))));
            image.dot(y) / image.norm()
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Per size `(k, p)`: directions the search calls outside, and those certified.
fn check(k: usize, p: usize, cones: usize, directions: usize) -> (usize, usize) {
    let mut rng = StdRng::seed_from_u64(0xCE27 + 100 * k as u64 + p as u64);
    let mut sampler = StdRng::seed_from_u64(0x5A3D);
    let (mut outside, mut certified) = (0, 0);
    for c in 0..cones {
        let forms: Vec<DMatrix<f64>> = (0..k).map(|_| symmetric(&mut rng, p)).collect();
        let cone = ReachableCone::new(
            DMatrix::identity(k, k),
            DMatrix::identity(p, p),
            forms.clone(),
            1e-12,
        );
        for d in 0..directions {
            let y = unit(&mut rng, k);
            let reach = cone.reach(&y);
            let is_outside = matches!(reach, ConeReach::Outside { .. });
            outside += usize::from(is_outside);
            let Some(lambda) = cone.separating_functional(&y) else {
                continue;
            };
            certified += 1;
            let at = format!("k = {k}, p = {p}, cone {c}, direction {d}");
            assert!(
                cone.certifies_outside(&lambda, &y),
                "{at}: not certified by its own functional"
            );
            let combined = forms
                .iter()
                .zip(lambda.iter())
                .fold(DMatrix::zeros(p, p), |acc, (a, &l)| acc + a * l);
            let lowest = combined.symmetric_eigenvalues().min();
            assert!(lowest >= 0.0, "{at}: λ_min(Σ λ_i A_i) = {lowest}");
            let separation = -lambda.dot(&y) / lambda.norm();
            assert!(separation >= 5e-3, "{at}: λᵀy = {separation} |λ|");
            let sampled = sampled_cosine(&forms, &y, 20_000, &mut sampler);
            assert!(sampled < 1.0 - 1e-5, "{at}: a sample reaches cosine {sampled}");
            assert!(is_outside, "{at}: certified, but the search says {reach:?}");
        }
    }
    (outside, certified)
}

#[test]
fn every_certificate_separates_and_the_search_agrees() {
    let (mut outside, mut certified) = (0, 0);
    for (k, p) in [(2, 2), (2, 3), (3, 3), (3, 4), (4, 5)] {
        let (o, c) = check(k, p, 16, 8);
        (outside, certified) = (outside + o, certified + c);
    }
    // Not vacuous: most outside directions are certified.
    assert!(
        2 * certified >= outside && certified > 0,
        "{certified} of {outside} outside directions certified"
    );
}

#[test]
fn two_forms_on_three_or_more_coordinates_certify_every_direction_clearly_outside() {
    // (On five null coordinates two random forms leave almost no direction outside.)
    for p in [3, 4] {
        let mut rng = StdRng::seed_from_u64(0xB41C + p as u64);
        let (mut clear, mut certified) = (0, 0);
        for c in 0..64 {
            let forms: Vec<DMatrix<f64>> = (0..2).map(|_| symmetric(&mut rng, p)).collect();
            let cone = ReachableCone::new(DMatrix::identity(2, 2), DMatrix::identity(p, p), forms, 1e-12);
            for d in 0..16 {
                let y = unit(&mut rng, 2);
                if let ConeReach::Outside { best_cosine } = cone.reach(&y) {
                    if best_cosine < 1.0 - 1e-3 {
                        clear += 1;
                        let found = cone.separating_functional(&y).is_some();
                        assert!(
                            found,
                            "p = {p}, cone {c}, direction {d}: cosine {best_cosine}, no certificate"
                        );
                        certified += 1;
                    }
                }
            }
        }
        assert!(clear > 0 && certified == clear, "p = {p}: {certified} of {clear}");
    }
}
