//! The metrics of a study: the error to the goal at the switching time, at `t0 + τ` and at the
//! end, peak torques, Monte Carlo percentiles, and the summary that collects them.

use super::{CaseRun, RunTable};
use crate::scenario::{BuiltScenario, ControllerKind};
use crate::sim::{Status, Trajectory};
use serde::{Serialize, Serializer};

/// Numbers as JSON numbers, non-finite ones as `"NaN"`, `"inf"`, `"-inf"`.
fn finite_or_text<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(v.len()))?;
    for &x in v {
        if x.is_finite() {
            seq.serialize_element(&x)?;
        } else {
            seq.serialize_element(&x.to_string())?;
        }
    }
    seq.end()
}

/// `‖q − q_d‖` at time `t` from the output trajectory (exact where `t` is an output instant,
/// linear in between); `None` if the run did not reach `t`.
#[must_use]
pub fn error_at(traj: &Trajectory, goal: &[f64], t: f64) -> Option<f64> {
    let last = *traj.t.last()?;
    if t > last + 1e-12 || t < traj.t[0] {
        return None;
    }
    let k = traj.t.partition_point(|&x| x < t).min(traj.len() - 1);
    let err = |k: usize| {
        traj.q_at(k)
            .iter()
            .zip(goal)
            .map(|(q, g)| (q - g).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    if (traj.t[k] - t).abs() <= 1e-12 * t.abs().max(1.0) || k == 0 {
        return Some(err(k));
    }
    let (t0, t1) = (traj.t[k - 1], traj.t[k]);
    let w = (t - t0) / (t1 - t0);
    let (qa, qb) = (traj.q_at(k - 1), traj.q_at(k));
    let s: f64 = goal
        .iter()
        .enumerate()
        .map(|(i, g)| (qa[i] * (1.0 - w) + qb[i] * w - g).powi(2))
        .sum();
    Some(s.sqrt())
}

/// The largest `max_i |u_i|` on the output samples at or before `t_s`, and after it (N·m): the
/// torque while the gains move and once they are frozen.
#[must_use]
pub fn peak_torque_split(traj: &Trajectory, t_s: f64) -> (f64, f64) {
    let (mut before, mut after) = (0.0f64, 0.0f64);
    for k in 0..traj.len() {
        let m = traj.u_at(k).iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if traj.t[k] <= t_s {
            before = before.max(m);
        } else {
            after = after.max(m);
        }
    }
    (before, after)
}

/// Percentiles of a sample (nearest rank on the sorted values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentiles {
    /// Median.
    pub p50: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
    /// Runs that failed (their values are left out when they did not reach the instant).
    pub failed_runs: usize,
}

/// The percentiles of `v`; `failed` is reported with them.
#[must_use]
pub fn percentiles(mut v: Vec<f64>, failed: usize) -> Percentiles {
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| -> Option<f64> {
        if v.is_empty() {
            return None;
        }
        let idx = ((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1);
        Some(v[idx])
    };
    Percentiles {
        p50: q(0.5),
        p95: q(0.95),
        max: v.last().copied(),
        failed_runs: failed,
    }
}

/// An integrator used from a time on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IntegratorUse {
    /// From when (s).
    pub from: f64,
    /// Which (`dopri5`, `exprb43`, `exprb2`, `exprb32`, `rodas4`, `rk4`).
    pub method: &'static str,
}

/// The metrics of one written case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    /// `itc-nominal`, `ptc-disturbed`, ...
    pub name: String,
    /// The controller.
    pub controller: ControllerKind,
    /// Whether the disturbance was applied.
    pub disturbed: bool,
    /// The seed of a random disturbance.
    pub seed: Option<u64>,
    /// `‖q − q_d‖` at the switching time (rad): the case's own latched `t_switch` for a PTC, the
    /// scenario's scheduled switching time for an ITC.
    pub error_at_switch: Option<f64>,
    /// `‖q − q_d‖` at `t0 + τ` (rad).
    pub error_at_tau: Option<f64>,
    /// `‖q − q_d‖` at the end, if the run reached it (rad).
    pub error_at_end: Option<f64>,
    /// The latched switching time of the PTC (s).
    pub t_switch: Option<f64>,
    /// Largest `|u_i|` per joint (N·m). In JSON a non-finite value is written as the string
    /// `"NaN"`, `"inf"` or `"-inf"` (JSON has no such numbers; `null` would hide it).
    #[serde(serialize_with = "finite_or_text")]
    pub max_abs_torque: Vec<f64>,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// The integrators used and from when (`method = "auto"` changes them after switching).
    pub integrators: Vec<IntegratorUse>,
    /// Wall-clock time of the simulation (s).
    pub wall_seconds: f64,
    /// `completed`, or `failed at t = … s: why`.
    pub status: String,
    /// The CSV file the case was written to, if a writer set it.
    pub csv: Option<String>,
}

