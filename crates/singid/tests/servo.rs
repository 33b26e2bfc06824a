//! The servo judged on integrated motion (THEORY.md §11): `q ← q + q̇ dt` under a constant task
//! twist, the tool's displacement read from forward kinematics alone.

#[allow(dead_code)]
mod common;

use common::cusp::{cusp, cuspidal_arm};
use nalgebra::DVector;
use singid::servo::{Servo, ServoOptions, ServoStatus, SERVO_A_RTOL};
use singid::{catalog, Error, Frame, Robot, SearchOptions};

const DT: f64 = 0.002;
const SPEED: f64 = 0.05;

/// The task-space displacement from `q0` to `q` over the task rows: the tool point's and the
/// rotation vector of `R R₀ᵀ`.
fn displacement(robot: &Robot, rows: &[usize], q0: &[f64], q: &[f64]) -> DVector<f64> {
    let (p0, p) = (robot.fk(q0).unwrap(), robot.fk(q).unwrap());
    let dp = p.translation.vector - p0.translation.vector;
    let phi = (p.rotation * p0.rotation.inverse()).scaled_axis();
    let full = [dp.x, dp.y, dp.z, phi.x, phi.y, phi.z];
    DVector::from_iterator(rows.len(), rows.iter().map(|&r| full[r]))
}

/// Runs the servo from `q0` under the constant `twist` for `duration` seconds, or until a joint
/// limit stops it; the final configuration, the largest joint speed, the statuses met and the
/// time it ran.
fn run(
    servo: &mut Servo,
    q0: &[f64],
    twist: &DVector<f64>,
    duration: f64,
) -> (Vec<f64>, f64, Vec<&'static str>, f64) {
    let mut q = q0.to_vec();
    let mut peak = 0.0_f64;
    let mut statuses = Vec::new();
    let steps = (duration / DT).round() as usize;
    for k in 0..steps {
        let step = servo.step(&q, twist.as_slice(), DT).unwrap();
        if step.joint_limit.is_some() {
            statuses.push("joint_limit");
            return (q, peak, statuses, k as f64 * DT);
        }
        peak = peak.max(step.qdot.amax());
        if statuses.last() != Some(&step.status.name()) {
            statuses.push(step.status.name());
        }
        for (qi, r) in q.iter_mut().zip(step.qdot.iter()) {
            *qi += r * DT;
        }
    }
    (q, peak, statuses, duration)
}

#[test]
fn regular_steps_are_the_exact_inverse_or_the_minimum_norm_rate() {
    for (robot, q) in [
        (catalog::ur5(), vec![0.3, -1.1, 0.9, 0.4, 1.1, 0.2]),
        (catalog::puma560(), vec![0.3, -0.5, 0.7, 0.4, 0.9, 0.2]),
        (catalog::panda(), vec![0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4]),
    ] {
        let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
        let v = DVector::from_vec(vec![0.01, -0.02, 0.03, 0.1, 0.0, -0.1]);
        let step = servo.step(&q, v.as_slice(), DT).unwrap();
        assert_eq!(step.status, ServoStatus::Tracking, "{}", robot.name());
        let j = robot.jacobian(&q, Frame::Base).unwrap();
        let j = nalgebra::DMatrix::from_fn(6, robot.dof(), |r, c| j[(r, c)]);
        // The minimum-norm solution Jᵀ(JJᵀ)⁻¹v (J⁻¹v when square), by nalgebra's LU.
        let exact = j.transpose() * (&j * j.transpose()).lu().solve(&v).unwrap();
        let err = (&step.qdot - &exact).norm() / exact.norm();
        assert!(err < 1e-12, "{}: relative difference {err:e}", robot.name());
    }
}

