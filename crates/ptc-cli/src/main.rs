//! `ptc`: prescribed-time control of Euler–Lagrange systems from the command line.
//!
//! A thin shell over the `ptc` library: scenario files (TOML), simulations, Monte Carlo studies,
//! figures, design tools and robot models.

mod design_cmd;
mod figures;
mod files;
mod model_cmd;
mod obstacle_outputs;
mod out;
mod run;
mod sweep_cmd;

use out::{say, sayln};

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use ptc::scenario::{self, BuiltScenario, Scenario};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

/// Prescribed-time control of Euler–Lagrange systems (Shakouri & Assadian).
///
/// A prescribed-time controller (PTC) drives a robot to its goal at a time τ you choose, whatever the
/// initial state, rejecting disturbances whose bound nobody knows. It is obtained from an ordinary
/// controller (the ITC) by the time-scale substitution of the paper's eq. 19.
#[derive(Parser)]
#[command(name = "ptc", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: ITC and PTC, nominal and disturbed, a Monte Carlo study, CSV files,
    /// summary.json and the figure.
    ///
    /// Without a file it runs the built-in scenario `paper-fig2` (the paper's Section IV-B example and
    /// its Fig. 2). Outputs go to `ptc-out/<scenario>` unless `--out` is given.
    Run {
        /// Scenario file (TOML), or the name of a built-in scenario (see `ptc scenarios`).
        scenario: Option<String>,
        /// Output directory (default: ptc-out/SCENARIO-NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Number of disturbed Monte Carlo runs per controller (overrides the scenario).
        #[arg(long)]
        runs: Option<usize>,
        /// Seed of the Monte Carlo study (overrides the scenario); run i uses a seed derived from it
        /// and i, so results do not depend on the thread count.
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar and no report on standard output.
        #[arg(long, short)]
        quiet: bool,
        /// Run only shard K of N (0 ≤ K < N; e.g. `--shard $SLURM_ARRAY_TASK_ID/16`): a
        /// deterministic slice of the runs, balanced by expected cost; writes its run table
        /// (runs.parquet, runs.csv) for `ptc merge`. A scenario with [sweep] always writes the
        /// run table, points.json and sweep.png/svg.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
    },
    /// Merge the run tables of shards 0..N of one study (`ptc run --shard K/N`) into the
    /// outputs of the whole study: runs.parquet, runs.csv, points.json, sweep.png/svg, exactly
    /// as an unsharded run writes them. Refuses missing, duplicated or mismatched shards.
    Merge {
        /// The shard output directories.
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// No report on standard output.
        #[arg(long, short)]
        quiet: bool,
    },
    /// List the built-in scenarios.
    Scenarios,
    /// Built-in scenarios: `ptc scenario show NAME` prints one as TOML to copy and edit.
    Scenario {
        #[command(subcommand)]
        action: ScenarioAction,
    },
    /// Load a robot from its URDF and print its model; `--check REF.json` compares its dynamics with
    /// reference values (e.g. from Pinocchio) and exits non-zero above the tolerance.
    Model {
        /// URDF file, or `builtin:panda` / `builtin:double-pendulum`.
        urdf: String,
        /// Reference file: {"joints", "gravity", "samples": [{"q","v","a","M","C","g","nle","tau"}]}.
        #[arg(long)]
        check: Option<PathBuf>,
        /// Largest relative error accepted by --check.
        #[arg(long, default_value_t = 1e-9)]
        tol: f64,
    },
    /// Design the PTC by the paper's Algorithm 1 for a scenario's nominal model and ITC: print a
    /// report of every step and write a scenario with the designed PTC that `ptc run` accepts.
    ///
    /// Exits non-zero, saying why with the numbers, when the linearised ITC is not Hurwitz, when
    /// no candidate time-scale function satisfies Assumption 1, or when the torque limit is below
    /// what any ε allows.
    Design {
        /// Scenario file (TOML), or the name of a built-in scenario.
        scenario: String,
        /// Prescribed time τ (s); the scenario's if absent.
        #[arg(long)]
        tau: Option<f64>,
        /// Largest torque |u_i| (N·m, per joint) the PTC may need before switching; ε is the
        /// smallest that keeps the predicted peak under it.
        #[arg(long)]
        torque_limit: Option<f64>,
        /// Accuracy ‖[q − q_d; q̇]‖ at which the gains stop growing (becomes σ).
        #[arg(long)]
        accuracy: Option<f64>,
        /// Where to write the designed scenario (default: ptc-out/NAME-designed.toml).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Horizon (s) of the ITC run on which Assumption 1 is checked (default: from the
        /// linearisation's slowest eigenvalue).
        #[arg(long)]
        itc_horizon: Option<f64>,
        /// Control period T (s) of the sampled loop the PTC will run in: prints the spectral
        /// radius of the zero-order-hold closed loop after the switch and along the gain schedule,
        /// and designs ε for it (the designed scenario gets a [sampling] section).
        #[arg(long)]
        sample_period: Option<f64>,
        /// Computational delay of the sampled loop, in whole samples (with --sample-period).
        #[arg(long, default_value_t = 0)]
        delay: usize,
        /// Margin: ε keeps the spectral radius after the switch at or below 1 − margin.
        #[arg(long, default_value_t = 0.02)]
        margin: f64,
        /// Write the report as JSON to this file (with "sampled" when --sample-period is given).
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Predict the PTC of a scenario from one simulation of its nominal ITC (Theorem 3) with the
    /// torque bound of the Remark after Theorem 3, and compare with a direct PTC simulation:
    /// CSV files, assess.json and a plot.
    Assess {
        /// Scenario file (TOML), or the name of a built-in scenario.
        scenario: String,
        /// Output directory (default: ptc-out/SCENARIO-NAME/assess).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also analyse the PTC in a sampled loop of this period (s); written to assess.json as
        /// "sampled".
        #[arg(long)]
        sample_period: Option<f64>,
        /// Computational delay of the sampled loop, in whole samples.
        #[arg(long, default_value_t = 0)]
        delay: usize,
        /// Margin of the spectral radius after switching (`≤ 1 − margin`).
        #[arg(long, default_value_t = 0.02)]
        margin: f64,
    },
}

