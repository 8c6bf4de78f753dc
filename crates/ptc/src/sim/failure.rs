//! Why a simulation stopped before its end ([`Failure`]).

use super::integrate::StepError;

/// A component of the state `y = [q; q̇]`, with 0-based joint indices; shown as `q1`, `dq1`, ...
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StateComponent {
    /// The position `q_j` of joint `j`.
    Position(usize),
    /// The velocity `q̇_j` of joint `j`.
    Velocity(usize),
}

impl StateComponent {
    /// The component at index `i` of `[q; q̇]` for `n` degrees of freedom.
    #[must_use]
    pub fn of_index(i: usize, n: usize) -> Self {
        if i < n {
            StateComponent::Position(i)
        } else {
            StateComponent::Velocity(i - n)
        }
    }

    /// The joint (0-based).
    #[must_use]
    pub fn joint(self) -> usize {
        match self {
            StateComponent::Position(j) | StateComponent::Velocity(j) => j,
        }
    }
}

impl std::fmt::Display for StateComponent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StateComponent::Position(j) => write!(f, "q{}", j + 1),
            StateComponent::Velocity(j) => write!(f, "dq{}", j + 1),
        }
    }
}

/// Why a simulation stopped before `t_end` (the trajectory up to [`Failure::t`] is kept in the
/// [`super::Solution`]). Its text (`Display`) is the reason the command line prints and writes
/// into `summary.json`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Failure {
    /// A state component is not finite at the end of a step.
    #[error("state {component} = {value:e} is non-finite or beyond max_state = {max_state:e}")]
    NonFiniteState {
        /// When (s).
        t: f64,
        /// Which component.
        component: StateComponent,
        /// Its value (NaN or infinite).
        value: f64,
        /// The limit [`super::SimOptions::max_state`] in effect.
        max_state: f64,
    },
    /// A state component exceeds [`super::SimOptions::max_state`] in magnitude at the end of a
    /// step.
    #[error("state {component} = {value:e} is non-finite or beyond max_state = {max_state:e}")]
    MaxState {
        /// When (s).
        t: f64,
        /// Which component.
        component: StateComponent,
        /// Its value.
        value: f64,
        /// The limit.
        max_state: f64,
    },
    /// The controller's torque of a joint is not finite at the end of a step.
    #[error("torque u{} is non-finite", .joint + 1)]
    NonFiniteTorque {
        /// When (s).
        t: f64,
        /// The joint (0-based).
        joint: usize,
    },
    /// The plant's inertia matrix `M(q)` was not positive definite at a state met during the
    /// last step.
    #[error("the plant's inertia matrix M(q) is not positive definite")]
    SingularMass {
        /// When (s).
        t: f64,
    },
    /// The integrator's step size fell below the smallest admissible value
    /// (`1e-14·max(1, |t|)`): the solution is too rough or too fast to resolve.
    #[error("step size collapsed to {h:e} s at t = {t} s")]
    StepCollapse {
        /// When (s).
        t: f64,
        /// The step size (s).
        h: f64,
    },
    /// The right-hand side (the state derivative) stayed non-finite although the integrator
    /// shrank the step.
    #[error("non-finite state derivative at t = {t} s")]
    NonFiniteDerivative {
        /// When (s).
        t: f64,
    },
    /// The step budget [`super::SimOptions::max_steps`] ran out before `t_end`.
    #[error("step budget ran out: {steps} accepted steps (simulation.max_steps) without reaching the end")]
    StepBudget {
        /// When (s).
        t: f64,
        /// The budget (accepted steps).
        steps: u64,
    },
    /// The wall-clock budget [`super::SimOptions::max_wall_seconds`] ran out before `t_end`.
    #[error("wall-clock budget ran out: {seconds} s (simulation.max_wall_seconds) without reaching the end")]
    WallBudget {
        /// When (s, simulated time).
        t: f64,
        /// The budget (s of wall-clock time).
        seconds: f64,
    },
    /// The run was cancelled ([`super::SimOptions::cancel`]), e.g. by Ctrl-C.
    #[error("cancelled at t = {t} s")]
    Cancelled {
        /// When (s).
        t: f64,
    },
    /// The iteration matrix of the implicit integrator (Rodas4) was singular for every step size
    /// tried.
    #[error("singular iteration matrix at t = {t} s")]
    SingularIterationMatrix {
        /// When (s).
        t: f64,
    },
}

