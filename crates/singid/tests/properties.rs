//! Property tests on random DH robots (2 to 7 joints, revolute and prismatic, `a` and `d` in
//! `[-1, 1]` m, `α` and `θ` in `[-π, π]`):
//!
//! - FK of a concatenated DH table is the product of the FKs of its two parts;
//! - the Jacobian and the Hessian agree with central finite differences (of FK and of the
//!   Jacobian), in every frame;
//! - at numerically located singular configurations, the class and the feasible direction are
//!   invariant under base and tool transforms: a base rotation R turns `f` into
//!   `blockdiag(R, R) f`; moving the tool point by `r` changes twists by `v' = v + ω × r`
//!   (`J' = T J`, `T = [I, −[r]×; 0, I]`), so the lost direction `u` (`uᵀJ = 0`) becomes
//!   `u' ∝ T⁻ᵀ u = [u_v; u_ω − r × u_v]` and `A' = A / ‖T⁻ᵀu‖` along the same null space (the
//!   term `(∂T/∂q) J N` vanishes there): `f' = T⁻ᵀ f / ‖T⁻ᵀ f‖`, a positive factor;
//! - `A_unit` is the second derivative of `d(s) = ∫ uᵀ J q' ds` along the fibre of the regular
//!   rows (THEORY.md §4): `(d(s) + d(−s)) / s² → A_unit`.
//!
//! The runs are seeded (set `PROPTEST_RNG_SEED` to explore other seeds, `PROPTEST_CASES` for more
//! cases). Cases where the located configuration is ill-conditioned (Newton does not converge,
//! corank 2, `σ_{m−1}` close to zero, `A` on a decision threshold) are skipped, but every test
//! counts its skips and fails when they exceed its bound, so none can pass vacuously.

use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Matrix6xX, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use singid::{Analysis, AnalysisOptions, Classification, DhConvention, DhRow, Frame, Robot, Task};

// The numerical tools the analysis tests share (the fibre integrator, the task Jacobian);
// this file uses two of them.
#[allow(dead_code)]
mod common;
use common::{fibre_displacement, task_jacobian};

/// Seed of the runs unless `PROPTEST_RNG_SEED` is set.
const SEED: u64 = 0x5eed_5151;

/// Runs `test` on `default_cases` inputs of `strategy` (unless `PROPTEST_CASES` says otherwise).
/// A case may be skipped by returning [`TestCaseError::Reject`]; more than `max_skips` skips per
/// `default_cases` cases fail the test, as does any failing case (reported after shrinking).
fn check<S: Strategy>(
    name: &str,
    default_cases: u32,
    max_skips: u32,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    let base = Config::default();
    let cases = if std::env::var_os("PROPTEST_CASES").is_some() {
        base.cases
    } else {
        default_cases
    };
    let config = Config {
        cases,
        // proptest aborts the run at this many rejections.
        max_global_rejects: max_skips * cases / default_cases,
        rng_seed: match base.rng_seed {
            RngSeed::Random => RngSeed::Fixed(SEED),
            RngSeed::Fixed(seed) => RngSeed::Fixed(seed),
        },
        failure_persistence: None,
        ..base
    };
    let (passed, skipped) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let result = TestRunner::new(config).run(&strategy, |value| {
        let outcome = test(value);
        match &outcome {
            Ok(()) => passed.fetch_add(1, Ordering::Relaxed),
            Err(TestCaseError::Reject(_)) => skipped.fetch_add(1, Ordering::Relaxed),
            Err(TestCaseError::Fail(_)) => 0,
        };
        outcome
    });
    let (passed, skipped) = (passed.into_inner(), skipped.into_inner());
    eprintln!(
        "{name}: {passed} cases checked, {skipped} skipped (at most {} allowed)",
        max_skips * cases / default_cases
    );
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    assert!(
        passed >= cases as usize,
        "{name}: only {passed} of {cases} cases checked"
    );
}

fn reject(reason: &'static str) -> TestCaseError {
    TestCaseError::reject(reason)
}

/// A DH row: a quarter of them prismatic.
fn row() -> impl Strategy<Value = DhRow> {
    (
        prop::bool::weighted(0.25),
        -1.0..1.0_f64,
        -PI..PI,
        -1.0..1.0_f64,
        -PI..PI,
    )
        .prop_map(|(prismatic, a, alpha, d, theta)| {
            if prismatic {
                DhRow::prismatic(a, alpha, d, theta)
            } else {
                DhRow::revolute(a, alpha, d, theta)
            }
        })
}

