//! What a simulation is asked to do: the time span, the integration method and its tolerances, and
//! the output grid ([`SimOptions`], [`Method`]).

use super::integrate::Tolerances;
use crate::error::{check_all_finite, check_finite, check_positive, Error, Result};

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4) throughout.
    Dopri5,
    /// Adaptive Rosenbrock (Rodas4, L-stable) throughout.
    Rodas4,
    /// Adaptive exponential Rosenbrock method `exprb32` (order 3, Jacobian reused) throughout.
    Exprb32,
    /// `exprb32` without local extrapolation throughout: the embedded exponential
    /// Rosenbrock–Euler solution (order 2) is propagated, with the same error estimates and step
    /// sizes and one right-hand-side evaluation per step instead of two
    /// ([`super::integrate::Exprb32::with_local_extrapolation`]).
    Exprb2,
    /// Fixed-step classical RK4 with step `h` (s): how a sampled real-time loop sees the plant.
    Rk4 {
        /// Step size (s).
        h: f64,
    },
    /// Dormand–Prince 5(4) while the PTC's gains are moving, handing over to the exponential
    /// Rosenbrock method `exprb43` in the ITC's time ([`super::integrate::TimeScaled`]) when that
    /// is cheaper (as the gains grow, each disturbance kink excites a mode near `−5.4·κ̇(t)` 1/s in
    /// the paper's example, which Dormand–Prince in `t` must resolve with several steps per
    /// sample, and which in the ITC's time is a fixed mode of a Jacobian that hardly changes); then
    /// the exponential Rosenbrock method `exprb2` ([`Method::Exprb2`]) once they are frozen: after
    /// switching the closed loop is stiff (eigenvalues near −2000 1/s) but its Jacobian hardly
    /// changes, and a disturbance kink every 10 ms restarts the stiff transient, which `exprb2`
    /// integrates exactly in one step where Dormand–Prince or Rodas4 need eight to ten. The
    /// choices are made by counted work ([`super::Solution::integrators`] lists them), the same on
    /// every machine. The default.
    Auto,
}

/// An integrator, as recorded in [`super::Solution::integrators`]. Shown by its [`name`](Self::name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Integrator {
    /// Adaptive Dormand–Prince 5(4) ([`super::integrate::Dopri5`]).
    Dopri5,
    /// Adaptive Rosenbrock method Rodas4 ([`super::integrate::Rodas4`]).
    Rodas4,
    /// Adaptive exponential Rosenbrock method `exprb32` ([`super::integrate::Exprb32`]).
    Exprb32,
    /// `exprb32` without local extrapolation ([`Method::Exprb2`]).
    Exprb2,
    /// Adaptive exponential Rosenbrock method `exprb43` in the ITC's time, while the PTC's gains
    /// grow ([`super::integrate::TimeScaled`]).
    Exprb43,
    /// Fixed-step classical RK4 ([`super::integrate::Rk4`]).
    Rk4,
}

impl Integrator {
    /// The lower-case name: `dopri5`, `rodas4`, `exprb32`, `exprb2`, `exprb43` or `rk4` (as in
    /// scenario files and `summary.json`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Dopri5 => "dopri5",
            Integrator::Rodas4 => "rodas4",
            Integrator::Exprb32 => "exprb32",
            Integrator::Exprb2 => "exprb2",
            Integrator::Exprb43 => "exprb43",
            Integrator::Rk4 => "rk4",
        }
    }
}

impl std::fmt::Display for Integrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The default step budget [`SimOptions::max_steps`].
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;

/// The largest number of values (`(1 + 4 n)` per output instant: `t`, `q`, `q̇`, `u`, `d`) an
/// output grid may hold: 2·10⁷ values, 160 MB.
pub const MAX_OUTPUT_VALUES: f64 = 2e7;