/// Every catalog family that `find_singularities` returns, commanded at 5 cm/s: toward `f` at
/// a fold (and never along `−f` the other way), along ±u at a self-motion, the tool moves at
/// least half the distance commanded over 2 s along the command (at a self-motion, over the 2 s
/// after the time its reconfiguration takes at the servo's speed).
#[test]
fn every_catalog_family_is_left_the_way_the_identification_says() {
    let search = SearchOptions {
        samples: 60,
        seed: 3,
        ..SearchOptions::default()
    };
    let mut checked = Vec::new();
    let mut weak_folds = 0;
    let mut no_way = 0;
    for name in ["ur5", "ur10", "puma560", "stanford", "paper", "panda"] {
        let robot = catalog::by_name(name, &[]).unwrap();
        let rows: Vec<usize> = (0..6).collect();
        for family in robot.find_singularities(&search).unwrap() {
            let a = &family.analysis;
            let q0 = family.representative.clone();
            let u = a.singular_directions.column(0).into_owned();
            // A fold whose A is under the servo's threshold needs null rates beyond any joint
            // speed (hundreds of rad/s for the PUMA 560's folded elbow, A_unit ≈ 1e-6): the servo
            // blocks both sides there, which is checked for the far side only.
            let terms = a.singular.as_ref().unwrap();
            let weak = terms.a_eigenvalues[0].amax() < SERVO_A_RTOL * a.derivatives.hessian_scale();
            let sides: Vec<(DVector<f64>, bool)> = match &a.classification {
                singid::Classification::Fold { feasible_direction } if weak => {
                    weak_folds += 1;
                    vec![(-feasible_direction, false)]
                }
                singid::Classification::Fold { feasible_direction } => {
                    vec![(feasible_direction.clone(), true), (-feasible_direction, false)]
                }
                singid::Classification::SelfMotion { .. } => vec![(u.clone(), true), (-&u, true)],
                _ => continue,
            };
            // At a self-motion the tool first waits (at rest) for the reconfiguration: its arc
            // at the servo's reconfiguration speed is added to the run.
            // Where no reconfiguration within the joint limits opens the direction (escape says
            // undecided), the servo must block it instead.
            let options = ServoOptions::default();
            let plan = robot
                .escape(&q0, u.as_slice(), 1.0, &singid::AnalysisOptions::default())
                .unwrap()
                .reconfiguration;
            let waiting = plan
                .as_ref()
                .map_or(0.0, |r| r.arc_length / options.reconfiguration_speed);
            let sides: Vec<(DVector<f64>, bool)> =
                if matches!(a.classification, singid::Classification::SelfMotion { .. }) && plan.is_none() {
                    no_way += 1;
                    vec![(u.clone(), false), (-&u, false)]
                } else {
                    sides
                };
            for (direction, feasible) in sides {
                let mut servo = Servo::new(&robot, options.clone()).unwrap();
                let (q, peak, statuses, ran) = run(&mut servo, &q0, &(&direction * SPEED), 2.0 + waiting);
                let along = displacement(&robot, &rows, &q0, &q).dot(&direction);
                // Up to a joint limit, if one stopped the run.
                let commanded = SPEED * (ran - waiting).min(2.0);
                if feasible {
                    assert!(
                        along > 0.0 && along >= 0.5 * commanded,
                        "{name} {} ({}) at {q0:?}: {along:.4} of {commanded} along the command, statuses {statuses:?}",
                        family.condition,
                        a.classification
                    );
                } else {
                    assert!(
                        along <= 1e-3,
                        "{name} {}: moved {along:.4} toward -f",
                        family.condition
                    );
                    assert!(peak < 1.0, "{name}: joint speed {peak} toward -f");
                    assert!(statuses.contains(&"blocked"), "{statuses:?}");
                }
                checked.push(format!(
                    "{name} {} {}: {along:.4}",
                    family.condition,
                    if feasible { "+" } else { "-" }
                ));
            }
        }
    }
    eprintln!("{}\n{weak_folds} weak folds checked on the far side only, {no_way} self-motions with no way within the limits", checked.join("\n"));
    assert!(checked.len() >= 12, "only {} runs", checked.len());
}

/// At a cusp (THEORY.md §6, `A = 0`, `κ ≠ 0`) both sides of `u` are open: commanded along
/// either, the servo walks the fibre of the regular rows (`d ≈ κ s³/6`) and the tool moves at
/// least half the distance commanded over 1 s, along the command and not across it.
#[test]
fn both_sides_of_a_cusp_are_left_along_the_command() {
    let robot = cuspidal_arm();
    let rows = [0, 1, 2];
    for (theta2, theta3) in [(-1.37175, -3.00083), (2.26513, 1.15864)] {
        let q0 = cusp(&robot, theta2, theta3);
        let analysis = robot.analyze(&q0, &singid::AnalysisOptions::default()).unwrap();
        assert!(
            matches!(
                analysis.classification,
                singid::Classification::TwoSided {
                    cause: singid::TwoSidedCause::Cusp { .. }
                }
            ),
            "{q0:?}: {}",
            analysis.classification
        );
        let u = analysis.singular_directions.column(0).into_owned();
        for side in [1.0, -1.0] {
            let direction = &u * side;
            let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
            let (q, peak, statuses, ran) = run(&mut servo, &q0, &(&direction * SPEED), 1.0);
            let moved = displacement(&robot, &rows, &q0, &q);
            let along = moved.dot(&direction);
            let across = (&moved - &direction * along).norm();
            let commanded = SPEED * ran;
            eprintln!(
                "cusp {q0:?} side {side}: {along:.5} of {commanded} along, {across:.2e} across, \
                 peak {peak:.3} rad/s, {statuses:?}"
            );
            assert!(
                along >= 0.5 * commanded,
                "{q0:?} side {side}: {along:.5} of {commanded} along the command, statuses {statuses:?}"
            );
            assert!(across <= 0.1 * along, "{across:e} across for {along:e} along");
            assert!(statuses.contains(&"escaping"), "{statuses:?}");
        }
    }
}