fn rows(len: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Vec<DhRow>> {
    prop::collection::vec(row(), len)
}

fn convention() -> impl Strategy<Value = DhConvention> {
    prop_oneof![Just(DhConvention::Standard), Just(DhConvention::Modified)]
}

fn configuration(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-PI..PI, n)
}

/// A rigid transform with a translation in `[-reach, reach]³` and any rotation.
fn isometry(reach: f64) -> impl Strategy<Value = Isometry3<f64>> {
    (
        prop::array::uniform3(-reach..reach),
        prop::array::uniform3(-1.0..1.0_f64),
        0.0..PI,
    )
        .prop_map(|(t, axis, angle)| {
            let axis = Vector3::from(axis);
            let rotation = if axis.norm() > 1e-3 {
                UnitQuaternion::from_scaled_axis(axis.normalize() * angle)
            } else {
                UnitQuaternion::identity()
            };
            Isometry3::from_parts(Vector3::from(t).into(), rotation)
        })
}

fn dh(convention: DhConvention, rows: &[DhRow]) -> Robot {
    Robot::from_dh("random", convention, rows).expect("finite DH table")
}

#[test]
fn fk_of_a_concatenated_table_is_the_product() {
    let strategy = (rows(1..=4), rows(1..=3), convention()).prop_flat_map(|(a, b, convention)| {
        let (na, nb) = (a.len(), b.len());
        (
            Just(a),
            Just(b),
            Just(convention),
            configuration(na),
            configuration(nb),
        )
    });
    check(
        "fk composition",
        256,
        0,
        strategy,
        |(a, b, convention, qa, qb)| {
            let joined = dh(convention, &[a.clone(), b.clone()].concat());
            let expected = dh(convention, &a).fk(&qa).unwrap() * dh(convention, &b).fk(&qb).unwrap();
            let got = joined.fk(&[qa, qb].concat()).unwrap();
            let (e, g) = (expected.to_homogeneous(), got.to_homogeneous());
            let scale = 1.0 + e.amax();
            prop_assert!((g - e).amax() <= 1e-13 * scale, "FK {g} against the product {e}");
            Ok(())
        },
    );
}

/// The twist matrix (6 × n, `[v; ω]`) in `frame` from central differences of FK with step `h`.
fn jacobian_by_differences(robot: &Robot, q: &[f64], frame: Frame, h: f64) -> Matrix6xX<f64> {
    let n = robot.dof();
    let pose = robot.fk(q).unwrap();
    let r = pose.rotation.to_rotation_matrix();
    let p = pose.translation.vector;
    let mut jac = Matrix6xX::zeros(n);
    for k in 0..n {
        let shifted = |delta: f64| {
            let mut q = q.to_vec();
            q[k] += delta;
            robot.fk(&q).unwrap()
        };
        let (plus, minus) = (shifted(h), shifted(-h));
        let v = (plus.translation.vector - minus.translation.vector) / (2.0 * h);
        let (rp, rm) = (
            plus.rotation.to_rotation_matrix(),
            minus.rotation.to_rotation_matrix(),
        );
        // R₊R₋ᵀ = exp(2h[ω]×) + O(h³) for the base-frame ω; R₋ᵀR₊ likewise for the tool frame.
        // The skew part of exp(2h[ω]×) is sin(2h|ω|)/|ω| [ω]× (an angle from acos would lose half
        // the digits at this size).
        let vee = |m: Matrix3<f64>| {
            Vector3::new(
                m[(2, 1)] - m[(1, 2)],
                m[(0, 2)] - m[(2, 0)],
                m[(1, 0)] - m[(0, 1)],
            ) / (4.0 * h)
        };
        let w_base = vee((rp * rm.inverse()).into_inner());
        let w_tool = vee((rm.inverse() * rp).into_inner());
        let (v, w) = match frame {
            Frame::Base => (v, w_base),
            Frame::Tool => (r.inverse() * v, w_tool),
            Frame::Spatial => (v - w_base.cross(&p), w_base),
        };
        jac.fixed_view_mut::<3, 1>(0, k).copy_from(&v);
        jac.fixed_view_mut::<3, 1>(3, k).copy_from(&w);
    }
    jac
}

