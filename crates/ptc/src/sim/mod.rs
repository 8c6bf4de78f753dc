//! Closed-loop simulation, disturbances and Monte Carlo studies.

mod closed_loop;
pub mod disturbance;
pub mod integrate;
mod monte_carlo;

pub use closed_loop::{
    simulate, ClosedLoop, Method, SimOptions, Solution, Status, StepHistory, Trajectory,
};
pub use monte_carlo::{monte_carlo, run_seed};
