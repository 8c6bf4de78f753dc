//! Algorithm 1 (PTC design) as one function with a report of every step.

use super::assessment::{assess, Assessment, SwitchKind};
use super::assumption::{check_assumption1, Assumption1Check};
use super::bounds::PeakTorque;
use super::exponential_design::{AlphaRule, ExponentialDesign};
use super::linearize::{linearize_itc, Linearization, LinearizationMethod};
use super::lyapunov::Godunov;
use super::response::{simulate_itc, DESIGN_TOLERANCES};
use crate::control::{Itc, PrescribedTime, Switching};
use crate::error::{check_all_finite, check_finite, check_positive, Error, Result};
use crate::mapping::{MappingSpec, TimeScale};
use crate::plant::EulerLagrange;
use crate::sim::integrate::Tolerances;
use nalgebra::DMatrix;
use std::fmt;

/// The class-`K1` candidates of steps 3–4, in order of decreasing decay rate of `μ̇` (each is
/// "slower" than the one before): eq. 30 with `a = τ` (`μ̇ = e^{−s/τ}`), eq. 29 with `b = 1`,
/// `a = τ^c` for `c = 0.5, 1` (`μ̇ ~ s^{−1−1/c}`), eq. 30p with `a = 2τ/π`, `b = 1` (`μ̇ ~ s^{−2}`),
/// and eq. 29 with `c = 2, 4`.
pub fn family_candidates(tau: f64) -> Vec<MappingSpec> {
    let frac = |c: f64| MappingSpec::fractional(tau.powf(c), 1.0, c);
    vec![
        MappingSpec::Logarithmic { a: vec![tau] },
        frac(0.5),
        frac(1.0),
        MappingSpec::tangent(2.0 * tau / std::f64::consts::PI, 1.0),
        frac(2.0),
        frac(4.0),
    ]
}

/// Inputs of Algorithm 1 besides the plant, the ITC and the initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOptions {
    /// The prescribed time `τ` (s).
    pub tau: f64,
    /// The PTC's start time `t0` (s).
    pub t0: f64,
    /// Largest admissible `max_i |u_i|` of the PTC before switching (N·m); `None`: no limit.
    pub torque_limit: Option<f64>,
    /// Accuracy `‖[q − q_d; q̇]‖` at which the gains may stop growing: becomes `σ` (eq. 26pp);
    /// `None`: time switching only.
    pub accuracy: Option<f64>,
    /// The exact state matrix `Q` of the linearised ITC closed loop, if known (Corollary 2's
    /// `[[0, I], [P, D]]`); `None`: the ITC's own
    /// ([`Itc::exact_closed_loop_matrix`](crate::control::Itc::exact_closed_loop_matrix)), or a
    /// numerical linearisation if it has none.
    pub closed_loop_matrix: Option<DMatrix<f64>>,
    /// Horizon of the ITC run used for Assumption 1 (s); `None`: `40/|max Re λ(Q)|` clamped to
    /// `[10, 5000]` s (2000 s for a marginal linearisation).
    pub itc_horizon: Option<f64>,
    /// Largest `κ̇(τ − ε)` (gain factor at the time switch) of the default `ε`; `400` is the paper's
    /// example (`κ̇(19 s) = 400`, `κ̇² = 1.6e5`).
    pub max_kappa_dot: f64,
    /// Samples of the PTC time grid on `[t0, t0 + τ − ε]` and of the ITC run.
    pub grid_points: usize,
    /// Tolerances of the design simulations.
    pub tol: Tolerances,
}

impl DesignOptions {
    /// Defaults for horizon `τ`: `t0 = 0`, no torque limit, no accuracy, numerical
    /// linearisation, `κ̇(τ − ε) ≤ 400`, 4000 samples, tolerances `1e-10`/`1e-12`.
    pub fn new(tau: f64) -> Self {
        Self {
            tau,
            t0: 0.0,
            torque_limit: None,
            accuracy: None,
            closed_loop_matrix: None,
            itc_horizon: None,
            max_kappa_dot: 400.0,
            grid_points: 4000,
            tol: DESIGN_TOLERANCES,
        }
    }
}

/// Which branch of Algorithm 1 chose the time-scale function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branch {
    /// Step 2: the ITC is exponentially stable; `μ` from eq. A-7.
    Exponential,
    /// Steps 3–4: a family search for a slower `μ` that satisfies Assumption 1.
    FamilySearch,
}

