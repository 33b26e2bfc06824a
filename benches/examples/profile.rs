//! A fixed workload for instruction-level profilers (callgrind), which count what criterion's
//! wall-clock timings on a shared machine cannot resolve. Run it twice, with `REPS=0` and with
//! `REPS=k`, and divide the difference of the two counts by `k ×` the configurations printed:
//! that removes the set-up (the robot, the configurations).
//!
//! ```sh
//! cargo build --release -p singid-bench --example profile
//! WORK=batch LEVEL=v3 SET=random REPS=4 valgrind --tool=callgrind target/release/examples/profile
//! ```
//!
//! Environment:
//! - `WORK`: `batch` (`batch::classify_at`, the default), `analyze` (`Robot::analyze` one
//!   configuration at a time) or `textbook` (the bench's textbook analysis, nalgebra SVD + LU);
//! - `LEVEL`: the batch loop's instruction-set level, `baseline`, `v3` (the default) or `v4`
//!   (valgrind runs up to AVX2, so `v4` only natively);
//! - `SET`: `random` (2048 uniformly random UR5 configurations, the default), `singular` (the
//!   UR5 elbow, wrist and shoulder sets, 2048 for the batch, 300 otherwise), or `elbow`,
//!   `wrist`, `shoulder` (a third of the 300 each), or `iiwa14` (300 configurations of the
//!   iiwa 14's singular set, `configs::projected_singular`);
//! - `REPS`: passes over the set (default 0).
use std::hint::black_box;

use singid::{batch, catalog, AnalysisOptions};
use singid_bench::{baseline, configs, random_configurations};

fn main() {
    let var = |name: &str, default: &str| std::env::var(name).unwrap_or_else(|_| default.into());
    let reps: usize = var("REPS", "0").parse().expect("REPS is a count");
    let work = var("WORK", "batch");
    let set = var("SET", "random");
    let robot = if set == "iiwa14" {
        catalog::iiwa14()
    } else {
        catalog::ur5()
    };
    let qs: Vec<Vec<f64>> = match set.as_str() {
        "random" => random_configurations(&robot, 2048, 1),
        "iiwa14" => configs::projected_singular(&robot, 300, 7),
        "singular" if work == "batch" => configs::ur5_singular(2048, 7),
        "singular" => configs::ur5_singular(300, 7),
        // `ur5_singular` cycles through the elbow, wrist and shoulder sets.
        part => {
            let offset = ["elbow", "wrist", "shoulder"]
                .iter()
                .position(|p| *p == part)
                .expect("SET is random, singular, elbow, wrist, shoulder or iiwa14");
            configs::ur5_singular(300, 7)
                .into_iter()
                .skip(offset)
                .step_by(3)
                .collect()
        }
    };
    let options = AnalysisOptions::default();
    let mut checksum = 0u64;
    match work.as_str() {
        "batch" => {
            let level = match var("LEVEL", "v3").as_str() {
                "baseline" => batch::Level::Baseline,
                "v3" => batch::Level::V3,
                "v4" => batch::Level::V4,
                other => panic!("LEVEL {other} is not baseline, v3 or v4"),
            };
            assert!(
                batch::Level::available().contains(&level),
                "this machine does not run {level:?}"
            );
            let flat = configs::flatten(&qs);
            let mut out = singid::BatchResults::new(qs.len(), 6);
            for _ in 0..reps {
                let summary = batch::classify_at(level, &robot, black_box(&flat), &options, out.view())
                    .expect("valid batch");
                checksum += summary.fallbacks as u64 + out.class.iter().map(|&c| u64::from(c)).sum::<u64>();
            }
        }
        "analyze" => {
            for _ in 0..reps {
                for q in &qs {
                    let analysis = robot.analyze(black_box(q), &options).expect("valid q");
                    checksum += u64::from(analysis.classification.code());
                }
            }
        }
        "textbook" => {
            for _ in 0..reps {
                for q in &qs {
                    let (sigma_min, a) = baseline::analysis_nalgebra(&robot, black_box(q));
                    checksum += u64::from(sigma_min < a);
                }
            }
        }
        other => panic!("WORK {other} is not batch, analyze or textbook"),
    }
    println!(
        "{work} on {} configurations × {reps} passes (checksum {checksum})",
        qs.len()
    );
}
