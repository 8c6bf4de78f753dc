//! The selection policy of [`super::Method::Auto`] ([`Selector`]): while a PTC's gains grow and
//! once they are frozen.

use super::integrate::{Exprb43, SolverStats};
use super::options::Integrator;

/// Method selection of [`super::Method::Auto`] in one phase of a run.
///
/// A primary method runs first and is watched. While it needs no more steps than the stops impose
/// (kinks and outputs, at most 1.5 steps per stop plus 4 per window), no method can take fewer
/// steps. Otherwise the other candidates are tried on a window each, and the run continues for a
/// while with the method of least work per simulated second: right-hand-side evaluations + LU
/// decompositions + (2n + 2) per evaluation of the matrix functions, `n` the state dimension.
/// The count is of work, not of time, so the choice and the results are the same on every machine.
///
/// - Once the gains are frozen ([`Selector::frozen`]): `exprb2` is primary (a step costs two
///   evaluations against Dormand–Prince's six and Rodas4's six plus an LU decomposition); Rodas4
///   and Dormand–Prince are tried when it is not optimal (a smooth, fast input such as a
///   sinusoidal disturbance, for which its embedded error estimate is pessimistic), and the choice
///   holds for 5 s.
/// - While a PTC's gains grow ([`Selector::growing`]): Dormand–Prince is primary, `exprb43` in the
///   ITC's time ([`super::integrate::TimeScaled`]) is tried when Dormand–Prince takes more steps
///   than the stops (as the gains grow, each disturbance kink excites a mode whose rate grows
///   like `κ̇`) and its work exceeds the least `exprb43` could need (a step per stop and output
///   instant, [`Exprb43::least_work_per_step`] each); a probe ends as soon as its work
///   exceeds the primary method's in a whole window; the choice holds for 1 s, and longer while it takes no more steps than the
///   stops, since the gains keep growing and Dormand–Prince only gets worse.
#[derive(Debug)]
pub(super) struct Selector {
    /// The phase's primary method, the others tried, and how long a choice holds (s).
    primary: Integrator,
    probes: &'static [Integrator],
    recheck: f64,
    /// `true` once the gains are frozen.
    pub(super) frozen: bool,
    /// While the gains grow: a chosen method that takes no more steps than the stops keeps
    /// running (no return to the primary method, which only gets worse), and each round the
    /// probes lose doubles how long the primary runs before the next (up to [`Self::MAX_HOLD`]).
    growing: bool,
    /// How long the primary runs after a round its probes lost (s).
    hold: f64,
    /// The method of the current [`Stage::Run`] is a probe.
    probe_won: bool,
    stage: Stage,
    window_start: f64,
    /// End of the current window: a stop for the driver, and when [`Selector::next`] is due.
    pub(super) window_end: f64,
    /// Statistics of the current stepper at the window's start.
    pub(super) at_start: SolverStats,
    /// Steps of the window that ended on a stop.
    pub(super) stopped: u64,
    /// Output instants of the window that fell inside a step (a stepper that prefers output
    /// stops would have stopped there too).
    pub(super) outputs_inside: u64,
    /// Work per second of the primary method and of each probe, in the last round.
    cost: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// The primary method, watched.
    Watch,
    /// Trying `probes[i]`.
    Probe(usize),
    /// Running the chosen method until the next check.
    Run,
}

impl Selector {
    const WINDOW: f64 = 0.25;
    const MAX_HOLD: f64 = 8.0;

    fn window(t: f64, t_end: f64) -> f64 {
        Self::WINDOW.min((t_end - t) / 20.0)
    }

    fn new(
        primary: Integrator,
        probes: &'static [Integrator],
        recheck: f64,
        frozen: bool,
        t: f64,
        t_end: f64,
        at_start: SolverStats,
    ) -> Self {
        Self {
            primary,
            probes,
            recheck,
            frozen,
            growing: !frozen,
            hold: recheck,
            probe_won: false,
            stage: Stage::Watch,
            window_start: t,
            window_end: t + Self::window(t, t_end),
            at_start,
            stopped: 0,
            outputs_inside: 0,
            cost: [0.0; 3],
        }
    }

