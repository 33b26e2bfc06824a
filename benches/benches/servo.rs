//! Servo latency: one `Servo::step_into` on a UR5, at a regular configuration and at singular
//! ones (the stretched elbow, a fold, commanded toward its feasible side `f`; the wrist, a
//! self-motion, commanded along its lost direction `u`; the upright pose, corank 3, commanded
//! along the first of its lost directions, which the cone test leaves undecided, along the
//! first of `±u_k` outside the cone, blocked, and along the first mix `Σ ±u_k` inside it,
//! escaping), beside one damped-least-squares step
//! written with nalgebra (Jacobian, `J Jᵀ + λ² I`, Cholesky solve), the first-order baseline.
//! "singid step" is a first step (the servo reset before each: at the fold it escapes, at the
//! self-motion it plans the reconfiguration, at corank 3 it searches the reachable cone, and
//! where blocked looks for the functional that certifies it);
//! "singid step, continuing" one cycle of a running servo (escaping, or reconfiguring with its
//! null motion's sign and plan kept, or at corank 3 starting the cone's search from the
//! previous cycle's null rate, or checking the previous cycle's certificate where blocked),
//! the cost a control loop pays every cycle.
//!
//! Group `reconfiguration` times the walk planned on entering a self-motion.
//!
//! `cargo bench -p singid-bench --bench servo`; read the ratios within one group.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::{DMatrix, DVector};
use singid::fibre::follow_self_motion;
use singid::servo::{Servo, ServoOptions};
use singid::{catalog, AnalysisOptions, Classification, ConeReach, Frame, Robot, Tolerances};

const DT: f64 = 0.002;

/// One DLS step: `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ v`, λ = 0.05.
fn dls_step(robot: &Robot, q: &[f64], v: &DVector<f64>) -> DVector<f64> {
    let j = robot.jacobian(q, Frame::Base).expect("valid q");
    let j = DMatrix::from_fn(6, j.ncols(), |r, c| j[(r, c)]);
    let gram = &j * j.transpose() + DMatrix::identity(6, 6) * 0.0025;
    let y = gram.cholesky().expect("positive definite").solve(v);
    j.transpose() * y
}

