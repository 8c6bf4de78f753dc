//! Closed-loop simulation, disturbances and Monte Carlo studies.

mod closed_loop;
pub mod disturbance;
pub mod integrate;
mod monte_carlo;

pub use closed_loop::{
    simulate, ClosedLoop, Method, SimOptions, Solution, Status, StepHistory, Trajectory,
};
pub use monte_carlo::{monte_carlo, run_seed};

/// Two instants closer than this (relative, `1e-12·max(1, |t|)`) are the same stop for the
/// simulator: a kink within it after the current time counts as passed.
#[inline]
pub(crate) fn stop_tolerance(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}
