//! `ptc design` (Algorithm 1) and `ptc assess` (Theorem 3 and the torque bound of the Remark after
//! it): design tools that work on a scenario's nominal model and ITC.

use crate::files;
use crate::out::{say, sayln};
use anyhow::{Context, Result};
use ptc::design::{design_ptc, Assessment, DesignOptions, DesignReport, DESIGN_TOLERANCES};
use ptc::scenario::{BuiltScenario, Scenario};
use ptc::sim::simulate;
use ptc::study::peak_torque_split;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `ptc design`.
#[derive(Debug, Clone, Default)]
pub struct DesignArgs {
    /// `τ` (s); the scenario's if absent.
    pub tau: Option<f64>,
    /// Torque limit (N·m), per joint.
    pub torque_limit: Option<f64>,
    /// Accuracy `‖[q − q_d; q̇]‖` (σ).
    pub accuracy: Option<f64>,
    /// Where the designed scenario is written.
    pub out: Option<PathBuf>,
    /// Horizon of the ITC run on which Assumption 1 is checked (s); automatic if absent.
    pub itc_horizon: Option<f64>,
    /// Control period (s) to design for: the sampled-loop analysis and its `ε`.
    pub sample_period: Option<f64>,
    /// Computational delay of the sampled loop (whole samples).
    pub delay: usize,
    /// Margin of the spectral radius after switching (`≤ 1 − margin`).
    pub margin: f64,
    /// Where to write the report as JSON.
    pub json: Option<PathBuf>,
}

/// The machine-readable report of `ptc design --json`.
#[derive(Serialize)]
struct DesignJson<'a> {
    scenario: &'a str,
    tau: f64,
    t0: f64,
    branch: &'static str,
    mapping: &'a ptc::mapping::MappingSpec,
    mapping_text: String,
    epsilon: f64,
    epsilon_rule: &'a str,
    sigma: Option<f64>,
    t_switch: Option<f64>,
    predicted_peak_torque: f64,
    assumption1_holds: bool,
    designed_scenario: String,
    sampled: Option<SampledJson>,
}

#[derive(Serialize)]
struct SampledJson {
    period: f64,
    delay: usize,
    margin: f64,
    spectral_radius_after_switch: f64,
    max_spectral_radius_before_switch: f64,
    stable: bool,
    smallest_epsilon: Option<f64>,
    largest_kappa_dot: Option<f64>,
    unstable_below_epsilon: Option<f64>,
    epsilon_used: f64,
}

fn print_sampled(a: &ptc::design::SampledAnalysis, what: &str) -> Result<()> {
    let f = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.6} s"));
    sayln!(
        "sampled {what}: T = {} s, delay {} samples: spectral radius {:.6} after the switch at t = {} s, \
         at most {:.6} before it: {}",
        a.period,
        a.delay,
        a.spectral_radius_after_switch,
        a.t_switch,
        a.max_spectral_radius_before_switch,
        if a.stable { "stable" } else { "UNSTABLE" }
    )?;
    sayln!(
        "        smallest ε with spectral radius ≤ 1 − {} = {}: {} (κ̇ at the switch {}); unstable for ε < {}",
        a.margin,
        1.0 - a.margin,
        f(a.smallest_epsilon),
        a.largest_kappa_dot.map_or("—".into(), |k| format!("{k:.3}")),
        f(a.unstable_below_epsilon)
    )?;
    Ok(())
}

/// Algorithm 1's options from a scenario: `τ`, `t0`, and the command's limits.
pub fn design_options(built: &BuiltScenario, args: &DesignArgs) -> DesignOptions {
    let mut o = DesignOptions::new(args.tau.unwrap_or(built.spec().ptc.tau));
    o.itc_horizon = args.itc_horizon;
    o.t0 = built.ptc_t0();
    o.torque_limit = args.torque_limit;
    o.accuracy = args.accuracy;
    o
}

/// Runs Algorithm 1 on a scenario's nominal model and ITC; returns the report.
pub fn run_design(built: &BuiltScenario, args: &DesignArgs) -> Result<DesignReport> {
    let opts = design_options(built, args);
    let d = design_ptc(
        built.nominal().clone(),
        built.itc().clone(),
        built.q0(),
        built.dq0(),
        &opts,
    )
    .context("Algorithm 1 (PTC design) failed")?;
    Ok(d.report)
}

