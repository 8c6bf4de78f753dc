//! Integrators for `ẏ = F(t, y)`: an adaptive Dormand–Prince 5(4) with dense output, a fixed-step
//! classical RK4 (how a sampled real-time loop sees the plant), an L-stable Rosenbrock method
//! (Rodas4) and an exponential Rosenbrock method (`exprb32`) for the stiff phase after the PTC's
//! gains are frozen.
//!
//! A problem ([`OdeSystem`]) is kept apart from the solver ([`Stepper`]) that advances it, as in
//! SciPy's `solve_ivp` or DifferentialEquations.jl. The caller drives the stepper one accepted step at
//! a time with a limit it must not cross, which is how kinks (switching instants, disturbance sample
//! instants) become step boundaries, and interpolates inside the last step with its dense output.
//! The three adaptive methods share one step loop (acceptance, retries after a rejected or
//! non-finite attempt, step-size limits, ending on the limit) and differ only in their stages,
//! error estimates and step-size controllers; `exprb32`, RK4 and the simulator's step history
//! share one cubic Hermite interpolant.
//!
//! No crate fitted all of: step boundaries at caller-chosen instants, dense output of the last step,
//! restart after an event, statistics, and no heap allocation per step; so the methods are written here
//! from their published tableaux (Hairer, Nørsett & Wanner, *Solving ODEs I*; Hairer & Wanner,
//! *Solving ODEs II*; Hochbruck & Ostermann, *Acta Numerica* 2010). The exponential method needs
//! the matrix functions `φ_k(hJ)` of small dense matrices, with a workspace reused across steps;
//! nalgebra's `exp` allocates per call and gives `φ_0` only, so they are computed here too.

use nalgebra::DMatrix;

mod common;
mod dopri5;
mod eigen_phi;
mod exprb;
mod exprb43;
mod phi;
mod rk4;
mod rosenbrock;
mod time_scaled;

pub(crate) use common::hermite;
pub use dopri5::Dopri5;
pub use exprb::Exprb32;
pub use exprb43::Exprb43;
pub use rk4::Rk4;
pub use rosenbrock::{Rodas4, RodasCoefficients};
pub use time_scaled::TimeScaled;

/// The right-hand side of an ODE `ẏ = F(t, y)`.
pub trait OdeSystem {
    /// Dimension of the state `y`.
    fn dim(&self) -> usize;
    /// Writes `F(t, y)` into `dy`. Non-finite values in `dy` are detected by the stepper.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
    /// Writes the Jacobian `∂F/∂y` at `(t, y)` into `jac` and returns `true`, or returns `false` if
    /// the system does not provide one (the stepper then uses finite differences).
    fn jacobian(&mut self, _t: f64, _y: &[f64], _jac: &mut DMatrix<f64>) -> bool {
        false
    }
    /// Writes the time derivative `∂F/∂t` at `(t, y)` into `dfdt` and returns `true`, or returns
    /// `false` if the system does not provide it (the default; implicit steppers then use a forward
    /// difference in `t`, which loses accuracy when `F` is a difference of large terms).
    fn time_derivative(&mut self, _t: f64, _y: &[f64], _dfdt: &mut [f64]) -> bool {
        false
    }
    /// For a closed loop `y = [q; q̇]` whose law follows a time scale from `t` to its next kink
    /// (a PTC before switching, eq. 19): the time scale `κ` and the `t0` it is applied from
    /// (`s = κ(t − t0)`), which [`TimeScaled`] integrates in. `None` (the default) otherwise.
    fn time_scale(&self) -> Option<(&dyn crate::mapping::TimeScale, f64)> {
        None
    }
    /// For a system `ẏ = f(y) + [0; B(y)·d(t)]` (a closed loop `y = [q; q̇]` with frozen gains
    /// and `B = M(q)⁻¹`) whose `d` is the linear interpolation of a table: its sample times and
    /// row-major values (`n` per time; the first or the last row outside the times). `None` (the
    /// default) if the system is not of that form.
    fn forcing_table(&self) -> Option<(&[f64], &[f64])> {
        None
    }
    /// `B(y) = M(q)⁻¹` (column-major `n × n`) of a system of the form of
    /// [`Self::forcing_table`], valid from `t` to its next stop; `false` (the default) if the
    /// system is not of that form there.
    fn forcing_gain(&mut self, _t: f64, _y: &[f64], _b: &mut [f64]) -> bool {
        false
    }
}

