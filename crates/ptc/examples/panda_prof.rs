//! Profiling helper for URDF models (`valgrind --tool=callgrind`): on the Panda, `n` evaluations
//! of `M(q)` plus `C(q̇,q)q̇ + g(q)` (9 joints, `dynamics`; one of the two alone: `mass`, `nle`),
//! of the obstacle term (`obstacle`), of the ITC's torque (`itc`: obstacle avoidance, joint limits
//! and PD + g) or of one PTC torque on that ITC (`torque`; 7 joints, fingers locked), with the
//! parameters of the `dynamics` and `obstacles` benches:
//! `cargo run --release -p ptc --example panda_prof -- [n] [dynamics|mass|nle|obstacle|itc|torque]`.

use std::hint::black_box;

use nalgebra::DMatrix;
use ptc::control::{Itc, Simulated};
use ptc::plant::EulerLagrange;

#[path = "../benches/fixtures/mod.rs"]
mod fixtures;
use fixtures::{
    panda7, panda9, panda_avoidance, panda_itc, panda_ptc, PANDA7_NEAR, PANDA7_V, PANDA9_Q,
    PANDA9_V,
};

fn main() {
    let mut args = std::env::args().skip(1);
    let n_iter: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mode = args.next().unwrap_or_else(|| "dynamics".into());
    let (q9, v9, q7, v7) = (PANDA9_Q, PANDA9_V, PANDA7_NEAR, PANDA7_V);
    let t0 = std::time::Instant::now();
    let check: f64 = match mode.as_str() {
        "dynamics" => {
            let mut robot = panda9();
            let n = robot.dof();
            let (mut m, mut nle) = (DMatrix::zeros(n, n), vec![0.0; n]);
            for k in 0..n_iter {
                let q = &q9[k & 1];
                robot.mass_matrix(black_box(q), &mut m);
                robot.nonlinear_effects(black_box(q), black_box(&v9), &mut nle);
                black_box((&m, &nle));
            }
            m.sum() + nle.iter().sum::<f64>()
        }
        "mass" | "nle" => {
            let mut robot = panda9();
            let n = robot.dof();
            let (mut m, mut nle) = (DMatrix::zeros(n, n), vec![0.0; n]);
            for k in 0..n_iter {
                let q = &q9[k & 1];
                if mode == "mass" {
                    robot.mass_matrix(black_box(q), &mut m);
                } else {
                    robot.nonlinear_effects(black_box(q), black_box(&v9), &mut nle);
                }
                black_box((&m, &nle));
            }
            m.sum() + nle.iter().sum::<f64>()
        }
        "obstacle" => {
            let mut r = panda7();
            let mut av = panda_avoidance(&r);
            let mut tau = [0.0; 7];
            for k in 0..n_iter {
                tau.fill(0.0);
                av.add_repulsion(&mut r, black_box(&q7[k & 1]), &mut tau);
                black_box(&tau);
            }
            tau.iter().sum()
        }
        "itc" => {
            let mut r = panda7();
            let mut itc = panda_itc(&r);
            let mut u = [0.0; 7];
            for k in 0..n_iter {
                itc.torque(&mut r, black_box(&q7[k & 1]), black_box(&v7), &mut u);
                black_box(&u);
            }
            u.iter().sum()
        }
        "torque" => {
            let r = panda7();
            let mut p = panda_ptc(&r);
            let mut u = [0.0; 7];
            for k in 0..n_iter {
                p.torque_frozen(
                    black_box(1.2),
                    black_box(&q7[k & 1]),
                    black_box(&v7),
                    &mut u,
                );
                black_box(&u);
            }
            u.iter().sum()
        }
        other => panic!("unknown mode {other:?} (dynamics, mass, nle, obstacle, itc, torque)"),
    };
    println!(
        "{mode}: {:.1} ns per evaluation (check sum {check:.17e})",
        t0.elapsed().as_nanos() as f64 / n_iter as f64
    );
}
