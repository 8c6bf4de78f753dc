//! Sweeps split into deterministic shards, and the merge of their tables.
//!
//! A [`Sweep`] lists every case of every point of a scenario (a scenario without `[sweep]` is
//! one point): its `run_id` is its index in that list (points in order, each point's cases in
//! the order of [`super::cases`]). A case's seed depends only on its point, its Monte Carlo
//! index and the base seed, never on the shard, so a case gives the same row in any shard.
//!
//! **Shards.** [`Sweep::plan`] gives each case a shard by greedy longest-processing-time
//! scheduling on an expected cost: the cases sorted by cost, largest first (ties by `run_id`),
//! each given to the shard with the least cost so far (ties: the lowest `k`). The cost model
//! ([`expected_cost`]) is the simulated span `t_end − t0` times a weight per case kind, from the
//! right-hand-side evaluations of the paper-fig2 cases: nominal ITC 1, nominal PTC 6, disturbed
//! ITC or PTC 16. The plan depends on the scenario and `N` alone.
//!
//! **Merge.** [`merge`] takes the tables of shards `0..N` of one scenario and returns exactly
//! the table of the whole study: it refuses tables of different scenarios, `ptc` versions or
//! `N`, a missing or duplicated shard, and a shard whose rows are not the cases the plan gives
//! it.

use super::table::{scenario_hash, RunRow, RunTable, Shard, TableMeta, VERSION};
use super::{cases_of, error_at, run_case_cancellable, Case, CaseRun, StudyResult};
use crate::error::{Error, Result};
use crate::scenario::{BuiltScenario, ControllerKind, Scenario, SweepPoint};
use crate::sim::{CancelFlag, Failure, Status};
use rayon::prelude::*;

/// The most cases a sweep may have (its table in memory is about 200 bytes a row).
pub const MAX_SWEEP_RUNS: usize = 20_000_000;

/// The expected cost of a case (see the module documentation): `span` is `t_end − t0` (s).
#[must_use]
pub fn expected_cost(case: &Case, span: f64) -> f64 {
    let w = match (case.disturbed, case.controller) {
        (false, ControllerKind::Itc) => 1.0,
        (false, ControllerKind::Ptc) => 6.0,
        (true, _) => 16.0,
    };
    w * span
}

/// Every case of a scenario's sweep, with the plan of its shards.
#[derive(Debug, Clone)]
pub struct Sweep {
    scenario: Scenario,
    toml: String,
    points: Vec<SweepPoint>,
    columns: Vec<String>,
    /// `(point, case)` by `run_id`.
    units: Vec<(usize, Case)>,
}

impl Sweep {
    /// Expands the scenario's sweep (without building the points: see [`Sweep::validate`]).
    pub fn new(scenario: &Scenario) -> Result<Self> {
        let points = scenario.sweep_points()?;
        let columns = match &scenario.sweep {
            Some(s) => s.columns(scenario.monte_carlo.seed)?,
            None => Vec::new(),
        };
        let too_many = || {
            Error::param(
                "sweep",
                format!("more than {MAX_SWEEP_RUNS} runs"),
                format!(
                    "at most {MAX_SWEEP_RUNS} runs (points × cases): fewer points or \
                     monte_carlo.runs"
                ),
            )
        };
        let mut units = Vec::new();
        for p in &points {
            // counted before they are listed: a huge `monte_carlo.runs` is refused without
            // allocating its cases
            if units.len().saturating_add(case_count(&p.scenario)) > MAX_SWEEP_RUNS {
                return Err(too_many());
            }
            for c in cases_of(&p.scenario) {
                units.push((p.index, c));
            }
            if units.len() > MAX_SWEEP_RUNS {
                return Err(too_many());
            }
        }
        let toml = scenario.to_toml()?;
        Ok(Self {
            scenario: scenario.clone(),
            toml,
            points,
            columns,
            units,
        })
    }