/// The Monte Carlo part of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarloSummary {
    /// Disturbed runs per controller.
    pub runs: usize,
    /// The study's seed.
    pub seed: u64,
    /// The disturbance, as described by the scenario.
    pub disturbance: String,
    /// `‖q − q_d‖` at `t0 + τ` over the ITC's runs.
    pub itc: Option<Percentiles>,
    /// `‖q − q_d‖` at `t0 + τ` over the PTC's runs.
    pub ptc: Option<Percentiles>,
    /// Wall-clock time of all the study's simulations (s).
    pub wall_seconds: f64,
}

/// The summary of a study (written as `summary.json` by `ptc run`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// Its description.
    pub description: String,
    /// `τ` (s).
    pub tau: f64,
    /// The PTC's `t0` (s).
    pub t0: f64,
    /// `ε` (s).
    pub epsilon: Option<f64>,
    /// `σ`.
    pub sigma: Option<f64>,
    /// The scheduled switching time `t0 + τ − ε`, or, without `ε`, the nominal PTC's state
    /// switch (s). With state switching each PTC case may latch earlier: see its `t_switch`.
    pub t_switch: Option<f64>,
    /// The end of the simulations (s).
    pub t_end: f64,
    /// The written cases (nominal, and disturbed run 0).
    pub cases: Vec<CaseSummary>,
    /// The Monte Carlo study, if there are disturbed runs.
    pub monte_carlo: Option<MonteCarloSummary>,
    /// Wall-clock time (s).
    pub wall_seconds: f64,
}

/// One Monte Carlo run as the summary counts it.
struct McRun {
    controller: ControllerKind,
    index: usize,
    error_at_tau: Option<f64>,
    failed: bool,
}

/// The switching time of a study ([`Summary::t_switch`]): `t0 + τ − ε` for time switching, else
/// the latched switch of the first PTC case among `cases` (in case order; the nominal PTC case, or
/// disturbed run 0's), if it switched.
#[must_use]
pub fn switch_time(built: &BuiltScenario, cases: &[CaseRun]) -> Option<f64> {
    built.t_epsilon().or_else(|| {
        cases
            .iter()
            .find(|c| c.case.controller == ControllerKind::Ptc)
            .and_then(|c| c.solution.t_switch)
    })
}

impl Summary {
    /// The metrics of `cases` (as [`super::run`] returns them).
    #[must_use]
    pub fn new(built: &BuiltScenario, cases: &[CaseRun], wall_seconds: f64) -> Self {
        let (t_switch, summaries) = Self::written(built, cases);
        let (goal, t_tau) = (built.goal(), built.t_tau());
        let mc: Vec<McRun> = cases
            .iter()
            .filter_map(|c| {
                Some(McRun {
                    controller: c.case.controller,
                    index: c.case.index?,
                    error_at_tau: error_at(&c.solution.trajectory, goal, t_tau),
                    failed: c.solution.status != Status::Completed,
                })
            })
            .collect();
        Self::assemble(built, t_switch, summaries, &mc, wall_seconds)
    }

