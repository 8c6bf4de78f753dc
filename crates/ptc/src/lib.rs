//! # ptc — prescribed-time control of Euler–Lagrange systems
//!
//! This crate implements the method of Shakouri & Assadian, *Prescribed-time control for perturbed
//! Euler–Lagrange systems with obstacle avoidance*: design an ordinary, asymptotically stable
//! infinite-time controller (ITC) `u = f(q̇, q)` for the nominal plant
//! `M(q)q̈ + C(q̇,q)q̇ + g(q) = u + d` (eqs. 1–2), then obtain the prescribed-time controller (PTC)
//! by the substitution of eq. 19 through a time-scale function `κ ∈ K1(τ)` (Definition 1).
//!
//! The modules follow the method's data flow:
//! - [`mapping`]: time-scale functions `κ` and their inverses `μ` (Definition 1, Lemma 1, eqs. 29, 30,
//!   30p, A-7).
//! - [`plant`]: Euler–Lagrange models (the [`plant::EulerLagrange`] trait, eqs. 33–35, the textbook
//!   two-link arm, URDF manipulators).
//! - [`control`]: ITCs (eqs. 36, 37, Corollary 2's ITC, obstacle avoidance) and the prescribed-time
//!   transform with switching (eqs. 19, 26p, 26pp), plus the closed forms of Corollaries 1 and 2.
//! - [`sim`]: closed-loop simulation, disturbances, integrators, Monte Carlo.
//! - [`design`]: Lyapunov equation, Godunov's bound (Lemma A-1), eq. A-7, Assumption 1,
//!   output assessment (Theorem 3), torque bounds and Algorithm 1.
//! - [`scenario`] (feature `serde`, on by default): every parameter of a run in one value, read
//!   from and written to TOML, validated and built once.
//! - [`study`] (feature `serde`): the cases of a scenario, its Monte Carlo runs in parallel, and
//!   their metrics and summary.
//!
//! Everything is in SI units: angles in rad, time in s, torque in N·m.
//!
//! Without the default feature `std` the crate is `#![no_std]` (with `alloc`): [`mapping`],
//! [`control`] (with the heap-free `control::fixed`) and [`plant`] (the two-link models and the
//! evaluation of a built URDF model) remain, with `libm` for the elementary functions; [`sim`],
//! [`design`], URDF parsing and file input need `std`.
#![warn(missing_docs)]
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

/// What the standard prelude would bring, for the `no_std` build (imported by each module with
/// `#[cfg(not(feature = "std"))] use crate::prelude::*;`).
#[cfg(not(feature = "std"))]
mod prelude {
    pub(crate) use alloc::boxed::Box;
    pub(crate) use alloc::format;
    pub(crate) use alloc::string::{String, ToString};
    pub(crate) use alloc::vec;
    pub(crate) use alloc::vec::Vec;
    pub(crate) use num_traits::Float;
}

pub mod control;
#[cfg(feature = "std")]
pub mod design;
pub mod error;
#[cfg(feature = "serde")]
pub mod fuzz;
pub mod mapping;
pub mod plant;
#[cfg(feature = "serde")]
pub mod scenario;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "serde")]
pub mod study;

pub use error::{Error, Result};