/// `ptc design`: prints the report and writes the designed scenario.
pub fn design(built: &BuiltScenario, args: &DesignArgs) -> Result<PathBuf> {
    let sc = built.spec();
    let report = run_design(built, args)?;
    say!("{report}")?;
    let mut designed = sc.with_designed_ptc(&report);
    let mut sampled = None;
    if let Some(period) = args.sample_period {
        let before = designed
            .build()
            .context("the designed scenario does not build")?
            .analyze_sampling(period, args.delay, args.margin)?;
        print_sampled(&before, "check of the design")?;
        let eps = match (before.smallest_epsilon, before.unstable_below_epsilon) {
            (Some(e), _) => e.max(report.epsilon),
            (None, Some(lim)) => {
                sayln!(
                    "warning: no ε gives a spectral radius ≤ {} at T = {period} s; ε = 1.1 × the stability limit",
                    1.0 - args.margin
                )?;
                (1.1 * lim).max(report.epsilon)
            }
            (None, None) => anyhow::bail!(
                "the PTC is unstable at the control period T = {period} s (delay {}) from t0 on: \
                 no ε helps, the ITC itself is too fast for this period",
                args.delay
            ),
        };
        if eps >= designed.ptc.tau {
            anyhow::bail!(
                "at the control period T = {period} s the PTC needs ε = {eps} s ≥ τ = {} s: \
                 choose a longer τ or a shorter period",
                designed.ptc.tau
            );
        }
        designed.ptc.switching.epsilon = Some(eps);
        designed.description = format!("{}; ε for T = {period} s", designed.description);
        designed.sampling = Some(ptc::scenario::SamplingSpec {
            period,
            delay: args.delay,
            resolution: Vec::new(),
            velocity: ptc::scenario::VelocitySpec::Measured,
            filter: None,
            position_noise: 0.0,
            velocity_noise: 0.0,
            jitter: 0.0,
        });
        let after = designed
            .build()
            .context("the designed scenario does not build")?
            .analyze_sampling(period, args.delay, args.margin)?;
        sayln!("sampled ε = {eps} s for the control period T = {period} s")?;
        print_sampled(&after, "designed PTC")?;
        sampled = Some(SampledJson {
            period,
            delay: args.delay,
            margin: args.margin,
            spectral_radius_after_switch: after.spectral_radius_after_switch,
            max_spectral_radius_before_switch: after.max_spectral_radius_before_switch,
            stable: after.stable,
            smallest_epsilon: before.smallest_epsilon,
            largest_kappa_dot: before.largest_kappa_dot,
            unstable_below_epsilon: before.unstable_below_epsilon,
            epsilon_used: eps,
        });
    }
    let text = designed.to_toml()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("ptc-out").join(format!("{}.toml", designed.name)));
    if let Some(dir) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create directory {}", dir.display()))?;
    }
    let header = format!(
        "# Scenario with the PTC designed by `ptc design` (Algorithm 1) from `{}`.\n# Run it with `ptc run {}`.\n",
        sc.name,
        out.display()
    );
    files::write_text(&out, &(header + &text))?;
    // the written file must load
    let loaded = Scenario::from_file(&out)
        .and_then(|s| s.build())
        .with_context(|| format!("the designed scenario {} does not load", out.display()))?;
    post_switch_check(&loaded, &report, args.torque_limit)?;
    if let Some(path) = &args.json {
        let j = DesignJson {
            scenario: &sc.name,
            tau: report.tau,
            t0: report.t0,
            branch: match report.branch {
                ptc::design::Branch::Exponential => "exponential",
                ptc::design::Branch::FamilySearch => "family-search",
            },
            mapping: &report.mapping,
            mapping_text: report.mapping.to_string(),
            epsilon: designed.ptc.switching.epsilon.unwrap_or(report.epsilon),
            epsilon_rule: &report.epsilon_rule,
            sigma: report.sigma,
            t_switch: designed
                .ptc
                .switching
                .epsilon
                .map(|e| report.t0 + report.tau - e),
            predicted_peak_torque: report.peak_torque().value,
            assumption1_holds: report.assumption.holds,
            designed_scenario: out.display().to_string(),
            sampled,
        };
        files::write_json(path, &j)?;
        sayln!("report written to {}", path.display())?;
    }
    sayln!("designed scenario written to {}", out.display())?;
    Ok(out)
}

