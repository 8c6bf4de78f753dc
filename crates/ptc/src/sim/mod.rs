//! Closed-loop simulation, disturbances and Monte Carlo studies.

pub mod integrate;