fn servo(c: &mut Criterion) {
    let robot = catalog::ur5();
    // 5 cm/s upward where regular; 5 cm/s along `f` or `u` at the singular configurations, so
    // that the step has a lost component to realise.
    let command = |q: &[f64]| {
        let analysis = robot.analyze(q, &AnalysisOptions::default()).expect("valid q");
        match analysis.classification {
            Classification::Regular | Classification::NearSingular { .. } => {
                DVector::from_vec(vec![0.0, 0.0, 0.05, 0.0, 0.0, 0.0])
            }
            Classification::Fold { feasible_direction } => feasible_direction * 0.05,
            _ => analysis.singular_directions.column(0) * 0.05,
        }
    };
    // At the upright pose, 5 cm/s along the first lost direction (undecided) and along the
    // first of ±u_k outside the reachable cone (blocked).
    let blocked = |q: &[f64]| {
        let analysis = robot.analyze(q, &AnalysisOptions::default()).expect("valid q");
        let Classification::HigherCorank { cone } = &analysis.classification else {
            panic!("corank ≥ 2");
        };
        let lost = &analysis.singular_directions;
        (0..lost.ncols())
            .flat_map(|i| [lost.column(i).into_owned(), -lost.column(i)])
            .find(|d| matches!(cone.reach(d), ConeReach::Outside { .. }))
            .expect("a lost direction outside the cone")
            * 0.05
    };
    // At the upright pose, 5 cm/s along the first mix `Σ ±u_k` inside the cone (escaping).
    let inside = |q: &[f64]| {
        let analysis = robot.analyze(q, &AnalysisOptions::default()).expect("valid q");
        let Classification::HigherCorank { cone } = &analysis.classification else {
            panic!("corank ≥ 2");
        };
        let lost = &analysis.singular_directions;
        (0..1 << lost.ncols())
            .map(|signs: usize| {
                let mix: DVector<f64> = (0..lost.ncols())
                    .map(|i| lost.column(i) * if signs >> i & 1 == 1 { -1.0 } else { 1.0 })
                    .sum();
                mix.normalize()
            })
            .find(|d| matches!(cone.reach(d), ConeReach::Inside { .. }))
            .expect("a mix of the lost directions inside the cone")
            * 0.05
    };
    let upright = [
        0.0,
        -std::f64::consts::FRAC_PI_2,
        0.0,
        -std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
    ];
    let cases = [
        (
            "regular",
            [0.3, -1.1, 0.9, 0.4, 1.1, 0.2],
            command(&[0.3, -1.1, 0.9, 0.4, 1.1, 0.2]),
        ),
        (
            "elbow fold",
            [0.3, -1.0, 0.0, 0.4, 1.1, 0.2],
            command(&[0.3, -1.0, 0.0, 0.4, 1.1, 0.2]),
        ),
        (
            "wrist self-motion",
            [0.3, -1.0, 0.7, 0.4, 0.0, 0.2],
            command(&[0.3, -1.0, 0.7, 0.4, 0.0, 0.2]),
        ),
        ("upright, corank 3", upright, command(&upright)),
        ("upright, corank 3, blocked", upright, blocked(&upright)),
        ("upright, corank 3, inside", upright, inside(&upright)),
    ];
    let mut g = c.benchmark_group("servo");
    g.throughput(Throughput::Elements(1));
    for (name, q, v) in cases {
        let mut s = Servo::new(&robot, ServoOptions::default()).expect("valid options");
        let mut out = [0.0; 6];
        g.bench_function(format!("singid step, {name}"), |b| {
            b.iter(|| {
                s.reset();
                black_box(
                    s.step_into(black_box(&q), v.as_slice(), DT, &mut out)
                        .expect("valid step"),
                )
            });
        });
        if name != "regular" {
            let mut s = Servo::new(&robot, ServoOptions::default()).expect("valid options");
            s.step_into(&q, v.as_slice(), DT, &mut out).expect("valid step");
            g.bench_function(format!("singid step, continuing, {name}"), |b| {
                b.iter(|| {
                    black_box(
                        s.step_into(black_box(&q), v.as_slice(), DT, &mut out)
                            .expect("valid step"),
                    )
                });
            });
        }
        g.bench_function(format!("nalgebra DLS step, {name}"), |b| {
            b.iter(|| black_box(dls_step(&robot, black_box(&q), &v)));
        });
    }
    g.finish();
}

/// The walk a servo plans on entering a self-motion (`fibre::follow_self_motion`, which explores
/// both senses of the null direction and keeps the shorter): UR5 wrist configurations
/// (θ₅ = 0), toward the lost direction `u`, started along either sense of the null direction.
fn reconfiguration(c: &mut Criterion) {
    let robot = catalog::ur5();
    let rows: Vec<usize> = (0..6).collect();
    let tol = Tolerances::default();
    let mut g = c.benchmark_group("reconfiguration");
    g.throughput(Throughput::Elements(1));
    for q in [[0.3, -1.0, 0.7, 0.4, 0.0, 0.2], [1.0, -2.0, -1.0, 2.0, 0.0, -0.5]] {
        let analysis = robot.analyze(&q, &AnalysisOptions::default()).expect("valid q");
        let Classification::SelfMotion { tangent } = &analysis.classification else {
            panic!("{q:?} is not a self-motion");
        };
        let u = analysis.singular_directions.column(0).into_owned();
        for (sense, start) in [("+", tangent.clone()), ("-", -tangent)] {
            g.bench_function(format!("follow_self_motion, {q:?}, start {sense}"), |b| {
                b.iter(|| black_box(follow_self_motion(&robot, &rows, black_box(&q), &start, &u, &tol)));
            });
        }
    }
    g.finish();
}

criterion_group!(benches, servo, reconfiguration);
criterion_main!(benches);
