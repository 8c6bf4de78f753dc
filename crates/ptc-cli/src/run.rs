//! `ptc run`: the study of a scenario (from the library), then its files, figures and report.

use crate::files;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use ptc::scenario::BuiltScenario;
use ptc::study::{self, StudyOptions, StudyResult, Summary};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `ptc run`.
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Quiet: no progress bar or report.
    pub quiet: bool,
}

/// Runs a scenario's study and writes its outputs into `opts.out`; returns the study.
pub fn run(built: &BuiltScenario, opts: &RunOptions) -> Result<StudyResult> {
    let start = Instant::now();
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("cannot create output directory {}", opts.out.display()))?;
    let sc = built.spec();
    let bar = if !opts.quiet && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(study::cases(built).len() as u64);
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
    let tick = || bar.inc(1);
    let mut result = study::run(
        built,
        &StudyOptions {
            progress: Some(&tick),
            ..StudyOptions::default()
        },
    )?;
    bar.finish_and_clear();

    if sc.output.csv {
        let written = result.cases.iter().filter(|c| c.case.is_written());
        for (k, c) in written.enumerate() {
            let file = format!("{}.csv", c.case.name());
            files::write_trajectory(&opts.out.join(&file), &c.solution.trajectory)?;
            result.summary.cases[k].csv = Some(file);
        }
    }
    result.summary.wall_seconds = start.elapsed().as_secs_f64();
    files::write_json(&opts.out.join("summary.json"), &result.summary)?;
    if sc.output.figure {
        crate::figures::write_fig2(built, &result, &opts.out)?;
    }
    if !opts.quiet {
        print_report(built, &result.summary, &opts.out);
    }
    crate::obstacle_outputs::write(built, &result, &opts.out, opts.quiet)?;
    Ok(result)
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.3e}"))
}

fn print_report(built: &BuiltScenario, s: &Summary, out: &Path) {
    println!(
        "scenario {}: τ = {} s, switching at {}",
        built.name(),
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
