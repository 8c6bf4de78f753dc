//! Studies: the cases of a scenario (ITC and PTC, nominal and disturbed), its Monte Carlo runs in
//! parallel, and the metrics reported on them.
//!
//! A study runs the [`Case`]s of a [`BuiltScenario`]: for each controller of `[cases]`, the nominal
//! case and the disturbed runs `0..runs` (run 0 is "the" disturbed case that is written and
//! drawn). Run `i` draws its disturbance from [`run_seed`]`(seed, i)`, and every run builds its own
//! plant and controller (the controllers of one disturbed run share its disturbance, generated
//! once: it depends on the seed alone), so the results are bit-identical whatever the number of
//! threads. The metrics ([`metrics`], [`obstacles`]) are plain functions of the solutions.

pub mod assess;
pub mod metrics;
pub mod obstacles;
pub mod shard;
pub mod table;

pub use assess::{assess_scenario, ScenarioAssessment};
pub use metrics::{
    error_at, peak_torque_split, percentiles, switch_time, CaseSummary, IntegratorUse,
    MonteCarloSummary, Percentiles, Summary,
};
pub use shard::{merge, Sweep};
pub use table::{RunRow, RunTable, Shard};

use crate::control::Simulated;
use crate::error::Result;
use crate::scenario::{BuiltScenario, ControllerKind, Scenario, TypedDisturbance};
use crate::sim::disturbance::Disturbance;
use crate::sim::{run_seed, simulate, simulate_sampled, CancelFlag, Failure, Solution, Status};
use rayon::prelude::*;
use std::time::Instant;

/// One simulation of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Case {
    /// The controller.
    pub controller: ControllerKind,
    /// Whether the disturbance is applied.
    pub disturbed: bool,
    /// The Monte Carlo index of a disturbed run; `None` for the nominal case.
    pub index: Option<usize>,
    /// The seed of a random disturbance (`run_seed(study seed, index)`); `None` when the
    /// disturbance is not random or not applied.
    pub seed: Option<u64>,
}

impl Case {
    /// `itc-nominal`, `ptc-disturbed`, ...: the file stem of a written case.
    #[must_use]
    pub fn name(&self) -> String {
        format!(
            "{}-{}",
            self.controller,
            if self.disturbed {
                "disturbed"
            } else {
                "nominal"
            }
        )
    }

    /// Whether this case is written and reported on its own: the nominal cases and disturbed
    /// run 0.
    #[must_use]
    pub fn is_written(&self) -> bool {
        self.index.is_none_or(|i| i == 0)
    }
}

/// A simulated case.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// Which case.
    pub case: Case,
    /// Its solution (up to the failure, if it failed).
    pub solution: Solution,
    /// Wall-clock time of the simulation (s).
    pub wall_seconds: f64,
}

impl CaseRun {
    /// The failure, as a message naming the case (and its seed), if the run failed.
    #[must_use]
    pub fn failure(&self) -> Option<String> {
        match &self.solution.status {
            Status::Completed => None,
            Status::Failed(failure) => Some(format!(
                "{}{}: simulation stopped at t = {} s: {failure}",
                self.case.name(),
                self.case
                    .seed
                    .map(|s| format!(" (seed {s})"))
                    .unwrap_or_default(),
                failure.t()
            )),
        }
    }
}

/// Options of [`run`].
#[derive(Default)]
pub struct StudyOptions<'a> {
    /// Disturbed runs `0..k` record the whole output grid; the others only `t0`, the switching
    /// time, `t0 + τ` and the end (what the summary needs). `None`: the scenario's
    /// `monte_carlo.figure_runs` (at least 1).
    pub full_output_runs: Option<usize>,
    /// Called once per finished run (from the worker threads).
    pub progress: Option<&'a (dyn Fn() + Sync)>,
    /// Called with each written case (nominal, and disturbed run 0; see [`Case::is_written`]) as
    /// soon as it finishes, from the worker threads: to write its files while the others run.
    pub on_written: Option<&'a (dyn Fn(&CaseRun) + Sync)>,
    /// Called with each case that records the whole output grid (the nominal cases and disturbed
    /// runs `0..full_output_runs`) as soon as it finishes, from the worker threads (after
    /// [`Self::on_written`] for a written one): to draw figures from them while the others run.
    pub on_full_output: Option<&'a (dyn Fn(&CaseRun) + Sync)>,
    /// Cancellation: once set, no further run starts and the runs in progress stop before their
    /// next step ([`crate::sim::Failure::Cancelled`]); [`run`] returns the finished runs with
    /// [`StudyResult::interrupted`] set (the stopped ones are not among them).
    pub cancel: Option<&'a CancelFlag>,
}

/// What a study computed.
#[derive(Debug, Clone)]
pub struct StudyResult {
    /// Every case, nominal first, then the disturbed runs in index order (each run's
    /// controllers in the order of `[cases] controllers`).
    pub cases: Vec<CaseRun>,
    /// The summary: the metrics of the written cases and the Monte Carlo percentiles.
    pub summary: Summary,
    /// Whether [`StudyOptions::cancel`] stopped the study before every run was done: `cases`
    /// then holds the finished runs only.
    pub interrupted: bool,
}

