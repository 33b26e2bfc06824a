//! `Robot::escape` at corank ≥ 2 does not depend on the SVD's basis of the lost subspace
//! (THEORY.md §7): the lost singular values are all zero, so any rotation `U_l R` of the lost
//! columns is an equally valid SVD, and so is any orthonormal basis of the null space.
//!
//! The analysis is re-expressed in rotated bases exactly as `Robot::analyze` would have built it
//! from such an SVD: `Θ` is linear in `u`, so `Θ'_j = Σ_i C_ij Θ_i` (likewise `A`, `A_unit`) with
//! `C = U_lᵀ U'_l`; the regular rows `K`, and with them `M` and `N`, only involve `U_r` and do not
//! change; a null basis `Q S` turns `A_unit` into `Sᵀ A_unit S`. The rebuilt `Θ'_j` are checked
//! against `Derivatives::theta(u'_j)`.
//!
//! The judge is the integrated motion: the escape's joint path `q₀ + q̇t + ½q̈t²`, followed for
//! the time in which the joints travel 1e-3 rad, and the tool's displacement
//! `X(t) = ∫ J q̇ dt` along it (`common::line_displacement`, Gauss–Legendre quadrature). For
//! every requested lost direction `y` that `escape` calls feasible, in every basis:
//! - the tool advances along `y` by 95 %–105 % of the predicted `½ a t²`;
//! - the lost part of `X` points along `y` (cosine ≥ 0.999);
//! - the regular rows stay held: `|U_rᵀ X| ≤ 0.01 · yᵀX`.
//!
//! The neglected terms are of relative size `O(δq)` for a joint travel `δq` when the image
//! `|Q(x)|` of the null rate is of the order of the forms' scale; measured: 0.9994–1.0006, cosine
//! 1 − 1e-9, drift 7e-4. Before the cone required a substantial image, rays on the boundary were
//! reported inside and escaped along at 5e5–1e6 rad/s with the regular rows drifting by 13–43 %
//! of the advance (PUMA), or at 6000 rad/s against the direction (the paper's robot, judged at
//! t = 2.5e-3 as in tests/analysis.rs).
//!
//! The requested directions: a dense sweep of the lost subspace, and, where `Q` has a real zero
//! `x₀` on the null circle, the rays `±[tᵀA_i x₀]_i` that the image tends to as `|Q| → 0` (on the
//! cone's boundary, which second order does not decide) and directions near them.

// The shared numerical tools; this file uses two of them.
#[allow(dead_code)]
mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::{line_displacement, rng, spherical_wrist_poses};
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::Rng;
use singid::catalog;
use singid::escape::escape_from;
use singid::svd::canonical_sign;
use singid::{Analysis, AnalysisOptions, Classification, ConeReach, Feasibility, ReachableCone, Robot};

/// A random orthogonal matrix (either determinant).
fn random_orthogonal(rng: &mut StdRng, k: usize) -> DMatrix<f64> {
    DMatrix::from_fn(k, k, |_, _| rng.random_range(-1.0..1.0))
        .qr()
        .q()
}

