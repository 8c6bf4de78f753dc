//! Numerical check of Assumption 1 along a simulated nominal ITC response.

use super::response::ItcResponse;
use crate::mapping::TimeScale;

/// Below this value of `μ̇²` the comparisons of Assumption 1 are below the resolution of the
/// simulated `q̈` (round-off of `M⁻¹(f − Cq̇ − g)` near the goal is about `1e-14`), so the check
/// stops there.
pub const MU_DOT_SQ_FLOOR: f64 = 1e-10;

/// The quantities of Assumption 1 at one ITC time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assumption1Sample {
    /// ITC time `Δt` (s).
    pub t: f64,
    /// `‖q̇(t)‖`.
    pub qd_norm: f64,
    /// `‖q̈(t)‖`.
    pub qdd_norm: f64,
    /// `‖f(q̇, q)‖`.
    pub f_norm: f64,
    /// `μ̇(Δt)`.
    pub mu_dot: f64,
}

impl Assumption1Sample {
    /// `‖q̇‖/μ̇`: the first condition holds iff it is `≤ 1`.
    pub fn velocity_ratio(&self) -> f64 {
        self.qd_norm / self.mu_dot
    }
    /// `min(‖q̈‖, ‖f‖)/μ̇²`: condition 1 or 2 holds iff it is `≤ 1`.
    pub fn second_ratio(&self) -> f64 {
        self.qdd_norm.min(self.f_norm) / (self.mu_dot * self.mu_dot)
    }
    /// Whether `‖q̇‖ ≤ μ̇` and (`‖q̈‖ ≤ μ̇²` or `‖f‖ ≤ μ̇²`).
    pub fn holds(&self) -> bool {
        self.velocity_ratio() <= 1.0 && self.second_ratio() <= 1.0
    }
    /// `max(‖q̇‖/μ̇, min(‖q̈‖,‖f‖)/μ̇²)`: by how much the sample fails (`> 1`) or holds (`≤ 1`).
    pub fn worst_ratio(&self) -> f64 {
        self.velocity_ratio().max(self.second_ratio())
    }
}

/// The verdict of [`check_assumption1`].
#[derive(Debug, Clone, PartialEq)]
pub struct Assumption1Check {
    /// Whether Assumption 1 holds on the checked horizon: the conditions hold at every sample of
    /// `[t̃, T]` with `t̃ ≤ T/2` (they must be seen to hold over at least the second half).
    pub holds: bool,
    /// The smallest `t̃` found: the first sample after the last failing one (`Some(0)` if no sample
    /// fails, `None` if the last sample fails).
    pub t_tilde: Option<f64>,
    /// The horizon `T` checked (s): the response's end, or earlier where `μ̇²` drops below
    /// [`MU_DOT_SQ_FLOOR`].
    pub horizon: f64,
    /// The last failing sample (where the conditions fail for the last time), if any.
    pub last_violation: Option<Assumption1Sample>,
    /// The worst sample in the second half `[T/2, T]` (largest [`Assumption1Sample::worst_ratio`]).
    pub worst_in_tail: Option<Assumption1Sample>,
}

impl std::fmt::Display for Assumption1Check {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.holds {
            write!(
                f,
                "holds for t ≥ t̃ = {:.4} s on [0, {:.4}] s",
                self.t_tilde.unwrap_or(0.0),
                self.horizon
            )?;
            if let Some(w) = &self.worst_in_tail {
                write!(f, " (largest ratio on [T/2, T]: {:.3e})", w.worst_ratio())?;
            }
            Ok(())
        } else {
            let v = self.worst_in_tail.or(self.last_violation);
            match v {
                Some(v) => write!(
                    f,
                    "fails on [0, {:.4}] s: at t = {:.4} s ‖q̇‖ = {:.3e} vs μ̇ = {:.3e} (ratio {:.3e}), \
                     min(‖q̈‖, ‖f‖) = {:.3e} vs μ̇² = {:.3e} (ratio {:.3e}){}",
                    self.horizon,
                    v.t,
                    v.qd_norm,
                    v.mu_dot,
                    v.velocity_ratio(),
                    v.qdd_norm.min(v.f_norm),
                    v.mu_dot * v.mu_dot,
                    v.second_ratio(),
                    match self.t_tilde {
                        Some(t) => format!("; it holds only from t = {t:.4} s"),
                        None => "; it fails at the end of the horizon".into(),
                    }
                ),
                None => write!(f, "cannot be checked (no samples)"),
            }
        }
    }
}

/// Checks Assumption 1 for `μ = κ⁻¹` along the nominal ITC response `resp`:
/// `‖q̇(t)‖ ≤ μ̇(Δt)` and (`‖q̈(t)‖ ≤ μ̇²(Δt)` or `‖f(q̇,q)‖ ≤ μ̇²(Δt)`) for all `t ≥ t̃`.
///
/// The check uses the samples of `resp` up to `min(end, T_floor)`, where `T_floor` is where `μ̇²`
/// falls below [`MU_DOT_SQ_FLOOR`]; it reports the smallest `t̃` found on that horizon, or where
/// and by how much the conditions fail. Being a check on a finite horizon, it cannot prove the
/// limit `t → ∞` of Assumption 1. Note that `‖f‖ → ‖g(q_d)‖`, so condition 2 can only hold where
/// gravity vanishes at the goal; condition 1 is the one that usually decides.
pub fn check_assumption1(resp: &ItcResponse, kappa: &dyn TimeScale) -> Assumption1Check {
    let mut samples = Vec::with_capacity(resp.len());
    for k in 0..resp.len() {
        let t = resp.t[k];
        let md = kappa.mu_eval(t).md;
        if (md * md).is_nan() || md * md < MU_DOT_SQ_FLOOR && k > 0 {
            break;
        }
        samples.push(Assumption1Sample {
            t,
            qd_norm: resp.qd_norm(k),
            qdd_norm: resp.qdd_norm(k),
            f_norm: resp.f_norm(k),
            mu_dot: md,
        });
    }
    let horizon = samples.last().map_or(0.0, |s| s.t);
    let last_fail = samples.iter().rposition(|s| !s.holds());
    let t_tilde = match last_fail {
        None => samples.first().map(|s| s.t),
        Some(i) if i + 1 < samples.len() => Some(samples[i + 1].t),
        Some(_) => None,
    };
    let worst_in_tail = samples
        .iter()
        .filter(|s| s.t >= 0.5 * horizon)
        .max_by(|a, b| a.worst_ratio().total_cmp(&b.worst_ratio()))
        .copied();
    Assumption1Check {
        holds: samples.len() > 1 && t_tilde.is_some_and(|t| t <= 0.5 * horizon),
        t_tilde,
        horizon,
        last_violation: last_fail.map(|i| samples[i]),
        worst_in_tail,
    }
}
