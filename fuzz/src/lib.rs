//! Input generators and invariant checks shared by the fuzz targets of singid.
//!
//! A target turns the fuzzer's bytes into robots, configurations and options with the generators
//! here, calls singid, and checks every result: a call either returns an error (whose message
//! names the problem) or values that are finite where singid documents them as numbers (NaN only
//! where it documents "not applicable", the batch `a_unit` of regular, near-singular and
//! corank ≥ 2 configurations). A violated check panics, which libFuzzer reports as a crash.
#![forbid(unsafe_code)]

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use arbitrary::{Result, Unstructured};
use nalgebra::{DMatrix, DVector, Isometry3, Vector3};
use singid::batch::{self, BatchResults};
use singid::{
    catalog, AccelerationRoots, Analysis, AnalysisOptions, ClassCode, Classification, DhConvention, DhRow,
    Error, Escape, Feasibility, Frame, JointKind, PartitionChoice, Robot, Servo, ServoOptions, ServoStatus,
    ServoStep, Task, Tolerances, TwoSidedCause,
};

/// Values that sit on the edges of what singid accepts, or where singularities live.
const SPECIAL: [f64; 27] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    FRAC_PI_2,
    -FRAC_PI_2,
    PI,
    -PI,
    2.0 * PI,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    1e-300,
    1e300,
    -1e300,
    1e154,
    1e9,
    f64::EPSILON,
    1e-12,
    1e-9,
    1e-4,
    1e-2,
];

/// A float: a value of a robot's scale (in `[-8, 8)`) most of the time, otherwise a multiple of
/// π/4, a special value (NaN, ±∞, ±0, extremes, subnormals) or a raw bit pattern.
///
/// # Errors
/// Never in practice (exhausted input reads as zeros).
pub fn float(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(match u.int_in_range(0_u8..=9)? {
        0 => f64::from_bits(u.arbitrary()?),
        1 | 2 => *u.choose(&SPECIAL)?,
        3 => f64::from(u.arbitrary::<i8>()?) * FRAC_PI_4,
        _ => f64::from(u.arbitrary::<i16>()?) / 4096.0,
    })
}

/// `len` floats of [`float`].
///
/// # Errors
/// As [`float`].
pub fn floats(u: &mut Unstructured<'_>, len: usize) -> Result<Vec<f64>> {
    (0..len).map(|_| float(u)).collect()
}

/// A length that is `expected` most of the time, otherwise one off either way or zero.
///
/// # Errors
/// As [`float`].
pub fn length(u: &mut Unstructured<'_>, expected: usize) -> Result<usize> {
    Ok(match u.int_in_range(0_u8..=15)? {
        0 => 0,
        1 => expected + 1,
        2 => expected.saturating_sub(1),
        _ => expected,
    })
}

/// A configuration for `n` joints (sometimes of the wrong length).
///
/// # Errors
/// As [`float`].
pub fn configuration(u: &mut Unstructured<'_>, n: usize) -> Result<Vec<f64>> {
    let len = length(u, n)?;
    floats(u, len)
}

/// A rigid transform from a translation and a rotation vector of [`float`]s.
///
/// # Errors
/// As [`float`].
pub fn isometry(u: &mut Unstructured<'_>) -> Result<Isometry3<f64>> {
    let t = Vector3::new(float(u)?, float(u)?, float(u)?);
    let r = Vector3::new(float(u)?, float(u)?, float(u)?);
    Ok(Isometry3::new(t, r))
}