    /// The summary of a study from its run table (a merge of shard tables): the written cases'
    /// metrics from `drawn` (the study's runs that its files draw, simulated again: see
    /// [`super::from_table`]) and the Monte Carlo percentiles from the table's rows, which are the
    /// same numbers [`Summary::new`] takes from the runs.
    #[must_use]
    pub fn from_table(
        built: &BuiltScenario,
        drawn: &[CaseRun],
        table: &RunTable,
        wall_seconds: f64,
    ) -> Self {
        let (t_switch, summaries) = Self::written(built, drawn);
        let mc: Vec<McRun> = table
            .rows
            .iter()
            .filter_map(|r| {
                Some(McRun {
                    controller: r.case.controller,
                    index: r.case.index?,
                    error_at_tau: r.error_at_tau,
                    failed: r.failure.is_some(),
                })
            })
            .collect();
        Self::assemble(built, t_switch, summaries, &mc, wall_seconds)
    }

    /// The switching time of the study and the metrics of its written cases among `cases`.
    fn written(built: &BuiltScenario, cases: &[CaseRun]) -> (Option<f64>, Vec<CaseSummary>) {
        let sc = built.spec();
        let goal = built.goal();
        let t_tau = built.t_tau();
        let t_switch = switch_time(built, cases);
        let summaries = cases
            .iter()
            .filter(|c| c.case.is_written())
            .map(|c| {
                let tr = &c.solution.trajectory;
                let s = &c.solution;
                CaseSummary {
                    name: c.case.name(),
                    controller: c.case.controller,
                    disturbed: c.case.disturbed,
                    seed: c.case.seed,
                    // at the case's own latched switch (a state switch may latch before
                    // t0 + τ − ε); the ITC at the scheduled one
                    error_at_switch: s.t_switch.or(t_switch).and_then(|t| error_at(tr, goal, t)),
                    error_at_tau: error_at(tr, goal, t_tau),
                    error_at_end: tr
                        .t
                        .last()
                        .filter(|&&t| t >= sc.simulation.t_end)
                        .and_then(|&t| error_at(tr, goal, t)),
                    t_switch: s.t_switch,
                    max_abs_torque: s.max_abs_torque.clone(),
                    steps: s.stats.steps,
                    rejected_steps: s.stats.rejected,
                    rhs_evaluations: s.stats.rhs_evaluations,
                    integrators: s
                        .integrators
                        .iter()
                        .map(|&(from, method)| IntegratorUse {
                            from,
                            method: method.name(),
                        })
                        .collect(),
                    wall_seconds: c.wall_seconds,
                    status: s.status.to_string(),
                    csv: None,
                }
            })
            .collect();
        (t_switch, summaries)
    }

    /// The summary from the written cases' metrics and the Monte Carlo runs.
    fn assemble(
        built: &BuiltScenario,
        t_switch: Option<f64>,
        summaries: Vec<CaseSummary>,
        mc: &[McRun],
        wall_seconds: f64,
    ) -> Self {
        let sc = built.spec();
        let runs = mc.iter().map(|r| r.index).max().map_or(0, |i| i + 1);
        let monte_carlo = (runs > 0).then(|| {
            let stat = |ctrl: ControllerKind| -> Option<Percentiles> {
                let v: Vec<&McRun> = mc.iter().filter(|r| r.controller == ctrl).collect();
                if v.is_empty() {
                    return None;
                }
                let errs: Vec<f64> = v.iter().filter_map(|r| r.error_at_tau).collect();
                let failed = v.iter().filter(|r| r.failed).count();
                Some(percentiles(errs, failed))
            };
            MonteCarloSummary {
                runs,
                seed: sc.monte_carlo.seed,
                disturbance: format!("{:?}", sc.disturbance),
                itc: stat(ControllerKind::Itc),
                ptc: stat(ControllerKind::Ptc),
                wall_seconds,
            }
        });
        Summary {
            scenario: sc.name.clone(),
            description: sc.description.clone(),
            tau: sc.ptc.tau,
            t0: built.ptc_t0(),
            epsilon: sc.ptc.switching.epsilon,
            sigma: sc.ptc.switching.sigma,
            t_switch,
            t_end: sc.simulation.t_end,
            cases: summaries,
            monte_carlo,
            wall_seconds,
        }
    }

    /// The metrics of the written case `name` (`ptc-nominal`, ...).
    #[must_use]
    pub fn case(&self, name: &str) -> Option<&CaseSummary> {
        self.cases.iter().find(|c| c.name == name)
    }
}
