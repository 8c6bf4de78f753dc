//! Rigid-body dynamics of the Panda (9 dof, from URDF): `M(q)` by CRBA plus `C(q̇,q)q̇ + g(q)` by
//! RNEA, the per-step cost of a model-based controller.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;
use ptc::plant::urdf::Robot;
use ptc::plant::EulerLagrange;

fn panda() -> Robot {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../reference/panda.urdf");
    Robot::from_urdf_file(path).expect("panda.urdf")
}

fn bench(c: &mut Criterion) {
    let mut robot = panda();
    let n = robot.dof();
    let mut m = DMatrix::zeros(n, n);
    let mut cm = DMatrix::zeros(n, n);
    let mut nle = vec![0.0; n];
    // Two configurations used alternately, so every iteration recomputes the kinematics.
    let qs = [
        [0.1, -0.4, 0.3, -2.0, 0.2, 1.4, 0.5, 0.01, 0.02],
        [-0.3, 0.6, -0.2, -1.1, -0.5, 2.1, -0.4, 0.03, 0.015],
    ];
    let v = [0.5, -1.0, 0.7, 0.2, -0.3, 1.1, -0.8, 0.05, -0.02];
    let mut k = 0usize;
    c.bench_function("panda9/M+nle", |b| {
        b.iter(|| {
            k ^= 1;
            let q = &qs[k];
            robot.mass_matrix(black_box(q), &mut m);
            robot.nonlinear_effects(black_box(q), black_box(&v), &mut nle);
            black_box((&m, &nle));
        })
    });
    c.bench_function("panda9/M", |b| {
        b.iter(|| {
            k ^= 1;
            robot.mass_matrix(black_box(&qs[k]), &mut m);
            black_box(&m);
        })
    });
    c.bench_function("panda9/nle", |b| {
        b.iter(|| {
            k ^= 1;
            robot.nonlinear_effects(black_box(&qs[k]), black_box(&v), &mut nle);
            black_box(&nle);
        })
    });
    c.bench_function("panda9/coriolis_matrix", |b| {
        b.iter(|| {
            k ^= 1;
            robot.coriolis_matrix(black_box(&qs[k]), black_box(&v), &mut cm);
            black_box(&cm);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