/// Across the band's edge the rate is continuous: along lines of configurations that cross
/// `σ_min = band·σ_1` at the UR5's elbow fold and next to its wrist self-motion (where the lost
/// direction is being turned), the rate changes in proportion to the step.
#[test]
fn the_rate_is_continuous_across_the_band_edge() {
    let robot = catalog::ur5();
    let band = ServoOptions::default().band;
    let v = DVector::from_vec(vec![0.02, 0.01, 0.03, 0.0, 0.05, 0.0]);
    let elbow = |t: f64| [0.3, -1.0, 0.4 * t, 0.4, 1.1, 0.2];
    // Off the wrist's singular set, where the reconfiguration with the tool at rest takes over.
    let wrist = |t: f64| [0.3, -1.0, 0.7, 0.4, 0.005 + 0.095 * t, 0.2];
    for (name, line) in [("elbow", &elbow as &dyn Fn(f64) -> [f64; 6]), ("wrist", &wrist)] {
        let ratio = |q: &[f64]| {
            let j = robot.jacobian(q, Frame::Base).unwrap();
            let s = j.singular_values();
            s.min() / s.max()
        };
        assert!(
            ratio(&line(0.0)) < band && ratio(&line(1.0)) > band,
            "{name}: no edge"
        );
        let mut statuses = std::collections::BTreeSet::new();
        let rates: Vec<DVector<f64>> = (0..400)
            .map(|i| {
                let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
                let step = servo.step(&line(f64::from(i) / 399.0), v.as_slice(), DT).unwrap();
                statuses.insert(step.status.name());
                step.qdot
            })
            .collect();
        let jumps: Vec<f64> = rates.windows(2).map(|w| (&w[1] - &w[0]).norm()).collect();
        let median = {
            let mut sorted = jumps.clone();
            sorted.sort_by(f64::total_cmp);
            sorted[sorted.len() / 2]
        };
        let largest = jumps.iter().copied().fold(0.0, f64::max);
        assert!(
            largest < 20.0 * median.max(1e-6),
            "{name}: largest jump {largest:e}, median {median:e}, statuses {statuses:?}"
        );
        if name == "wrist" {
            assert!(statuses.contains("turning"), "{statuses:?}");
        }
    }
}

/// `blocked` says the command's lost part is not realised: near the stretched elbow, commanded
/// toward `−f`, the realised twist `J q̇` (read from the Jacobian, not the status) has under 60 %
/// of the commanded speed along `−f` wherever the step says blocked, and over 40 % where it says
/// near-singular (the first-order term toward the band's edge); both occur across the band.
#[test]
fn blocked_steps_do_not_realise_the_blocked_direction() {
    let robot = catalog::ur5();
    let elbow = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2];
    let analysis = robot
        .analyze(&elbow, &singid::AnalysisOptions::default())
        .unwrap();
    let singid::Classification::Fold { feasible_direction } = &analysis.classification else {
        panic!("the stretched elbow is a fold");
    };
    let toward = -feasible_direction;
    let twist = &toward * SPEED;
    let mut seen = std::collections::BTreeSet::new();
    for i in 0..=60 {
        let mut q = elbow;
        q[2] = 0.005 * f64::from(i);
        let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
        let step = servo.step(&q, twist.as_slice(), DT).unwrap();
        let j = robot.jacobian(&q, Frame::Base).unwrap();
        let realised = (j * &step.qdot).dot(&toward) / SPEED;
        let name = step.status.name();
        seen.insert(name);
        match name {
            "blocked" => assert!(realised <= 0.6, "theta3 = {}: blocked, realised {realised}", q[2]),
            "near_singular" => assert!(
                realised >= 0.4,
                "theta3 = {}: near singular, realised {realised}",
                q[2]
            ),
            _ => {}
        }
    }
    assert!(
        seen.contains("blocked") && seen.contains("near_singular"),
        "{seen:?}"
    );
}