/// One candidate of the time-scale function and its Assumption 1 verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateReport {
    /// The candidate.
    pub mapping: MappingSpec,
    /// Assumption 1 along the nominal ITC run.
    pub assumption: Assumption1Check,
}

/// What Algorithm 1 did, step by step.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignReport {
    /// `τ` (s).
    pub tau: f64,
    /// `t0` (s).
    pub t0: f64,
    /// Step 2: the linearised ITC closed loop at the goal.
    pub linearization: Linearization,
    /// Whether `Q` is Hurwitz (local exponential stability).
    pub exponentially_stable: bool,
    /// Eq. A-2 and Lemma A-1 for `Q`, when it is Hurwitz.
    pub godunov: Option<Godunov>,
    /// The branch taken.
    pub branch: Branch,
    /// Every candidate tried, in order, with its Assumption 1 verdict.
    pub candidates: Vec<CandidateReport>,
    /// The chosen time-scale function.
    pub mapping: MappingSpec,
    /// Assumption 1 for the chosen one.
    pub assumption: Assumption1Check,
    /// Horizon of the ITC run used for Assumption 1 (s).
    pub itc_horizon: f64,
    /// Step 5: `ε` (s).
    pub epsilon: f64,
    /// How `ε` was chosen.
    pub epsilon_rule: String,
    /// Step 5: `σ`, if state switching is used.
    pub sigma: Option<f64>,
    /// The switching rule of the PTC.
    pub switching: Switching,
    /// The predicted PTC (Theorem 3) up to the switching time.
    pub predicted: Assessment,
    /// Notes on choices and their consequences.
    pub notes: Vec<String>,
}

impl DesignReport {
    /// The predicted peak torque before switching.
    pub fn peak_torque(&self) -> &PeakTorque {
        &self.predicted.peak
    }
    /// The predicted switching time (absolute, s).
    pub fn t_switch(&self) -> Option<f64> {
        self.predicted.t_switch
    }
    /// The predicted `‖[q − q_d; q̇]‖` at the last sample before switching.
    pub fn error_at_switch(&self) -> f64 {
        self.predicted
            .error_norm
            .last()
            .copied()
            .unwrap_or(f64::NAN)
    }
}

fn fmt_complex(l: &nalgebra::Complex<f64>) -> String {
    if l.im.abs() < 1e-7 * l.norm().max(1.0) {
        format!("{:.6}", l.re)
    } else {
        format!(
            "{:.6} {} {:.6}i",
            l.re,
            if l.im < 0.0 { "−" } else { "+" },
            l.im.abs()
        )
    }
}

