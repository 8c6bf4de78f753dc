//! `ptc run`: the study of a scenario (from the library), then its files, figures and report.

use crate::files;
use crate::out::sayln;
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use ptc::scenario::BuiltScenario;
use ptc::study::{self, CaseRun, StudyOptions, StudyResult, Summary};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Options of `ptc run`.
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Quiet: no progress bar or report.
    pub quiet: bool,
    /// Set by Ctrl-C: no further run starts, the runs in progress stop.
    pub cancel: &'static ptc::sim::CancelFlag,
}

/// Runs a scenario's study and writes its outputs into `opts.out`; returns the study.
///
/// The directory is locked while the run writes into it (a second run into it fails at once);
/// the files an earlier run listed in `.ptc-outputs` are removed first; each written case's CSV
/// is written as soon as the case finishes, so an interrupted run keeps them, and `summary.json`
/// then lists what finished.
pub fn run(built: &BuiltScenario, opts: &RunOptions) -> Result<StudyResult> {
    let start = Instant::now();
    let out = &opts.out;
    let _lock = files::lock_dir(out)?;
    let mut manifest = files::Manifest::take_over(out)?;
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
    // Written cases' CSV files, as they finish (from the worker threads).
    let written: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let write_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let on_written = |c: &CaseRun| {
        if !sc.output.csv {
            return;
        }
        let file = format!("{}.csv", c.case.name());
        match files::write_trajectory(&out.join(&file), &c.solution.trajectory) {
            Ok(()) => lock(&written).push(file),
            Err(e) => {
                lock(&write_error).get_or_insert(e);
                opts.cancel.cancel();
            }
        }
    };
    // Fig. 2, drawn by the thread that finishes the last of its cases while the other runs go on
    let early_figure = sc
        .output
        .figure
        .then(|| crate::figures::EarlyFig2::new(built, out));
    let on_full_output = |c: &CaseRun| {
        if let Some(f) = &early_figure {
            f.add(c);
        }
    };
    let result = study::run(
        built,
        &StudyOptions {
            progress: Some(&tick),
            on_written: Some(&on_written),
            on_full_output: Some(&on_full_output),
            cancel: Some(opts.cancel),
            ..StudyOptions::default()
        },
    );
    bar.finish_and_clear();
    let written = std::mem::take(&mut *lock(&written));
    for f in &written {
        manifest.add(f);
    }
    let figure = early_figure
        .as_ref()
        .and_then(crate::figures::EarlyFig2::take);
    if matches!(figure, Some(Ok(()))) {
        manifest.add("figure.png");
        manifest.add("figure.svg");
    }
    if let Some(e) = lock(&write_error).take() {
        manifest.save()?;
        return Err(e);
    }
    let mut result = result?;
    result.summary.wall_seconds = start.elapsed().as_secs_f64();
    if result.interrupted {
        set_csv_names(&mut result, &written);
        files::write_json(&out.join("summary.json"), &result.summary)?;
        manifest.add("summary.json");
        manifest.save()?;
        eprintln!(
            "interrupted: {} of {} runs finished; kept in {}: {}",
            result.cases.len(),
            study::cases(built).len(),
            out.display(),
            manifest.files().join(", ")
        );
        return Ok(result);
    }
    let sweep = ptc::study::Sweep::new(sc)?;
    let table = sweep.table_of_study(built, &result)?;
    write_study(
        built,
        &mut result,
        &table,
        &written,
        out,
        &mut manifest,
        opts.quiet,
        figure,
    )?;
    manifest.save()?;
    Ok(result)
}

/// Sets the `csv` of the summary's cases whose file is among `written`.
fn set_csv_names(result: &mut StudyResult, written: &[String]) {
    for c in result.summary.cases.iter_mut() {
        let file = format!("{}.csv", c.name);
        if written.contains(&file) {
            c.csv = Some(file);
        }
    }
}

/// The files of a finished study besides its case CSVs: `summary.json` (naming the case CSVs
/// in `written`), its run table (`runs.parquet`, `runs.csv`, `points.json`), Fig. 2, the
/// obstacle outputs, and the report on standard output unless `quiet`. Shared by `ptc run` and
/// by `ptc merge` of a study without `[sweep]`. `figure`: the outcome of Fig. 2 where it was
/// already written while the study ran ([`crate::figures::EarlyFig2`]); `None` draws it here.
#[allow(clippy::too_many_arguments)]
pub fn write_study(
    built: &BuiltScenario,
    result: &mut StudyResult,
    table: &ptc::study::RunTable,
    written: &[String],
    out: &Path,
    manifest: &mut files::Manifest,
    quiet: bool,
    figure: Option<Result<()>>,
) -> Result<()> {
    set_csv_names(result, written);
    files::write_json(&out.join("summary.json"), &result.summary)?;
    manifest.add("summary.json");
    crate::sweep_cmd::write_table(table, out, false, manifest)?;
    if built.spec().output.figure {
        match figure {
            Some(written) => written?,
            None => crate::figures::write_fig2(built, result, out)?,
        }
        manifest.add("figure.png");
        manifest.add("figure.svg");
    }
    if !quiet {
        print_report(built, &result.summary, out)?;
    }
    for f in crate::obstacle_outputs::write(built, result, out, quiet)? {
        manifest.add(&f);
    }
    Ok(())
}

/// Locks a mutex, also one a panicking thread left poisoned (its data stays usable: a list of
/// names, a figure's state).
pub(crate) fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.3e}"))
}

fn print_report(built: &BuiltScenario, s: &Summary, out: &Path) -> Result<()> {
    sayln!(
        "scenario {}: τ = {} s, switching at {}",
        built.name(),
        s.tau,
        fmt_opt(s.t_switch)
    )?;
    sayln!(
        "{:<16} {:>14} {:>14} {:>14} {:>8} {:>9}  status",
        "case",
        "‖e‖ at t_s",
        "‖e‖ at τ",
        "‖e‖ at end",
        "steps",
        "wall ms"
    )?;
    for c in &s.cases {
        sayln!(
            "{:<16} {:>14} {:>14} {:>14} {:>8} {:>9.2}  {}",
            c.name,
            fmt_opt(c.error_at_switch),
            fmt_opt(c.error_at_tau),
            fmt_opt(c.error_at_end),
            c.steps,
            c.wall_seconds * 1e3,
            c.status
        )?;
    }
    if let Some(mc) = &s.monte_carlo {
        sayln!(
            "Monte Carlo: {} disturbed runs per controller in {:.2} s (all cases)",
            mc.runs,
            mc.wall_seconds
        )?;
        for (name, p) in [("itc", &mc.itc), ("ptc", &mc.ptc)] {
            if let Some(p) = p {
                sayln!(
                    "  {name}: ‖q − q_d‖ at τ  p50 {}  p95 {}  max {}  failed {}",
                    fmt_opt(p.p50),
                    fmt_opt(p.p95),
                    fmt_opt(p.max),
                    p.failed_runs
                )?;
            }
        }
    }
    sayln!("outputs in {}", out.display())?;
    Ok(())
}