/// Simulates the designed PTC on the nominal model over the scenario's horizon and prints its peak
/// torque before and after the switch: the prediction covers only the time before it (after it
/// the gains are frozen and Theorem 3's mapping no longer holds).
fn post_switch_check(built: &BuiltScenario, r: &DesignReport, limit: Option<f64>) -> Result<()> {
    let mut plant = built.nominal().clone();
    let mut ctrl = built.ptc_controller()?;
    let mut opts = built.sim_options().clone();
    opts.tol = DESIGN_TOLERANCES;
    opts.t_end = opts.t_end.max(built.t_tau());
    let sol = simulate(
        &mut plant,
        &mut ctrl,
        &built.no_disturbance(),
        built.q0(),
        built.dq0(),
        &opts,
    )?;
    let ts = sol.t_switch.or(r.t_switch()).unwrap_or(f64::INFINITY);
    let (before, after) = peak_torque_split(&sol.trajectory, ts);
    sayln!(
        "check   designed PTC simulated on the nominal model to t = {} s: peak torque {before:.6} N·m before the switch, \
         {after:.6} N·m after it (frozen gains, not predicted)",
        opts.t_end
    )?;
    if let Some(u) = limit.filter(|&u| after > u) {
        sayln!(
            "warning: after the switch the frozen-gain PTC needs {after:.6} N·m > the torque limit {u} N·m; \
             the limit is only guaranteed before the switch"
        )?;
    }
    Ok(())
}

/// What `ptc assess` measured.
#[derive(Debug, Clone, Serialize)]
pub struct AssessSummary {
    /// Scenario name.
    pub scenario: String,
    /// `τ` (s).
    pub tau: f64,
    /// Predicted switching time (s).
    pub t_switch_predicted: Option<f64>,
    /// Switching time of the direct simulation (s).
    pub t_switch_simulated: Option<f64>,
    /// Samples compared (before switching).
    pub samples: usize,
    /// Largest `|q_pred − q_sim|` (rad).
    pub max_q_error: f64,
    /// Largest `|q̇_pred − q̇_sim|` (rad/s).
    pub max_dq_error: f64,
    /// Predicted peak `max_i |u_i|` before switching (N·m).
    pub predicted_peak_torque: f64,
    /// Its joint (1-based).
    pub predicted_peak_joint: usize,
    /// Its PTC time (s).
    pub predicted_peak_time: f64,
    /// Its ITC time (s).
    pub predicted_peak_itc_time: Option<f64>,
    /// Simulated peak `max_i |u_i|` on the same samples (N·m).
    pub simulated_peak_torque: f64,
    /// Simulated peak over the whole run, after switching too (N·m).
    pub simulated_peak_torque_whole_run: f64,
    /// The bound `‖g‖ + ‖f̃‖/μ̇² − (μ̈/μ̇³)‖M‖‖q̇‖` (largest over the samples, N·m).
    pub torque_bound: f64,
    /// The PTC in a sampled loop, with `--sample-period`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampled: Option<ptc::design::SampledAnalysis>,
}

fn write_predicted_csv(path: &Path, a: &Assessment) -> Result<()> {
    files::write_atomic(path, |w| {
        let n = a.n;
        let mut h = vec!["t".to_string(), "t_itc".into(), "kappa_dot".into()];
        for p in ["q", "dq", "u"] {
            for i in 1..=n {
                h.push(format!("{p}{i}"));
            }
        }
        h.extend(
            ["u_bound", "l_tilde_norm", "l_tilde_bound", "error_norm"]
                .iter()
                .map(|s| s.to_string()),
        );
        writeln!(w, "{}", h.join(","))?;
        for k in 0..a.len() {
            write!(w, "{},{},{}", a.s[k], a.t_itc[k], a.kappa_dot[k])?;
            for v in a.q_at(k).iter().chain(a.qd_at(k)).chain(a.u_at(k)) {
                write!(w, ",{v}")?;
            }
            writeln!(
                w,
                ",{},{},{},{}",
                a.u_bound[k], a.l_tilde_norm[k], a.l_tilde_bound[k], a.error_norm[k]
            )?;
        }
        Ok(())
    })
}