#[derive(Subcommand)]
enum ScenarioAction {
    /// Print a built-in scenario as TOML.
    Show {
        /// Name of the built-in scenario.
        name: String,
    },
}

/// A scenario file or built-in, and the name errors give it.
fn load_scenario(arg: Option<&str>) -> Result<(Scenario, String)> {
    let (sc, origin) = match arg {
        None => (
            Scenario::builtin("paper-fig2"),
            "builtin:paper-fig2".to_string(),
        ),
        Some(s) => {
            let p = PathBuf::from(s);
            if p.exists() {
                (Scenario::from_file(&p), p.display().to_string())
            } else if scenario::builtin_names().contains(&s) {
                (Scenario::builtin(s), format!("builtin:{s}"))
            } else {
                bail!("`{s}` is neither a scenario file nor a built-in scenario (see `ptc scenarios`)")
            }
        }
    };
    let sc = sc.with_context(|| format!("in scenario file {origin}"))?;
    Ok((sc, origin))
}

/// Builds a scenario; errors name its file.
fn build(sc: &Scenario, origin: &str) -> Result<BuiltScenario> {
    sc.build()
        .with_context(|| format!("in scenario file {origin}"))
}

/// Set by the first Ctrl-C (SIGINT) or SIGTERM during `ptc run`: no further run starts, the runs
/// in progress stop at their next step, and what finished is written.
static INTERRUPTED: std::sync::LazyLock<ptc::sim::CancelFlag> =
    std::sync::LazyLock::new(ptc::sim::CancelFlag::new);

/// Whether a first interrupt has been seen (a second one stops at once).
static INTERRUPTED_ONCE: AtomicBool = AtomicBool::new(false);

/// The most worker threads `--threads` may ask for.
const MAX_THREADS: usize = 1024;

/// Exit status after an interrupt (128 + SIGINT).
const EXIT_INTERRUPTED: u8 = 130;

/// For `ptc run`: the first Ctrl-C (or SIGTERM, or SIGHUP) stops cleanly (no further run starts,
/// the runs in progress stop at their next step, finished cases are kept); a second one stops at
/// once. Other commands keep the default (stop at once; their files are written atomically, so
/// none is left torn).
fn catch_interrupts() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED_ONCE.swap(true, Ordering::SeqCst) {
            eprintln!("interrupted again: stopping at once");
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
        INTERRUPTED.cancel();
        eprintln!("interrupted: stopping the runs in progress, then writing what finished");
    });
}