/// Error tolerances of an adaptive method: the local error of component `i` is kept below
/// `atol + rtol·|y_i|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance, `> 0`.
    pub rtol: f64,
    /// Absolute tolerance, `> 0`.
    pub atol: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
        }
    }
}

/// Counters of the work a stepper did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations (including those for finite-difference Jacobians).
    pub rhs_evaluations: u64,
    /// Jacobian evaluations.
    pub jacobian_evaluations: u64,
    /// LU decompositions.
    pub lu_decompositions: u64,
    /// Evaluations of the matrix functions `φ_k(hJ)` (exponential methods).
    pub matrix_functions: u64,
}

impl std::ops::AddAssign for SolverStats {
    fn add_assign(&mut self, o: Self) {
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.rhs_evaluations += o.rhs_evaluations;
        self.jacobian_evaluations += o.jacobian_evaluations;
        self.lu_decompositions += o.lu_decompositions;
        self.matrix_functions += o.matrix_functions;
    }
}

/// Why a stepper could not take a step.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The step size fell below the smallest admissible value.
    StepSizeTooSmall {
        /// Time at which it happened (s).
        t: f64,
        /// The step size (s).
        h: f64,
    },
    /// The right-hand side returned a non-finite value.
    NonFinite {
        /// Time at which it happened (s).
        t: f64,
    },
    /// The iteration matrix of an implicit method was singular.
    Singular {
        /// Time at which it happened (s).
        t: f64,
    },
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::StepSizeTooSmall { t, h } => {
                write!(f, "step size collapsed to {h:e} s at t = {t} s")
            }
            StepError::NonFinite { t } => write!(f, "non-finite state derivative at t = {t} s"),
            StepError::Singular { t } => write!(f, "singular iteration matrix at t = {t} s"),
        }
    }
}

/// A one-step method driven one accepted step at a time.
pub trait Stepper: Send {
    /// Starts (or restarts, e.g. after an event) at `(t0, y0)`. Clears the step history but keeps
    /// the statistics.
    fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]);
    /// Takes one accepted step that ends at or before `t_limit`; it ends exactly at `t_limit` when the
    /// step would otherwise cross it. `t_limit` must be greater than the current time.
    fn step(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError>;
    /// Current time (end of the last accepted step).
    fn t(&self) -> f64;
    /// Start of the last accepted step (equals [`Stepper::t`] right after a reset).
    fn t_prev(&self) -> f64;
    /// Current state.
    fn y(&self) -> &[f64];
    /// Dense output: writes the state at `t ∈ [t_prev, t]` into `out`.
    fn interpolate(&self, t: f64, out: &mut [f64]);
    /// Work done so far.
    fn stats(&self) -> SolverStats;
    /// `true` if output instants should be step boundaries because [`Stepper::interpolate`] is
    /// not accurate inside long steps across which a stiff system is far from smooth (default
    /// `false`).
    fn prefers_output_stops(&self) -> bool {
        false
    }
    /// `true` if the stepper finds the kinks of a forcing itself ([`OdeSystem::forcing_table`])
    /// and may take steps across several of them, so that a driver does not make them stops
    /// (default `false`).
    fn spans_kinks(&self) -> bool {
        false
    }

    /// Steps until the current time reaches `t_end` exactly (the last step ends on it); does
    /// nothing if `t_end` is not after the current time. On error the stepper is left at the last
    /// accepted step.
    fn advance_to(&mut self, sys: &mut dyn OdeSystem, t_end: f64) -> Result<(), StepError> {
        while self.t() < t_end {
            self.step(sys, t_end)?;
        }
        Ok(())
    }
}
