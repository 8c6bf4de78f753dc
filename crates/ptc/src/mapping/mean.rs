//! Means of class-M functions (Lemma 1.4, Section IV-A).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::inverse::invert_mu;
use super::sum::common_tau;
use super::{below_tau, mu_outside, KappaEval, MuEval, TimeScale};
use crate::error::Result;

/// The mean `μ = (1/n) Σ_i μ_i` of class `M(τ)` functions with a common `τ`, itself of class
/// `M(τ)` (Lemma 1.4 and Section IV-A after eq. 30p).
///
/// `μ, μ̇, μ̈` are the means of the members'. Its `κ = μ⁻¹` solves `(1/n) Σ μ_i(s) = t` for `s` by
/// a safeguarded Newton iteration; then, by Lemma 1.1, `κ̇ = 1/μ̇(s)` and `κ̈ = −μ̈(s)/μ̇(s)³`.
/// Hence `κ̇(0)` is the harmonic mean of the members' `κ̇_i(0)`.
/// `t ≥ τ` gives `+∞`, `t < 0` gives NaN, `μ(+∞) = τ`.
#[derive(Debug)]
pub struct MeanOfM {
    tau: f64,
    members: Vec<Box<dyn TimeScale>>,
}

impl MeanOfM {
    /// Builds the mean of the inverses of `members` (Lemma 1.4); errors if it is empty (field
    /// `members`) or if some `members[i].tau` differs from `members[0].tau`.
    pub fn new(members: Vec<Box<dyn TimeScale>>) -> Result<Self> {
        let tau = common_tau(&members)?;
        Ok(Self { tau, members })
    }

    /// The members whose inverses `μ_i` are averaged.
    #[must_use]
    pub fn members(&self) -> &[Box<dyn TimeScale>] {
        &self.members
    }
}

impl TimeScale for MeanOfM {
    fn tau(&self) -> f64 {
        self.tau
    }

    /// `κ(t) = μ⁻¹(t)` by root finding, `κ̇ = 1/μ̇(κ)`, `κ̈ = −μ̈(κ)/μ̇(κ)³` (Lemma 1.1).
    fn eval(&self, t: f64) -> KappaEval {
        if let Some(e) = KappaEval::outside(t, self.tau) {
            return e;
        }
        let s = invert_mu(self.tau, t, |s| {
            let e = self.mu_eval(s);
            (e.m, e.md)
        });
        if !s.is_finite() {
            return KappaEval::INF;
        }
        let e = self.mu_eval(s);
        let kd = 1.0 / e.md;
        KappaEval {
            k: s,
            kd,
            kdd: -e.mdd * kd * kd * kd,
        }
    }

    /// `(1/n) Σ μ_i(s)`.
    fn mu(&self, s: f64) -> f64 {
        if let Some(m) = mu_outside(s, self.tau) {
            return m;
        }
        let sum: f64 = self.members.iter().map(|m| m.mu(s)).sum();
        below_tau(sum / self.members.len() as f64, self.tau)
    }

    /// Means of the members' `μ_i, μ̇_i, μ̈_i`.
    fn mu_eval(&self, s: f64) -> MuEval {
        let mut acc = MuEval {
            m: 0.0,
            md: 0.0,
            mdd: 0.0,
        };
        for m in &self.members {
            let e = m.mu_eval(s);
            acc.m += e.m;
            acc.md += e.md;
            acc.mdd += e.mdd;
        }
        let n = self.members.len() as f64;
        MuEval {
            m: if s == f64::INFINITY {
                self.tau
            } else {
                below_tau(acc.m / n, self.tau)
            },
            md: acc.md / n,
            mdd: acc.mdd / n,
        }
    }
}