#[test]
fn jacobian_and_hessian_match_finite_differences() {
    let strategy = (rows(2..=7), convention()).prop_flat_map(|(rows, convention)| {
        let n = rows.len();
        (Just(rows), Just(convention), configuration(n))
    });
    check("finite differences", 256, 0, strategy, |(rows, convention, q)| {
        let robot = dh(convention, &rows);
        let n = robot.dof();
        for frame in [Frame::Base, Frame::Tool, Frame::Spatial] {
            let jac = robot.jacobian(&q, frame).unwrap();
            let scale = 1.0 + jac.amax();
            let fd = jacobian_by_differences(&robot, &q, frame, 1e-5);
            prop_assert!(
                (&jac - &fd).amax() <= 1e-8 * scale,
                "{frame:?} Jacobian {jac} against differences {fd}"
            );
            let hessian = robot.hessian(&q, frame).unwrap();
            let h = 1e-5;
            for (k, hk) in hessian.iter().enumerate() {
                let mut plus = q.clone();
                let mut minus = q.clone();
                plus[k] += h;
                minus[k] -= h;
                let fd = (robot.jacobian(&plus, frame).unwrap() - robot.jacobian(&minus, frame).unwrap())
                    / (2.0 * h);
                prop_assert!(
                    (hk - &fd).amax() <= 1e-8 * scale,
                    "{frame:?} Hessian slice {k} of {n}: {hk} against differences {fd}"
                );
            }
        }
        Ok(())
    });
}

/// nalgebra's SVD with the singular values in descending order: `(σ, U, V)`.
fn sorted_svd(j: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
    let svd = j.clone().svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let sigma = order.iter().map(|&i| svd.singular_values[i]).collect();
    let u = DMatrix::from_fn(u.nrows(), order.len(), |r, c| u[(r, order[c])]);
    let v = DMatrix::from_fn(vt.ncols(), order.len(), |r, c| vt[(order[c], r)]);
    (sigma, u, v)
}

/// Newton on `σ_min` of the square task Jacobian from `start`: `q ← q − σ_min g/‖g‖²` with
/// `g_k = u_mᵀ (∂J/∂q_k) v_m`, steps of at most 0.5, until `σ_min < 1e-13 σ₁`.
fn locate_singular(robot: &Robot, rows: &[usize], start: &[f64]) -> Option<Vec<f64>> {
    let (m, n) = (rows.len(), robot.dof());
    assert_eq!(m, n, "a square task Jacobian");
    let mut q = start.to_vec();
    for _ in 0..80 {
        let (sigma, u, v) = sorted_svd(&task_jacobian(robot, &q, rows));
        if sigma[m - 1] < 1e-13 * sigma[0] {
            return Some(q);
        }
        let hessian = robot.hessian(&q, Frame::Base).unwrap();
        let g = DVector::from_fn(n, |k, _| {
            (0..m)
                .map(|i| {
                    u[(i, m - 1)]
                        * (0..n)
                            .map(|c| hessian[k][(rows[i], c)] * v[(c, m - 1)])
                            .sum::<f64>()
                })
                .sum::<f64>()
        });
        let mut step = &g * (sigma[m - 1] / g.norm_squared());
        if !step.iter().all(|s| s.is_finite()) {
            return None;
        }
        if step.norm() > 0.5 {
            step *= 0.5 / step.norm();
        }
        for (qi, si) in q.iter_mut().zip(step.iter()) {
            *qi -= si;
        }
    }
    None
}

/// A random non-redundant robot with its square task: 3 joints with the position task or 6
/// joints with the full task, and a start for the Newton search.
fn square_robot() -> impl Strategy<Value = (Vec<DhRow>, DhConvention, Task, Vec<f64>)> {
    prop_oneof![
        (rows(3..=3), convention(), Just(Task::Position), configuration(3)),
        (rows(6..=6), convention(), Just(Task::Full), configuration(6)),
    ]
}

/// A located singular configuration of `robot` with `task` and its analysis, or the reason to
/// skip: Newton fails, corank 2, or `σ_{m−1}` under `1e-3 σ₁` (two singular sets close by).
fn singular_analysis(
    robot: &Robot,
    task: &Task,
    start: &[f64],
) -> Result<(Vec<f64>, Analysis), TestCaseError> {
    let rows = task.rows().unwrap();
    let m = rows.len();
    let q0 = locate_singular(robot, &rows, start).ok_or_else(|| reject("Newton did not converge"))?;
    let options = AnalysisOptions {
        task: Some(task.clone()),
        ..AnalysisOptions::default()
    };
    let analysis = robot.analyze(&q0, &options).unwrap();
    if analysis.corank != 1 {
        return Err(reject("corank 2"));
    }
    if analysis.svd.sigma[m - 2] < 1e-3 * analysis.svd.sigma_max() {
        return Err(reject("sigma_{m-1} close to zero"));
    }
    Ok((q0, analysis))
}

