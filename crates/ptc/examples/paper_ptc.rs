//! Builds the paper's PTC (Section IV-B: eq. 36 ITC with joint limits, eq. 29 map with a = 20,
//! b = c = 1, τ = 20 s, time switching at 19 s) and prints the torque at a few states, as a 1 kHz
//! control loop would call it.
//!
//! Run with `cargo run --release -p ptc --example paper_ptc`.

use ptc::control::{
    Compose, Controller, JointLimit, JointLimits, PdGravity, PrescribedTime, Switching,
};
use ptc::mapping::FractionalPolynomial;
use ptc::plant::TwoLinkPaper;

fn main() -> ptc::Result<()> {
    let deg = std::f64::consts::PI / 180.0;
    // eq. 36: f = P q_e + D q̇ + g(q) + γ(q), P = −0.1 I, D = −I, q_d = [90°, 0]
    let pd = PdGravity::diagonal(&[-0.1, -0.1], &[-1.0, -1.0], &[90.0 * deg, 0.0], true)?;
    // eq. 37 on joint 2: limits ±3°, influence 0.5°, η = 1e-9
    let limits = JointLimits::new(
        2,
        vec![JointLimit {
            joint: 1,
            q_min: -3.0 * deg,
            q_max: 3.0 * deg,
            rho: 0.5 * deg,
            eta: 1e-9,
        }],
    )?;
    // eq. 19 with eq. 26p: κ(t) = 20t/(20 − t), ε = 1 s
    let mut ptc = PrescribedTime::new(
        TwoLinkPaper::default(),
        pd.plus(limits),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )?;
    let mut u = [0.0; 2];
    println!(
        "{:>6} {:>22} {:>22} {:>22} {:>10} {:>8} {:>9}",
        "t [s]", "q [deg]", "dq [deg/s]", "u [N·m]", "κ̇", "κ̈/κ̇", "switched"
    );
    for (t, q, dq) in [
        (0.0, [0.0, 0.0], [0.0, 0.0]),
        (5.0, [30.0, 1.0], [10.0, -0.5]),
        (10.0, [75.0, -2.0], [8.0, 0.2]),
        (15.0, [89.0, 2.8], [1.0, 0.1]),
        (19.5, [90.0, 0.01], [0.01, 0.0]),
    ] {
        let q = [q[0] * deg, q[1] * deg];
        let dq = [dq[0] * deg, dq[1] * deg];
        ptc.torque(t, &q, &dq, &mut u);
        let s = ptc.status();
        println!(
            "{t:>6.1} {:>22} {:>22} {:>22} {:>10.2} {:>8.3} {:>9}",
            format!("[{:.2}, {:.2}]", q[0] / deg, q[1] / deg),
            format!("[{:.2}, {:.2}]", dq[0] / deg, dq[1] / deg),
            format!("[{:.4}, {:.4}]", u[0], u[1]),
            s.kappa_dot,
            s.kddot_over_kdot,
            s.switched
        );
    }
    Ok(())
}
