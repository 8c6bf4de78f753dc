//! Rigid-body dynamics of the Panda (9 dof, from URDF): `M(q)` by CRBA plus `C(q̇,q)q̇ + g(q)` by
//! RNEA, the per-step cost of a model-based controller.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DMatrix;
use ptc::plant::EulerLagrange;

mod fixtures;
use fixtures::{panda9, PANDA9_Q, PANDA9_V};

fn bench(c: &mut Criterion) {
    let mut robot = panda9();
    let n = robot.dof();
    let mut m = DMatrix::zeros(n, n);
    let mut cm = DMatrix::zeros(n, n);
    let mut nle = vec![0.0; n];
    // two configurations used alternately: every iteration recomputes the kinematics
    let (qs, v) = (PANDA9_Q, PANDA9_V);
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