/// `A_unit` (scalar for a square task) and its zero tolerance.
fn a_unit(analysis: &Analysis) -> (f64, f64) {
    let terms = analysis.singular.as_ref().expect("singular terms");
    (terms.a_unit[0][(0, 0)], terms.zero_tolerance)
}

/// The scale of the second derivatives at the analysed configuration.
fn hessian_scale(analysis: &Analysis) -> f64 {
    analysis.derivatives.hessian_scale()
}

/// `blockdiag(R, R)` restricted to the task rows applied to `f`.
fn rotate_task_vector(rotation: &Matrix3<f64>, rows: &[usize], f: &DVector<f64>) -> DVector<f64> {
    let mut six = [0.0; 6];
    for (i, &r) in rows.iter().enumerate() {
        six[r] = f[i];
    }
    let v = rotation * Vector3::new(six[0], six[1], six[2]);
    let w = rotation * Vector3::new(six[3], six[4], six[5]);
    let out = [v.x, v.y, v.z, w.x, w.y, w.z];
    DVector::from_fn(rows.len(), |i, _| out[rows[i]])
}

/// What two analyses of one singular configuration must agree on.
enum Agreement {
    /// `A` is well clear of both zero tolerances: a fold in both, with corresponding directions.
    Fold,
    /// `A` is well inside both, and so is, or is not, the cubic coefficient `κ`: the same class.
    ThirdOrder,
}

/// What `a` and `b` must agree on; `None` when a term lies near its threshold in either.
fn comparable(a: &Analysis, b: &Analysis) -> Option<Agreement> {
    let decided = |value: f64, tol: f64| {
        if value.abs() > 1e3 * tol {
            Some(true)
        } else if value.abs() < 0.1 * tol {
            Some(false)
        } else {
            None
        }
    };
    let terms = |x: &Analysis| -> Option<(bool, Option<bool>)> {
        let (value, tol) = a_unit(x);
        if decided(value, tol)? {
            return Some((true, None));
        }
        let third = x.singular.as_ref()?.third_order.as_ref()?;
        Some((false, Some(decided(third.kappa, tol)?)))
    };
    match (terms(a)?, terms(b)?) {
        ((true, _), (true, _)) => Some(Agreement::Fold),
        ((false, x), (false, y)) if x == y => Some(Agreement::ThirdOrder),
        _ => None,
    }
}

fn feasible_direction(analysis: &Analysis) -> Option<DVector<f64>> {
    match &analysis.classification {
        Classification::Fold { feasible_direction } => Some(feasible_direction.clone()),
        _ => None,
    }
}

