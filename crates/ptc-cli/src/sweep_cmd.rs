//! `ptc run` of a sweep or of one shard, and `ptc merge`: the run table (Parquet and CSV), the
//! summary per point and the sweep figure, all from the library's [`ptc::study::Sweep`].

use crate::files;
use crate::out::sayln;
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use ptc::scenario::Scenario;
use ptc::study::{RunTable, Shard, Sweep};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The run table of a whole study or of one shard.
pub const TABLE_PARQUET: &str = "runs.parquet";
/// The same table as CSV.
pub const TABLE_CSV: &str = "runs.csv";
/// The summary per point (whole studies only).
pub const POINTS_JSON: &str = "points.json";

/// Runs `shard` of the scenario's sweep (the whole study when `None`) and writes its outputs
/// into `out`: `runs.parquet` and `runs.csv`, and for the whole study also `points.json` and
/// `sweep.png`/`sweep.svg` (when the scenario's `[output] figure` is on and it has a sweep). Returns the number of
/// failed runs (they are rows of the table).
pub fn run(
    sc: &Scenario,
    origin: &str,
    shard: Option<Shard>,
    out: &Path,
    quiet: bool,
    cancel: &ptc::sim::CancelFlag,
) -> Result<usize> {
    let start = Instant::now();
    let sweep = Sweep::new(sc).with_context(|| format!("in scenario file {origin}"))?;
    sweep
        .validate()
        .with_context(|| format!("in scenario file {origin}"))?;
    let shard = shard.unwrap_or(Shard::WHOLE);
    let _lock = files::lock_dir(out)?;
    let mut manifest = files::Manifest::take_over(out)?;
    let runs = sweep.shard_runs(shard).len();
    let bar = if !quiet && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(runs as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {pos}/{len} runs ({elapsed}, eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_message(format!("{} shard {shard}", sc.name));
        b
    } else {
        ProgressBar::hidden()
    };
    let tick = || bar.inc(1);
    let table = sweep.run(shard, Some(&tick), Some(cancel));
    bar.finish_and_clear();
    let table = table?;
    write_table(&table, out, sc.output.figure, &mut manifest)?;
    manifest.save()?;
    let failed = table.rows.iter().filter(|r| r.failure.is_some()).count();
    if failed > 0 {
        // the table is complete (failed runs are rows): the exit status stays 0
        eprintln!(
            "warning: {failed} of {} runs failed (rows with a failure in {TABLE_CSV})",
            table.rows.len()
        );
    }
    if !quiet {
        sayln!(
            "scenario {}: shard {shard}: {} runs of {} ({} points) in {:.2} s, {failed} failed",
            sc.name,
            table.rows.len(),
            sweep.len(),
            sweep.points().len(),
            start.elapsed().as_secs_f64()
        )?;
        sayln!("outputs in {}", out.display())?;
    }
    Ok(failed)
}

/// Writes a table's files into `out` (see [`run`]).
pub fn write_table(
    table: &RunTable,
    out: &Path,
    figure: bool,
    manifest: &mut files::Manifest,
) -> Result<()> {
    let parquet = table.to_parquet()?;
    files::write_atomic(&out.join(TABLE_PARQUET), |w| {
        std::io::Write::write_all(w, &parquet)
    })?;
    manifest.add(TABLE_PARQUET);
    files::write_text(&out.join(TABLE_CSV), &table.to_csv())?;
    manifest.add(TABLE_CSV);
    if table.meta.shard == Shard::WHOLE {
        files::write_json(&out.join(POINTS_JSON), &table.summary())?;
        manifest.add(POINTS_JSON);
        // the figure draws against the swept parameters: none for a plain scenario
        if figure && !table.parameters.is_empty() {
            let fig = ptc_plot::figures::sweep(table);
            ptc_plot::render(&fig, &out.join("sweep.png"), &out.join("sweep.svg"))?;
            manifest.add("sweep.png");
            manifest.add("sweep.svg");
            if let Some(fig) = ptc_plot::figures::heatmap(table) {
                ptc_plot::render(&fig, &out.join("heatmap.png"), &out.join("heatmap.svg"))?;
                manifest.add("heatmap.png");
                manifest.add("heatmap.svg");
            }
        }
    }
    Ok(())
}

/// `ptc merge DIR... --out OUT`: reads `runs.parquet` of every shard directory, merges them
/// (refusing missing, duplicated or mismatched shards) and writes the whole study's outputs into
/// `out`, exactly as `ptc run` without `--shard` writes them.
pub fn merge(dirs: &[PathBuf], out: &Path, quiet: bool) -> Result<()> {
    if dirs.is_empty() {
        bail!("ptc merge: give the shard directories (each with a {TABLE_PARQUET})");
    }
    let mut tables = Vec::with_capacity(dirs.len());
    let mut names = Vec::with_capacity(dirs.len());
    for d in dirs {
        let f = d.join(TABLE_PARQUET);
        if !f.is_file() {
            bail!(
                "{} has no {TABLE_PARQUET}: not a finished shard (a shard writes its table only \
                 when all its runs are done; rerun it)",
                d.display()
            );
        }
        tables.push(RunTable::read_parquet(&f)?);
        names.push(d.display().to_string());
    }
    let merged = ptc::study::merge(tables, &names)?;
    let sc = Scenario::from_toml_str(&merged.meta.scenario)
        .context("merge: the shards' scenario does not read with this ptc")?;
    let _lock = files::lock_dir(out)?;
    let mut manifest = files::Manifest::take_over(out)?;
    if sc.sweep.is_some() {
        write_table(&merged, out, sc.output.figure, &mut manifest)?;
    } else {
        // a study without [sweep]: also its summary, case CSVs and figures, as `ptc run` writes
        // them; the runs they draw are simulated again (deterministic, so the same runs)
        let built = sc
            .build()
            .context("merge: the shards' scenario does not build with this ptc")?;
        let mut result = ptc::study::from_table(&built, &merged)?;
        let mut written = Vec::new();
        if sc.output.csv {
            for c in result.written() {
                let file = format!("{}.csv", c.case.name());
                files::write_trajectory(&out.join(&file), &c.solution.trajectory)?;
                manifest.add(&file);
                written.push(file);
            }
        }
        crate::run::write_study(
            &built,
            &mut result,
            &merged,
            &written,
            out,
            &mut manifest,
            quiet,
            None,
        )?;
    }
    manifest.save()?;
    let failed = merged.rows.iter().filter(|r| r.failure.is_some()).count();
    if failed > 0 {
        eprintln!(
            "warning: {failed} of {} runs failed (rows with a failure in {TABLE_CSV})",
            merged.rows.len()
        );
    }
    if !quiet {
        sayln!(
            "merged {} shards: {} runs; outputs in {}",
            dirs.len(),
            merged.rows.len(),
            out.display()
        )?;
    }
    Ok(())
}