    /// The scenario (with its `[sweep]`).
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The points.
    #[must_use]
    pub fn points(&self) -> &[SweepPoint] {
        &self.points
    }
    /// The parameter columns of the table.
    #[must_use]
    pub fn columns(&self) -> &[String] {
        &self.columns
    }
    /// Cases in the whole study.
    #[must_use]
    pub fn len(&self) -> usize {
        self.units.len()
    }
    /// Whether there are no cases.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.units.is_empty()
    }
    /// The hash of the scenario (see [`scenario_hash`]).
    #[must_use]
    pub fn hash(&self) -> String {
        scenario_hash(&self.toml)
    }

    /// Builds every point once (in parallel), so that a bad value fails every shard alike; the
    /// error of the first bad point names it and its values.
    pub fn validate(&self) -> Result<()> {
        self.points
            .par_iter()
            .map(|p| self.build_point(p).map(drop))
            .collect::<Result<Vec<()>>>()
            .map(drop)
    }

    fn build_point(&self, p: &SweepPoint) -> Result<BuiltScenario> {
        p.scenario.build().map_err(|e| match &self.scenario.sweep {
            Some(s) => e.within_point(p.index, &p.values, s),
            None => e,
        })
    }

    /// The expected cost of each case, by `run_id`.
    #[must_use]
    pub fn costs(&self) -> Vec<f64> {
        // in bounds: a unit's point is the `index` of a point, its position in `points`
        self.units
            .iter()
            .map(|(p, c)| {
                let s = &self.points[*p].scenario.simulation;
                expected_cost(c, s.t_end - s.t0)
            })
            .collect()
    }

    /// The shard of each case for `n` shards (greedy longest processing time; see the module
    /// documentation).
    #[must_use]
    pub fn plan(&self, n: usize) -> Vec<usize> {
        let costs = self.costs();
        // in bounds: `order`, `i`, `a` and `b` index `costs` and `shard` (one entry per case),
        // `k` indexes `load`, which has at least one entry, so `min_by` always finds one
        let mut order: Vec<usize> = (0..costs.len()).collect();
        order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
        let mut load = vec![0.0f64; n.max(1)];
        let mut shard = vec![0usize; costs.len()];
        for i in order {
            let k = (0..load.len())
                .min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b)))
                .unwrap_or(0);
            load[k] += costs[i];
            shard[i] = k;
        }
        shard
    }

    /// The `run_id`s of a shard, in order.
    #[must_use]
    pub fn shard_runs(&self, shard: Shard) -> Vec<usize> {
        self.plan(shard.n)
            .iter()
            .enumerate()
            .filter(|(_, &k)| k == shard.k)
            .map(|(i, _)| i)
            .collect()
    }

    /// Runs the cases of `shard` in parallel on the current rayon pool (every point is built
    /// first: see [`Sweep::validate`]) and returns its table. A case whose simulation fails is
    /// a row with its failure; none is dropped. `progress` is called once per finished case;
    /// once `cancel` is set no further case starts, the cases in progress stop at their next
    /// step, and the shard fails with an error saying so (a shard is rerun whole).
    pub fn run(
        &self,
        shard: Shard,
        progress: Option<&(dyn Fn() + Sync)>,
        cancel: Option<&CancelFlag>,
    ) -> Result<RunTable> {
        self.validate()?;
        let runs = self.shard_runs(shard);
        // in bounds: `runs` are run ids (positions in `units`), a unit's point a position in
        // `points`, and `needed` and `built` have one entry per point
        let mut needed = vec![false; self.points.len()];
        for &r in &runs {
            needed[self.units[r].0] = true;
        }
        let built: Vec<Option<BuiltScenario>> = self
            .points
            .par_iter()
            .zip(needed.par_iter())
            .map(|(p, &n)| n.then(|| self.build_point(p)).transpose())
            .collect::<Result<_>>()?;
        let cancelled = || cancel.is_some_and(CancelFlag::is_cancelled);
        // one run per task (as in `study::run`)
        let rows: Vec<Option<RunRow>> = runs
            .par_iter()
            .with_max_len(1)
            .map(|&r| {
                if cancelled() {
                    return None;
                }
                let (p, case) = self.units[r];
                // every needed point was built just above
                let b = built[p].as_ref()?;
                let row = self.row(r, b, &case, cancel)?;
                if let Some(f) = progress {
                    f();
                }
                Some(row)
            })
            .collect();
        if rows.iter().any(Option::is_none) {
            return Err(Error::Data(format!(
                "shard {shard} interrupted before all its {} runs finished: nothing written; \
                 run the shard again",
                runs.len()
            )));
        }
        Ok(RunTable {
            meta: self.meta(shard),
            parameters: self.columns.clone(),
            rows: rows.into_iter().flatten().collect(),
        })
    }

    fn meta(&self, shard: Shard) -> TableMeta {
        TableMeta {
            scenario: self.toml.clone(),
            scenario_hash: self.hash(),
            version: VERSION.to_string(),
            shard,
            total_runs: self.units.len(),
        }
    }

    /// The row of one run; `None` if the run was cancelled before it finished. The run records
    /// its whole output grid when the study would (the nominal cases and disturbed runs
    /// `0..figure_runs`: see [`super::StudyOptions::full_output_runs`]), so that its row is
    /// the row of the same case in [`Sweep::table_of_study`].
    fn row(
        &self,
        run_id: usize,
        built: &BuiltScenario,
        case: &Case,
        cancel: Option<&CancelFlag>,
    ) -> Option<RunRow> {
        let run = run_case_cancellable(built, case, full_output(built, case), cancel);
        if matches!(&run, Ok(r) if matches!(r.solution.status, Status::Failed(Failure::Cancelled { .. })))
        {
            return None;
        }
        Some(self.row_of(run_id, built, case, run.as_ref()))
    }

    /// The row of run `run_id` from its result.
    fn row_of(
        &self,
        run_id: usize,
        built: &BuiltScenario,
        case: &Case,
        run: std::result::Result<&CaseRun, &Error>,
    ) -> RunRow {
        // in bounds: `run_id` is a run of this sweep (from `shard_runs`, or a position in a
        // study whose cases are checked to be `units`), and its point a position in `points`
        let (point, _) = self.units[run_id];
        let parameters = self.points[point]
            .values
            .iter()
            .flat_map(|v| v.numbers().iter().copied())
            .collect();
        let mut row = RunRow {
            run_id,
            point,
            parameters,
            case: *case,
            error_at_switch: None,
            error_at_tau: None,
            error_at_end: None,
            t_switch: None,
            peak_torque: f64::NAN,
            steps: 0,
            rejected_steps: 0,
            failure: None,
        };
        match run {
            Err(e) => row.failure = Some(e.to_string()),
            Ok(run) => {
                let s = &run.solution;
                let tr = &s.trajectory;
                let goal = built.goal();
                row.error_at_switch = s
                    .t_switch
                    .or(built.t_epsilon())
                    .and_then(|t| error_at(tr, goal, t));
                row.error_at_tau = error_at(tr, goal, built.t_tau());
                row.error_at_end =
                    tr.t.last()
                        .filter(|&&t| t >= built.spec().simulation.t_end)
                        .and_then(|&t| error_at(tr, goal, t));
                row.t_switch = s.t_switch;
                row.peak_torque = s.max_abs_torque.iter().fold(0.0f64, |a, &x| {
                    if x.is_nan() || a.is_nan() {
                        f64::NAN
                    } else {
                        a.max(x.abs())
                    }
                });
                row.steps = s.stats.steps;
                row.rejected_steps = s.stats.rejected;
                row.failure = run.failure();
            }
        }
        row
    }

    /// The run table of a finished study of a scenario without `[sweep]` (one point), as
    /// [`Sweep::run`] of the whole study gives it: one row per case, from the study's own runs.
    /// Refuses a sweep of several points, an interrupted study and a study of another scenario
    /// (different cases).
    pub fn table_of_study(&self, built: &BuiltScenario, study: &StudyResult) -> Result<RunTable> {
        if self.points.len() != 1 {
            return Err(Error::Data(format!(
                "a study's table is of a scenario without [sweep]; this one has {} points",
                self.points.len()
            )));
        }
        if study.interrupted {
            return Err(Error::Data(
                "an interrupted study has no run table (not every run finished)".into(),
            ));
        }
        let same = study.cases.len() == self.units.len()
            && study
                .cases
                .iter()
                .zip(&self.units)
                .all(|(c, (_, u))| c.case == *u);
        if !same {
            return Err(Error::Data(format!(
                "the study's {} runs are not the scenario's {} cases",
                study.cases.len(),
                self.units.len()
            )));
        }
        let rows = study
            .cases
            .iter()
            .enumerate()
            .map(|(id, c)| self.row_of(id, built, &c.case, Ok(c)))
            .collect();
        Ok(RunTable {
            meta: self.meta(Shard::WHOLE),
            parameters: self.columns.clone(),
            rows,
        })
    }
}