#[test]
fn class_and_feasible_direction_follow_base_and_tool_transforms() {
    let strategy = (square_robot(), isometry(2.0), isometry(0.5));
    check(
        "base and tool transforms",
        256,
        32,
        strategy,
        |((rows, convention, task, start), base, tool)| {
            let robot = dh(convention, &rows);
            let (q0, analysis) = singular_analysis(&robot, &task, &start)?;
            let task_rows = task.rows().unwrap();
            let options = AnalysisOptions {
                task: Some(task.clone()),
                ..AnalysisOptions::default()
            };
            let reference = a_unit(&analysis);
            let scale = hessian_scale(&analysis);
            // Where the Hessian vanishes, A is rounding noise of the order of ε σ₁.
            let floor = 1e-12 * analysis.svd.sigma_max();

            // Base transform: everything in the base frame turns with R; A is unchanged.
            let moved = robot
                .clone()
                .with_base(base)
                .unwrap()
                .analyze(&q0, &options)
                .unwrap();
            prop_assert_eq!(moved.corank, 1);
            let rotation = base.rotation.to_rotation_matrix().into_inner();
            // A flips with the sign of u, which the SVD (and the canonical sign) may choose
            // differently once the base has turned; sign(A)·u does not.
            let (a_moved, _) = a_unit(&moved);
            prop_assert!(
                (a_moved.abs() - reference.0.abs()).abs() <= 1e-9 * (reference.0.abs() + scale) + floor,
                "A_unit {a_moved} after a base transform, {} before",
                reference.0
            );
            match comparable(&analysis, &moved).ok_or_else(|| reject("A on its threshold"))? {
                Agreement::Fold => {
                    let (f, g) = (feasible_direction(&analysis), feasible_direction(&moved));
                    let (f, g) = f.zip(g).ok_or_else(|| TestCaseError::fail("a fold in both"))?;
                    let expected = rotate_task_vector(&rotation, &task_rows, &f);
                    prop_assert!((&g - &expected).amax() < 1e-9, "f' = {g}, R f = {expected}");
                }
                Agreement::ThirdOrder => {
                    prop_assert_eq!(analysis.classification.name(), moved.classification.name());
                }
            }

            // Tool transform: its rotation changes nothing in the base frame; its offset moves
            // the tool point, which changes the full task as T⁻ᵀ (the position task is another
            // map altogether, so only the rotation is applied there).
            let tool = if task == Task::Full {
                tool
            } else {
                Isometry3::from_parts(nalgebra::Translation3::identity(), tool.rotation)
            };
            let tooled_robot = robot.clone().with_tool(tool).unwrap();
            let tooled = tooled_robot.analyze(&q0, &options).unwrap();
            prop_assert_eq!(tooled.corank, 1);
            let r =
                tooled_robot.fk(&q0).unwrap().translation.vector - robot.fk(&q0).unwrap().translation.vector;
            let covector = |f: &DVector<f64>| -> DVector<f64> {
                if task != Task::Full {
                    return f.clone();
                }
                let (fv, fw) = (Vector3::new(f[0], f[1], f[2]), Vector3::new(f[3], f[4], f[5]));
                let fw = fw - r.cross(&fv);
                DVector::from_column_slice(&[fv.x, fv.y, fv.z, fw.x, fw.y, fw.z])
            };
            let u0 = analysis.singular_directions.column(0).into_owned();
            let (a_tooled, _) = a_unit(&tooled);
            let expected = reference.0.abs() / covector(&u0).norm();
            prop_assert!(
                (a_tooled.abs() - expected).abs() <= 1e-7 * expected + 1e-9 * scale + floor,
                "|A_unit| {} after a tool offset, |A|/|T^-T u| = {expected}",
                a_tooled.abs()
            );
            match comparable(&analysis, &tooled).ok_or_else(|| reject("A on its threshold"))? {
                Agreement::Fold => {
                    let (f, g) = (feasible_direction(&analysis), feasible_direction(&tooled));
                    let (f, g) = f.zip(g).ok_or_else(|| TestCaseError::fail("a fold in both"))?;
                    let expected = covector(&f).normalize();
                    prop_assert!(
                        (&g - &expected).amax() < 1e-8,
                        "f' = {g}, T^-T f / |T^-T f| = {expected}"
                    );
                }
                Agreement::ThirdOrder => {
                    prop_assert_eq!(analysis.classification.name(), tooled.classification.name());
                }
            }
            Ok(())
        },
    );
}

#[test]
fn a_unit_is_the_curvature_of_the_fibre() {
    check(
        "fibre check",
        256,
        32,
        square_robot(),
        |(rows, convention, task, start)| {
            let robot = dh(convention, &rows);
            let (q0, analysis) = singular_analysis(&robot, &task, &start)?;
            let task_rows = task.rows().unwrap();
            let m = task_rows.len();
            let (a, _) = a_unit(&analysis);
            // U_r and the null direction from nalgebra's SVD at q0, independent of the analysis.
            let (_, u_full, v) = sorted_svd(&task_jacobian(&robot, &q0, &task_rows));
            let u_r = u_full.columns(0, m - 1).into_owned();
            let u = analysis.singular_directions.column(0).into_owned();
            let start = v.column(m - 1).into_owned();
            // d(s) = uᵀ X(s) along the fibre of the regular rows (RK4, 8 steps).
            let d = |s: f64| u.dot(&fibre_displacement(&robot, &task_rows, &u_r, &q0, &start, s, 8));
            let curvature = |s: f64| (d(s) + d(-s)) / (s * s);
            // (d(s) + d(−s))/s² = A_unit + c₂s² + c₄s⁴ + …: two Richardson steps remove the s²
            // and s⁴ terms. What is left: truncation O(s⁶) against the second derivatives'
            // scale, and rounding of the integrals O(ε σ₁ / s) against the first derivatives'
            // (it dominates where the Hessian vanishes, as on a prismatic-prismatic-revolute arm
            // with the tool point on the last axis).
            let s = 0.02;
            let (c1, c2, c4) = (curvature(s), curvature(s / 2.0), curvature(s / 4.0));
            let richardson = |coarse: f64, fine: f64| (4.0 * fine - coarse) / 3.0;
            let estimate = (16.0 * richardson(c2, c4) - richardson(c1, c2)) / 15.0;
            let scale = hessian_scale(&analysis);
            prop_assert!(
                (estimate - a).abs() <= 1e-6 * scale + 1e-6 * a.abs() + 1e-10 * analysis.svd.sigma_max(),
                "fibre curvature {estimate} against A_unit {a} (Hessian scale {scale}) at {q0:?}"
            );
            Ok(())
        },
    );
}
