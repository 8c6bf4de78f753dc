//! One PTC torque evaluation for the paper's two-link example (eq. 36 ITC with joint limits, eq. 29
//! map, time switching at 19 s).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ptc::control::*;
use ptc::mapping::FractionalPolynomial;
use ptc::plant::TwoLinkPaper;

mod fixtures;
use fixtures::{paper_ptc, DEG};

fn bench(c: &mut Criterion) {
    let mut ptc = paper_ptc();
    let mut u = [0.0; 2];
    let mut t = 0.0;
    // the state moves at every call, as in a control loop: no cache of the last configuration
    let mut q1 = 0.7;
    c.bench_function("ptc_torque_paper_example", |b| {
        b.iter(|| {
            t += 1e-4;
            q1 += 1e-9;
            if t > 18.0 {
                t = 0.0;
                q1 = 0.7;
            }
            ptc.torque(
                black_box(t),
                black_box(&[q1, 2.7 * DEG]),
                black_box(&[0.3, -0.01]),
                &mut u,
            );
            black_box(u);
        })
    });

    // the same law on stack storage (`control::fixed`)
    let itc = fixed::FixedPd::new([-0.1, -0.1], [-1.0, -1.0], [90.0 * DEG, 0.0], true)
        .and_then(|f| {
            f.with_joint_limit(JointLimit {
                joint: 1,
                q_min: -3.0 * DEG,
                q_max: 3.0 * DEG,
                rho: 0.5 * DEG,
                eta: 1e-9,
            })
        })
        .unwrap();
    let mut fixed = fixed::FixedPrescribedTime::new(
        TwoLinkPaper::default(),
        itc,
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
    .unwrap();
    let mut t = 0.0;
    c.bench_function("fixed_ptc_torque_paper_example", |b| {
        b.iter(|| {
            t += 1e-4;
            if t > 18.0 {
                t = 0.0;
            }
            fixed.torque(
                black_box(t),
                black_box(&[0.7, 2.7 * DEG]),
                black_box(&[0.3, -0.01]),
                &mut u,
            );
            black_box(u);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
