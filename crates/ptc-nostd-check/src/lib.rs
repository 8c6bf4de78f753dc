//! A `#![no_std]` library on `ptc` with `default-features = false`, built by the test command on
//! its own (so that no other package turns `std` on) and, where the target is installed, for
//! `thumbv7em-none-eabihf` (Cortex-M4F, no operating system). It uses what firmware uses: the
//! heap-free fixed-size PTC on the paper's two-link arm, and the general PTC on a built URDF model.
#![no_std]

use ptc::control::fixed::{FixedPd, FixedPrescribedTime};
use ptc::control::{Controller, JointLimit, PdGravity, PrescribedTime, Switching};
use ptc::mapping::{Exponential, FractionalPolynomial};
use ptc::plant::urdf::{Robot, RobotModel};
use ptc::plant::TwoLinkPaper;

/// The paper's Section IV-B PTC (eq. 36 with eq. 37 on joint 2, time switching at `τ − 1 s`) on
/// stack storage, with eq. A-7's class-K1 map (`τ = 20 s`, `‖X‖ = 1`), which needs no heap.
pub type PaperPtc = FixedPrescribedTime<2, TwoLinkPaper, FixedPd<2>, Exponential>;

/// Builds [`PaperPtc`] without allocating.
pub fn paper_ptc() -> ptc::Result<PaperPtc> {
    let itc = FixedPd::new(
        [-0.1, -0.1],
        [-1.0, -1.0],
        [core::f64::consts::FRAC_PI_2, 0.0],
        true,
    )?
    .with_joint_limit(JointLimit {
        joint: 1,
        q_min: -0.052_359_877_559_829_88,
        q_max: 0.052_359_877_559_829_88,
        rho: 0.008_726_646_259_971_648,
        eta: 1e-9,
    })?;
    FixedPrescribedTime::new(
        TwoLinkPaper::default(),
        itc,
        Exponential::k1(20.0, 1.0)?,
        0.0,
        Switching::time(1.0),
    )
}

/// One control period: the torque at `(t, q, q̇)`.
pub fn step(ptc: &mut PaperPtc, t: f64, q: &[f64; 2], qd: &[f64; 2]) -> [f64; 2] {
    let mut u = [0.0; 2];
    ptc.torque(t, q, qd, &mut u);
    u
}

/// The general PTC (eq. 19, eq. 29's map) on a URDF model built elsewhere: PD + g on every joint.
pub fn urdf_ptc(
    model: RobotModel,
    goal: &[f64],
) -> ptc::Result<PrescribedTime<Robot, PdGravity, FractionalPolynomial>> {
    let n = model.dof();
    let p = ptc::plant::urdf::nalgebra::DMatrix::from_diagonal_element(n, n, -1.0);
    let itc = PdGravity::new(p.clone(), p * 2.0, goal, true)?;
    PrescribedTime::new(
        Robot::new(model),
        itc,
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
}

/// One control period of [`urdf_ptc`]'s controller (through the [`Controller`] trait).
pub fn urdf_step(ptc: &mut impl Controller, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
    ptc.torque(t, q, qd, out);
}