/// `ptc assess`: simulates the nominal ITC once, predicts the PTC (Theorem 3) and its torque bound,
/// simulates the PTC directly for comparison (on the nominal model, with the design tolerances),
/// and writes `predicted-ptc.csv`, `simulated-ptc.csv`, `assess.json` and `assess.png`/`.svg`.
pub fn assess_cmd(
    built: &BuiltScenario,
    out: &Path,
    sampled: Option<(f64, usize, f64)>,
) -> Result<AssessSummary> {
    let sc = built.spec();
    // as `ptc run`: the directory is locked while written, and files of an earlier run removed
    let _lock = files::lock_dir(out)?;
    let mut manifest = files::Manifest::take_over(out)?;
    let r = ptc::study::assess_scenario(built).context("`ptc assess`")?;
    let (a, sol, cmp) = (&r.assessment, &r.simulation, &r.comparison);
    let (samples, eq, edq, sim_peak) = (
        cmp.samples,
        cmp.max_q_error,
        cmp.max_dq_error,
        cmp.simulated_peak_torque,
    );
    let summary = AssessSummary {
        scenario: sc.name.clone(),
        tau: sc.ptc.tau,
        t_switch_predicted: a.t_switch,
        t_switch_simulated: sol.t_switch,
        samples,
        max_q_error: eq,
        max_dq_error: edq,
        predicted_peak_torque: a.peak.value,
        predicted_peak_joint: a.peak.joint + 1,
        predicted_peak_time: a.peak.at,
        predicted_peak_itc_time: a.peak.at_itc,
        simulated_peak_torque: sim_peak,
        simulated_peak_torque_whole_run: sol.max_abs_torque.iter().copied().fold(0.0, f64::max),
        torque_bound: a.bound_peak,
        sampled: match sampled {
            Some((t, k, m)) => Some(built.analyze_sampling(t, k, m)?),
            None => None,
        },
    };
    write_predicted_csv(&out.join("predicted-ptc.csv"), a)?;
    files::write_trajectory(&out.join("simulated-ptc.csv"), &sol.trajectory)?;
    files::write_json(&out.join("assess.json"), &summary)?;
    ptc_plot::render(
        &ptc_plot::figures::assess(built, a, sol),
        &out.join("assess.png"),
        &out.join("assess.svg"),
    )?;
    for f in [
        "predicted-ptc.csv",
        "simulated-ptc.csv",
        "assess.json",
        "assess.png",
        "assess.svg",
    ] {
        manifest.add(f);
    }
    manifest.save()?;
    sayln!(
        "{}: PTC predicted from one nominal ITC run (Theorem 3), τ = {} s",
        sc.name,
        sc.ptc.tau
    )?;
    sayln!(
        "  predicted switch at {}, simulated at {}",
        a.t_switch.map_or("—".into(), |t| format!("{t:.6} s")),
        sol.t_switch.map_or("—".into(), |t| format!("{t:.6} s"))
    )?;
    sayln!(
        "  prediction vs direct simulation before switching ({samples} samples): max |Δq| = {eq:.3e} rad, max |Δq̇| = {edq:.3e} rad/s"
    )?;
    sayln!(
        "  peak torque before switching: predicted {:.6} N·m (joint {}, t = {:.4} s, ITC time {:.4} s), simulated {:.6} N·m",
        a.peak.value,
        a.peak.joint + 1,
        a.peak.at,
        a.peak.at_itc.unwrap_or(f64::NAN),
        sim_peak
    )?;
    sayln!(
        "  torque bound (Remark after Theorem 3): {:.6} N·m; simulated peak over the whole run (after switching too): {:.6} N·m",
        a.bound_peak, summary.simulated_peak_torque_whole_run
    )?;
    sayln!("  after the switch the gains are frozen and the prediction no longer applies")?;
    if let Some(a) = &summary.sampled {
        print_sampled(a, "loop")?;
    }
    sayln!("  written to {}", out.display())?;
    Ok(summary)
}
