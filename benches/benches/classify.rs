//! Classification throughput: singid's batch loop against what a Rust user writes today, on
//! uniformly random configurations, on singular sets and in a near-singular band.
//!
//! `cargo bench -p singid-bench --bench classify`; read the ratios within one group.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use singid::batch::{self, BatchOutput};
use singid::{catalog, AnalysisOptions, Robot};
use singid_bench::{baseline, configs, random_configurations};

const COUNT: usize = 2048;

fn classify_all(robot: &Robot, flat: &[f64], threads: Option<usize>) -> u64 {
    let count = flat.len() / robot.dof();
    let mut class = vec![0u8; count];
    let mut sigma = vec![0.0; count];
    let mut corank = vec![0u8; count];
    let mut dir = vec![0.0; count * 6];
    let mut a = vec![0.0; count];
    let mut w = vec![0.0; count];
    let mut kappa = vec![0.0; count];
    let out = BatchOutput {
        class: &mut class,
        sigma_min: &mut sigma,
        corank: &mut corank,
        feasible_direction: &mut dir,
        a_unit: &mut a,
        manipulability: &mut w,
        condition_number: &mut kappa,
    };
    let options = AnalysisOptions::default();
    match threads {
        None => batch::classify(robot, flat, &options, out),
        Some(t) => batch::classify_parallel(robot, flat, &options, out, Some(t)),
    }
    .expect("valid batch");
    class.iter().map(|&c| u64::from(c)).sum()
}

fn group(c: &mut Criterion, name: &str, robot: &Robot, set: &[Vec<f64>], singular: bool) {
    let flat = configs::flatten(set);
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(set.len() as u64));
    g.bench_function("singid_classify", |b| {
        b.iter(|| classify_all(robot, black_box(&flat), None));
    });
    g.bench_function("jacobian+nalgebra_svd", |b| {
        b.iter(|| {
            set.iter()
                .map(|q| baseline::sigma_min_nalgebra(robot, black_box(q)))
                .sum::<f64>()
        });
    });
    g.bench_function("jacobian+faer_svd", |b| {
        b.iter(|| {
            set.iter()
                .map(|q| baseline::sigma_min_faer(robot, black_box(q)))
                .sum::<f64>()
        });
    });
    if singular {
        let options = AnalysisOptions::default();
        // One configuration at a time, as `analyze` is called: the loop prepared once.
        let classifier = batch::Classifier::new(robot, &options).expect("valid options");
        g.bench_function("singid_classifier_one_at_a_time", |b| {
            b.iter(|| {
                set.iter()
                    .map(|q| u64::from(classifier.classify(black_box(q)).expect("valid").class))
                    .sum::<u64>()
            });
        });
        g.bench_function("singid_analyze", |b| {
            b.iter(|| {
                set.iter()
                    .map(|q| {
                        u64::from(
                            robot
                                .analyze(black_box(q), &options)
                                .expect("valid")
                                .classification
                                .code(),
                        )
                    })
                    .sum::<u64>()
            });
        });
        if robot.dof() == 6 {
            g.bench_function("analysis_nalgebra_svd_lu", |b| {
                b.iter(|| {
                    set.iter()
                        .map(|q| baseline::analysis_nalgebra(robot, black_box(q)).1)
                        .sum::<f64>()
                });
            });
        }
    }
    g.finish();
}

fn ur5(c: &mut Criterion) {
    let robot = catalog::ur5();
    let random = random_configurations(&robot, COUNT, 1);
    let singular = configs::ur5_singular(COUNT, 2);
    let near = configs::near_band(&singular, 3);
    group(c, "ur5_random", &robot, &random, false);
    group(c, "ur5_singular", &robot, &singular, true);
    group(c, "ur5_near_singular", &robot, &near, true);
}

fn panda(c: &mut Criterion) {
    let robot = catalog::panda();
    let random = random_configurations(&robot, COUNT, 4);
    let singular = configs::projected_singular(&robot, 256, 5);
    let near = configs::near_band(&singular, 6);
    group(c, "panda_random", &robot, &random, false);
    group(c, "panda_singular", &robot, &singular, true);
    group(c, "panda_near_singular", &robot, &near, true);
}

/// The iiwa 14 on its singular sets: a redundant arm whose semidefinite `A` on a two-dimensional
/// null space is decided from `κ` along its kernel line, or by `analyze` where `A` vanishes.
fn iiwa(c: &mut Criterion) {
    let robot = catalog::iiwa14();
    let singular = configs::projected_singular(&robot, 256, 7);
    group(c, "iiwa14_singular", &robot, &singular, true);
}

/// The batch loop at each instruction-set level this machine runs (same results, bit for bit).
fn levels(c: &mut Criterion) {
    let robot = catalog::ur5();
    let random = random_configurations(&robot, COUNT, 1);
    let flat = configs::flatten(&random);
    let mut g = c.benchmark_group("ur5_random_levels");
    g.throughput(Throughput::Elements(random.len() as u64));
    for level in batch::Level::available() {
        g.bench_with_input(
            BenchmarkId::new("classify_at", format!("{level:?}")),
            &level,
            |b, &level| {
                b.iter(|| {
                    let mut out = singid::BatchResults::new(COUNT, 6);
                    batch::classify_at(
                        level,
                        &robot,
                        black_box(&flat),
                        &AnalysisOptions::default(),
                        out.view(),
                    )
                    .expect("valid batch");
                    out.class.iter().map(|&c| u64::from(c)).sum::<u64>()
                });
            },
        );
    }
    g.finish();
}

fn threads(c: &mut Criterion) {
    let robot = catalog::ur5();
    let random = random_configurations(&robot, 32 * COUNT, 7);
    let flat = configs::flatten(&random);
    let mut g = c.benchmark_group("ur5_threads");
    g.throughput(Throughput::Elements(random.len() as u64));
    for t in [1, 2] {
        g.bench_with_input(BenchmarkId::new("classify_parallel", t), &t, |b, &t| {
            b.iter(|| classify_all(&robot, black_box(&flat), Some(t)));
        });
    }
    g.finish();
}

criterion_group!(benches, ur5, panda, iiwa, levels, threads);
criterion_main!(benches);