impl fmt::Display for DesignReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Algorithm 1 (PTC design), τ = {} s, t0 = {} s",
            self.tau, self.t0
        )?;
        let lin = &self.linearization;
        writeln!(
            f,
            "step 1  ITC given; closed loop linearised at the goal ({})",
            match lin.method {
                LinearizationMethod::Exact =>
                    "exact: Corollary 2's Q = [[0, I], [P, D]]".to_string(),
                LinearizationMethod::FiniteDifference { step } =>
                    format!("central differences, relative step {step:e}"),
            }
        )?;
        writeln!(f, "        Q =")?;
        for i in 0..lin.q.nrows() {
            let row: Vec<String> = (0..lin.q.ncols())
                .map(|j| format!("{:>10.4}", lin.q[(i, j)]))
                .collect();
            writeln!(f, "          [{} ]", row.join(""))?;
        }
        let ev: Vec<String> = lin.eigenvalues.iter().map(fmt_complex).collect();
        writeln!(f, "        eigenvalues of Q: {}", ev.join(", "))?;
        writeln!(
            f,
            "step 2  exponentially stable: {} (max Re λ = {:.6})",
            if self.exponentially_stable {
                "yes"
            } else {
                "no"
            },
            lin.max_real_part()
        )?;
        if let Some(g) = &self.godunov {
            writeln!(
                f,
                "        eq. A-2: ‖X‖ = {:.6}, ‖X⁻¹‖ = {:.6}; Lemma A-1: ‖exp(Qt)‖ ≤ {:.4}·exp(−t/{:.4})",
                g.x_norm,
                g.x_inv_norm,
                g.constant(),
                2.0 * g.x_norm
            )?;
        }
        writeln!(
            f,
            "        branch: {}",
            match self.branch {
                Branch::Exponential => "exponential (step 2, eq. A-7)",
                Branch::FamilySearch => "family search (steps 3-4)",
            }
        )?;
        for c in &self.candidates {
            writeln!(f, "        candidate {}", c.mapping)?;
            writeln!(f, "          Assumption 1: {}", c.assumption)?;
        }
        writeln!(f, "        chosen: {}", self.mapping)?;
        writeln!(
            f,
            "        Assumption 1 (ITC run on [0, {:.4}] s): {}",
            self.itc_horizon, self.assumption
        )?;
        writeln!(
            f,
            "step 5  ε = {:.6} s: {}",
            self.epsilon, self.epsilon_rule
        )?;
        match self.sigma {
            Some(s) => writeln!(f, "        σ = {s:e} (from the accuracy)")?,
            None => writeln!(f, "        σ: none (time switching only; give an accuracy to switch on ‖[q − q_d; q̇]‖ < σ)")?,
        }
        let p = &self.predicted;
        match (p.t_switch, p.switch_kind) {
            (Some(ts), Some(k)) => writeln!(
                f,
                "        predicted switch at t = {ts:.6} s ({}), ‖[q − q_d; q̇]‖ = {:.3e} there",
                match k {
                    SwitchKind::Time => "time, t0 + τ − ε",
                    SwitchKind::State => "state, ‖[q − q_d; q̇]‖ < σ",
                },
                self.error_at_switch()
            )?,
            _ => writeln!(f, "        predicted switch: none on the grid")?,
        }
        let pk = &p.peak;
        writeln!(
            f,
            "        predicted peak torque before switching: {:.6} N·m (joint {}) at t = {:.6} s (ITC time {:.6} s); per joint {:?}",
            pk.value,
            pk.joint + 1,
            pk.at,
            pk.at_itc.unwrap_or(f64::NAN),
            pk.per_joint.iter().map(|x| (x * 1e6).round() / 1e6).collect::<Vec<_>>()
        )?;
        writeln!(
            f,
            "        torque bound (Remark after Theorem 3, ‖g‖ + ‖f̃‖/μ̇² − (μ̈/μ̇³)‖M‖‖q̇‖): {:.6} N·m",
            p.bound_peak
        )?;
        writeln!(f, "step 6  PTC = eq. 26p with f and κ = μ⁻¹")?;
        for n in &self.notes {
            writeln!(f, "note: {n}")?;
        }
        Ok(())
    }
}

/// The result of Algorithm 1: the PTC and the report.
#[derive(Debug)]
pub struct Design<P, F> {
    /// The designed PTC (eq. 26p).
    pub ptc: PrescribedTime<P, F, Box<dyn TimeScale>>,
    /// What each step did.
    pub report: DesignReport,
}

/// The smallest `ε ∈ (0, τ)` with `κ̇(τ − ε) ≤ k_max` (bisection; `κ̇` is increasing for `K1`).
fn epsilon_for_gain(kappa: &dyn TimeScale, k_max: f64) -> f64 {
    let tau = kappa.tau();
    let (mut lo, mut hi) = (0.0, tau);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if kappa.kappa_dot(m) <= k_max {
            lo = m;
        } else {
            hi = m;
        }
        if hi - lo <= 1e-13 * tau {
            break;
        }
    }
    round_up(tau - lo).max(1e-9 * tau)
}

/// Rounds `x > 0` up to 6 significant digits (a readable `ε`; rounding up only lowers the gains),
/// ignoring a relative excess below `1e-9` (bisection noise).
fn round_up(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let p = 10f64.powi(5 - x.log10().floor() as i32);
    (x * p * (1.0 - 1e-9)).ceil() / p
}

fn grid(t0: f64, len: f64, points: usize) -> Vec<f64> {
    (0..=points)
        .map(|k| t0 + len * k as f64 / points as f64)
        .collect()
}

