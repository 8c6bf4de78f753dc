//! `ptc design` (Algorithm 1) and `ptc assess` (Theorem 3 and the torque bound of the Remark after
//! it): design tools that work on a scenario's nominal model and ITC.

use crate::plot::{self, Color, Figure, Marker, Panel, Series, SeriesStyle};
use crate::scenario::{FracTerm, ItcKind, MappingSpec, PlantSpec, Scenario, TanTerm};
use anyhow::{Context, Result};
use ptc::control::{ComputedTorque, PrescribedTime};
use ptc::design::{
    assess, design_ptc, Assessment, DesignOptions, DesignReport, MappingChoice, DESIGN_TOLERANCES,
};
use ptc::plant::EulerLagrange;
use ptc::sim::disturbance::NoDisturbance;
use ptc::sim::{simulate, Solution, Status};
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
}

/// The scenario's mapping spec for a designed time-scale function.
pub fn mapping_spec(m: &MappingChoice) -> MappingSpec {
    match m {
        MappingChoice::Exponential { alpha, x_norm } => MappingSpec::Exponential {
            alpha: *alpha,
            x_norm: *x_norm,
        },
        MappingChoice::Logarithmic { a } => MappingSpec::Logarithmic { a: vec![*a] },
        MappingChoice::Fractional { terms } => MappingSpec::Fractional {
            terms: terms
                .iter()
                .map(|&(a, b, c)| FracTerm { a, b, c })
                .collect(),
        },
        MappingChoice::Tangent { terms } => MappingSpec::Tangent {
            terms: terms.iter().map(|&(a, b)| TanTerm { a, b }).collect(),
        },
    }
}

/// Algorithm 1's options from a scenario: `τ`, `t0`, and Corollary 2's exact `Q` when the ITC is a
/// plain computed-torque law.
pub fn design_options(sc: &Scenario, args: &DesignArgs) -> Result<DesignOptions> {
    let tau = args.tau.unwrap_or(sc.ptc.tau);
    let mut o = DesignOptions::new(tau);
    o.itc_horizon = args.itc_horizon;
    o.t0 = sc.ptc_t0();
    o.torque_limit = args.torque_limit;
    o.accuracy = args.accuracy;
    if sc.itc.kind == ItcKind::ComputedTorque && sc.itc.joint_limits.is_empty() {
        let n = sc.initial.q.len();
        let ct = ComputedTorque::new(
            sc.itc.p.matrix("p", n)?,
            sc.itc.d.matrix("d", n)?,
            &sc.itc.goal,
        )?;
        o.closed_loop_matrix = Some(ct.closed_loop_matrix());
    }
    Ok(o)
}

/// Runs Algorithm 1 on a scenario's nominal model and ITC; returns the report.
pub fn run_design(sc: &Scenario, args: &DesignArgs) -> Result<DesignReport> {
    let model = sc.build_nominal().context("in [nominal]")?;
    let itc = sc.build_itc(model.dof()).context("in [itc]")?;
    let opts = design_options(sc, args)?;
    let d = design_ptc(model, itc, &sc.initial.q, &sc.initial.dq, &opts)
        .context("Algorithm 1 (PTC design) failed")?;
    Ok(d.report)
}

/// The scenario with the designed PTC (`[ptc]` replaced), with relative file paths made absolute
/// so the file can be written anywhere.
pub fn designed_scenario(sc: &Scenario, r: &DesignReport) -> Scenario {
    let mut d = sc.clone();
    d.name = format!("{}-designed", sc.name.trim_end_matches("-designed"));
    d.description = format!(
        "{} [PTC designed by Algorithm 1 ({}); ε = {} s{}]",
        sc.description,
        match r.branch {
            ptc::design::Branch::Exponential => "eq. A-7",
            ptc::design::Branch::FamilySearch => "family search",
        },
        r.epsilon,
        r.sigma.map_or(String::new(), |s| format!(", σ = {s}"))
    );
    d.ptc.tau = r.tau;
    d.ptc.mapping = mapping_spec(&r.mapping);
    d.ptc.scale_to_k1 = false;
    d.ptc.switching.epsilon = Some(r.epsilon);
    d.ptc.switching.sigma = r.sigma;
    let abs = |f: &mut String| {
        if !f.starts_with("builtin:") && Path::new(f.as_str()).is_relative() {
            *f = sc.base_dir.join(&*f).display().to_string();
        }
    };
    for p in std::iter::once(&mut d.plant).chain(d.nominal.as_mut()) {
        if let PlantSpec::Urdf { file, .. } = p {
            abs(file);
        }
    }
    if let crate::scenario::DisturbanceSpec::Csv { file } = &mut d.disturbance {
        abs(file);
    }
    d
}

