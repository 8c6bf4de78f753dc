//! Sums of class-K functions (Lemma 1.4).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::inverse::invert_kappa;
use super::{mu_outside, KappaEval, TimeScale};
use crate::error::{Error, Result};

/// The sum `κ = Σ_i κ_i` of class `K(τ)` functions with a common `τ`, itself of class `K(τ)`
/// (Lemma 1.4). `κ`, `κ̇`, `κ̈` add; `μ = κ⁻¹` is found by a safeguarded Newton iteration.
///
/// Note that `K1` is not closed under sums (`κ̇(0)` adds up); use [`super::Scaled`].
/// `t ≥ τ` gives `+∞`, `t < 0` gives NaN, `μ(+∞) = τ`.
#[derive(Debug)]
pub struct Sum {
    tau: f64,
    members: Vec<Box<dyn TimeScale>>,
}

/// Checks that `members` is non-empty and all share `members[0].tau`; returns that `τ`.
pub(crate) fn common_tau(members: &[Box<dyn TimeScale>]) -> Result<f64> {
    let first = members
        .first()
        .ok_or_else(|| Error::param("members", "[]", "at least one time-scale function"))?;
    let tau = first.tau();
    for (i, m) in members.iter().enumerate().skip(1) {
        let ti = m.tau();
        if ti != tau {
            return Err(Error::param(
                format!("members[{i}].tau"),
                ti,
                format!("equal to members[0].tau = {tau} (Lemma 1.4 needs a common τ)"),
            ));
        }
    }
    Ok(tau)
}

impl Sum {
    /// Builds the sum of `members` (Lemma 1.4); errors if it is empty (field `members`) or if
    /// some `members[i].tau` differs from `members[0].tau`.
    pub fn new(members: Vec<Box<dyn TimeScale>>) -> Result<Self> {
        let tau = common_tau(&members)?;
        Ok(Self { tau, members })
    }

    /// The summands `κ_i`.
    #[must_use]
    pub fn members(&self) -> &[Box<dyn TimeScale>] {
        &self.members
    }
}

impl TimeScale for Sum {
    fn tau(&self) -> f64 {
        self.tau
    }

    /// `Σ κ_i`, `Σ κ̇_i`, `Σ κ̈_i`.
    fn eval(&self, t: f64) -> KappaEval {
        if let Some(e) = KappaEval::outside(t, self.tau) {
            return e;
        }
        let mut acc = KappaEval {
            k: 0.0,
            kd: 0.0,
            kdd: 0.0,
        };
        for m in &self.members {
            let e = m.eval(t);
            acc.k += e.k;
            acc.kd += e.kd;
            acc.kdd += e.kdd;
        }
        acc
    }

    fn mu(&self, s: f64) -> f64 {
        if let Some(m) = mu_outside(s, self.tau) {
            return m;
        }
        invert_kappa(self.tau, s, |t| {
            let e = self.eval(t);
            (e.k, e.kd)
        })
    }
}