fn row_max(u: &[f64], n: usize, k: usize) -> f64 {
    u[k * n..(k + 1) * n]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Algorithm 1 of the paper (PTC design) for a nominal `model`, an ITC `itc` with a goal and the
/// initial state `(q0, q̇0)`:
///
/// 1. the ITC is given; its nominal closed loop is linearised at the goal (exactly if
///    [`DesignOptions::closed_loop_matrix`] is given, else numerically);
/// 2. if `Q` is Hurwitz, eq. A-2 gives `X` and `μ` is eq. A-7 with `α = ‖X‖/τ` — the member of
///    eq. A-7 with `κ̇(0) = 1`, so `μ ∈ M1(τ)` as step 2 asks; it exists iff `τ > 2‖X‖`. It is
///    accepted if Assumption 1 holds on the simulated ITC run, or without that check when `Q` is
///    exact (Corollary 2 needs no Assumption 1);
/// 3. (and 4.) otherwise the class-`K1` candidates of [`family_candidates`], slower and slower,
///    are checked against Assumption 1 and the first that satisfies it is taken;
/// 5. `ε`: the largest admissible gains — the smallest `ε` with `κ̇(τ − ε) ≤`
///    [`DesignOptions::max_kappa_dot`] — unless a torque limit is given, then the smallest `ε`
///    whose predicted peak `max_i |h_i|` over `[t0, t0 + τ − ε]` (Theorem 3 and the Remark
///    after it) stays at or below the limit; `σ` is the accuracy, if given;
/// 6. the PTC of eq. 26p is built.
///
/// The ITC is simulated twice on the nominal model (once for Assumption 1 on a uniform grid, once
/// sampled at `κ(s)` for the prediction). Errors, each with the numbers: the goal is not an
/// equilibrium, `Q` has an eigenvalue with positive real part ([`Error::NotHurwitz`]), no
/// candidate satisfies Assumption 1 ([`Error::Numerical`], context "Algorithm 1, steps 3-4"),
/// the torque limit is below the PTC's initial torque ([`Error::InvalidParameter`] on
/// `torque_limit`), or a failed simulation.
pub fn design_ptc<P, F>(
    model: P,
    mut itc: F,
    q0: &[f64],
    qd0: &[f64],
    opts: &DesignOptions,
) -> Result<Design<P, F>>
where
    P: EulerLagrange + Clone,
    F: Itc<P>,
{
    let tau = check_positive("tau", opts.tau)?;
    let t0 = check_finite("t0", opts.t0)?;
    let n = model.dof();
    if q0.len() != n {
        return Err(Error::dim("q0", n, q0.len()));
    }
    if qd0.len() != n {
        return Err(Error::dim("dq0", n, qd0.len()));
    }
    check_all_finite("q0", q0)?;
    check_all_finite("dq0", qd0)?;
    if let Some(u) = opts.torque_limit {
        check_positive("torque_limit", u)?;
    }
    if let Some(a) = opts.accuracy {
        check_positive("accuracy", a)?;
    }
    if !(opts.max_kappa_dot.is_finite() && opts.max_kappa_dot > 1.0) {
        return Err(Error::param(
            "max_kappa_dot",
            opts.max_kappa_dot,
            "a finite number > 1",
        ));
    }
    if opts.grid_points < 10 {
        return Err(Error::param("grid_points", opts.grid_points, "at least 10"));
    }
    let goal = itc
        .goal()
        .ok_or_else(|| {
            Error::param(
                "itc.goal",
                "none",
                "an ITC with a goal q_d (Algorithm 1 linearises at it)",
            )
        })?
        .to_vec();
    let mut notes = Vec::new();

    // Step 1-2: linearisation at the goal.
    let mut lin_model = model.clone();
    let mut lin = linearize_itc(&mut lin_model, &mut itc, &goal)?;
    let scale = 1e-6 * (1.0 + lin.q.abs().max());
    if lin.equilibrium_residual > scale {
        return Err(Error::param(
            "itc.goal",
            format!("{goal:?}"),
            format!(
                "an equilibrium of the nominal closed loop; there ‖q̈‖ = {:.3e} (e.g. gravity not compensated)",
                lin.equilibrium_residual
            ),
        ));
    }
    let exact_q = opts
        .closed_loop_matrix
        .clone()
        .or_else(|| itc.exact_closed_loop_matrix());
    if let Some(q) = &exact_q {
        if q.nrows() != 2 * n || q.ncols() != 2 * n {
            return Err(Error::dim("closed_loop_matrix (2n × 2n)", 2 * n, q.nrows()));
        }
        lin = Linearization {
            equilibrium_residual: lin.equilibrium_residual,
            ..Linearization::from_matrix(q.clone(), LinearizationMethod::Exact)?
        };
    }
    let exact = lin.method == LinearizationMethod::Exact;
    let max_re = lin.max_real_part();
    if max_re > lin.marginal_tolerance() {
        let ev: Vec<String> = lin.eigenvalues.iter().map(fmt_complex).collect();
        return Err(Error::NotHurwitz {
            field: format!(
                "Q (ITC closed loop linearised at the goal; eigenvalues {}): the ITC is unstable",
                ev.join(", ")
            ),
            max_real_part: max_re,
        });
    }
    let hurwitz = lin.is_hurwitz();
    let godunov = if hurwitz {
        Some(Godunov::new(&lin.q)?)
    } else {
        None
    };

    // The nominal ITC run for Assumption 1.
    let horizon = match opts.itc_horizon {
        Some(h) => check_positive("itc_horizon", h)?,
        None if hurwitz => (40.0 / -max_re).clamp(10.0, 5000.0),
        None => 2000.0,
    };
    let resp = simulate_itc(
        &model,
        &mut itc,
        q0,
        qd0,
        horizon,
        horizon / opts.grid_points as f64,
        &[],
        opts.tol,
    )?;

    let mut candidates = Vec::new();
    let mut chosen: Option<(MappingSpec, Assumption1Check, Branch)> = None;
    if let Some(g) = &godunov {
        match ExponentialDesign::from_matrix(&lin.q, tau, AlphaRule::K1) {
            Ok(d) => {
                let choice = MappingSpec::Exponential {
                    alpha: d.alpha,
                    x_norm: d.x_norm(),
                };
                let check = check_assumption1(&resp, &d.mapping);
                candidates.push(CandidateReport {
                    mapping: choice.clone(),
                    assumption: check.clone(),
                });
                notes.push(format!(
                    "eq. A-7 with α = ‖X‖/τ = {:.6} is the only member with κ̇(0) = 1 (class K1, which the PTC needs); \
                     it is μ(s) = τ(1 − e^(−s/τ)), κ(t) = −τ ln(1 − t/τ), so ‖X‖ only decides admissibility (τ > 2‖X‖ = {:.6} s)",
                    d.alpha,
                    2.0 * g.x_norm
                ));
                // Lemma A-1 bounds the ITC's decay by e^{−s/(2‖X‖)}, while μ̇ = e^{−αs/‖X‖} and
                // μ̇² = e^{−2αs/‖X‖}: the q̇ condition of Assumption 1 is guaranteed for α < 0.5,
                // the q̈ (or f) condition only for α < 0.25. Either way it is checked numerically
                // on the simulated run, even for an exact linear closed loop (Corollary 2).
                if d.alpha < 0.25 {
                    notes.push(format!(
                        "α = {:.6} < 0.25: Lemma A-1 (decay rate 1/(2‖X‖)) guarantees both conditions of Assumption 1 \
                         (μ̇ decays at α/‖X‖, μ̇² at 2α/‖X‖); checked numerically too",
                        d.alpha
                    ));
                } else {
                    notes.push(format!(
                        "α = {:.6} ∈ [0.25, 0.5): Lemma A-1 guarantees only ‖q̇‖ ≤ μ̇; the condition on ‖q̈‖ (or ‖f‖) ≤ μ̇² \
                         (μ̇² decays at 2α/‖X‖ ≥ 1/(2‖X‖)) rests on the numerical check",
                        d.alpha
                    ));
                }
                if check.holds {
                    chosen = Some((choice, check, Branch::Exponential));
                } else {
                    notes.push(format!(
                        "eq. A-7 fails Assumption 1 on the simulated run{}; searching slower families",
                        if exact {
                            " (the closed loop is exactly linear, but α is too large for Lemma A-1's bound)"
                        } else {
                            " (the linearisation is only local)"
                        }
                    ));
                }
            }
            Err(_) => notes.push(format!(
                "eq. A-7 has no class-K1 member for τ = {tau} s ≤ 2‖X‖ = {:.6} s (α = ‖X‖/τ would be ≥ 0.5); \
                 normalising another α with κ̇(0) would give the same μ(s) = τ(1 − e^(−s/τ)) without the Proposition's \
                 guarantee, so Algorithm 1 goes on with steps 3-4",
                2.0 * g.x_norm
            )),
        }
    } else {
        notes.push(format!(
            "Q is not Hurwitz (max Re λ = {max_re:.3e} within the tolerance {:.3e} of 0): not exponentially stable, steps 3-4",
            lin.marginal_tolerance()
        ));
    }
    if chosen.is_none() {
        for c in family_candidates(tau) {
            let k = c.build(tau)?;
            let check = check_assumption1(&resp, k.as_ref());
            candidates.push(CandidateReport {
                mapping: c.clone(),
                assumption: check.clone(),
            });
            if check.holds {
                chosen = Some((c, check, Branch::FamilySearch));
                break;
            }
        }
    }
    let (mapping, assumption, branch) = match chosen {
        Some(c) => c,
        None => {
            let list: Vec<String> = candidates
                .iter()
                .map(|c| format!("{}: {}", c.mapping, c.assumption))
                .collect();
            return Err(Error::Numerical {
                context: "Algorithm 1, steps 3-4 (Assumption 1)".into(),
                reason: format!(
                    "no candidate time-scale function satisfies Assumption 1 on the nominal ITC run [0, {horizon}] s \
                     (try a longer τ, a longer itc_horizon or a faster ITC):\n  {}",
                    list.join("\n  ")
                ),
            });
        }
    };
    let kappa = mapping.build(tau)?;
    crate::mapping::check_k1(kappa.as_ref())?;

    // Step 5: ε and σ.
    let sigma = opts.accuracy;
    let eps_min = epsilon_for_gain(kappa.as_ref(), opts.max_kappa_dot);
    let run = |itc: &mut F, eps: f64| -> Result<Assessment> {
        assess(
            &model,
            itc,
            kappa.as_ref(),
            t0,
            Switching {
                epsilon: Some(eps),
                sigma,
            },
            q0,
            qd0,
            &grid(t0, tau - eps, opts.grid_points),
            opts.tol,
        )
    };
    let mut eps = eps_min;
    let mut predicted = run(&mut itc, eps)?;
    let mut epsilon_rule = format!(
        "largest admissible gains, κ̇(τ − ε) = {:.1} (max_kappa_dot)",
        kappa.kappa_dot(tau - eps)
    );
    if let Some(limit) = opts.torque_limit {
        let too_low = |p: &Assessment, k: usize| {
            let u0 = row_max(&p.u, n, 0);
            let uk = row_max(&p.u, n, k);
            Error::param(
                "torque_limit",
                limit,
                format!(
                    "≥ {:.6} N·m: the predicted PTC torque is already {uk:.6} N·m at t = {:.6} s, at the start \
                     (the ITC's own torque max_i |f_i(q̇0, q0)| at t0 is {u0:.6} N·m), so no ε in (0, τ) keeps the \
                     predicted peak below the limit",
                    u0.max(uk),
                    p.s[k]
                ),
            )
        };
        let mut ok = false;
        for _ in 0..8 {
            let first_over = (0..predicted.len()).find(|&k| row_max(&predicted.u, n, k) > limit);
            match first_over {
                None => {
                    ok = true;
                    break;
                }
                Some(k) if k <= 1 => return Err(too_low(&predicted, k)),
                Some(k) => {
                    let s_ok = predicted.s[k - 1] - t0;
                    eps = round_up(tau - s_ok).min(tau - s_ok + 1e-6 * tau);
                    if eps >= tau {
                        return Err(too_low(&predicted, k));
                    }
                    predicted = run(&mut itc, eps)?;
                }
            }
        }
        if !ok {
            return Err(Error::Numerical {
                context: "Algorithm 1, step 5 (ε from the torque limit)".into(),
                reason: format!("the search for ε did not settle (last ε = {eps} s)"),
            });
        }
        epsilon_rule = if eps == eps_min {
            format!(
                "largest admissible gains, κ̇(τ − ε) = {:.1}; the predicted peak {:.6} N·m is within the torque limit {limit} N·m",
                kappa.kappa_dot(tau - eps),
                predicted.peak.value
            )
        } else {
            format!(
                "smallest ε whose predicted peak max_i |h_i| over [t0, t0 + τ − ε] stays ≤ the torque limit {limit} N·m \
                 (κ̇(τ − ε) = {:.3})",
                kappa.kappa_dot(tau - eps)
            )
        };
    }
    if let (Some(a), Some(SwitchKind::Time)) = (opts.accuracy, predicted.switch_kind) {
        let e = predicted.error_norm.last().copied().unwrap_or(f64::NAN);
        if e > a {
            notes.push(format!(
                "at the time switch the predicted ‖[q − q_d; q̇]‖ = {e:.3e} is above the accuracy {a:e}; \
                 after it the frozen gains keep converging, but not in prescribed time"
            ));
        }
    }
    notes.push(
        "after the switch the gains are frozen and the mapping of Theorem 3 no longer holds: the torque after t_s is not predicted"
            .into(),
    );
    let switching = Switching {
        epsilon: Some(eps),
        sigma,
    };
    let ptc = PrescribedTime::new(model, itc, kappa, t0, switching)?;
    Ok(Design {
        ptc,
        report: DesignReport {
            tau,
            t0,
            linearization: lin,
            exponentially_stable: hurwitz,
            godunov,
            branch,
            candidates,
            mapping,
            assumption,
            itc_horizon: horizon,
            epsilon: eps,
            epsilon_rule,
            sigma,
            switching,
            predicted,
            notes,
        },
    })
}
