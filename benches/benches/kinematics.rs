//! Forward kinematics alone against forward kinematics plus the base-frame Jacobian, per
//! configuration, for a 6-joint (UR5) and a 7-joint (Panda) arm.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use singid::{catalog, Frame, Robot};
use singid_bench::{random_configurations, Cycle};

/// Precomputed configurations each bench cycles through.
const CONFIGURATIONS: usize = 1024;

fn kinematics(c: &mut Criterion) {
    for robot in [catalog::ur5(), catalog::panda()] {
        bench_robot(c, &robot);
    }
}

fn bench_robot(c: &mut Criterion, robot: &Robot) {
    let qs = random_configurations(robot, CONFIGURATIONS, 0x5EED);
    let mut group = c.benchmark_group(format!("kinematics/{}", robot.name()));
    group.throughput(Throughput::Elements(1));
    group.bench_function("fk", |b| {
        let mut qs = Cycle::new(qs.clone());
        b.iter(|| robot.fk(black_box(qs.next_item())).unwrap());
    });
    group.bench_function("fk+jacobian", |b| {
        let mut qs = Cycle::new(qs.clone());
        b.iter(|| robot.jacobian(black_box(qs.next_item()), Frame::Base).unwrap());
    });
    group.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
