//! The selection policy of [`super::Method::Auto`] once the PTC's gains are frozen
//! ([`Selector`]).

use super::integrate::SolverStats;
use super::options::Integrator;

/// Method selection of [`super::Method::Auto`] once the gains are frozen.
///
/// `exprb32` runs first. While it needs no more steps than the stops impose (kinks and outputs,
/// at most 1.5 steps per stop plus 4 per window), no method can be cheaper: each needs a step per
/// stop, and an `exprb32` step costs three right-hand-side evaluations against Dormand–Prince's
/// six and Rodas4's six plus an LU decomposition. Otherwise (a smooth, fast input such as a
/// sinusoidal disturbance, for which its embedded error estimate is pessimistic) Rodas4 and then
/// Dormand–Prince are tried on a window each, and the run continues for 5 s with the method of
/// least work per simulated second: right-hand-side evaluations + LU decompositions + (2n + 2)
/// per evaluation of the matrix functions, `n` the state dimension. The count is of work, not of
/// time, so the choice and the results are the same on every machine.
#[derive(Debug)]
pub(super) struct Selector {
    stage: Stage,
    window_start: f64,
    /// End of the current window: a stop for the driver, and when [`Selector::next`] is due.
    pub(super) window_end: f64,
    /// Statistics of the current stepper at the window's start.
    pub(super) at_start: SolverStats,
    /// Steps of the window that ended on a stop.
    pub(super) stopped: u64,
    /// Work per second of exprb32, Rodas4 in the last probes.
    cost: [f64; 2],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// exprb32, watched.
    Watch,
    /// Trying Rodas4, then Dormand–Prince.
    ProbeRodas,
    ProbeDopri,
    /// Running the chosen method until the next check.
    Run,
}

impl Selector {
    const WINDOW: f64 = 0.25;
    const RECHECK: f64 = 5.0;

    fn window(t: f64, t_end: f64) -> f64 {
        Self::WINDOW.min((t_end - t) / 20.0)
    }

    /// The gains were frozen at `t`: watch exprb32.
    pub(super) fn start(t: f64, t_end: f64, at_start: SolverStats) -> Self {
        Self {
            stage: Stage::Watch,
            window_start: t,
            window_end: t + Self::window(t, t_end),
            at_start,
            stopped: 0,
            cost: [0.0; 2],
        }
    }

    /// A window ended at `t` with the stepper's statistics `now`; returns the stepper of the next
    /// window if it changes.
    pub(super) fn next(
        &mut self,
        t: f64,
        t_end: f64,
        now: SolverStats,
        dim: usize,
    ) -> Option<Integrator> {
        let d = |a: u64, b: u64| (a - b) as f64;
        let work = d(now.rhs_evaluations, self.at_start.rhs_evaluations)
            + d(now.lu_decompositions, self.at_start.lu_decompositions)
            + (2 * dim + 2) as f64 * d(now.matrix_functions, self.at_start.matrix_functions);
        let cost = work / (t - self.window_start).max(1e-300);
        let steps = now.steps - self.at_start.steps;
        let stopped = self.stopped;
        self.window_start = t;
        self.at_start = now;
        self.stopped = 0;
        let short = t + Self::window(t, t_end);
        let (stage, end, kind) = match self.stage {
            Stage::Watch if 2 * steps <= 3 * stopped + 8 => {
                (Stage::Watch, t + Self::RECHECK.min(t_end - t), None)
            }
            Stage::Watch => {
                self.cost[0] = cost;
                (Stage::ProbeRodas, short, Some(Integrator::Rodas4))
            }
            Stage::ProbeRodas => {
                self.cost[1] = cost;
                (Stage::ProbeDopri, short, Some(Integrator::Dopri5))
            }
            Stage::ProbeDopri => {
                let [e, r] = self.cost;
                let best = if e <= r && e <= cost {
                    Integrator::Exprb32
                } else if r <= cost {
                    Integrator::Rodas4
                } else {
                    Integrator::Dopri5
                };
                (
                    Stage::Run,
                    t + Self::RECHECK,
                    (best != Integrator::Dopri5).then_some(best),
                )
            }
            Stage::Run => (Stage::Watch, short, Some(Integrator::Exprb32)),
        };
        self.stage = stage;
        self.window_end = end;
        kind
    }
}