fn main() -> std::process::ExitCode {
    match real_main() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn real_main() -> Result<std::process::ExitCode> {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version through `say!`, so that a failing standard output is an error
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) =>
        {
            say!("{}", e.render())?;
            return Ok(std::process::ExitCode::SUCCESS);
        }
        Err(e) => e.exit(),
    };
    match cli.command {
        Command::Run {
            scenario,
            out,
            runs,
            seed,
            threads,
            quiet,
            shard,
        } => {
            let shard: Option<ptc::study::Shard> = shard
                .map(|s| s.parse().with_context(|| format!("--shard {s}")))
                .transpose()?;
            let (mut sc, origin) = load_scenario(scenario.as_deref())?;
            if let Some(r) = runs {
                if r == 0 && sc.cases.disturbed {
                    bail!(
                        "--runs 0: must be at least 1, because the disturbed cases are run 0 \
                         (set `disturbed = false` in the scenario's [cases] for no disturbed runs)"
                    );
                }
                sc.monte_carlo.runs = r;
            }
            if let Some(s) = seed {
                sc.monte_carlo.seed = s;
            }
            let out = out.unwrap_or_else(|| PathBuf::from("ptc-out").join(&sc.name));
            let mut pool = rayon::ThreadPoolBuilder::new();
            if let Some(t) = threads {
                if !(1..=MAX_THREADS).contains(&t) {
                    bail!("--threads {t}: must be in 1..={MAX_THREADS}");
                }
                pool = pool.num_threads(t);
            }
            let pool = pool.build().context("cannot start the worker threads")?;
            if shard.is_some() || sc.sweep.is_some() {
                catch_interrupts();
                let r =
                    pool.install(|| sweep_cmd::run(&sc, &origin, shard, &out, quiet, &INTERRUPTED));
                return match r {
                    Err(e) if INTERRUPTED.is_cancelled() => {
                        eprintln!("error: {e:#}");
                        Ok(std::process::ExitCode::from(EXIT_INTERRUPTED))
                    }
                    r => r.map(|_| std::process::ExitCode::SUCCESS),
                };
            }
            let built = build(&sc, &origin)?;
            catch_interrupts();
            let res = pool.install(|| {
                run::run(
                    &built,
                    &run::RunOptions {
                        out,
                        quiet,
                        cancel: &INTERRUPTED,
                    },
                )
            })?;
            let failures = res.failures();
            if res.interrupted {
                Ok(std::process::ExitCode::from(EXIT_INTERRUPTED))
            } else if failures.is_empty() {
                Ok(std::process::ExitCode::SUCCESS)
            } else {
                for f in &failures {
                    eprintln!("error: {f} (the trajectory up to then is written)");
                }
                Ok(std::process::ExitCode::from(1))
            }
        }
        Command::Merge { dirs, out, quiet } => {
            sweep_cmd::merge(&dirs, &out, quiet)?;
            Ok(std::process::ExitCode::SUCCESS)
        }
        Command::Scenarios => {
            for name in scenario::builtin_names() {
                let sc = Scenario::builtin(name)?;
                sayln!("{name:<18} {}", sc.description)?;
            }
            Ok(std::process::ExitCode::SUCCESS)
        }
        Command::Scenario {
            action: ScenarioAction::Show { name },
        } => {
            say!("{}", scenario::builtin_text(&name)?)?;
            Ok(std::process::ExitCode::SUCCESS)
        }
        Command::Design {
            scenario,
            tau,
            torque_limit,
            accuracy,
            out,
            itc_horizon,
            sample_period,
            delay,
            margin,
            json,
        } => {
            let (sc, origin) = load_scenario(Some(&scenario))?;
            let built = sc
                .build_for_design()
                .with_context(|| format!("in scenario file {origin}"))?;
            design_cmd::design(
                &built,
                &design_cmd::DesignArgs {
                    tau,
                    torque_limit,
                    accuracy,
                    out,
                    itc_horizon,
                    sample_period,
                    delay,
                    margin,
                    json,
                },
            )?;
            Ok(std::process::ExitCode::SUCCESS)
        }
        Command::Assess {
            scenario,
            out,
            sample_period,
            delay,
            margin,
        } => {
            let (sc, origin) = load_scenario(Some(&scenario))?;
            let out = out.unwrap_or_else(|| PathBuf::from("ptc-out").join(&sc.name).join("assess"));
            let sampled = sample_period.map(|t| (t, delay, margin));
            design_cmd::assess_cmd(&build(&sc, &origin)?, &out, sampled)?;
            Ok(std::process::ExitCode::SUCCESS)
        }
        Command::Model { urdf, check, tol } => {
            ptc::plant::urdf::reference::check_tolerance("--tol", tol)?;
            let model = scenario::load_urdf(&urdf, std::path::Path::new("."))?;
            say!("{}", model_cmd::describe(&model))?;
            if let Some(reference) = check {
                let report = model_cmd::check(&model, &reference, tol)?;
                sayln!("{report}")?;
                if !report.passed(tol) {
                    eprintln!("error: largest relative error above --tol = {tol:e}");
                    return Ok(std::process::ExitCode::from(1));
                }
            }
            Ok(std::process::ExitCode::SUCCESS)
        }
    }
}
