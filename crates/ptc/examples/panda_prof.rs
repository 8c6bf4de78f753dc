//! Profiling helper for URDF models (`valgrind --tool=callgrind`): on the Panda, `n` evaluations
//! of `M(q)` plus `C(q̇,q)q̇ + g(q)` (9 joints, `dynamics`), of the obstacle term (`obstacle`) or of
//! one PTC torque with obstacle avoidance, joint limits and PD + g (`torque`; 7 joints, fingers
//! locked), with the parameters of the `dynamics` and `obstacles` benches:
//! `cargo run --release -p ptc --example panda_prof -- [n] [dynamics|obstacle|torque]`.

use std::hint::black_box;
use std::path::PathBuf;

use nalgebra::DMatrix;
use ptc::control::*;
use ptc::mapping::FractionalPolynomial;
use ptc::plant::urdf::{Robot, RobotModel};
use ptc::plant::{EulerLagrange, Kinematics};

fn urdf() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../reference/panda.urdf")
}

fn panda7() -> Robot {
    let m = RobotModel::from_urdf_file(urdf())
        .expect("panda.urdf")
        .lock_joints(&[("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)])
        .expect("lock fingers");
    Robot::new(m)
}

fn avoidance(r: &Robot) -> ObstacleAvoidance {
    let l = |n: &str| r.link_index(n).expect("link");
    ObstacleAvoidance::new(
        r,
        vec![Obstacle::sphere([0.66, 0.0, 0.25], 0.08, 0.15, 1e-3)],
        vec![
            LinkSegment::new(l("panda_link2"), [0.0; 3], [0.0, -0.316, 0.0], 0.07),
            LinkSegment::new(l("panda_link4"), [0.0; 3], [-0.0825, 0.384, 0.0], 0.07),
            LinkSegment::new(l("panda_link6"), [0.0; 3], [0.088, 0.0, 0.0], 0.06),
            LinkSegment::new(l("panda_link7"), [0.0; 3], [0.0, 0.0, 0.107], 0.05),
            LinkSegment::new(l("panda_hand"), [0.0, -0.09, 0.03], [0.0, 0.09, 0.03], 0.03),
            LinkSegment::new(l("panda_hand"), [0.0, 0.0, 0.03], [0.0, 0.0, 0.1034], 0.03),
        ],
    )
    .expect("obstacle term")
}

fn ptc7(r: &Robot) -> PrescribedTime<Robot, impl Itc<Robot>, FractionalPolynomial> {
    let pd = PdGravity::diagonal(
        &[-4.0, -5.0, -3.0, -2.0, -0.5, -0.5, -0.2],
        &[-6.0, -7.5, -4.5, -3.0, -0.25, -0.3, -0.08],
        &[0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6],
        true,
    )
    .expect("pd");
    let itc = pd
        .plus(JointLimits::from_urdf(r.model(), 0.15, 1e-3).expect("limits"))
        .plus(avoidance(r));
    PrescribedTime::new(
        r.clone(),
        itc,
        FractionalPolynomial::new(2.0, &[(2.0, 1.0, 1.0)]).expect("kappa"),
        0.0,
        Switching::time(0.125),
    )
    .expect("ptc")
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n_iter: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mode = args.next().unwrap_or_else(|| "dynamics".into());
    let q9 = [
        [0.1, -0.4, 0.3, -2.0, 0.2, 1.4, 0.5, 0.01, 0.02],
        [-0.3, 0.6, -0.2, -1.1, -0.5, 2.1, -0.4, 0.03, 0.015],
    ];
    let v9 = [0.5, -1.0, 0.7, 0.2, -0.3, 1.1, -0.8, 0.05, -0.02];
    let q7 = [
        [-0.1, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785],
        [0.05, 0.25, 0.05, -1.85, 0.05, 2.15, 0.7],
    ];
    let v7 = [0.5, -1.0, 0.7, 0.2, -0.3, 1.1, -0.8];
    let t0 = std::time::Instant::now();
    let check: f64 = match mode.as_str() {
        "dynamics" => {
            let mut robot = Robot::from_urdf_file(urdf()).expect("panda.urdf");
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
        "obstacle" => {
            let mut r = panda7();
            let mut av = avoidance(&r);
            let mut tau = [0.0; 7];
            for k in 0..n_iter {
                tau.fill(0.0);
                av.add_repulsion(&mut r, black_box(&q7[k & 1]), &mut tau);
                black_box(&tau);
            }
            tau.iter().sum()
        }
        "torque" => {
            let r = panda7();
            let mut p = ptc7(&r);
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
        other => panic!("unknown mode {other:?} (dynamics, obstacle, torque)"),
    };
    println!(
        "{mode}: {:.1} ns per evaluation (check sum {check:.17e})",
        t0.elapsed().as_nanos() as f64 / n_iter as f64
    );
}