    /// The gains were frozen at `t`: watch exprb2.
    pub(super) fn frozen(t: f64, t_end: f64, at_start: SolverStats) -> Self {
        Self::new(
            Integrator::Exprb2,
            &[Integrator::Rodas4, Integrator::Dopri5],
            5.0,
            true,
            t,
            t_end,
            at_start,
        )
    }

    /// A PTC's gains grow from `t`: watch Dormand–Prince.
    pub(super) fn growing(t: f64, t_end: f64, at_start: SolverStats) -> Self {
        Self::new(
            Integrator::Dopri5,
            &[Integrator::Exprb43],
            1.0,
            false,
            t,
            t_end,
            at_start,
        )
    }

    /// The work of the current stepper since the window's start, by the statistics `now`.
    fn work(&self, now: &SolverStats, dim: usize) -> f64 {
        let d = |a: u64, b: u64| (a - b) as f64;
        d(now.rhs_evaluations, self.at_start.rhs_evaluations)
            + d(now.lu_decompositions, self.at_start.lu_decompositions)
            + (2 * dim + 2) as f64 * d(now.matrix_functions, self.at_start.matrix_functions)
    }

    /// While the gains grow: `true` if the probe running has already done more work than the
    /// primary method did in a whole window, so that it has lost and its window can end now.
    pub(super) fn probe_lost(&self, now: &SolverStats, dim: usize) -> bool {
        self.growing
            && matches!(self.stage, Stage::Probe(_))
            && self.work(now, dim) > self.cost[0] * (self.window_end - self.window_start)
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
        let work = self.work(&now, dim);
        let cost = work / (t - self.window_start).max(1e-300);
        let steps = now.steps - self.at_start.steps;
        let stopped = self.stopped;
        // `exprb43` takes at least a step per stop and output instant
        let least_probe_work =
            (stopped + self.outputs_inside) as f64 * Exprb43::least_work_per_step(dim);
        self.window_start = t;
        self.at_start = now;
        self.stopped = 0;
        self.outputs_inside = 0;
        let short = t + Self::window(t, t_end);
        let (stage, end, kind) = match self.stage {
            Stage::Watch if 2 * steps <= 3 * stopped + 8 => {
                (Stage::Watch, t + self.recheck.min(t_end - t), None)
            }
            Stage::Watch if self.growing && work <= least_probe_work => (Stage::Watch, short, None),
            Stage::Watch => {
                self.cost[0] = cost;
                (Stage::Probe(0), short, Some(self.probes[0]))
            }
            Stage::Probe(i) if i + 1 < self.probes.len() => {
                self.cost[i + 1] = cost;
                (Stage::Probe(i + 1), short, Some(self.probes[i + 1]))
            }
            Stage::Probe(i) => {
                self.cost[i + 1] = cost;
                // the least work; on a tie the earlier candidate, the primary first
                let mut best = (self.cost[0], self.primary);
                for (k, &m) in self.probes.iter().enumerate() {
                    if self.cost[k + 1] < best.0 {
                        best = (self.cost[k + 1], m);
                    }
                }
                let current = self.probes[i];
                self.probe_won = best.1 != self.primary;
                let mut run_for = self.recheck;
                if self.growing {
                    if best.1 == self.primary {
                        run_for = self.hold;
                        self.hold = (2.0 * self.hold).min(Self::MAX_HOLD);
                    } else {
                        self.hold = self.recheck;
                    }
                }
                (
                    Stage::Run,
                    t + run_for,
                    (best.1 != current).then_some(best.1),
                )
            }
            Stage::Run if self.growing && self.probe_won && 2 * steps <= 3 * stopped + 8 => {
                (Stage::Run, t + self.recheck.min(t_end - t), None)
            }
            // while the gains grow the primary is not restarted when it is the one running
            Stage::Run if self.growing && !self.probe_won => (Stage::Watch, short, None),
            Stage::Run => (Stage::Watch, short, Some(self.primary)),
        };
        self.stage = stage;
        self.window_end = end;
        kind
    }
}
