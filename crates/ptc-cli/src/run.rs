//! `ptc run`: the cases of a scenario, its Monte Carlo study, and the outputs.

use crate::scenario::Scenario;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use ptc::sim::{run_seed, simulate, Solution, Status, Trajectory};
use rayon::prelude::*;
use serde::Serialize;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One simulated case.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// `itc` or `ptc`.
    pub controller: &'static str,
    /// Whether the disturbance was applied.
    pub disturbed: bool,
    /// Monte Carlo index (disturbed runs) or `None` (nominal).
    pub index: Option<usize>,
    /// Seed of the disturbance.
    pub seed: Option<u64>,
    /// The solution.
    pub solution: Solution,
    /// Wall-clock time of the simulation (s).
    pub wall_seconds: f64,
}

impl CaseRun {
    /// File stem, e.g. `ptc-nominal`, `itc-disturbed`.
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
}

/// Runs one case.
///
/// With `full_output = false` only `t0`, the switching time, `t0 + τ` and the end are recorded (Monte
/// Carlo runs that are neither written nor drawn).
pub fn run_case(
    sc: &Scenario,
    ptc: bool,
    disturbed: bool,
    seed: u64,
    full_output: bool,
) -> Result<(Solution, f64)> {
    let mut plant = sc.build_plant()?;
    let mut ctrl = sc.build_controller(ptc)?;
    let dist: Box<dyn ptc::sim::disturbance::Disturbance> = if disturbed {
        sc.build_disturbance(seed)?
    } else {
        Box::new(ptc::sim::disturbance::NoDisturbance {
            n: sc.initial.q.len(),
        })
    };
    let mut opts = sc.sim_options()?;
    if !full_output {
        opts.output_dt = opts.t_end - opts.t0;
    }
    let start = Instant::now();
    let sol = simulate(
        &mut plant,
        &mut ctrl,
        &dist,
        &sc.initial.q,
        &sc.initial.dq,
        &opts,
    )?;
    Ok((sol, start.elapsed().as_secs_f64()))
}

/// `‖q − q_d‖` at time `t` from the output trajectory (exact where `t` is an output instant,
/// linear in between), `None` if the run did not reach `t`.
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

#[derive(Serialize)]
struct CaseSummary {
    name: String,
    controller: &'static str,
    disturbed: bool,
    seed: Option<u64>,
    error_at_switch: Option<f64>,
    error_at_tau: Option<f64>,
    error_at_end: Option<f64>,
    t_switch: Option<f64>,
    max_abs_torque: Vec<f64>,
    steps: u64,
    rejected_steps: u64,
    rhs_evaluations: u64,
    /// The integrators used and from when (`method = "auto"` changes them after switching).
    integrators: Vec<IntegratorUse>,
    wall_seconds: f64,
    status: String,
    csv: Option<String>,
}

#[derive(Serialize)]
struct IntegratorUse {
    from: f64,
    method: &'static str,
}

#[derive(Serialize)]
struct Percentiles {
    p50: Option<f64>,
    p95: Option<f64>,
    max: Option<f64>,
    failed_runs: usize,
}

#[derive(Serialize)]
struct McSummary {
    runs: usize,
    seed: u64,
    disturbance: String,
    itc: Option<Percentiles>,
    ptc: Option<Percentiles>,
    wall_seconds: f64,
}

#[derive(Serialize)]
struct Summary {
    scenario: String,
    description: String,
    tau: f64,
    t0: f64,
    epsilon: Option<f64>,
    sigma: Option<f64>,
    t_switch: Option<f64>,
    t_end: f64,
    cases: Vec<CaseSummary>,
    monte_carlo: Option<McSummary>,
    wall_seconds: f64,
}

/// Options of `ptc run`.
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Quiet: no progress bar or report.
    pub quiet: bool,
}

/// What a run produced (for tests and the report).
pub struct RunOutput {
    /// Failures, as messages.
    pub failures: Vec<String>,
}