/// A teleoperation line through the UR5's wrist singularity (the tool twist of θ5 turning at
/// −0.3 rad/s from θ5 = 0.3, held constant: the line meets the singularity with a component
/// along u): turning the lost direction away from the command in the band tracks the twist at
/// least twice as well as damped least squares (λ = 0.05, the best first-order baseline of
/// `scripts/bench_servo.py`), both under a π rad/s joint speed limit (uniform scaling), judged
/// on the integrated motion; and where it crosses, the command lies in the range of J.
#[test]
fn a_line_through_a_wrist_singularity_is_tracked_better_than_damped_least_squares() {
    let robot = catalog::ur5();
    let limit = std::f64::consts::PI;
    let q0 = [0.3, -1.0, 0.7, 0.4, 0.3, 0.2];
    let j0 = robot.jacobian(&q0, Frame::Base).unwrap();
    let v = j0.column(4) * -0.3;
    let jac = |q: &[f64]| {
        let j = robot.jacobian(q, Frame::Base).unwrap();
        nalgebra::Matrix6::from_fn(|r, c| j[(r, c)])
    };
    let dls = |q: &[f64]| {
        let j = jac(q);
        let gram = j * j.transpose() + nalgebra::Matrix6::identity() * 0.05_f64.powi(2);
        j.transpose() * gram.lu().solve(&v).unwrap()
    };
    let mut servo = Servo::new(
        &robot,
        ServoOptions {
            max_joint_speed: Some(vec![limit; 6]),
            ..ServoOptions::default()
        },
    )
    .unwrap();
    let steps = 1000;
    let mut rms = [0.0_f64; 2];
    let mut peak = 0.0_f64;
    let mut turning = 0;
    let mut closest = (f64::INFINITY, 0.0);
    for (k, rms) in rms.iter_mut().enumerate() {
        let mut q = q0.to_vec();
        for _ in 0..steps {
            let qdot = if k == 0 {
                let step = servo.step(&q, v.as_slice(), DT).unwrap();
                turning += usize::from(step.status.name() == "turning");
                peak = peak.max(step.qdot.amax());
                nalgebra::Vector6::from_column_slice(step.qdot.as_slice())
            } else {
                let r = dls(&q);
                r * (limit / r.amax()).min(1.0)
            };
            let j = jac(&q);
            *rms += (j * qdot - v).norm_squared();
            if k == 0 {
                let svd = j.svd(true, false);
                let i = svd.singular_values.imin();
                let ratio = svd.singular_values[i] / svd.singular_values.max();
                if ratio < closest.0 {
                    let u = svd.u.unwrap().column(i).into_owned();
                    closest = (ratio, u.dot(&v).abs() / v.norm());
                }
            }
            for (qi, r) in q.iter_mut().zip(qdot.iter()) {
                *qi += r * DT;
            }
        }
        *rms = (*rms / f64::from(steps)).sqrt();
    }
    assert!(
        rms[0] <= 0.5 * rms[1],
        "RMS twist error {:e} against DLS {:e}",
        rms[0],
        rms[1]
    );
    assert!(peak <= limit * (1.0 + 1e-12), "peak joint speed {peak}");
    assert!(turning > 50, "{turning} turning steps");
    assert!(closest.0 < 1e-3, "closest sigma ratio {:e}", closest.0);
    assert!(
        closest.1 < 0.02,
        "|u.v|/|v| = {:e} where the line crosses",
        closest.1
    );
}

#[test]
fn speed_acceleration_and_position_limits_hold() {
    let robot = catalog::ur5();
    let options = ServoOptions {
        max_joint_speed: Some(vec![0.5; 6]),
        max_joint_acceleration: Some(vec![5.0; 6]),
        ..ServoOptions::default()
    };
    let mut servo = Servo::new(&robot, options).unwrap();
    let v = DVector::from_vec(vec![0.5, -0.3, 0.2, 0.0, 0.0, 1.0]);
    let mut q = vec![0.3, -1.1, 0.9, 0.4, 1.1, 0.2];
    let mut previous = DVector::zeros(6);
    for _ in 0..200 {
        let step = servo.step(&q, v.as_slice(), DT).unwrap();
        assert!(step.qdot.amax() <= 0.5 * (1.0 + 1e-12));
        assert!((&step.qdot - &previous).amax() <= 5.0 * DT * (1.0 + 1e-9));
        previous = step.qdot.clone();
        for (qi, r) in q.iter_mut().zip(step.qdot.iter()) {
            *qi += r * DT;
        }
    }
    // A joint next to its limit is stopped there, and the step says which.
    let limited = Robot::from_dh(
        "limited",
        singid::DhConvention::Standard,
        &[
            singid::DhRow::revolute(1.0, 0.0, 0.0, 0.0).limited(-1.0, 1.0),
            singid::DhRow::revolute(1.0, 0.0, 0.0, 0.0).limited(-1.0, 1.0),
        ],
    )
    .unwrap()
    .with_task(singid::Task::Rows(vec![0, 1]))
    .unwrap();
    let mut servo = Servo::new(&limited, ServoOptions::default()).unwrap();
    let mut q = vec![0.999, 0.5];
    let mut stopped = false;
    for _ in 0..100 {
        let step = servo.step(&q, &[-0.5, 0.5], DT).unwrap();
        stopped |= step.joint_limit == Some(0);
        for (qi, r) in q.iter_mut().zip(step.qdot.iter()) {
            *qi += r * DT;
        }
        assert!(q.iter().all(|x| (-1.0..=1.0).contains(x)), "{q:?}");
    }
    assert!(stopped);
}