/// A DH table of 0 to 9 rows: kinds, parameters, sometimes names (some of which collide with
/// the default `joint{i}` names) and limits.
///
/// # Errors
/// As [`float`].
pub fn dh_rows(u: &mut Unstructured<'_>) -> Result<Vec<DhRow>> {
    let count = u.int_in_range(0_usize..=9)?;
    let mut rows = Vec::with_capacity(count);
    for _ in 0..count {
        let (a, alpha, d, theta) = (float(u)?, float(u)?, float(u)?, float(u)?);
        let mut row = if u.arbitrary()? {
            DhRow::prismatic(a, alpha, d, theta)
        } else {
            DhRow::revolute(a, alpha, d, theta)
        };
        if u.ratio(1_u8, 8)? {
            row = row.named(*u.choose(&["j", "joint1", "joint2", ""])?);
        }
        if u.ratio(1_u8, 3)? {
            row = row.limited(float(u)?, float(u)?);
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Optional base and tool transforms applied to a built robot.
fn placed(u: &mut Unstructured<'_>, robot: singid::Result<Robot>) -> Result<singid::Result<Robot>> {
    let Ok(mut robot) = robot else { return Ok(robot) };
    if u.ratio(1_u8, 4)? {
        robot = match robot.with_base(isometry(u)?) {
            Ok(r) => r,
            Err(e) => return Ok(Err(e)),
        };
    }
    if u.ratio(1_u8, 4)? {
        robot = match robot.with_tool(isometry(u)?) {
            Ok(r) => r,
            Err(e) => return Ok(Err(e)),
        };
    }
    Ok(Ok(robot))
}

/// A robot from a DH table of [`dh_rows`], standard or modified, with optional base and tool.
///
/// # Errors
/// As [`float`].
pub fn dh_robot(u: &mut Unstructured<'_>) -> Result<singid::Result<Robot>> {
    let convention = if u.arbitrary()? {
        DhConvention::Modified
    } else {
        DhConvention::Standard
    };
    let rows = dh_rows(u)?;
    let robot = Robot::from_dh("fuzz", convention, &rows);
    placed(u, robot)
}

/// A catalog robot (or an unknown name), with up to three parameters (known or not), and
/// optional base and tool.
///
/// # Errors
/// As [`float`].
pub fn catalog_robot(u: &mut Unstructured<'_>) -> Result<singid::Result<Robot>> {
    let index = u.int_in_range(0..=catalog::NAMES.len())?;
    let name = catalog::NAMES.get(index).copied().unwrap_or("nope");
    let mut params = Vec::new();
    for _ in 0..u.int_in_range(0_u8..=3)? {
        let key = *u.choose(&["a1", "a2", "d4", "l1", "l2", "l3", "x"])?;
        params.push((key, float(u)?));
    }
    let robot = catalog::by_name(name, &params);
    placed(u, robot)
}

/// A catalog robot ([`catalog_robot`]) or a DH one ([`dh_robot`]), either way at even odds;
/// `None` where building it failed (the error checked with [`check_error`]).
///
/// # Errors
/// As [`float`].
pub fn any_robot(u: &mut Unstructured<'_>) -> Result<Option<Robot>> {
    let robot = if u.arbitrary()? {
        catalog_robot(u)?
    } else {
        dh_robot(u)?
    };
    Ok(robot.map_err(|e| check_error(&e)).ok())
}

/// A task: the robot's default, a named one, or explicit rows (some invalid).
///
/// # Errors
/// As [`float`].
pub fn task(u: &mut Unstructured<'_>) -> Result<Option<Task>> {
    Ok(match u.int_in_range(0_u8..=5)? {
        0 | 1 => None,
        2 => Some(Task::Full),
        3 => Some(Task::Position),
        4 => Some(Task::Orientation),
        _ => {
            let len = u.int_in_range(0_usize..=7)?;
            let rows = (0..len)
                .map(|_| u.int_in_range(0_usize..=7))
                .collect::<Result<_>>()?;
            Some(Task::Rows(rows))
        }
    })
}

fn tolerance(u: &mut Unstructured<'_>, default: f64) -> Result<f64> {
    Ok(match u.int_in_range(0_u8..=5)? {
        0..=2 => default,
        3 | 4 => 10_f64.powi(-u.int_in_range(1_i32..=15)?),
        _ => float(u)?,
    })
}

/// Tolerances: each the default, a power of ten or any [`float`].
///
/// # Errors
/// As [`float`].
pub fn tolerances(u: &mut Unstructured<'_>) -> Result<Tolerances> {
    let d = Tolerances::default();
    Ok(Tolerances {
        rank_rtol: tolerance(u, d.rank_rtol)?,
        near_singular_rtol: tolerance(u, d.near_singular_rtol)?,
        zero_rtol: tolerance(u, d.zero_rtol)?,
    })
}

/// The automatic partition, or a forced list of secondary joints (sometimes invalid).
///
/// # Errors
/// As [`float`].
pub fn partition(u: &mut Unstructured<'_>) -> Result<PartitionChoice> {
    if u.ratio(3_u8, 4)? {
        return Ok(PartitionChoice::Auto);
    }
    let len = u.int_in_range(0_usize..=4)?;
    let joints = (0..len)
        .map(|_| u.int_in_range(0_usize..=9))
        .collect::<Result<_>>()?;
    Ok(PartitionChoice::Secondary(joints))
}

/// Analysis options from [`task`], [`tolerances`] and [`partition`].
///
/// # Errors
/// As [`float`].
pub fn options(u: &mut Unstructured<'_>) -> Result<AnalysisOptions> {
    Ok(AnalysisOptions {
        task: task(u)?,
        tolerances: tolerances(u)?,
        partition: partition(u)?,
    })
}

/// Panics unless every value is finite.
pub fn finite(what: &str, values: &[f64]) {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        panic!("{what}: entry {i} is {} (of {values:?})", values[i]);
    }
}

fn unit(what: &str, v: &[f64]) {
    finite(what, v);
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        (norm - 1.0).abs() < 1e-6,
        "{what} is not a unit vector: norm {norm}"
    );
}

/// Panics unless the error's message is not empty and its data fit its kind.
pub fn check_error(e: &Error) {
    let message = e.to_string();
    assert!(!message.is_empty(), "empty message for {e:?}");
    match e {
        Error::NonFinite { value, .. } => {
            assert!(
                !value.is_finite(),
                "NonFinite error with the finite value {value}: {message}"
            );
        }
        Error::NotSingular { sigma_min, tolerance } => {
            assert!(
                sigma_min > tolerance || sigma_min.is_nan() || tolerance.is_nan(),
                "NotSingular although sigma_min {sigma_min} <= {tolerance}: {message}"
            );
        }
        _ => {}
    }
}

/// Whether `q` is a valid configuration of `robot` (length and finiteness).
#[must_use]
pub fn valid_q(robot: &Robot, q: &[f64]) -> bool {
    q.len() == robot.dof() && q.iter().all(|v| v.is_finite())
}

/// Checks the model's own invariants: names unique, axes unit, transforms and limits sane.
pub fn check_robot(robot: &Robot) {
    let n = robot.dof();
    assert!(n >= 1, "a robot without joints");
    for (i, joint) in robot.joints().iter().enumerate() {
        assert!(
            robot.joints()[..i].iter().all(|j| j.name != joint.name),
            "joint name '{}' twice",
            joint.name
        );
        unit("joint axis", joint.axis.as_slice());
        finite("joint origin", joint.origin.translation.vector.as_slice());
        unit("joint origin rotation", joint.origin.rotation.coords.as_slice());
        if let Some(l) = joint.limits {
            assert!(l.lower <= l.upper, "limits {l:?}");
        }
        assert_eq!(robot.joint_index(&joint.name), Ok(i));
    }
    for (what, iso) in [
        ("base", robot.base()),
        ("flange", robot.flange()),
        ("tool", robot.tool()),
    ] {
        finite(what, iso.translation.vector.as_slice());
        unit(what, iso.rotation.coords.as_slice());
    }
}

/// FK, chain state, Jacobians and Hessians in every frame at `q`: errors exactly for a bad `q`
/// (or an overflowing chain), finite values otherwise.
pub fn check_kinematics(robot: &Robot, q: &[f64]) {
    let n = robot.dof();
    let valid = valid_q(robot, q);
    let outcome = |what: &str, result: &singid::Result<()>| match result {
        Ok(()) => assert!(valid, "{what} accepted the bad q {q:?}"),
        Err(e) => {
            check_error(e);
            if valid {
                assert!(
                    matches!(e, Error::NonFinite { .. }),
                    "{what} rejected a valid q with {e}"
                );
            }
        }
    };
    let r = robot.fk(q).map(|pose| {
        finite("fk translation", pose.translation.vector.as_slice());
        finite("fk rotation", pose.rotation.coords.as_slice());
    });
    outcome("fk", &r);
    let r = robot.chain_state(q).map(|state| {
        assert_eq!(state.joint_frames.len(), n);
        for (frame, (axis, origin)) in state
            .joint_frames
            .iter()
            .zip(state.axes.iter().zip(&state.origins))
        {
            finite("joint frame", frame.translation.vector.as_slice());
            finite("joint frame rotation", frame.rotation.coords.as_slice());
            finite("joint axis in the base frame", axis.as_slice());
            finite("joint origin in the base frame", origin.as_slice());
        }
    });
    outcome("chain_state", &r);
    for frame in [Frame::Base, Frame::Tool, Frame::Spatial] {
        let r = robot.jacobian(q, frame).map(|j| {
            assert_eq!(j.ncols(), n);
            finite("jacobian", j.as_slice());
        });
        outcome("jacobian", &r);
        let r = robot.hessian(q, frame).map(|h| {
            assert_eq!(h.len(), n);
            for hk in &h {
                assert_eq!(hk.ncols(), n);
                finite("hessian", hk.as_slice());
            }
        });
        outcome("hessian", &r);
    }
}

fn check_matrix(what: &str, m: &DMatrix<f64>, shape: (usize, usize)) {
    assert_eq!(m.shape(), shape, "{what} shape");
    finite(what, m.as_slice());
}

/// The documented contract of an [`Analysis`] of `q` with a task of `m` rows.
pub fn check_analysis(robot: &Robot, q: &[f64], m: usize, a: &Analysis) {
    let n = robot.dof();
    assert_eq!(a.q.as_slice(), q);
    assert_eq!(a.task_rows.len(), m);
    check_matrix("jacobian", &a.jacobian, (m, n));
    check_matrix("U", &a.svd.u, (m, m));
    check_matrix("V", &a.svd.v, (n, n));
    let sigma = a.svd.sigma.as_slice();
    finite("sigma", sigma);
    assert!(
        sigma.iter().all(|&s| s >= 0.0),
        "negative singular value {sigma:?}"
    );
    assert!(
        sigma.windows(2).all(|w| w[0] >= w[1]),
        "unsorted singular values {sigma:?}"
    );
    assert!(
        a.rank <= m && a.corank == m - a.rank,
        "rank {} corank {}",
        a.rank,
        a.corank
    );
    finite("tolerances", &[a.rank_tolerance, a.near_singular_threshold]);
    assert!(a.rank_tolerance >= 0.0 && a.near_singular_threshold >= a.rank_tolerance);
    let lost = a.corank.max(1);
    check_matrix("singular directions", &a.singular_directions, (m, lost));
    for col in a.singular_directions.column_iter() {
        unit("singular direction", col.as_slice());
    }
    check_matrix("null space", &a.null_space, (n, n - a.rank));
    assert_eq!(
        a.classification.is_singular(),
        a.corank > 0,
        "{:?}",
        a.classification
    );
    match (&a.singular, a.corank) {
        (None, 0) => {}
        (Some(t), c) if c > 0 => {
            let r = a.rank;
            check_matrix("K", &t.k, (r, n));
            check_matrix("L", &t.l, (c, n));
            check_matrix("K_p", &t.partition.k_p, (r, r));
            check_matrix("K_s", &t.partition.k_s, (r, n - r));
            check_matrix("M", &t.partition.m, (n, r));
            check_matrix("N", &t.partition.n, (n, n - r));
            finite("rcond", &[t.partition.rcond, t.zero_tolerance]);
            assert!(t.zero_tolerance >= 0.0);
            check_matrix("null basis", &t.null_basis, (n, n - r));
            assert_eq!(t.theta.len(), c);
            assert_eq!(t.a.len(), c);
            assert_eq!(t.a_unit.len(), c);
            assert_eq!(t.a_eigenvalues.len(), c);
            for k in 0..c {
                check_matrix("theta", &t.theta[k], (n, n));
                check_matrix("A", &t.a[k], (n - r, n - r));
                check_matrix("A_unit", &t.a_unit[k], (n - r, n - r));
                finite("eigenvalues of A_unit", t.a_eigenvalues[k].as_slice());
                assert_eq!(t.a_eigenvalues[k].len(), n - r);
            }
            if let Some(third) = &t.third_order {
                unit("third-order direction", third.direction.as_slice());
                finite("c", third.c.as_slice());
                finite("w0", third.w0.as_slice());
                finite("w1", third.w1.as_slice());
                finite("T0 and kappa", &[third.t0, third.kappa]);
            }
        }
        (s, c) => panic!("singular terms {} at corank {c}", s.is_some()),
    }
    let u0 = a.singular_directions.column(0).into_owned();
    let same_line = |what: &str, f: &DVector<f64>| {
        unit(what, f.as_slice());
        let dot = f.dot(&u0).abs();
        assert!((dot - 1.0).abs() < 1e-9, "{what} is not ±u: |f·u| = {dot}");
    };
    match &a.classification {
        Classification::Regular => assert_eq!(a.corank, 0),
        Classification::NearSingular { direction } => {
            assert_eq!(a.corank, 0);
            assert!(a.sigma_min() <= a.near_singular_threshold);
            same_line("near-singular direction", direction);
        }
        Classification::Fold { feasible_direction } => {
            assert_eq!(a.corank, 1);
            same_line("feasible direction", feasible_direction);
        }
        Classification::TwoSided { cause } => {
            assert_eq!(a.corank, 1);
            if let TwoSidedCause::Cusp { kappa } = cause {
                finite("kappa", &[*kappa]);
            }
        }
        Classification::SelfMotion { tangent } => {
            assert_eq!(a.corank, 1);
            unit("self-motion tangent", tangent.as_slice());
        }
        Classification::Degenerate { vanishing } => {
            assert_eq!(a.corank, 1);
            assert!(!vanishing.is_empty());
        }
        Classification::HigherCorank { cone } => {
            assert!(a.corank >= 2);
            assert_eq!(cone.corank(), a.corank);
            assert_eq!(cone.forms.len(), a.corank);
        }
    }
}

/// The contract of an [`Escape`] for `n` joints and `m` task rows.
pub fn check_escape(e: &Escape, n: usize, m: usize) {
    assert_eq!(e.qdot.len(), n);
    assert_eq!(e.qddot.len(), n);
    assert_eq!(e.qdddot.len(), n);
    assert_eq!(e.direction.len(), m);
    finite("escape qdot", e.qdot.as_slice());
    finite("escape qddot", e.qddot.as_slice());
    finite("escape qdddot", e.qdddot.as_slice());
    finite("escape prediction", &[e.predicted]);
    unit("escape direction", e.direction.as_slice());
    assert!(e.order <= 3, "order {}", e.order);
    if e.feasibility != Feasibility::Feasible {
        assert!(
            e.qdot.iter().all(|&x| x == 0.0),
            "a rate for an infeasible request"
        );
    }
    assert!(!e.reason.is_empty());
}

/// The contract of [`AccelerationRoots`] for `n` joints.
pub fn check_roots(r: &AccelerationRoots, n: usize) {
    assert!(r.roots.len() <= 2);
    finite("roots", &r.roots);
    assert!(
        r.roots.windows(2).all(|w| w[0] <= w[1]),
        "unsorted roots {:?}",
        r.roots
    );
    assert_eq!(r.joint_rates.len(), r.roots.len());
    for rate in &r.joint_rates {
        assert_eq!(rate.len(), n);
        finite("joint rates", rate.as_slice());
    }
    finite(
        "quadratic coefficients",
        &[r.coefficients.0, r.coefficients.1, r.coefficients.2],
    );
}

/// `analyze`, then `escape`, `feasible_acceleration` and `batch::classify` on `q` and a few
/// rows near it, each checked against its contract and against the analysis.
///
/// # Errors
/// As [`float`].
pub fn exercise(u: &mut Unstructured<'_>, robot: &Robot, q: &[f64], options: &AnalysisOptions) -> Result<()> {
    let n = robot.dof();
    let rows = options.task.as_ref().unwrap_or(robot.task()).rows();
    let m = rows.as_ref().map_or(6, Vec::len);
    let analysis = robot.analyze(q, options);
    match &analysis {
        Ok(a) => check_analysis(robot, q, m, a),
        Err(e) => check_error(e),
    }
    if valid_q(robot, q) && rows.is_ok() && m <= n && options.tolerances.validate().is_ok() {
        if let Err(e) = &analysis {
            assert!(
                matches!(
                    e,
                    Error::NonFinite { .. }
                        | Error::SingularPartition { .. }
                        | Error::InvalidParameter { .. }
                ),
                "analyze rejected valid input with {e}"
            );
            // A forced partition that does not fit, or lengths whose squares overflow.
            if let Error::InvalidParameter { name, .. } = e {
                assert!(
                    name == "partition" || name == "scale",
                    "analyze rejected valid input with {e}"
                );
            }
        }
    }
    let singular = analysis.as_ref().is_ok_and(|a| a.classification.is_singular());

    let len = length(u, m)?;
    let direction = floats(u, len)?;
    let magnitude = float(u)?;
    match robot.escape(q, &direction, magnitude, options) {
        Ok(e) => {
            assert!(singular, "escape succeeded where analyze says not singular");
            check_escape(&e, n, m);
        }
        Err(e) => check_error(&e),
    }

    let len = length(u, m.saturating_sub(1))?;
    let ydot = floats(u, len)?;
    let dddot = float(u)?;
    match robot.feasible_acceleration(q, &ydot, dddot, options) {
        Ok(r) => {
            assert!(
                singular,
                "feasible_acceleration succeeded where analyze says not singular"
            );
            check_roots(&r, n);
        }
        Err(e) => check_error(&e),
    }

    if q.len() == n {
        exercise_batch(u, robot, q, options, m)?;
    }
    Ok(())
}

/// `batch::classify` on `q` and up to three rows near it or anywhere, checked row by row against
/// `analyze`.
fn exercise_batch(
    u: &mut Unstructured<'_>,
    robot: &Robot,
    q: &[f64],
    options: &AnalysisOptions,
    m: usize,
) -> Result<()> {
    let n = robot.dof();
    let mut qs = q.to_vec();
    for _ in 0..u.int_in_range(0_u8..=3)? {
        if u.arbitrary()? {
            let scale = 10_f64.powi(-u.int_in_range(0_i32..=14)?);
            for &qi in q {
                qs.push(qi + scale * f64::from(u.arbitrary::<i8>()?) / 128.0);
            }
        } else {
            qs.extend(floats(u, n)?);
        }
    }
    let count = qs.len() / n;
    if std::env::var_os("SINGID_FUZZ_SHOW").is_some() {
        eprintln!("batch rows = {qs:?}");
    }
    let mut out = BatchResults::new(count, m);
    let Ok(summary) = batch::classify(robot, &qs, options, out.view()).map_err(|e| check_error(&e)) else {
        return Ok(());
    };
    assert_eq!(summary.configurations, count);
    assert!(summary.fallbacks <= count);
    for (i, row) in qs.chunks_exact(n).enumerate() {
        let class = out.class[i];
        assert!(usize::from(class) < Classification::NAMES.len(), "class {class}");
        let sigma = out.sigma_min[i];
        finite("batch sigma_min", &[sigma]);
        assert!(sigma >= 0.0);
        assert!(usize::from(out.corank[i]) <= m);
        finite(
            "batch feasible direction",
            &out.feasible_direction[i * m..(i + 1) * m],
        );
        let a_unit = out.a_unit[i];
        // `A_unit` exists where the corank is 1: folds, two-sided points, degenerate points and
        // self-motions; NaN elsewhere.
        let corank_one = [
            ClassCode::Fold,
            ClassCode::TwoSided,
            ClassCode::Degenerate,
            ClassCode::SelfMotion,
        ];
        if corank_one.iter().any(|&code| code as u8 == class) {
            finite("batch a_unit", &[a_unit]);
        } else {
            assert!(a_unit.is_nan(), "a_unit {a_unit} for class {class}");
        }
        match robot.analyze(row, options) {
            Ok(a) if !comparable(robot, row, &options.tolerances) => {
                check_analysis(robot, row, m, &a);
            }
            Ok(a) => {
                assert_eq!(
                    class,
                    a.classification.code(),
                    "batch says {} where analyze says {} at {row:?}",
                    Classification::NAMES[usize::from(class)],
                    a.classification.name()
                );
                // Both are exact to the rounding of the Jacobian's entries (ρ of `Tolerances`),
                // which is all there is of a row that nearly vanishes.
                let scale = a.svd.sigma_max();
                let rounding = a.derivatives.rounding_level();
                assert!(
                    (sigma - a.sigma_min()).abs() <= 1e-8 * scale + 1e-6 * a.sigma_min() + 10.0 * rounding,
                    "batch sigma_min {sigma} against analyze {} (sigma_1 {scale}, rounding {rounding})",
                    a.sigma_min()
                );
            }
            Err(e) => panic!("batch classified row {i} ({row:?}) that analyze rejects: {e}"),
        }
    }
    Ok(())
}

/// Largest length (metres) of a model whose batch classes must equal those of `analyze`.
const WELL_SCALED: f64 = 1e3;

/// Smallest rank and near-singular tolerances under which the batch classes must equal those of
/// `analyze`.
const ABOVE_ROUNDING: f64 = 1e-10;

/// Whether the batch loop and `analyze` must agree on the class at `q`: every translation of the
/// model and every prismatic joint value at most [`WELL_SCALED`], and the rank and near-singular
/// tolerances at least [`ABOVE_ROUNDING`]. The two compute the Jacobian and `σ_min` in different
/// orders; with lengths far apart (a tool 1e116 m away from links of 1 m) rounding is all that is
/// left of the Jacobian, and a tolerance near the rounding level (`rank_rtol = 5e-299`) compares
/// rounding errors, so there both answers are finite but may differ.
fn comparable(robot: &Robot, q: &[f64], tolerances: &Tolerances) -> bool {
    if tolerances.rank_rtol < ABOVE_ROUNDING || tolerances.near_singular_rtol < ABOVE_ROUNDING {
        return false;
    }
    let small = |v: &Vector3<f64>| v.iter().all(|x| x.abs() <= WELL_SCALED);
    robot.joints().iter().zip(q).all(|(joint, &qi)| {
        small(&joint.origin.translation.vector)
            && (joint.kind == JointKind::Revolute || qi.abs() <= WELL_SCALED)
    }) && [robot.base(), robot.flange(), robot.tool()]
        .iter()
        .all(|iso| small(&iso.translation.vector))
}

/// The names of the `<link>` elements of a URDF text (as written, up to `max`, distinct).
#[must_use]
pub fn link_names(text: &str, max: usize) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("<link") {
        rest = &rest[at + 5..];
        let tag = &rest[..rest.find('>').unwrap_or(rest.len())];
        let Some(at) = tag.find("name=") else { continue };
        let value = &tag[at + 5..];
        let Some(quote) = value.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            continue;
        };
        let value = &value[1..];
        let name = &value[..value.find(quote).unwrap_or(value.len())];
        if !names.contains(&name) {
            names.push(name);
            if names.len() == max {
                break;
            }
        }
    }
    names
}

