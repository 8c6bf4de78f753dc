//! Profiling helper (`valgrind --tool=callgrind`): `n` evaluations of the closed-loop right-hand
//! side of the paper's example (PTC, eq. 19, model, disturbance, 2×2 solve), as the
//! `closed_loop_rhs_paper_fig2` bench makes them (the state moves a little at every call):
//! `cargo run --release -p ptc --example rhs_prof -- [n]`.
use ptc::control::*;
use ptc::mapping::FractionalPolynomial;
use ptc::plant::TwoLinkPaper;
use ptc::sim::disturbance::*;
use ptc::sim::integrate::OdeSystem;
use ptc::sim::*;
use std::hint::black_box;
const DEG: f64 = std::f64::consts::PI / 180.0;

fn main() {
    let n_iter: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let pd = PdGravity::diagonal(&[-0.1, -0.1], &[-1.0, -1.0], &[90.0 * DEG, 0.0], true).unwrap();
    let jl = JointLimits::new(
        2,
        vec![JointLimit {
            joint: 1,
            q_min: -3.0 * DEG,
            q_max: 3.0 * DEG,
            rho: 0.5 * DEG,
            eta: 1e-9,
        }],
    )
    .unwrap();
    let mut ctrl = PrescribedTime::new(
        TwoLinkPaper::default(),
        pd.plus(jl),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
    .unwrap();
    let d = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 50.0, 1).unwrap();
    let mut plant = TwoLinkPaper::default();
    let mut sys = ClosedLoop::new(&mut plant, &mut ctrl, &d).unwrap();
    let mut dy = [0.0; 4];
    let (mut t, mut q1) = (0.0, 0.7);
    let t0 = std::time::Instant::now();
    for _ in 0..n_iter {
        t += 1.234e-4;
        q1 += 1e-9;
        if t > 25.0 {
            t = 0.0;
            q1 = 0.7;
        }
        sys.rhs(
            black_box(t),
            black_box(&[q1, 2.7 * DEG, 0.3, -0.01]),
            &mut dy,
        );
        black_box(dy);
    }
    println!(
        "{:.1} ns per rhs; {:?}",
        t0.elapsed().as_nanos() as f64 / n_iter as f64,
        dy
    );
}
