//! The result of a simulation: the sampled [`Trajectory`], the dense [`StepHistory`], solver
//! statistics and how the run ended ([`Solution`], [`Status`]).

use super::failure::Failure;
use super::integrate::{hermite, SolverStats};
use super::options::Integrator;
use crate::error::{Error, Result};

/// How a run ended. Shown as `completed` or `failed at t = ... s: <reason>`.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached `t_end`.
    Completed,
    /// Stopped early (when and why); the trajectory up to [`Failure::t`] is kept.
    Failed(Failure),
}

impl Status {
    /// The failure, if the run stopped early.
    #[must_use]
    pub fn failure(&self) -> Option<&Failure> {
        match self {
            Status::Completed => None,
            Status::Failed(f) => Some(f),
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::Completed => f.write_str("completed"),
            Status::Failed(e) => write!(f, "failed at t = {} s: {e}", e.t()),
        }
    }
}

/// A sampled trajectory: time, state, control and disturbance, row-major with `n` values per row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Degrees of freedom.
    pub n: usize,
    /// Times (s).
    pub t: Vec<f64>,
    /// Positions (rad), `n` per sample.
    pub q: Vec<f64>,
    /// Velocities (rad/s), `n` per sample.
    pub qd: Vec<f64>,
    /// Control torques (N·m), `n` per sample.
    pub u: Vec<f64>,
    /// Disturbance torques (N·m), `n` per sample.
    pub d: Vec<f64>,
}

/// `v.extend_from_slice(s)` with the length known at compile time for one to three values (one
/// or two degrees of freedom are the common case, and a `memcpy` call for 16 bytes costs more
/// than the copy).
#[inline(always)]
fn extend_small(v: &mut Vec<f64>, s: &[f64]) {
    match *s {
        [a] => v.extend_from_slice(&[a]),
        [a, b] => v.extend_from_slice(&[a, b]),
        [a, b, c] => v.extend_from_slice(&[a, b, c]),
        _ => v.extend_from_slice(s),
    }
}

impl Trajectory {
    /// An empty trajectory of `n` degrees of freedom.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            ..Default::default()
        }
    }
    /// Reserves room for `samples` more samples.
    pub(crate) fn reserve(&mut self, samples: usize) {
        self.t.reserve(samples);
        for v in [&mut self.q, &mut self.qd, &mut self.u, &mut self.d] {
            v.reserve(samples * self.n);
        }
    }
    /// Appends the sample `(t, y = [q; q̇], u, d)`.
    pub(crate) fn push(&mut self, t: f64, y: &[f64], u: &[f64], d: &[f64]) {
        self.t.push(t);
        extend_small(&mut self.q, &y[..self.n]);
        extend_small(&mut self.qd, &y[self.n..]);
        extend_small(&mut self.u, u);
        extend_small(&mut self.d, d);
    }
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Positions of sample `k`.
    #[must_use]
    pub fn q_at(&self, k: usize) -> &[f64] {
        &self.q[k * self.n..(k + 1) * self.n]
    }
    /// Velocities of sample `k`.
    #[must_use]
    pub fn qd_at(&self, k: usize) -> &[f64] {
        &self.qd[k * self.n..(k + 1) * self.n]
    }
    /// Torques of sample `k`.
    #[must_use]
    pub fn u_at(&self, k: usize) -> &[f64] {
        &self.u[k * self.n..(k + 1) * self.n]
    }
    /// Disturbances of sample `k`.
    #[must_use]
    pub fn d_at(&self, k: usize) -> &[f64] {
        &self.d[k * self.n..(k + 1) * self.n]
    }
}

/// Accepted steps `(t, y, ẏ)` for dense output over the whole run (cubic Hermite between steps).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepHistory {
    dim: usize,
    t: Vec<f64>,
    y: Vec<f64>,
    dy: Vec<f64>,
}

impl StepHistory {
    /// An empty history of states of dimension `dim`.
    pub(crate) fn new(dim: usize) -> Self {
        Self {
            dim,
            ..Default::default()
        }
    }

    /// Appends the accepted point `(t, y, ẏ)`.
    pub(crate) fn push(&mut self, t: f64, y: &[f64], dy: &[f64]) {
        self.t.push(t);
        self.y.extend_from_slice(y);
        self.dy.extend_from_slice(dy);
    }

    /// State at `t` by cubic Hermite interpolation between accepted steps (clamped to the range).
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        let m = self.t.len();
        let d = self.dim;
        if m == 0 {
            out.fill(f64::NAN);
            return;
        }
        if t <= self.t[0] || m == 1 {
            out.copy_from_slice(&self.y[..d]);
            return;
        }
        if t >= self.t[m - 1] {
            out.copy_from_slice(&self.y[(m - 1) * d..]);
            return;
        }
        let k = self.t.partition_point(|&x| x <= t) - 1;
        let (y0, y1) = (
            &self.y[k * d..(k + 1) * d],
            &self.y[(k + 1) * d..(k + 2) * d],
        );
        let (f0, f1) = (
            &self.dy[k * d..(k + 1) * d],
            &self.dy[(k + 1) * d..(k + 2) * d],
        );
        hermite(self.t[k], self.t[k + 1], y0, f0, y1, f1, t, out);
    }

    /// Times of the accepted steps.
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.t
    }
}

/// The result of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The trajectory on the output grid (up to the failure, if any).
    pub trajectory: Trajectory,
    /// Solver statistics (summed over restarts and methods).
    pub stats: SolverStats,
    /// The latched switching time, if the PTC switched.
    pub t_switch: Option<f64>,
    /// How the run ended.
    pub status: Status,
    /// Largest `|u_i|` seen at accepted steps and output points, per joint (N·m).
    pub max_abs_torque: Vec<f64>,
    /// Accepted steps, if [`super::SimOptions::keep_steps`].
    pub steps: Option<StepHistory>,
    /// The integrators used, as `(from time (s), integrator)` in order: one entry for a fixed
    /// method; for [`super::Method::Auto`] also each change after switching.
    pub integrators: Vec<(f64, Integrator)>,
}

impl Solution {
    /// `Ok(self)` if the run completed, else the error (the trajectory is lost in this form; use the
    /// fields directly to keep it).
    pub fn into_result(self) -> Result<Self> {
        match self.status {
            Status::Completed => Ok(self),
            Status::Failed(failure) => Err(Error::Simulation {
                context: None,
                failure,
            }),
        }
    }

    /// State `[q; q̇]` at any `t` in the run, from the accepted steps (needs
    /// [`super::SimOptions::keep_steps`]); `None` otherwise.
    pub fn state_at(&self, t: f64, out: &mut [f64]) -> Option<()> {
        self.steps.as_ref().map(|h| h.state_at(t, out))
    }
}