/// Everything a robot loaded from a URDF must support: its model invariants, the kinematics at
/// zero and at a generic configuration, and the analysis with the batch there.
pub fn check_loaded_robot(robot: &Robot) {
    check_robot(robot);
    let n = robot.dof();
    let mut u = Unstructured::new(&[]);
    for q in [vec![0.0; n], (0..n).map(|i| 0.3 + 0.1 * i as f64).collect()] {
        check_kinematics(robot, &q);
        let _ = exercise(&mut u, robot, &q, &AnalysisOptions::default());
    }
}

/// Per-joint limits for `n` joints: none most of the time, otherwise a list of [`float`]s
/// (sometimes of the wrong length, with non-positive, infinite or NaN entries) or of positive
/// values of a robot's scale.
fn joint_limits(u: &mut Unstructured<'_>, n: usize) -> Result<Option<Vec<f64>>> {
    Ok(match u.int_in_range(0_u8..=3)? {
        0 | 1 => None,
        2 => {
            let len = length(u, n)?;
            Some(floats(u, len)?)
        }
        _ => Some(
            (0..n)
                .map(|_| Ok(0.05 + f64::from(u.arbitrary::<u8>()?) / 16.0))
                .collect::<Result<_>>()?,
        ),
    })
}

/// Servo options: the task of [`task`], the tolerances of [`tolerances`], the band, ramp time
/// and reconfiguration speed each the default, a power of ten or any [`float`], and
/// [`joint_limits`].
///
/// # Errors
/// As [`float`].
pub fn servo_options(u: &mut Unstructured<'_>, n: usize) -> Result<ServoOptions> {
    let d = ServoOptions::default();
    Ok(ServoOptions {
        task: task(u)?,
        band: tolerance(u, d.band)?,
        ramp_time: tolerance(u, d.ramp_time)?,
        reconfiguration_speed: tolerance(u, d.reconfiguration_speed)?,
        max_joint_speed: joint_limits(u, n)?,
        max_joint_acceleration: joint_limits(u, n)?,
        position_limits: u.arbitrary()?,
        tolerances: tolerances(u)?,
    })
}

