//! Closed-loop simulation, disturbances and Monte Carlo studies.
//!
//! As in SciPy's `solve_ivp` or DifferentialEquations.jl, the problem is kept apart from the
//! solver and the solution:
//! - `problem.rs`: the closed loop of a plant, a controller and a disturbance as an ODE
//!   ([`ClosedLoop`]);
//! - `options.rs`: the time span, the integration method and the output grid ([`SimOptions`],
//!   [`Method`]);
//! - `driver.rs`: [`simulate`], which steps from stop to stop, handles switching events, records
//!   outputs and checks the state; `auto.rs`: how [`Method::Auto`] selects the integrator;
//! - `solution.rs`: the sampled [`Trajectory`], the dense [`StepHistory`], statistics and the
//!   [`Status`] ([`Solution`]); `failure.rs`: why a run stopped early ([`Failure`]);
//! - `sampled.rs`: [`simulate_sampled`], the controller in a sampled loop (zero-order hold,
//!   delay, quantisation, velocity estimation, noise, jitter: [`Sampling`]);
//! - [`integrate`]: the integrators; [`disturbance`]: disturbance torques; Monte Carlo studies
//!   ([`monte_carlo`]).

mod auto;
pub mod disturbance;
mod driver;
mod failure;
pub mod integrate;
mod monte_carlo;
mod options;
mod problem;
mod sampled;
mod solution;

pub use disturbance::NoDisturbance;
pub use driver::simulate;
pub use failure::{Failure, StateComponent};
pub use monte_carlo::{monte_carlo, run_seed};
pub use options::{
    CancelFlag, Integrator, Method, SimOptions, DEFAULT_MAX_STEPS, MAX_OUTPUT_VALUES,
};
pub use problem::ClosedLoop;
pub use sampled::{simulate_sampled, Sampling, VelocitySource};
pub use solution::{Solution, Status, StepHistory, Trajectory};

/// Two instants closer than this (relative, `1e-12·max(1, |t|)`) are the same stop for the
/// simulator: a kink within it after the current time counts as passed.
#[inline]
pub(crate) fn stop_tolerance(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}
