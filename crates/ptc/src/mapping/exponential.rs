//! The exponential class-M function of eq. A-7 (Proposition after Lemma A-1).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::logarithmic::{log_eval, log_mu_eval};
use super::{check_coef, check_tau, KappaEval, MuEval, TimeScale};
use crate::error::{Error, Result};

/// The class `M(τ)` function of eq. A-7, `μ(s) = τ(1 − exp(−α s/‖X‖))`, `0 < α < 0.5`, where `X`
/// solves the Lyapunov equation `XQ + QᵀX = −I` (eq. A-2); its inverse is logarithmic,
/// `κ(t) = −(‖X‖/α) ln(1 − t/τ)` (eq. 30 with `A = ‖X‖/α`).
///
/// **Class.** The paper's Proposition only claims `μ ∈ M(τ)` (its `μ̇ = (ατ/‖X‖) e^{−αs/‖X‖}` is
/// the `β = ατ` case of Lemma 1.6), while Algorithm 1 step 2 asks for `μ ∈ M1(τ)` "from condition
/// A-7". In general `κ̇(0) = ‖X‖/(ατ) ≠ 1`, so `κ` is class `K` but not `K1`; `κ̈ > 0` always holds.
/// It is `K1` exactly when `α = ‖X‖/τ`, which is admissible (`α < 0.5`) iff `τ > 2‖X‖`; see
/// [`Exponential::k1`]. Normalising with [`super::Scaled`] gives `μ_s(s) = τ(1 − e^{−s/τ})`
/// whatever `α` and `‖X‖` are, i.e. the decay rate of eq. A-7 is lost unless `α = ‖X‖/τ`.
///
/// `t ≥ τ` gives `+∞`, `t < 0` gives NaN, `μ(+∞) = τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exponential {
    tau: f64,
    alpha: f64,
    x_norm: f64,
    gain: f64,
}

impl Exponential {
    /// Builds eq. A-7 from `τ > 0`, `α ∈ (0, 0.5)` and `‖X‖ > 0` (fields `tau`, `alpha`, `x_norm`).
    pub fn new(tau: f64, alpha: f64, x_norm: f64) -> Result<Self> {
        let tau = check_tau(tau)?;
        if !(alpha > 0.0 && alpha < 0.5) {
            return Err(Error::param("alpha", alpha, "in (0, 0.5) (eq. A-7)"));
        }
        let x_norm = check_coef("x_norm", x_norm)?;
        Ok(Self {
            tau,
            alpha,
            x_norm,
            gain: x_norm / alpha,
        })
    }

    /// The class-`K1` member of eq. A-7 (Definition 1.2 with Algorithm 1 step 2): `α = ‖X‖/τ`, so
    /// that `κ̇(0) = 1` and `μ(s) = τ(1 − e^{−s/τ})`. Requires `τ > 2‖X‖` (error on field `alpha`).
    pub fn k1(tau: f64, x_norm: f64) -> Result<Self> {
        let tau = check_tau(tau)?;
        let x_norm = check_coef("x_norm", x_norm)?;
        let alpha = x_norm / tau;
        if !(alpha > 0.0 && alpha < 0.5) {
            return Err(Error::param(
                "alpha",
                alpha,
                format!(
                    "in (0, 0.5) (eq. A-7); α = ‖X‖/τ needs τ > 2‖X‖ = {}",
                    2.0 * x_norm
                ),
            ));
        }
        Self::new(tau, alpha, x_norm)
    }

    /// The rate parameter `α ∈ (0, 0.5)` of eq. A-7.
    #[must_use]
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The norm `‖X‖` of the Lyapunov solution of eq. A-2.
    #[must_use]
    pub fn x_norm(&self) -> f64 {
        self.x_norm
    }
}

impl TimeScale for Exponential {
    fn tau(&self) -> f64 {
        self.tau
    }
    /// `κ(t) = −(‖X‖/α) ln(1 − t/τ)`, `κ̇ = (‖X‖/α)/(τ−t)`, `κ̈ = (‖X‖/α)/(τ−t)²`.
    fn eval(&self, t: f64) -> KappaEval {
        log_eval(self.tau, self.gain, t)
    }
    /// Eq. A-7: `μ(s) = τ(1 − exp(−α s/‖X‖))` (via `exp_m1`).
    fn mu(&self, s: f64) -> f64 {
        log_mu_eval(self.tau, self.gain, s).m
    }
    /// Closed form of eq. A-7: `μ̇ = (ατ/‖X‖) e^{−αs/‖X‖}`, `μ̈ = −(α/‖X‖) μ̇`.
    fn mu_eval(&self, s: f64) -> MuEval {
        log_mu_eval(self.tau, self.gain, s)
    }
}