/// Checks one servo step of `robot` (n joints, m task rows) under `options`: a rate of length n,
/// finite, within the joint speed limits it was given; a limit scale in `[0, 1]`; a joint index
/// in range; the status's numbers finite, its directions unit vectors of length m and its
/// escape order 2 or 3.
pub fn check_servo_step(step: &ServoStep, options: &ServoOptions, n: usize, m: usize) {
    assert_eq!(step.qdot.len(), n, "rate of the wrong length");
    finite("servo rate", step.qdot.as_slice());
    assert!(
        (0.0..=1.0).contains(&step.limit_scale),
        "limit scale {} outside [0, 1]",
        step.limit_scale
    );
    if let Some(j) = step.joint_limit {
        assert!(j < n, "joint limit index {j} for {n} joints");
    }
    if let Some(limits) = &options.max_joint_speed {
        for (j, (rate, limit)) in step.qdot.iter().zip(limits).enumerate() {
            assert!(
                rate.abs() <= limit * (1.0 + 1e-9),
                "joint {j} at {rate} over its speed limit {limit}"
            );
        }
    }
    let unit = |direction: &[f64]| {
        assert_eq!(direction.len(), m, "status direction of the wrong length");
        finite("status direction", direction);
        let norm = direction.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() <= 1e-9, "status direction of norm {norm}");
    };
    let ratio = match &step.status {
        ServoStatus::Tracking => 0.0,
        ServoStatus::Fallback { reason } => {
            assert!(!reason.to_string().is_empty(), "empty fallback reason");
            0.0
        }
        ServoStatus::NearSingular { sigma_ratio } => *sigma_ratio,
        ServoStatus::Escaping {
            direction,
            order,
            sigma_ratio,
        } => {
            unit(direction);
            assert!(matches!(order, 2 | 3), "escape of order {order}");
            *sigma_ratio
        }
        ServoStatus::Reconfiguring {
            alignment,
            sigma_ratio,
        }
        | ServoStatus::Turning {
            alignment,
            sigma_ratio,
        } => {
            assert!(
                (0.0..=1.0 + 1e-9).contains(alignment),
                "alignment {alignment} outside [0, 1]"
            );
            *sigma_ratio
        }
        ServoStatus::Blocked {
            direction,
            sigma_ratio,
        } => {
            unit(direction);
            *sigma_ratio
        }
    };
    assert!(ratio.is_finite() && ratio >= 0.0, "σ ratio {ratio}");
}