/// `ptc design`: prints the report and writes the designed scenario.
pub fn design(sc: &Scenario, args: &DesignArgs) -> Result<PathBuf> {
    let report = run_design(sc, args)?;
    print!("{report}");
    let designed = designed_scenario(sc, &report);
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
    std::fs::write(&out, header + &text)
        .with_context(|| format!("cannot write {}", out.display()))?;
    // the written file must load
    let loaded = Scenario::from_file(&out)
        .with_context(|| format!("the designed scenario {} does not load", out.display()))?;
    post_switch_check(&loaded, &report, args.torque_limit)?;
    println!("designed scenario written to {}", out.display());
    Ok(out)
}

/// Simulates the designed PTC on the nominal model over the scenario's horizon and prints its peak
/// torque before and after the switch: the prediction covers only the time before it (after it
/// the gains are frozen and Theorem 3's mapping no longer holds).
fn post_switch_check(sc: &Scenario, r: &DesignReport, limit: Option<f64>) -> Result<()> {
    let model = sc.build_nominal()?;
    let n = model.dof();
    let mut plant = model.clone();
    let mut ctrl = sc.build_controller(true)?;
    let mut opts = sc.sim_options()?;
    opts.tol = DESIGN_TOLERANCES;
    opts.t_end = opts.t_end.max(sc.ptc_t0() + sc.ptc.tau);
    let sol = simulate(
        &mut plant,
        &mut ctrl,
        &NoDisturbance { n },
        &sc.initial.q,
        &sc.initial.dq,
        &opts,
    )?;
    let ts = sol.t_switch.or(r.t_switch()).unwrap_or(f64::INFINITY);
    let tr = &sol.trajectory;
    let (mut before, mut after) = (0.0f64, 0.0f64);
    for k in 0..tr.len() {
        let m = tr.u_at(k).iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if tr.t[k] <= ts {
            before = before.max(m);
        } else {
            after = after.max(m);
        }
    }
    println!(
        "check   designed PTC simulated on the nominal model to t = {} s: peak torque {before:.6} N·m before the switch, \
         {after:.6} N·m after it (frozen gains, not predicted)",
        opts.t_end
    );
    if let Some(u) = limit.filter(|&u| after > u) {
        println!(
            "warning: after the switch the frozen-gain PTC needs {after:.6} N·m > the torque limit {u} N·m; \
             the limit is only guaranteed before the switch"
        );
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
}

fn write_predicted_csv(path: &Path, a: &Assessment) -> Result<()> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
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
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Compares the assessment with the direct simulation on their common samples.
fn compare(a: &Assessment, sol: &Solution) -> (usize, f64, f64, f64) {
    let tr = &sol.trajectory;
    let (mut count, mut eq, mut edq, mut peak) = (0, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..a.len() {
        let s = a.s[k];
        let j = tr.t.partition_point(|&t| t < s - 1e-12);
        if j >= tr.len() || (tr.t[j] - s).abs() > 1e-9 * s.abs().max(1.0) {
            continue;
        }
        count += 1;
        for i in 0..a.n {
            eq = eq.max((a.q_at(k)[i] - tr.q_at(j)[i]).abs());
            edq = edq.max((a.qd_at(k)[i] - tr.qd_at(j)[i]).abs());
            peak = peak.max(tr.u_at(j)[i].abs());
        }
    }
    (count, eq, edq, peak)
}

fn assess_figure(sc: &Scenario, a: &Assessment, sol: &Solution) -> Figure {
    let n = a.n.min(4);
    let tr = &sol.trajectory;
    let deg = 180.0 / std::f64::consts::PI;
    let pred =
        SeriesStyle::dashed(Color::DARK_RED, 3).labelled("predicted from the ITC (Theorem 3)");
    let simst = SeriesStyle::solid(Color::DARK_BLUE, 2).labelled("simulated PTC");
    let bound =
        SeriesStyle::dashed(Color::GRAY, 2).labelled("± torque bound (Remark after Theorem 3)");
    let mut vlines = vec![Marker {
        at: sc.ptc_t0() + sc.ptc.tau,
        label: "τ".into(),
        style: SeriesStyle::dashed(Color::BLACK, 1)
            .labelled(format!("t0 + τ = {} s", sc.ptc_t0() + sc.ptc.tau)),
    }];
    if let Some(ts) = a.t_switch {
        vlines.push(Marker {
            at: ts,
            label: "tₛ".into(),
            style: SeriesStyle::dashed(Color::DARK_GREEN, 1)
                .labelled(format!("predicted switch tₛ = {ts:.4} s")),
        });
    }
    let col = |v: &[f64], nn: usize, i: usize, f: f64| -> Vec<f64> {
        v.chunks(nn).map(|r| r[i] * f).collect()
    };
    let mut panels = Vec::new();
    for (name, unit, f, pv, sv) in [
        ("q", "deg", deg, &a.q, &tr.q),
        ("dq/dt", "deg/s", deg, &a.qd, &tr.qd),
        ("u", "N·m", 1.0, &a.u, &tr.u),
    ] {
        for i in 0..n {
            let mut series = vec![
                Series {
                    t: tr.t.clone(),
                    y: col(sv, tr.n, i, f),
                    style: simst.clone(),
                },
                Series {
                    t: a.s.clone(),
                    y: col(pv, a.n, i, f),
                    style: pred.clone(),
                },
            ];
            if name == "u" {
                series.push(Series {
                    t: a.s.clone(),
                    y: a.u_bound.clone(),
                    style: bound.clone(),
                });
                series.push(Series {
                    t: a.s.clone(),
                    y: a.u_bound.iter().map(|b| -b).collect(),
                    style: bound.clone(),
                });
            }
            panels.push(Panel {
                title: format!("{name} joint {}", i + 1),
                x_label: "t [s]".into(),
                y_label: format!("{name}{} [{unit}]", i + 1),
                series,
                vlines: vlines.clone(),
                ..Panel::default()
            });
        }
    }
    let mut fig = Figure {
        title: Some(format!(
            "{}: PTC predicted from one ITC run vs simulated (nominal model)",
            sc.name
        )),
        rows: 3,
        cols: n,
        panels,
        ..Figure::default()
    };
    fig.collect_legend();
    fig
}

/// `ptc assess`: simulates the nominal ITC once, predicts the PTC (Theorem 3) and its torque bound,
/// simulates the PTC directly for comparison (on the nominal model, with the design tolerances),
/// and writes `predicted-ptc.csv`, `simulated-ptc.csv`, `assess.json` and `assess.png`/`.svg`.
pub fn assess_cmd(sc: &Scenario, out: &Path) -> Result<AssessSummary> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let model = sc.build_nominal().context("in [nominal]")?;
    let n = model.dof();
    let kappa = sc.build_mapping().context("in [ptc.mapping]")?;
    let t0 = sc.ptc_t0();
    if t0 != sc.simulation.t0 {
        anyhow::bail!(
            "`ptc assess` needs the PTC to start with the simulation (ptc.t0 = {t0} s, simulation.t0 = {} s): \
             Theorem 3 maps the initial state at t0",
            sc.simulation.t0
        );
    }
    let sw = sc.switching();
    // direct PTC simulation on the nominal model
    let mut opts = sc.sim_options()?;
    opts.tol = DESIGN_TOLERANCES;
    let mut plant = model.clone();
    let mut ptc = PrescribedTime::new(model.clone(), sc.build_itc(n)?, sc.build_mapping()?, t0, sw)
        .context("in [ptc]")?;
    let sol = simulate(
        &mut plant,
        &mut ptc,
        &NoDisturbance { n },
        &sc.initial.q,
        &sc.initial.dq,
        &opts,
    )?;
    if let Status::Failed(reason) = &sol.status {
        let t = reason.t();
        anyhow::bail!("the direct PTC simulation stopped at t = {t} s: {reason}");
    }
    let grid: Vec<f64> = sol
        .trajectory
        .t
        .iter()
        .copied()
        .filter(|&s| s >= t0)
        .collect();
    let mut itc = sc.build_itc(n)?;
    let a = assess(
        &model,
        &mut itc,
        kappa.as_ref(),
        t0,
        sw,
        &sc.initial.q,
        &sc.initial.dq,
        &grid,
        DESIGN_TOLERANCES,
    )
    .context("output assessment (Theorem 3) failed")?;
    let (samples, eq, edq, sim_peak) = compare(&a, &sol);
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
    };
    write_predicted_csv(&out.join("predicted-ptc.csv"), &a)?;
    crate::run::write_csv(&out.join("simulated-ptc.csv"), &sol.trajectory)?;
    std::fs::write(
        out.join("assess.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    plot::render(
        &assess_figure(sc, &a, &sol),
        &out.join("assess.png"),
        &out.join("assess.svg"),
    )?;
    println!(
        "{}: PTC predicted from one nominal ITC run (Theorem 3), τ = {} s",
        sc.name, sc.ptc.tau
    );
    println!(
        "  predicted switch at {}, simulated at {}",
        a.t_switch.map_or("—".into(), |t| format!("{t:.6} s")),
        sol.t_switch.map_or("—".into(), |t| format!("{t:.6} s"))
    );
    println!(
        "  prediction vs direct simulation before switching ({samples} samples): max |Δq| = {eq:.3e} rad, max |Δq̇| = {edq:.3e} rad/s"
    );
    println!(
        "  peak torque before switching: predicted {:.6} N·m (joint {}, t = {:.4} s, ITC time {:.4} s), simulated {:.6} N·m",
        a.peak.value,
        a.peak.joint + 1,
        a.peak.at,
        a.peak.at_itc.unwrap_or(f64::NAN),
        sim_peak
    );
    println!(
        "  torque bound (Remark after Theorem 3): {:.6} N·m; simulated peak over the whole run (after switching too): {:.6} N·m",
        a.bound_peak, summary.simulated_peak_torque_whole_run
    );
    println!("  after the switch the gains are frozen and the prediction no longer applies");
    println!("  written to {}", out.display());
    Ok(summary)
}