/// The analysis that an SVD with lost columns `U_l R` (then put in canonical signs, as
/// `analyze` does) and the null basis `Q S` gives.
fn rebased(analysis: &Analysis, lost_rotation: &DMatrix<f64>, null_rotation: &DMatrix<f64>) -> Analysis {
    let mut a = analysis.clone();
    let (m, r) = (a.task_rows.len(), a.rank);
    let k = m - r;
    let old = analysis.singular_directions.clone();
    let rotated = &old * lost_rotation;
    a.svd.u.columns_mut(r, k).copy_from(&rotated);
    let mut lost = rotated;
    for mut col in lost.column_iter_mut() {
        let mut c = col.clone_owned();
        canonical_sign(c.as_mut_slice());
        col.copy_from(&c);
    }
    a.singular_directions = lost.clone();
    // u'_j = Σ_i C_ij u_i.
    let c = old.transpose() * &lost;
    let mix = |forms: &[DMatrix<f64>]| -> Vec<DMatrix<f64>> {
        (0..k)
            .map(|j| {
                (0..k).fold(DMatrix::zeros(forms[0].nrows(), forms[0].ncols()), |acc, i| {
                    acc + &forms[i] * c[(i, j)]
                })
            })
            .collect()
    };
    let t = a.singular.as_mut().expect("singular terms");
    t.theta = mix(&t.theta);
    for (j, theta) in t.theta.iter().enumerate() {
        let direct = analysis.derivatives.theta(&lost.column(j).into_owned());
        assert!((theta - &direct).amax() < 1e-12 * (1.0 + direct.amax()));
    }
    t.a = mix(&t.a);
    t.l = lost.transpose() * &a.jacobian;
    t.null_basis = &t.null_basis * null_rotation;
    t.a_unit = mix(&t.a_unit)
        .into_iter()
        .map(|f| null_rotation.transpose() * f * null_rotation)
        .collect();
    t.a_eigenvalues = t
        .a_unit
        .iter()
        .map(|f| {
            let mut e = f.clone().symmetric_eigen().eigenvalues;
            e.as_mut_slice().sort_by(f64::total_cmp);
            e
        })
        .collect();
    a.classification = Classification::HigherCorank {
        cone: ReachableCone::new(lost, t.null_basis.clone(), t.a_unit.clone(), t.zero_tolerance),
    };
    a
}

/// The corank ≥ 2 configurations: the PUMA 560 and the paper's robot with the arm singular and
/// θ₄ ∈ {0, π}, θ₅ = 0 (as in tests/analysis.rs), and the UR5 at its upright pose (rank 3).
fn cases() -> Vec<(Robot, Vec<f64>)> {
    let mut out = Vec::new();
    for seed in [23, 15] {
        let mut rng = rng(seed);
        for theta4 in [0.0, PI] {
            out.extend(spherical_wrist_poses(&mut rng, theta4));
        }
    }
    out.push((catalog::ur5(), vec![0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0]));
    out
}