impl StudyResult {
    /// The failed runs, as messages.
    #[must_use]
    pub fn failures(&self) -> Vec<String> {
        self.cases.iter().filter_map(CaseRun::failure).collect()
    }

    /// The written cases (nominal, and disturbed run 0).
    pub fn written(&self) -> impl Iterator<Item = &CaseRun> {
        self.cases.iter().filter(|c| c.case.is_written())
    }

    /// The case named `name` (`ptc-nominal`, ...; disturbed: run 0).
    #[must_use]
    pub fn case(&self, name: &str) -> Option<&CaseRun> {
        self.written().find(|c| c.case.name() == name)
    }
}

/// The cases of a scenario, in the order they are reported.
#[must_use]
pub fn cases(built: &BuiltScenario) -> Vec<Case> {
    cases_of(built.spec())
}

/// The cases of a scenario (as [`cases`], from the scenario before it is built).
#[must_use]
pub fn cases_of(sc: &Scenario) -> Vec<Case> {
    let random = sc.disturbance_is_random();
    let runs = if sc.cases.disturbed {
        if random {
            sc.monte_carlo.runs
        } else {
            1
        }
    } else {
        0
    };
    let mut v = Vec::new();
    if sc.cases.nominal {
        for &c in &sc.cases.controllers {
            v.push(Case {
                controller: c,
                disturbed: false,
                index: None,
                seed: None,
            });
        }
    }
    for i in 0..runs {
        for &c in &sc.cases.controllers {
            v.push(Case {
                controller: c,
                disturbed: true,
                index: Some(i),
                seed: random.then(|| run_seed(sc.monte_carlo.seed, i as u64)),
            });
        }
    }
    v
}

/// Simulates one case. With `full_output = false` only `t0`, the switching time, `t0 + τ` and
/// the end are recorded.
pub fn run_case(built: &BuiltScenario, case: &Case, full_output: bool) -> Result<CaseRun> {
    run_case_cancellable(built, case, full_output, None)
}

/// [`run_case`], stopped before its next step once `cancel` is set (its solution then fails with
/// [`crate::sim::Failure::Cancelled`], trajectory kept).
pub fn run_case_cancellable(
    built: &BuiltScenario,
    case: &Case,
    full_output: bool,
    cancel: Option<&CancelFlag>,
) -> Result<CaseRun> {
    run_case_sharing(built, case, full_output, cancel, &mut None)
}

/// A disturbance generated for one seed, kept for the other cases of the same disturbed run.
type SharedDisturbance = Option<(u64, TypedDisturbance)>;

/// [`run_case_cancellable`] with the disturbance of `shared` when it was generated for the
/// case's seed (else generated and kept there).
fn run_case_sharing(
    built: &BuiltScenario,
    case: &Case,
    full_output: bool,
    cancel: Option<&CancelFlag>,
    shared: &mut SharedDisturbance,
) -> Result<CaseRun> {
    // The controller as its concrete type, so that the simulation of each kind is monomorphised
    // (no trait object in the right-hand side).
    match case.controller {
        ControllerKind::Itc => run_case_with(
            built,
            case,
            full_output,
            cancel,
            shared,
            built.itc_controller()?,
        ),
        // eq. 29's map as its own type where it is one: `κ` inlined into the right-hand side
        ControllerKind::Ptc => match built.ptc_controller_fractional() {
            Some(ptc) => run_case_with(built, case, full_output, cancel, shared, ptc?),
            None => run_case_with(
                built,
                case,
                full_output,
                cancel,
                shared,
                built.ptc_controller()?,
            ),
        },
    }
}

