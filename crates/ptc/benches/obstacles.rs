//! Obstacle avoidance on the Panda (7 arm joints, fingers locked), with the parameters of
//! `scenarios/panda-obstacle.toml`: the obstacle term alone, one PTC torque evaluation (eq. 19 on
//! PD + g + URDF joint limits + the obstacle potential), and one nominal PTC run to 5 s at
//! rtol = 1e-8.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use ptc::control::*;
use ptc::mapping::FractionalPolynomial;
use ptc::plant::urdf::{Robot, RobotModel};
use ptc::plant::Kinematics;
use ptc::sim::disturbance::NoDisturbance;
use ptc::sim::integrate::Tolerances;
use ptc::sim::{simulate, SimOptions, Status};

fn panda() -> Robot {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../reference/panda.urdf");
    let m = RobotModel::from_urdf_file(path)
        .expect("panda.urdf")
        .lock_joints(&[("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)])
        .expect("lock fingers");
    Robot::new(m)
}

const GOAL: [f64; 7] = [0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6];
const Q0: [f64; 7] = [-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];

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

fn itc(r: &Robot) -> ItcSum<ItcSum<PdGravity, JointLimits>, ObstacleAvoidance> {
    let pd = PdGravity::diagonal(
        &[-4.0, -5.0, -3.0, -2.0, -0.5, -0.5, -0.2],
        &[-6.0, -7.5, -4.5, -3.0, -0.25, -0.3, -0.08],
        &GOAL,
        true,
    )
    .expect("pd");
    let limits = r
        .model()
        .joint_limits()
        .iter()
        .enumerate()
        .map(|(i, l)| JointLimit {
            joint: i,
            q_min: l.lower,
            q_max: l.upper,
            rho: 0.15,
            eta: 1e-3,
        })
        .collect();
    pd.plus(JointLimits::new(7, limits).expect("limits"))
        .plus(avoidance(r))
}

fn ptc(r: &Robot) -> PrescribedTime<Robot, impl Itc<Robot>, FractionalPolynomial> {
    PrescribedTime::new(
        r.clone(),
        itc(r),
        FractionalPolynomial::new(2.0, &[(2.0, 1.0, 1.0)]).expect("kappa"),
        0.0,
        Switching::time(0.125),
    )
    .expect("ptc")
}

fn bench(c: &mut Criterion) {
    let r = panda();
    // Two configurations near the sphere (inside its influence), used alternately so every
    // evaluation recomputes the kinematics.
    let qs = [
        [-0.1, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785],
        [0.05, 0.25, 0.05, -1.85, 0.05, 2.15, 0.7],
    ];
    let v = [0.5, -1.0, 0.7, 0.2, -0.3, 1.1, -0.8];
    let mut k = 0usize;

    let mut model = r.clone();
    let mut av = avoidance(&r);
    let mut tau = [0.0; 7];
    c.bench_function("panda7/obstacle_term", |b| {
        b.iter(|| {
            k ^= 1;
            tau.fill(0.0);
            av.add_repulsion(&mut model, black_box(&qs[k]), &mut tau);
            black_box(&tau);
        })
    });

    let mut p = ptc(&r);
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
            let mut ctrl = ptc(&r);
            let s = simulate(
                &mut plant,
                &mut ctrl,
                &NoDisturbance { n: 7 },
                &Q0,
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