#[test]
fn bad_input_gets_typed_errors() {
    let robot = catalog::ur5();
    let q = [0.3, -1.1, 0.9, 0.4, 1.1, 0.2];
    let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
    let nan = [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert!(matches!(servo.step(&q, &nan, DT), Err(Error::NonFinite { .. })));
    assert!(matches!(servo.step(&q, &[0.0; 5], DT), Err(Error::Shape { .. })));
    assert!(matches!(
        servo.step(&q, &[0.0; 6], 0.0),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        servo.step(&q, &[0.0; 6], -1.0),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        servo.step(&[0.0; 5], &[0.0; 6], DT),
        Err(Error::Shape { .. })
    ));
    let bad = |options: ServoOptions| Servo::new(&robot, options).err();
    assert!(matches!(
        bad(ServoOptions {
            max_joint_speed: Some(vec![-1.0; 6]),
            ..ServoOptions::default()
        }),
        Some(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        bad(ServoOptions {
            max_joint_acceleration: Some(vec![1.0; 5]),
            ..ServoOptions::default()
        }),
        Some(Error::Shape { .. })
    ));
    assert!(matches!(
        bad(ServoOptions {
            band: 1.5,
            ..ServoOptions::default()
        }),
        Some(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        bad(ServoOptions {
            ramp_time: 0.0,
            ..ServoOptions::default()
        }),
        Some(Error::InvalidParameter { .. })
    ));
}

/// At the UR5's upright pose (corank 3) a command outside the reachable cone is blocked, and a
/// running servo keeps the functional that certifies the verdict (THEORY.md §7) instead of
/// searching the cone again each cycle. While the command's regular part moves the arm, its
/// blocked cycles are those of a new servo at each configuration, which searches: the same
/// verdict and the same rate.
#[test]
fn a_command_certified_outside_the_cone_is_blocked_where_a_search_blocks_it() {
    let robot = catalog::ur5();
    let h = std::f64::consts::FRAC_PI_2;
    let q0 = [0.0, -h, 0.0, -h, 0.0, 0.0];
    let analysis = robot.analyze(&q0, &singid::AnalysisOptions::default()).unwrap();
    let singid::Classification::HigherCorank { cone } = &analysis.classification else {
        panic!("the upright UR5 is of corank 3");
    };
    let lost = &analysis.singular_directions;
    let outside = (0..lost.ncols())
        .flat_map(|i| [lost.column(i).into_owned(), -lost.column(i)])
        .find(|d| {
            matches!(cone.reach(d), singid::ConeReach::Outside { .. })
                && cone.separating_functional(d).is_some()
        })
        .expect("a lost direction certified outside");
    // The regular direction of the largest singular value.
    let svd = robot.jacobian(&q0, Frame::Base).unwrap().svd(true, false);
    let regular = svd.u.unwrap().column(svd.singular_values.imax()).into_owned();
    let twist = &outside * SPEED + &regular * 0.02;
    let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
    let mut q = q0.to_vec();
    let mut blocked = 0;
    for k in 0..100 {
        let step = servo.step(&q, twist.as_slice(), DT).unwrap();
        let searched = Servo::new(&robot, ServoOptions::default())
            .unwrap()
            .step(&q, twist.as_slice(), DT)
            .unwrap();
        let (name, searched_name) = (step.status.name(), searched.status.name());
        assert_eq!(
            name == "blocked",
            searched_name == "blocked",
            "step {k}: {name} against {searched_name}"
        );
        if name == "blocked" {
            blocked += 1;
            assert_eq!(step.qdot, searched.qdot, "step {k}");
        }
        for (qi, r) in q.iter_mut().zip(step.qdot.iter()) {
            *qi += r * DT;
        }
    }
    assert!(blocked >= 50, "{blocked} blocked steps of 100");
}
