//! Design tools: Lyapunov equation, eq. A-7, Assumption 1, output assessment, torque bounds, Algorithm 1.
//!
//! The paper is a design method; these tools carry it out:
//! - [`solve_lyapunov`], [`Godunov`]: eq. A-2 `XQ + QᵀX = −I` for any Hurwitz `Q`, and Lemma A-1.
//! - [`linearize_itc`], [`Linearization`]: exponential stability of an ITC from its nominal closed
//!   loop linearised at the goal (exact for Corollary 2's `Q = [[0, I], [P, D]]`).
//! - [`ExponentialDesign`]: eq. A-7 from `Q` (or an ITC) and `τ`.
//! - [`simulate_itc`], [`ItcResponse`]: the nominal ITC run the other tools evaluate.
//! - [`check_assumption1`]: Assumption 1 along that run.
//! - [`assess`], [`Assessment`], [`ptc_output`], [`itc_output`]: Theorem 3 — the PTC predicted from
//!   the ITC run, outputs mapped both ways.
//! - [`ptc_torque_in_itc_time`], [`normalized_torque_bound`], [`PeakTorque`]: the Remark after
//!   Theorem 3 — the PTC torque and its bound before running the PTC.
//! - [`design_ptc`]: Algorithm 1 as one function, with a [`DesignReport`] of every step.

mod algorithm;
mod assessment;
mod assumption;
mod bounds;
mod exponential_design;
mod linearize;
mod lyapunov;
mod response;
mod sampled;

pub use algorithm::{
    design_ptc, family_candidates, Branch, CandidateReport, Design, DesignOptions, DesignReport,
};
pub use assessment::{
    assess, itc_output, itc_velocity_from_ptc, ptc_output, ptc_velocity_from_itc, Assessment,
    Comparison, SwitchKind,
};
pub use assumption::{check_assumption1, Assumption1Check, Assumption1Sample, MU_DOT_SQ_FLOOR};
pub use bounds::{
    kappa_derivatives_from_mu, normalized_torque_bound, peak_torque, ptc_torque_in_itc_time,
    PeakTorque,
};
pub use exponential_design::{AlphaRule, ExponentialDesign};
pub use linearize::{linearize_itc, Linearization, LinearizationMethod};
pub use lyapunov::{check_hurwitz, eigenvalues, norm2, solve_lyapunov, spectral_abscissa, Godunov};
pub use response::{simulate_itc, ItcResponse, DESIGN_TOLERANCES};
pub use sampled::{
    analyze_sampling, controller_gain, linearize_plant, sampled_closed_loop, spectral_radius,
    zoh_discretize, SampledAnalysis, SampledPoint,
};