/// Lost coordinates to request: for k = 2 every 1°, and near the boundary rays of the zeros
/// of `Q` on the null circle; for k = 3 deterministic random unit vectors.
fn requests(analysis: &Analysis, rng: &mut StdRng) -> Vec<DVector<f64>> {
    let t = analysis.singular.as_ref().expect("singular terms");
    let (k, p) = (analysis.corank, t.null_basis.ncols());
    let forms = &t.a_unit;
    let mut out = Vec::new();
    if k == 2 && p == 2 {
        for i in 0..360 {
            let a = (f64::from(i) + 0.5) / 360.0 * 2.0 * PI;
            out.push(DVector::from_vec(vec![a.cos(), a.sin()]));
        }
        let scale = forms.iter().map(DMatrix::norm_squared).sum::<f64>().sqrt();
        let image = |phi: f64| {
            let x = DVector::from_vec(vec![phi.cos(), phi.sin()]);
            DVector::from_iterator(k, forms.iter().map(|f| x.dot(&(f * &x))))
        };
        // Zeros of Q: minima of |Q| on a grid, refined by golden-section search.
        let n: i32 = 3600;
        for i in 0..n {
            let at = |j: i32| image((f64::from(i + j)) / f64::from(n) * PI).norm();
            if !(at(0) <= at(-1) && at(0) <= at(1)) {
                continue;
            }
            let (mut lo, mut hi) = (
                f64::from(i - 1) / f64::from(n) * PI,
                f64::from(i + 1) / f64::from(n) * PI,
            );
            for _ in 0..100 {
                let m1 = lo + (hi - lo) * 0.382;
                let m2 = lo + (hi - lo) * 0.618;
                if image(m1).norm() < image(m2).norm() {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            let phi = 0.5 * (lo + hi);
            if image(phi).norm() > 1e-9 * scale {
                continue;
            }
            let x0 = DVector::from_vec(vec![phi.cos(), phi.sin()]);
            let tangent = DVector::from_vec(vec![-phi.sin(), phi.cos()]);
            let ray = DVector::from_iterator(k, forms.iter().map(|f| tangent.dot(&(f * &x0)))).normalize();
            let angle = ray[1].atan2(ray[0]);
            for side in [0.0, PI] {
                for offset in [
                    0.0, 1e-6, -1e-6, 1e-4, -1e-4, 1e-3, -1e-3, 3e-3, -3e-3, 1e-2, -1e-2, 3e-2, -3e-2,
                ] {
                    let a = angle + side + offset;
                    out.push(DVector::from_vec(vec![a.cos(), a.sin()]));
                }
            }
        }
    } else {
        for _ in 0..200 {
            out.push(DVector::from_fn(k, |_, _| rng.random_range(-1.0..1.0)).normalize());
        }
    }
    out
}

/// The integrated motion of a feasible escape: (fraction of the predicted advance reached along
/// `y`, cosine of the lost part of `X` to `y`, `|U_rᵀX| / yᵀX`).
fn judge(
    robot: &Robot,
    analysis: &Analysis,
    y: &DVector<f64>,
    qdot: &DVector<f64>,
    qddot: &DVector<f64>,
) -> (f64, f64, f64) {
    let rows = &analysis.task_rows;
    let t = 1e-3 / qdot.norm();
    let x = line_displacement(robot, rows, analysis.q.as_slice(), qdot, qddot, t);
    let predicted = 0.5 * t * t;
    let lost = &analysis.singular_directions * (analysis.singular_directions.transpose() * &x);
    let regular = analysis.svd.u.columns(0, analysis.rank).transpose() * &x;
    let along = y.dot(&x);
    (
        along / predicted,
        y.dot(&lost) / lost.norm(),
        regular.norm() / along.abs(),
    )
}

#[test]
fn escape_at_corank_two_and_three_is_independent_of_the_lost_basis() {
    let opts = AnalysisOptions::default();
    let mut rng = rng(41);
    let (mut inside, mut outside, mut undecided) = (0, 0, 0);
    let mut worst = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, 0.0_f64);
    for (robot, q) in cases() {
        let analysis = robot.analyze(&q, &opts).unwrap();
        assert!(
            analysis.corank >= 2,
            "{} at {q:?}: corank {}",
            robot.name(),
            analysis.corank
        );
        let (k, p) = (
            analysis.corank,
            analysis.singular.as_ref().unwrap().null_basis.ncols(),
        );
        let base = analysis.singular_directions.clone();
        let mut bases = vec![(DMatrix::identity(k, k), DMatrix::identity(p, p))];
        for _ in 0..3 {
            bases.push((random_orthogonal(&mut rng, k), random_orthogonal(&mut rng, p)));
        }
        let ys = requests(&analysis, &mut rng);
        let mut failures = Vec::new();
        for coordinates in &ys {
            let y = &base * coordinates;
            let mut verdicts = Vec::new();
            for (lost_rotation, null_rotation) in &bases {
                let rotated = rebased(&analysis, lost_rotation, null_rotation);
                let e = escape_from(&robot, &rotated, y.as_slice(), 1.0).unwrap();
                verdicts.push(e.feasibility);
                match e.feasibility {
                    Feasibility::Feasible => {
                        assert_eq!(e.order, 2, "{}", e.reason);
                        let (fraction, cosine, drift) = judge(&robot, &rotated, &y, &e.qdot, &e.qddot);
                        worst.0 = worst.0.min(fraction);
                        worst.1 = worst.1.max(fraction);
                        worst.2 = worst.2.min(cosine);
                        worst.3 = worst.3.max(drift);
                        if !(0.95..=1.05).contains(&fraction) || cosine < 0.999 || drift > 0.01 {
                            failures.push(format!(
                                "y = {:?}: along {fraction:.4} of the prediction, cosine {cosine:.4}, \
                                 regular drift {drift:.3e}, |q̇| = {:.3e}",
                                coordinates.as_slice(),
                                e.qdot.norm()
                            ));
                        }
                    }
                    Feasibility::Infeasible => assert_eq!(e.qdot, DVector::zeros(q.len())),
                    Feasibility::Undecided => {}
                    Feasibility::AfterReconfiguration => panic!("{}", e.reason),
                }
            }
            // The verdict does not depend on the basis (a direction on the boundary within the
            // search's resolution may read undecided in one basis and decided in another).
            let feasible = verdicts.contains(&Feasibility::Feasible);
            let infeasible = verdicts.contains(&Feasibility::Infeasible);
            assert!(
                !(feasible && infeasible),
                "{} at {q:?}, y = {:?}: {verdicts:?}",
                robot.name(),
                coordinates.as_slice()
            );
            match verdicts[0] {
                Feasibility::Feasible => inside += 1,
                Feasibility::Infeasible => outside += 1,
                _ => undecided += 1,
            }
        }
        assert!(
            failures.is_empty(),
            "{} at {q:?}: {} of {} escapes miss y:\n{}",
            robot.name(),
            failures.len(),
            ys.len() * bases.len(),
            failures.join("\n")
        );
    }
    eprintln!(
        "corank ≥ 2 escapes in rotated bases: {inside} inside, {outside} outside, {undecided} \
         undecided; advance along y {:.4}–{:.4} of the prediction, cosine ≥ {:.6}, regular drift \
         ≤ {:.2e}",
        worst.0, worst.1, worst.2, worst.3
    );
    assert!(inside > 0 && outside > 0);
}

/// The UR5 at q = 0 (elbow and wrist both singular) has rank 5: a single lost direction, whose
/// basis is unique up to the sign that `canonical_sign` fixes; nothing to rotate there.
#[test]
fn ur5_at_zero_is_corank_one() {
    let analysis = catalog::ur5()
        .analyze(&[0.0; 6], &AnalysisOptions::default())
        .unwrap();
    assert_eq!(analysis.corank, 1);
}

/// `Q(x) = (x₁², 2x₁x₂)` has the zero `x = (0, 1)`; its image is the closed half-plane
/// `Q₁ ≥ 0`, and the boundary rays `±(0, 1)` are approached only as `|Q| → 0`
/// (`Q(ε, 1) = (ε², 2ε)`). They are undecided, not inside; a direction 0.05 rad into the
/// half-plane is reached at `|Q| ≈ 0.2`, one outside it is outside, in every basis.
#[test]
fn the_rays_at_a_zero_of_q_are_on_the_boundary() {
    let forms = [
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]),
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]),
    ];
    let mut rng = rng(43);
    for trial in 0..6 {
        let (r, s) = if trial == 0 {
            (DMatrix::identity(2, 2), DMatrix::identity(2, 2))
        } else {
            (random_orthogonal(&mut rng, 2), random_orthogonal(&mut rng, 2))
        };
        // Lost basis R (task space = R²), null basis S: A'_j = Σ_i R_ij Sᵀ A_i S.
        let rotated: Vec<DMatrix<f64>> = (0..2)
            .map(|j| s.transpose() * (&forms[0] * r[(0, j)] + &forms[1] * r[(1, j)]) * &s)
            .collect();
        let cone = ReachableCone::new(r.clone(), s.clone(), rotated, 1e-12);
        for side in [1.0, -1.0] {
            let ray = DVector::from_vec(vec![0.0, side]);
            assert_eq!(cone.reach(&ray), ConeReach::Undecided, "trial {trial}");
            let into = DVector::from_vec(vec![0.05_f64.sin(), side * 0.05_f64.cos()]);
            match cone.reach(&into) {
                ConeReach::Inside { null_rate, curvature } => {
                    assert!(curvature > 0.15, "trial {trial}: |Q| = {curvature}");
                    let x = null_rate;
                    let q = DVector::from_vec(vec![x[0] * x[0], 2.0 * x[0] * x[1]]);
                    assert!((q.normalize() - &into).norm() < 1e-6, "trial {trial}: Q = {q}");
                }
                other => panic!("trial {trial}: {other:?}"),
            }
            let out = DVector::from_vec(vec![-0.05_f64.sin(), side * 0.05_f64.cos()]);
            assert!(
                matches!(cone.reach(&out), ConeReach::Outside { .. }),
                "trial {trial}"
            );
        }
    }
}
