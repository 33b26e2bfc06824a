//! Dense SVD of `6 × n` task Jacobians: nalgebra, faer and `singid::Svd` (preconditioned
//! one-sided Jacobi on the stack up to n = 8, faer beyond): the measurement behind both
//! choices.
//!
//! `cargo bench -p singid-bench --bench svd`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn svd(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(11);
    let mut g = c.benchmark_group("svd_6xn");
    g.throughput(Throughput::Elements(1));
    for n in [6usize, 7, 12, 24, 48, 96] {
        let m = DMatrix::<f64>::from_fn(6, n, |_, _| rng.random_range(-1.0..1.0));
        let f = faer::Mat::<f64>::from_fn(6, n, |r, c| m[(r, c)]);
        g.bench_with_input(BenchmarkId::new("nalgebra_full", n), &m, |b, m| {
            b.iter(|| black_box(m).clone().svd(true, true).singular_values[0]);
        });
        g.bench_with_input(BenchmarkId::new("faer_full", n), &f, |b, f| {
            b.iter(|| black_box(f).svd().expect("converges").S().column_vector()[0]);
        });
        g.bench_with_input(BenchmarkId::new("singid_svd", n), &m, |b, m| {
            b.iter(|| singid::Svd::new(black_box(m)).expect("finite").sigma[0]);
        });
    }
    g.finish();
}

criterion_group!(benches, svd);
criterion_main!(benches);
