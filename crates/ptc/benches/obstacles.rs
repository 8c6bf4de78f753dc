//! Obstacle avoidance on the Panda (7 arm joints, fingers locked), with the parameters of
//! `scenarios/panda-obstacle.toml`: the obstacle term alone, one PTC torque evaluation (eq. 19 on
//! PD + g + URDF joint limits + the obstacle potential), and one nominal PTC run to 5 s at
//! rtol = 1e-8.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use ptc::control::*;
use ptc::sim::disturbance::NoDisturbance;
use ptc::sim::integrate::Tolerances;
use ptc::sim::{simulate, SimOptions, Status};

mod fixtures;
use fixtures::{panda7, panda_avoidance, panda_ptc, PANDA7_NEAR, PANDA7_V, PANDA_Q0};

fn bench(c: &mut Criterion) {
    let r = panda7();
    // two configurations near the sphere, used alternately: every evaluation recomputes the
    // kinematics
    let (qs, v) = (PANDA7_NEAR, PANDA7_V);
    let mut k = 0usize;

    let mut model = r.clone();
    let mut av = panda_avoidance(&r);
    let mut tau = [0.0; 7];
    c.bench_function("panda7/obstacle_term", |b| {
        b.iter(|| {
            k ^= 1;
            tau.fill(0.0);
            av.add_repulsion(&mut model, black_box(&qs[k]), &mut tau);
            black_box(&tau);
        })
    });

    let mut p = panda_ptc(&r);
    let mut u = [0.0; 7];
    c.bench_function("panda7/ptc_torque_with_obstacles", |b| {
        b.iter(|| {
            k ^= 1;
            p.torque_frozen(black_box(1.2), black_box(&qs[k]), black_box(&v), &mut u);
            black_box(&u);
        })
    });

    let opts = SimOptions {
        t_end: 5.0,
        tol: Tolerances {
            rtol: 1e-8,
            atol: 1e-10,
        },
        output_dt: 0.01,
        extra_outputs: vec![1.875, 2.0],
        ..SimOptions::default()
    };
    let mut g = c.benchmark_group("panda-obstacle");
    g.sample_size(10);
    g.bench_function("nominal_ptc_run_5s", |b| {
        b.iter(|| {
            let mut plant = r.clone();
            let mut ctrl = panda_ptc(&r);
            let s = simulate(
                &mut plant,
                &mut ctrl,
                &NoDisturbance { n: 7 },
                &PANDA_Q0,
                &[0.0; 7],
                &opts,
            )
            .expect("simulate");
            assert_eq!(s.status, Status::Completed);
            black_box(s.trajectory.len());
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
