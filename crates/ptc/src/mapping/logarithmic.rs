//! The logarithmic time-scale function of eq. 30.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::{below_tau, check_coef, check_tau, mu_outside, KappaEval, MuEval, TimeScale};
use crate::error::{Error, Result};

/// `κ(t) = −A ln(1 − t/τ)` with `κ̇ = A/(τ−t)`, `κ̈ = A/(τ−t)²` (shared by eqs. 30 and A-7).
#[inline]
pub(crate) fn log_eval(tau: f64, gain: f64, t: f64) -> KappaEval {
    if let Some(e) = KappaEval::outside(t, tau) {
        return e;
    }
    let h = tau - t;
    let k = if t <= 0.5 * tau {
        -gain * (-t / tau).ln_1p()
    } else {
        -gain * (h / tau).ln()
    };
    let kd = gain / h;
    KappaEval { k, kd, kdd: kd / h }
}

/// `μ(s) = τ(1 − e^{−s/A})`, `μ̇ = (τ/A) e^{−s/A}`, `μ̈ = −μ̇/A` (shared by eqs. 30 and A-7).
#[inline]
pub(crate) fn log_mu_eval(tau: f64, gain: f64, s: f64) -> MuEval {
    if let Some(m) = mu_outside(s, tau) {
        let d = if m.is_nan() { f64::NAN } else { 0.0 };
        return MuEval { m, md: d, mdd: -d };
    }
    let u = -s / gain;
    let md = tau / gain * u.exp();
    MuEval {
        m: below_tau(-tau * u.exp_m1(), tau),
        md,
        mdd: -md / gain,
    }
}

/// Logarithmic time-scale function (eq. 30): `κ(t) = −Σ_i a_i ln(1 − t/τ) = −A ln(1 − t/τ)` with
/// `A = Σ a_i > 0`, a class `K(τ)` function.
///
/// `κ̇(0) = A/τ`, so it is of class `K1` (Definition 1.2) iff `A = τ` (`κ̈ = A/(τ−t)² > 0` always):
/// build that one with [`Logarithmic::k1`], or normalise any other with [`super::Scaled`]. The inverse is in closed form,
/// `μ(s) = τ(1 − e^{−s/A})` (computed with `exp_m1`), as are `μ̇` and `μ̈`.
/// `t ≥ τ` gives `+∞`, `t < 0` gives NaN, `μ(+∞) = τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Logarithmic {
    tau: f64,
    gain: f64,
}

impl Logarithmic {
    /// Builds eq. 30 from `τ > 0` and the coefficients `a_i > 0` (finite, at least one).
    /// Errors name the field, e.g. `a[1]`.
    pub fn new(tau: f64, a: &[f64]) -> Result<Self> {
        let tau = check_tau(tau)?;
        if a.is_empty() {
            return Err(Error::param("a", "[]", "at least one coefficient a_i > 0"));
        }
        let mut gain = 0.0;
        for (i, &ai) in a.iter().enumerate() {
            gain += check_coef(format!("a[{i}]"), ai)?;
        }
        check_coef("a (sum)", gain)?;
        Ok(Self { tau, gain })
    }

    /// The class-`K1` member of eq. 30 (Definition 1.2): `κ(t) = −τ ln(1 − t/τ)`, i.e. `A = τ`,
    /// so that `κ̇(0) = A/τ = 1`, with `κ̈ = τ/(τ − t)² > 0` and `μ(s) = τ(1 − e^{−s/τ})`.
    /// Errors: field `tau` (finite `> 0`).
    pub fn k1(tau: f64) -> Result<Self> {
        let tau = check_tau(tau)?;
        Self::new(tau, &[tau])
    }

    /// The total gain `A = Σ a_i` of eq. 30.
    #[must_use]
    pub fn gain(&self) -> f64 {
        self.gain
    }
}

impl TimeScale for Logarithmic {
    fn tau(&self) -> f64 {
        self.tau
    }
    /// Closed-form `κ, κ̇, κ̈` of eq. 30.
    fn eval(&self, t: f64) -> KappaEval {
        log_eval(self.tau, self.gain, t)
    }
    /// Closed-form `μ(s) = τ(1 − e^{−s/A})`.
    fn mu(&self, s: f64) -> f64 {
        log_mu_eval(self.tau, self.gain, s).m
    }
    /// Closed-form `μ, μ̇, μ̈` (consistent with Lemma 1.1).
    fn mu_eval(&self, s: f64) -> MuEval {
        log_mu_eval(self.tau, self.gain, s)
    }
}