/// A cancellation flag shared between a simulation and whoever may stop it (a Ctrl-C handler, a
/// study that is being cancelled): once [`cancel`](Self::cancel)led, a run checks it before each
/// step and stops with [`super::Failure::Cancelled`], keeping its trajectory. Clones share one
/// flag; two flags are equal when they are the same flag.
#[derive(Debug, Clone, Default)]
pub struct CancelFlag(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl CancelFlag {
    /// A new flag, not set.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the flag: runs checking it stop before their next step.
    pub fn cancel(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    /// Whether the flag is set.
    #[must_use]
    pub fn is_cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl PartialEq for CancelFlag {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Options of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Initial time `t0` (s).
    pub t0: f64,
    /// Final time (s), `> t0`.
    pub t_end: f64,
    /// Integration method.
    pub method: Method,
    /// Tolerances of the adaptive methods.
    pub tol: Tolerances,
    /// Spacing of the output grid (s), `> 0`; the output holds `t0, t0 + dt, ...` and `t_end`.
    pub output_dt: f64,
    /// Largest step of the adaptive methods (s), if any.
    pub max_step: Option<f64>,
    /// The run stops with an error when any state component exceeds this in magnitude.
    pub max_state: f64,
    /// Keep every accepted step (for [`super::Solution::state_at`], dense output over the whole
    /// run).
    pub keep_steps: bool,
    /// Step budget: the run stops with [`super::Failure::StepBudget`] (trajectory kept) after this
    /// many accepted steps without reaching `t_end`. The default, [`DEFAULT_MAX_STEPS`], is far
    /// above what any built-in scenario needs (about 8000 steps) and stops a run that grinds
    /// (a stiff or diverging closed loop, a tiny `max_step`) within about a minute.
    pub max_steps: u64,
    /// Wall-clock budget (s): the run stops with [`super::Failure::WallBudget`] (trajectory kept)
    /// once this much time has passed. `None`: no wall-clock limit (runs stay deterministic).
    pub max_wall_seconds: Option<f64>,
    /// Cancellation: once the flag is set, the run stops before its next step with
    /// [`super::Failure::Cancelled`] (trajectory kept). `None`: the run cannot be cancelled.
    pub cancel: Option<CancelFlag>,
    /// Extra output instants, merged into the grid. The controller's own instants
    /// ([`crate::control::Simulated::output_instants`]: `t0 + τ − ε` and `t0 + τ` for a PTC) are
    /// always on it; listing them here too changes nothing.
    pub extra_outputs: Vec<f64>,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            t0: 0.0,
            t_end: 50.0,
            method: Method::Auto,
            tol: Tolerances::default(),
            output_dt: 0.01,
            max_step: None,
            max_state: 1e8,
            keep_steps: false,
            max_steps: DEFAULT_MAX_STEPS,
            max_wall_seconds: None,
            cancel: None,
            extra_outputs: Vec::new(),
        }
    }
}

impl SimOptions {
    /// Validates the options; errors name the field.
    pub fn validate(&self) -> Result<()> {
        check_finite("t0", self.t0)?;
        check_finite("t_end", self.t_end)?;
        if self.t_end <= self.t0 {
            return Err(Error::param(
                "t_end",
                self.t_end,
                format!("> t0 = {}", self.t0),
            ));
        }
        check_positive("rtol", self.tol.rtol)?;
        check_positive("atol", self.tol.atol)?;
        // Below ~1e-14 no f64 step can meet the tolerance (the run would grind into a step
        // collapse); at 0.1 and above the result has no digit to trust.
        if !(1e-14..0.1).contains(&self.tol.rtol) {
            return Err(Error::param(
                "rtol",
                self.tol.rtol,
                "in [1e-14, 0.1): a relative tolerance that double precision can meet and that \
                 leaves a digit to trust",
            ));
        }
        check_positive("output_dt", self.output_dt)?;
        self.check_output_size(1)?;
        if let Some(h) = self.max_step {
            check_positive("max_step", h)?;
        }
        if let Method::Rk4 { h } = self.method {
            check_positive("integrator.h", h)?;
        }
        check_positive("max_state", self.max_state)?;
        if self.max_steps == 0 {
            return Err(Error::param("max_steps", 0, "at least 1"));
        }
        if let Some(w) = self.max_wall_seconds {
            check_positive("max_wall_seconds", w)?;
        }
        check_all_finite("extra_outputs", &self.extra_outputs)?;
        Ok(())
    }

    /// Checks that the output grid of a run with `n` degrees of freedom fits in
    /// [`MAX_OUTPUT_VALUES`] (so that it is never allocated beyond what memory allows).
    pub fn check_output_size(&self, n: usize) -> Result<()> {
        let per_point = (1 + 4 * n) as f64;
        let points = (self.t_end - self.t0) / self.output_dt + 1.0;
        let values = points * per_point;
        if values.is_nan() || values > MAX_OUTPUT_VALUES {
            let min_dt = (self.t_end - self.t0) * per_point / MAX_OUTPUT_VALUES;
            return Err(Error::param(
                "output_dt",
                self.output_dt,
                format!(
                    "at least {min_dt:e} s: (t_end − t0)/output_dt output instants of {} values \
                     each must stay within {MAX_OUTPUT_VALUES:e} values",
                    1 + 4 * n
                ),
            ));
        }
        Ok(())
    }

    /// The output instants: `t0, t0 + dt, ...`, `t_end`, then the controller's `instants` and the
    /// extra outputs inside `[t0, t_end]`, sorted. An instant within `1e-9·max(1, |t|)` of one
    /// already there replaces it, so merging the same instants twice changes nothing and an
    /// extra output wins over a controller's instant one rounding error away.
    #[must_use]
    pub(crate) fn output_grid(&self, instants: &[f64]) -> Vec<f64> {
        let n_out = ((self.t_end - self.t0) / self.output_dt).floor() as usize;
        // `k` counted in floating point (the value of `k as f64`), the room for the exact
        // instants reserved
        let mut g: Vec<f64> =
            Vec::with_capacity(n_out + 2 + instants.len() + self.extra_outputs.len());
        let mut kf = 0.0f64;
        for _ in 0..=n_out {
            let t = self.t0 + kf * self.output_dt;
            kf += 1.0;
            if t <= self.t_end {
                g.push(t);
            }
        }
        let mut exact = vec![self.t_end];
        exact.extend(
            instants
                .iter()
                .chain(&self.extra_outputs)
                .copied()
                .filter(|&t| t >= self.t0 && t <= self.t_end),
        );
        // the first instant within round-off of each exact one, else a new one: the grid's
        // increasing part by bisection, the instants added since one by one
        let sorted = g.len();
        for t in exact {
            let tol = 1e-9 * t.abs().max(1.0);
            let k = g[..sorted].partition_point(|&x| x < t - tol);
            let near = |i: usize| i < sorted && (g[i] - t).abs() <= tol;
            // (the one below too, for the rounding of `t − tol`)
            let found = if k > 0 && near(k - 1) {
                Some(k - 1)
            } else if near(k) {
                Some(k)
            } else {
                g[sorted..]
                    .iter()
                    .position(|x| (*x - t).abs() <= tol)
                    .map(|i| sorted + i)
            };
            match found {
                Some(i) => g[i] = t,
                None => g.push(t),
            }
        }
        if !g.is_sorted_by(|a, b| a.total_cmp(b).is_le()) {
            g.sort_by(|a, b| a.total_cmp(b));
        }
        g.dedup();
        g
    }
}