fn percentiles(mut v: Vec<f64>, failed: usize) -> Percentiles {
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

/// Runs a scenario and writes its outputs into `opts.out`.
pub fn run(sc: &Scenario, opts: &RunOptions) -> Result<RunOutput> {
    let start = Instant::now();
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("cannot create output directory {}", opts.out.display()))?;
    let controllers: Vec<bool> = sc.cases.controllers.iter().map(|c| c == "ptc").collect();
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
    // jobs: (ptc?, disturbed?, index)
    let mut jobs: Vec<(bool, bool, Option<usize>)> = Vec::new();
    if sc.cases.nominal {
        for &p in &controllers {
            jobs.push((p, false, None));
        }
    }
    for i in 0..runs {
        for &p in &controllers {
            jobs.push((p, true, Some(i)));
        }
    }
    let bar = if !opts.quiet && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(jobs.len() as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {pos}/{len} runs ({elapsed}, eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_message(sc.name.clone());
        b
    } else {
        ProgressBar::hidden()
    };
    let keep = sc.monte_carlo.figure_runs.max(1);
    let mc_start = Instant::now();
    let results: Vec<Result<CaseRun>> = jobs
        .par_iter()
        .map(|&(p, disturbed, index)| {
            let seed = index.map(|i| run_seed(sc.monte_carlo.seed, i as u64));
            // full trajectories only where they are written or drawn
            let full = index.is_none_or(|i| i < keep);
            let r = run_case(sc, p, disturbed, seed.unwrap_or(0), full).map(|(solution, wall)| {
                CaseRun {
                    controller: if p { "ptc" } else { "itc" },
                    disturbed,
                    index,
                    seed: if disturbed && random { seed } else { None },
                    solution,
                    wall_seconds: wall,
                }
            });
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mc_wall = mc_start.elapsed().as_secs_f64();
    let cases: Vec<CaseRun> = results.into_iter().collect::<Result<_>>()?;

    let goal = sc.itc.goal.clone();
    let t0p = sc.ptc_t0();
    let tau = sc.ptc.tau;
    let t_sw_nominal = cases
        .iter()
        .find(|c| c.controller == "ptc")
        .and_then(|c| c.solution.t_switch);
    let t_switch_time = sc
        .ptc
        .switching
        .epsilon
        .map(|e| t0p + tau - e)
        .or(t_sw_nominal);
    let mut failures = Vec::new();
    let mut summaries = Vec::new();
    for c in &cases {
        let written = c.index.is_none() || c.index == Some(0);
        let mut csv = None;
        if written && sc.output.csv {
            let path = opts.out.join(format!("{}.csv", c.name()));
            write_csv(&path, &c.solution.trajectory)?;
            csv = Some(
                path.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned(),
            );
        }
        if let Status::Failed(reason) = &c.solution.status {
            let t = reason.t();
            failures.push(format!(
                "{}{}: simulation stopped at t = {t} s: {reason}",
                c.name(),
                c.seed.map(|s| format!(" (seed {s})")).unwrap_or_default()
            ));
        }
        if !written {
            continue;
        }
        let tr = &c.solution.trajectory;
        summaries.push(CaseSummary {
            name: c.name(),
            controller: c.controller,
            disturbed: c.disturbed,
            seed: c.seed,
            error_at_switch: t_switch_time.and_then(|t| error_at(tr, &goal, t)),
            error_at_tau: error_at(tr, &goal, t0p + tau),
            error_at_end: tr.t.last().and_then(|&t| {
                if t >= sc.simulation.t_end {
                    error_at(tr, &goal, t)
                } else {
                    None
                }
            }),
            t_switch: c.solution.t_switch,
            max_abs_torque: c.solution.max_abs_torque.clone(),
            steps: c.solution.stats.steps,
            rejected_steps: c.solution.stats.rejected,
            rhs_evaluations: c.solution.stats.rhs_evaluations,
            integrators: c
                .solution
                .integrators
                .iter()
                .map(|&(from, method)| IntegratorUse {
                    from,
                    method: method.name(),
                })
                .collect(),
            wall_seconds: c.wall_seconds,
            status: match &c.solution.status {
                Status::Completed => "completed".into(),
                Status::Failed(reason) => format!("failed at t = {} s: {reason}", reason.t()),
            },
            csv,
        });
    }
    let mc = (runs > 0).then(|| {
        let stat = |ctrl: &str| -> Option<Percentiles> {
            let v: Vec<&CaseRun> = cases
                .iter()
                .filter(|c| c.controller == ctrl && c.index.is_some())
                .collect();
            if v.is_empty() {
                return None;
            }
            let errs: Vec<f64> = v
                .iter()
                .filter_map(|c| error_at(&c.solution.trajectory, &goal, t0p + tau))
                .collect();
            let failed = v
                .iter()
                .filter(|c| c.solution.status != Status::Completed)
                .count();
            Some(percentiles(errs, failed))
        };
        McSummary {
            runs,
            seed: sc.monte_carlo.seed,
            disturbance: format!("{:?}", sc.disturbance),
            itc: stat("itc"),
            ptc: stat("ptc"),
            wall_seconds: mc_wall,
        }
    });
    let summary = Summary {
        scenario: sc.name.clone(),
        description: sc.description.clone(),
        tau,
        t0: t0p,
        epsilon: sc.ptc.switching.epsilon,
        sigma: sc.ptc.switching.sigma,
        t_switch: t_switch_time,
        t_end: sc.simulation.t_end,
        cases: summaries,
        monte_carlo: mc,
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    let path = opts.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)? + "\n")
        .with_context(|| format!("cannot write {}", path.display()))?;
    if sc.output.figure {
        crate::figures::write_fig2(sc, &cases, t_switch_time, &opts.out)?;
    }
    if !opts.quiet {
        print_report(sc, &summary, &opts.out);
    }
    if !sc.itc.obstacles.is_empty() {
        crate::obstacle_outputs::write(sc, &cases, &opts.out, opts.quiet)?;
    }
    Ok(RunOutput { failures })
}

/// Writes `t,q1..qn,dq1..dqn,u1..un,d1..dn`.
pub fn write_csv(path: &Path, tr: &Trajectory) -> Result<()> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    let n = tr.n;
    let mut header = vec!["t".to_string()];
    for p in ["q", "dq", "u", "d"] {
        for i in 1..=n {
            header.push(format!("{p}{i}"));
        }
    }
    writeln!(w, "{}", header.join(","))?;
    for k in 0..tr.len() {
        write!(w, "{}", tr.t[k])?;
        for v in tr
            .q_at(k)
            .iter()
            .chain(tr.qd_at(k))
            .chain(tr.u_at(k))
            .chain(tr.d_at(k))
        {
            write!(w, ",{v}")?;
        }
        writeln!(w)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.3e}"))
}

fn print_report(sc: &Scenario, s: &Summary, out: &Path) {
    println!(
        "scenario {}: τ = {} s, switching at {}",
        sc.name,
        s.tau,
        fmt_opt(s.t_switch)
    );
    println!(
        "{:<16} {:>14} {:>14} {:>14} {:>8} {:>9}  status",
        "case", "‖e‖ at t_s", "‖e‖ at τ", "‖e‖ at end", "steps", "wall ms"
    );
    for c in &s.cases {
        println!(
            "{:<16} {:>14} {:>14} {:>14} {:>8} {:>9.2}  {}",
            c.name,
            fmt_opt(c.error_at_switch),
            fmt_opt(c.error_at_tau),
            fmt_opt(c.error_at_end),
            c.steps,
            c.wall_seconds * 1e3,
            c.status
        );
    }
    if let Some(mc) = &s.monte_carlo {
        println!(
            "Monte Carlo: {} disturbed runs per controller in {:.2} s (all cases)",
            mc.runs, mc.wall_seconds
        );
        for (name, p) in [("itc", &mc.itc), ("ptc", &mc.ptc)] {
            if let Some(p) = p {
                println!(
                    "  {name}: ‖q − q_d‖ at τ  p50 {}  p95 {}  max {}  failed {}",
                    fmt_opt(p.p50),
                    fmt_opt(p.p95),
                    fmt_opt(p.max),
                    p.failed_runs
                );
            }
        }
    }
    println!("outputs in {}", out.display());
}