/// The number of cases [`cases_of`] lists for `sc`, without listing them (saturating).
fn case_count(sc: &Scenario) -> usize {
    let runs = match (sc.cases.disturbed, sc.disturbance_is_random()) {
        (false, _) => 0,
        (true, true) => sc.monte_carlo.runs,
        (true, false) => 1,
    };
    sc.cases
        .controllers
        .len()
        .saturating_mul(usize::from(sc.cases.nominal).saturating_add(runs))
}

/// Whether a study records the whole output grid of `case` (see
/// [`super::StudyOptions::full_output_runs`]).
pub(crate) fn full_output(built: &BuiltScenario, case: &Case) -> bool {
    let keep = built.spec().monte_carlo.figure_runs.max(1);
    case.index.is_none_or(|i| i < keep)
}

/// Merges the tables of shards `0..N` of one study into the table of the whole study (shard
/// `0/1`), exactly as one run of it gives. `names[i]` says where `tables[i]` came from (a
/// directory), for the messages. Refuses, saying which: no tables; tables of another scenario,
/// `ptc` version, `N` or total; a shard given twice; missing shards; a shard whose rows are not
/// the runs the plan gives it.
pub fn merge(tables: Vec<RunTable>, names: &[String]) -> Result<RunTable> {
    let name = |i: usize| {
        names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("table {i}"))
    };
    let first = tables
        .first()
        .ok_or_else(|| Error::Data("merge: no shard tables given".into()))?;
    let m0 = first.meta.clone();
    for (i, t) in tables.iter().enumerate() {
        let m = &t.meta;
        let mismatch = |what: &str, a: &str, b: &str| {
            Error::Data(format!(
                "merge: {} is of another {what} ({b}) than {} ({a}); shards of one study only",
                name(i),
                name(0)
            ))
        };
        if m.scenario_hash != m0.scenario_hash || m.scenario != m0.scenario {
            return Err(mismatch("scenario", &m0.scenario_hash, &m.scenario_hash));
        }
        if m.version != m0.version {
            return Err(mismatch("ptc version", &m0.version, &m.version));
        }
        if m.shard.n != m0.shard.n {
            return Err(mismatch(
                "number of shards",
                &m0.shard.n.to_string(),
                &m.shard.n.to_string(),
            ));
        }
        if m.total_runs != m0.total_runs || t.parameters != first.parameters {
            return Err(mismatch(
                "size",
                &m0.total_runs.to_string(),
                &m.total_runs.to_string(),
            ));
        }
        // in bounds: `i < tables.len()` by the enumerate
        if let Some(j) = tables[..i].iter().position(|u| u.meta.shard.k == m.shard.k) {
            return Err(Error::Data(format!(
                "merge: shard {} is given twice ({} and {})",
                m.shard,
                name(j),
                name(i)
            )));
        }
    }
    let n = m0.shard.n;
    // No two tables share a `k` (checked above), so those below `n` are the shards present.
    // At most the first `LISTED` missing ones are named: a table that claims a huge `n` costs
    // no more than the few shards given.
    const LISTED: usize = 20;
    let present = tables.iter().filter(|t| t.meta.shard.k < n).count();
    let missing_count = n - present;
    if missing_count > 0 {
        let mut missing: Vec<String> = (0..n)
            .filter(|k| !tables.iter().any(|t| t.meta.shard.k == *k))
            .take(LISTED)
            .map(|k| k.to_string())
            .collect();
        if missing_count > LISTED {
            missing.push("...".into());
        }
        return Err(Error::Data(format!(
            "merge: {missing_count} of {n} shards missing: k = {} (run them with --shard k/{n})",
            missing.join(", ")
        )));
    }
    let scenario = Scenario::from_toml_str(&m0.scenario)?;
    let sweep = Sweep::new(&scenario)?;
    if sweep.len() != m0.total_runs || sweep.hash() != m0.scenario_hash {
        return Err(Error::Data(format!(
            "merge: the tables' scenario gives {} runs (hash {}), not the {} they say (hash {}): \
             written by another ptc version?",
            sweep.len(),
            sweep.hash(),
            m0.total_runs,
            m0.scenario_hash
        )));
    }
    if first.parameters != sweep.columns {
        return Err(Error::Data(format!(
            "merge: the tables' parameter columns {:?} are not the scenario's {:?}",
            first.parameters, sweep.columns
        )));
    }
    let plan = sweep.plan(n);
    let mut rows: Vec<Option<RunRow>> = vec![None; sweep.len()];
    for (i, t) in tables.into_iter().enumerate() {
        let k = t.meta.shard.k;
        let want = plan.iter().filter(|&&s| s == k).count();
        let got = t.rows.len();
        for r in t.rows {
            let id = r.run_id;
            // in bounds: `rows` has one entry per entry of `plan`, and `rows[id]` is read only
            // when `plan.get(id)` found one
            if plan.get(id) != Some(&k) || rows[id].is_some() {
                return Err(Error::Data(format!(
                    "merge: {} (shard {k}/{n}) holds run {id}, which is not one of its runs",
                    name(i)
                )));
            }
            rows[id] = Some(r);
        }
        if got != want {
            return Err(Error::Data(format!(
                "merge: {} (shard {k}/{n}) holds {got} runs, not its {want}: rerun that shard",
                name(i)
            )));
        }
    }
    Ok(RunTable {
        meta: TableMeta {
            shard: Shard::WHOLE,
            ..m0
        },
        parameters: sweep.columns.clone(),
        rows: rows.into_iter().flatten().collect(),
    })
}
