//! Models defined outside the library: `EulerLagrange`'s default methods against hand-computed
//! values and the library's own closed forms, their (absence of) allocation per call, and the
//! `custom_robot` example (a user pendulum reaches its goal at τ under the PTC, not under the ITC).

use crate::common;

#[allow(dead_code)]
#[path = "../../examples/custom_robot.rs"]
mod custom_robot;

use common::count;
use nalgebra::DMatrix;
use ptc::plant::{EulerLagrange, TwoLinkPlanar};

/// The textbook planar two-link arm with the paper's parameters (`a = 2.16`, `b = m2 l1 lc2 = 0.5`,
/// `d = m2 lc2² + I2 = 0.58`, `g0 = 9.81`), written as a user would: only the four required methods.
struct UserArm;

impl EulerLagrange for UserArm {
    fn dof(&self) -> usize {
        2
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        let c2 = q[1].cos();
        m[(0, 0)] = 2.16 + 2.0 * 0.5 * c2;
        m[(0, 1)] = 0.58 + 0.5 * c2;
        m[(1, 0)] = 0.58 + 0.5 * c2;
        m[(1, 1)] = 0.58;
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        let h = -0.5 * q[1].sin();
        c[(0, 0)] = h * qd[1];
        c[(0, 1)] = h * (qd[0] + qd[1]);
        c[(1, 0)] = -h * qd[0];
        c[(1, 1)] = 0.0;
    }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        let c12 = (q[0] + q[1]).cos();
        g[0] = 9.81 * (1.5 * q[0].cos() + 0.5 * c12);
        g[1] = 9.81 * 0.5 * c12;
    }
}

/// A model whose `gravity` is the inner model's `nonlinear_effects` at zero velocity, so the
/// defaults are re-entered while the outer call is running.
struct GravityFromNle(UserArm);

impl EulerLagrange for GravityFromNle {
    fn dof(&self) -> usize {
        2
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        self.0.mass_matrix(q, m)
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        let mut scratch = [0.0; 2];
        self.0.nonlinear_effects(q, qd, &mut scratch);
        self.0.coriolis_matrix(q, qd, c)
    }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        self.0.nonlinear_effects(q, &[0.0, 0.0], g)
    }
}

#[test]
fn defaults_match_hand_computed_values() {
    // q = [0, π/2], q̇ = [1, 2]: h = −b sin q2 = −0.5, cos q1 = 1, cos(q1 + q2) ≈ 0
    // C q̇ = [h q̇2 q̇1 + h (q̇1 + q̇2) q̇2, −h q̇1²] = [−1 − 3, 0.5] = [−4, 0.5]
    // g = 9.81 [1.5 + 0.5 cos(π/2), 0.5 cos(π/2)]
    let (q, qd) = ([0.0, std::f64::consts::FRAC_PI_2], [1.0, 2.0]);
    let c12 = q[1].cos();
    let mut arm = UserArm;
    let mut cv = [f64::NAN; 2];
    arm.coriolis_times_velocity(&q, &qd, &mut cv);
    assert!(
        (cv[0] + 4.0).abs() < 1e-12 && (cv[1] - 0.5).abs() < 1e-12,
        "{cv:?}"
    );
    let mut nle = [f64::NAN; 2];
    arm.nonlinear_effects(&q, &qd, &mut nle);
    let expected = [-4.0 + 9.81 * (1.5 + 0.5 * c12), 0.5 + 9.81 * 0.5 * c12];
    for i in 0..2 {
        assert!(
            (nle[i] - expected[i]).abs() < 1e-12,
            "{nle:?} vs {expected:?}"
        );
    }
    assert_eq!(arm.name(), "euler-lagrange model");

    // the one-degree-of-freedom pendulum of the example: C = 0, g = 9.81 sin q
    let mut p = custom_robot::Pendulum;
    let mut out = [f64::NAN];
    p.coriolis_times_velocity(&[0.4], &[3.0], &mut out);
    assert_eq!(out, [0.0]);
    p.nonlinear_effects(&[0.4], &[3.0], &mut out);
    assert!((out[0] - 9.81 * 0.4f64.sin()).abs() < 1e-14);
}

#[test]
fn defaults_agree_with_the_library_closed_forms() {
    let mut arm = UserArm;
    let mut boxed: Box<dyn EulerLagrange> = Box::new(UserArm);
    let mut reentrant = GravityFromNle(UserArm);
    let mut lib = TwoLinkPlanar::paper();
    for k in 0..50 {
        let x = k as f64;
        let q = [(0.37 * x).sin() * 3.0, (0.91 * x + 0.2).cos() * 3.0];
        let qd = [(1.3 * x).cos() * 2.0, (0.7 * x).sin() * 4.0 - 1.0];
        let mut want = [0.0; 2];
        lib.coriolis_times_velocity(&q, &qd, &mut want);
        let mut got = [0.0; 2];
        arm.coriolis_times_velocity(&q, &qd, &mut got);
        for i in 0..2 {
            assert!((got[i] - want[i]).abs() < 1e-12, "C q̇ at {q:?}, {qd:?}");
        }
        lib.nonlinear_effects(&q, &qd, &mut want);
        for model in [
            &mut arm as &mut dyn EulerLagrange,
            &mut boxed,
            &mut reentrant,
        ] {
            model.nonlinear_effects(&q, &qd, &mut got);
            for i in 0..2 {
                assert!((got[i] - want[i]).abs() < 1e-12, "C q̇ + g at {q:?}, {qd:?}");
            }
        }
    }
}

#[test]
fn defaults_do_not_allocate_per_call() {
    let mut arm = UserArm;
    let (q, qd) = ([0.3, -0.2], [0.5, 1.5]);
    let mut out = [0.0; 2];
    // the first call on this thread may allocate the scratch buffers
    arm.nonlinear_effects(&q, &qd, &mut out);
    let n = count(|| {
        for _ in 0..1000 {
            arm.coriolis_times_velocity(&q, &qd, &mut out);
            arm.nonlinear_effects(&q, &qd, &mut out);
        }
    });
    assert_eq!(n, 0, "{n} allocations in 1000 calls of each default");
    // the counter works
    let n = count(|| drop(std::hint::black_box(vec![1u8])));
    assert!(n > 0);
}

#[test]
fn custom_robot_example_reaches_the_goal_at_tau() {
    let (itc, ptc) = custom_robot::errors().unwrap();
    println!("custom_robot: |q(τ)| ITC {itc:e} rad, PTC {ptc:e} rad");
    assert!(ptc < 1e-6, "PTC error at τ: {ptc:e} rad");
    // q̈ = −q − 2q̇ from q = 1: q(2) = 3 e^{−2} ≈ 0.406 rad
    assert!(itc > 0.1, "ITC error at τ: {itc:e} rad");
    assert!(
        (itc - 3.0 * (-2.0f64).exp()).abs() < 1e-6,
        "ITC error at τ: {itc:e} rad"
    );
}