/// Runs a servo of `robot` from `q` under `options` for up to `cycles` steps of the twist
/// `twist` and the time step `dt`, integrating the rate (q ← q + q̇ dt) while it stays finite,
/// each step checked ([`check_servo_step`]) and each error named ([`check_error`]); then a
/// reset, a step into a buffer of the wrong length (an error) and one into the right one (the
/// first step's rate again, bit for bit).
pub fn exercise_servo(
    robot: &Robot,
    options: &ServoOptions,
    start: &[f64],
    twist: &[f64],
    dt: f64,
    cycles: usize,
) {
    let mut servo = match Servo::new(robot, options.clone()) {
        Ok(servo) => servo,
        Err(e) => {
            check_error(&e);
            return;
        }
    };
    let (n, m) = (robot.dof(), servo.task_rows().len());
    let mut q = start.to_vec();
    let mut first = None;
    for _ in 0..cycles {
        match servo.step(&q, twist, dt) {
            Ok(step) => {
                check_servo_step(&step, options, n, m);
                for (qi, rate) in q.iter_mut().zip(step.qdot.iter()) {
                    *qi += rate * dt;
                }
                first.get_or_insert(step);
            }
            Err(e) => {
                check_error(&e);
                break;
            }
        }
        if !q.iter().all(|x| x.is_finite()) {
            break;
        }
    }
    let Some(first) = first else { return };
    servo.reset();
    let mut wrong = vec![0.0; n + 1];
    assert!(
        servo.step_into(start, twist, dt, &mut wrong).is_err(),
        "a rate buffer of {} entries for {n} joints accepted",
        n + 1
    );
    let mut rate = vec![0.0; n];
    match servo.step_into(start, twist, dt, &mut rate) {
        Ok(_) => {
            let same = rate
                .iter()
                .zip(first.qdot.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(
                same,
                "after a reset the first step gave {rate:?}, before it {}",
                first.qdot
            );
        }
        Err(e) => panic!("the first step succeeded, the same step after a reset failed: {e}"),
    }
}