impl Failure {
    /// When the run stopped (s).
    #[must_use]
    pub fn t(&self) -> f64 {
        match *self {
            Failure::NonFiniteState { t, .. }
            | Failure::MaxState { t, .. }
            | Failure::NonFiniteTorque { t, .. }
            | Failure::SingularMass { t }
            | Failure::StepCollapse { t, .. }
            | Failure::NonFiniteDerivative { t }
            | Failure::SingularIterationMatrix { t }
            | Failure::StepBudget { t, .. }
            | Failure::WallBudget { t, .. }
            | Failure::Cancelled { t } => t,
        }
    }

    /// The failure of a state component `value` at `t`: [`Failure::NonFiniteState`] if it is not
    /// finite, else [`Failure::MaxState`].
    pub(crate) fn state(t: f64, component: StateComponent, value: f64, max_state: f64) -> Self {
        if value.is_finite() {
            Failure::MaxState {
                t,
                component,
                value,
                max_state,
            }
        } else {
            Failure::NonFiniteState {
                t,
                component,
                value,
                max_state,
            }
        }
    }
}

impl From<StepError> for Failure {
    fn from(e: StepError) -> Self {
        match e {
            StepError::StepSizeTooSmall { t, h } => Failure::StepCollapse { t, h },
            StepError::NonFinite { t } => Failure::NonFiniteDerivative { t },
            StepError::Singular { t } => Failure::SingularIterationMatrix { t },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The texts are those the simulator wrote as its reasons before the failures were typed
    /// (the command line prints them and writes them into `summary.json`).
    #[test]
    fn texts_are_the_reasons_of_the_command_line() {
        let (v, max) = (-1.0161966448346328e4, 1e4);
        let f = Failure::state(0.15, StateComponent::of_index(3, 2), v, max);
        assert!(matches!(f, Failure::MaxState { .. }));
        assert_eq!(
            f.to_string(),
            format!("state dq2 = {v:e} is non-finite or beyond max_state = {max:e}")
        );
        let f = Failure::state(0.5, StateComponent::of_index(0, 2), f64::NAN, 1e8);
        assert!(matches!(
            f,
            Failure::NonFiniteState {
                component: StateComponent::Position(0),
                ..
            }
        ));
        assert_eq!(
            f.to_string(),
            "state q1 = NaN is non-finite or beyond max_state = 1e8"
        );
        assert_eq!(f.t(), 0.5);
        let f = Failure::NonFiniteTorque { t: 2.0, joint: 1 };
        assert_eq!(f.to_string(), "torque u2 is non-finite");
        assert_eq!(
            Failure::SingularMass { t: 1.0 }.to_string(),
            "the plant's inertia matrix M(q) is not positive definite"
        );
        for (e, text) in [
            (
                StepError::StepSizeTooSmall { t: 1.5, h: 3e-15 },
                "step size collapsed to 3e-15 s at t = 1.5 s",
            ),
            (
                StepError::NonFinite { t: 0.25 },
                "non-finite state derivative at t = 0.25 s",
            ),
            (
                StepError::Singular { t: 4.0 },
                "singular iteration matrix at t = 4 s",
            ),
        ] {
            let f = Failure::from(e.clone());
            assert_eq!(f.to_string(), e.to_string());
            assert_eq!(f.to_string(), text);
        }
        assert_eq!(
            Failure::from(StepError::StepSizeTooSmall { t: 1.5, h: 3e-15 }),
            Failure::StepCollapse { t: 1.5, h: 3e-15 }
        );
    }
}