/// [`run_case_cancellable`] with its controller built.
fn run_case_with<C: Simulated>(
    built: &BuiltScenario,
    case: &Case,
    full_output: bool,
    cancel: Option<&CancelFlag>,
    shared: &mut SharedDisturbance,
    mut ctrl: C,
) -> Result<CaseRun> {
    let mut plant = built.plant().clone();
    let mut opts = built.sim_options().clone();
    opts.cancel = cancel.cloned();
    if !full_output {
        opts.output_dt = opts.t_end - opts.t0;
    }
    let start = Instant::now();
    let none: TypedDisturbance;
    let d = if case.disturbed {
        let seed = case.seed.unwrap_or(0);
        match shared {
            Some((s, d)) if *s == seed => d,
            _ => &shared.insert((seed, built.disturbance_typed(seed)?)).1,
        }
    } else {
        none = TypedDisturbance::Other(Box::new(built.no_disturbance()));
        &none
    };
    // a sampled loop draws its sensor noise and jitter from the run's seed (the study's seed for
    // the nominal cases)
    let sampling_seed = case
        .seed
        .unwrap_or_else(|| run_seed(built.spec().monte_carlo.seed, u64::MAX));
    let sampling = built.sampling(sampling_seed);
    // the integrated noise as its concrete type: its lookup inlined into the right-hand side
    let solution = match d {
        TypedDisturbance::Noise(d) => {
            simulate_with(built, &mut plant, &mut ctrl, d, &opts, sampling)
        }
        TypedDisturbance::Other(d) => {
            simulate_with(built, &mut plant, &mut ctrl, &**d, &opts, sampling)
        }
    }?;
    Ok(CaseRun {
        case: *case,
        solution,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

/// [`simulate`] (or [`simulate_sampled`] with `sampling`) of the scenario's plant, `ctrl` and
/// `d` from the scenario's initial state.
fn simulate_with<Pl, C, D>(
    built: &BuiltScenario,
    plant: &mut Pl,
    ctrl: &mut C,
    d: &D,
    opts: &crate::sim::SimOptions,
    sampling: Option<crate::sim::Sampling>,
) -> Result<Solution>
where
    Pl: crate::plant::EulerLagrange + ?Sized,
    C: Simulated,
    D: Disturbance + ?Sized,
{
    match sampling {
        None => simulate(plant, ctrl, d, built.q0(), built.dq0(), opts),
        Some(s) => simulate_sampled(plant, ctrl, d, built.q0(), built.dq0(), opts, &s),
    }
}

/// Runs every case of the scenario in parallel on the current rayon pool and summarises them.
pub fn run(built: &BuiltScenario, opts: &StudyOptions) -> Result<StudyResult> {
    let start = Instant::now();
    let keep = opts
        .full_output_runs
        .unwrap_or(built.spec().monte_carlo.figure_runs.max(1));
    let jobs = cases(built);
    let cancelled = || opts.cancel.is_some_and(CancelFlag::is_cancelled);
    // the controllers of one disturbed run, one after the other on one thread, generate its
    // disturbance once
    let groups: Vec<&[Case]> = jobs
        .chunk_by(|a, b| a.disturbed && b.disturbed && a.index == b.index)
        .collect();
    let run_one = |c: &Case, shared: &mut SharedDisturbance| {
        if cancelled() {
            return None;
        }
        let full = c.index.is_none_or(|i| i < keep);
        let r = run_case_sharing(built, c, full, opts.cancel, shared);
        // a run stopped by the cancellation did not finish
        if matches!(&r, Ok(run) if matches!(run.solution.status, Status::Failed(Failure::Cancelled { .. })))
        {
            return None;
        }
        if let (Ok(run), Some(f)) = (&r, opts.on_written) {
            if c.is_written() {
                f(run);
            }
        }
        if let (Ok(run), Some(f)) = (&r, opts.on_full_output) {
            if full {
                f(run);
            }
        }
        if let Some(p) = opts.progress {
            p();
        }
        Some(r)
    };
    // one group per task, so that an idle thread can always take the next group: rayon otherwise
    // runs long stretches of groups as one sequential piece that no other thread can take a part
    // of, and the study's end waits on it
    let results: Vec<Option<Result<CaseRun>>> = groups
        .par_iter()
        .with_max_len(1)
        .flat_map_iter(|group| {
            let mut shared = None;
            group
                .iter()
                .map(|c| run_one(c, &mut shared))
                .collect::<Vec<_>>()
        })
        .collect();
    let interrupted = results.iter().any(Option::is_none);
    let cases: Vec<CaseRun> = results.into_iter().flatten().collect::<Result<_>>()?;
    let summary = Summary::new(built, &cases, start.elapsed().as_secs_f64());
    Ok(StudyResult {
        cases,
        summary,
        interrupted,
    })
}

/// The study result of a whole-study run table of a scenario without `[sweep]` (for instance
/// [`merge`]d from shards), for the files a study writes: the runs those files draw (the
/// nominal cases and disturbed runs `0..figure_runs`, as [`run`] records them in full) are
/// simulated again, in parallel — every run is deterministic, so they are the runs of the
/// shards, bit for bit — and the summary's Monte Carlo percentiles come from the table's rows
/// ([`Summary::from_table`]). [`StudyResult::cases`] holds the runs simulated again only.
///
/// Refuses a table of another scenario than `built`'s, a shard's table and a sweep's.
pub fn from_table(built: &BuiltScenario, table: &RunTable) -> Result<StudyResult> {
    let start = Instant::now();
    let sweep = Sweep::new(built.spec())?;
    if table.meta.shard != Shard::WHOLE {
        return Err(crate::error::Error::Data(format!(
            "the table is of shard {} only: merge the shards first",
            table.meta.shard
        )));
    }
    if sweep.points().len() != 1 || sweep.hash() != table.meta.scenario_hash {
        return Err(crate::error::Error::Data(format!(
            "the table (scenario hash {}) is not of this scenario without [sweep] (hash {})",
            table.meta.scenario_hash,
            sweep.hash()
        )));
    }
    let drawn: Vec<Case> = cases(built)
        .into_iter()
        .filter(|c| shard::full_output(built, c))
        .collect();
    let cases: Vec<CaseRun> = drawn
        .par_iter()
        .map(|c| run_case(built, c, true))
        .collect::<Result<_>>()?;
    let summary = Summary::from_table(built, &cases, table, start.elapsed().as_secs_f64());
    Ok(StudyResult {
        cases,
        summary,
        interrupted: false,
    })
}
