//! Profiling helper (`valgrind --tool=callgrind`): `n` evaluations of the closed-loop right-hand
//! side of the paper's example (PTC, eq. 19, model, disturbance, 2×2 solve), as the
//! `closed_loop_rhs_paper_fig2` bench makes them (the state moves a little at every call):
//! `cargo run --release -p ptc --example rhs_prof -- [n]`.
use ptc::sim::integrate::OdeSystem;
use ptc::sim::ClosedLoop;
use std::hint::black_box;

#[path = "../benches/fixtures/mod.rs"]
mod fixtures;
use fixtures::{paper_disturbance, paper_ptc, RhsSweep};

fn main() {
    let n_iter: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let mut ctrl = paper_ptc();
    let d = paper_disturbance(1);
    let mut plant = ptc::plant::TwoLinkPaper::default();
    let mut sys = ClosedLoop::new(&mut plant, &mut ctrl, &d).unwrap();
    let mut dy = [0.0; 4];
    let mut sweep = RhsSweep::default();
    let t0 = std::time::Instant::now();
    for _ in 0..n_iter {
        let (t, y) = sweep.next_state();
        sys.rhs(black_box(t), black_box(&y), &mut dy);
        black_box(dy);
    }
    println!(
        "{:.1} ns per rhs; {:?}",
        t0.elapsed().as_nanos() as f64 / n_iter as f64,
        dy
    );
}
