//! IK + Jacobian solves per second and potential-field iterations per second
//! (`cargo bench -p paw-plan --bench kin`).
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Vector3;
use paw_plan::kin::field::{Field, Obstacle};
use paw_plan::kin::planar::{Elbow, PlanarArm};

fn benches(c: &mut Criterion) {
    let arm = PlanarArm::new([500.0, 400.0, 100.0]).unwrap();
    let poses: Vec<Vector3<f64>> = (0..1000)
        .map(|i| {
            Vector3::new(
                200.0 + 0.4 * f64::from(i),
                300.0,
                -std::f64::consts::FRAC_PI_2,
            )
        })
        .collect();
    let v = Vector3::new(100.0, 0.0, 0.0);
    let mut g = c.benchmark_group("kin");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("ik_and_joint_velocity_x1000", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for p in &poses {
                let q = arm.inverse(black_box(p), Elbow::Down).unwrap();
                acc += arm.joint_velocity(&q, &v).unwrap()[0];
            }
            acc
        })
    });
    let mut field = Field {
        goal: [10.0, 10.0],
        zeta: 1.0,
        d_star: 2.0,
        eta: 1.0,
        rho0: 2.0,
        obstacles: heapless::Vec::new(),
    };
    field
        .obstacles
        .push(Obstacle {
            center: [4.0, 6.0],
            radius: 1.0,
        })
        .unwrap();
    field
        .obstacles
        .push(Obstacle {
            center: [7.0, 5.0],
            radius: 1.0,
        })
        .unwrap();
    let mut steps = 0u64;
    field.descend([0.0, 0.0], 0.05, 0.05, 2000, |i, _| steps = i as u64);
    g.throughput(Throughput::Elements(steps));
    g.bench_function("field_descent_two_obstacles", |b| {
        b.iter(|| field.descend(black_box([0.0, 0.0]), 0.05, 0.05, 2000, |_, _| {}))
    });
    g.finish();
}

criterion_group!(kin, benches);
criterion_main!(kin);
