//! The tangent time-scale function of eq. 30p.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use core::f64::consts::FRAC_PI_2;

use super::inverse::invert_kappa;
use super::{
    below_tau, check_coef, check_tau, check_unit_exponent, mu_outside, pw, KappaEval, KddAcc,
    TimeScale,
};
use crate::error::{Error, Result};

/// Tangent time-scale function (eq. 30p): `κ(t) = Σ_i a_i tan^{b_i}(π t/(2τ))`, `a_i, b_i > 0`,
/// a class `K(τ)` function.
///
/// With `ω = π/(2τ)`, `T = tan(ωt)`: `κ̇_i = a b ω T^{b−1}(1+T²)`,
/// `κ̈_i = a b ω² (1+T²)[(b−1)(1+T²)T^{b−2} + 2T^b]`. For `t > τ/2`, `T = 1/tan(ω(τ−t))` keeps full
/// accuracy near `τ`. `κ̇(0) = Σ_{b_i=1} a_i ω` (`+∞` if some `b < 1`), so one term with `b = 1`,
/// `a = 2τ/π` is of class `K1` ([`Tangent::k1`]); other choices need [`super::Scaled`] (or are not `K1` at all:
/// `b < 1` has `κ̇(0) = ∞` and `κ̈ < 0` near 0; `b > 1` alone has `κ̇(0) = 0`).
///
/// `μ` is in closed form for one term, `μ(s) = (2τ/π) atan((s/a)^{1/b})`, otherwise it is found by
/// a safeguarded Newton iteration. `t ≥ τ` gives `+∞`, `t < 0` gives NaN, `μ(+∞) = τ`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tangent {
    tau: f64,
    terms: Box<[(f64, f64)]>,
}

impl Tangent {
    /// Builds eq. 30p from `τ > 0` and the terms `(a_i, b_i)`, each `> 0` and finite, at least one.
    /// Errors name the field, e.g. `terms[0].b`.
    pub fn new(tau: f64, terms: &[(f64, f64)]) -> Result<Self> {
        let tau = check_tau(tau)?;
        if terms.is_empty() {
            return Err(Error::param("terms", "[]", "at least one term (a, b)"));
        }
        for (i, &(a, b)) in terms.iter().enumerate() {
            check_coef(format!("terms[{i}].a"), a)?;
            check_coef(format!("terms[{i}].b"), b)?;
        }
        Ok(Self {
            tau,
            terms: terms.into(),
        })
    }

    /// The class-`K1` member of eq. 30p with one term (Definition 1.2):
    /// `κ(t) = (2τ/π) tan^b(π t/(2τ))` with `b = 1`, i.e. `a = 2τ/π = 1/ω`, so that
    /// `κ̇(0) = a b ω = 1`; `κ̈ = 2aω² T(1 + T²) ≥ 0` with `T = tan(ωt)`, and
    /// `μ(s) = (2τ/π) atan(π s/(2τ))`.
    ///
    /// Only `b = 1` normalises: `κ̇(0) = 0` for `b > 1` and `+∞` for `b < 1`, whatever `a` is.
    /// Errors: field `tau` (finite `> 0`), `b` (must be 1).
    pub fn k1(tau: f64, b: f64) -> Result<Self> {
        let tau = check_tau(tau)?;
        check_unit_exponent(b, "30p")?;
        Self::new(tau, &[(tau / FRAC_PI_2, 1.0)])
    }

    /// The terms `(a_i, b_i)` of eq. 30p.
    #[must_use]
    pub fn terms(&self) -> &[(f64, f64)] {
        &self.terms
    }
}

impl TimeScale for Tangent {
    fn tau(&self) -> f64 {
        self.tau
    }

    /// Closed-form `κ, κ̇, κ̈` of eq. 30p.
    fn eval(&self, t: f64) -> KappaEval {
        if let Some(e) = KappaEval::outside(t, self.tau) {
            return e;
        }
        let w = FRAC_PI_2 / self.tau;
        let tt = if t <= 0.5 * self.tau {
            (w * t).tan()
        } else {
            1.0 / (w * (self.tau - t)).tan()
        };
        let sec2 = 1.0 + tt * tt;
        let (mut k, mut kd) = (0.0, 0.0);
        let mut kdd = KddAcc::new();
        for &(a, b) in self.terms.iter() {
            let tb = pw(tt, b);
            k += a * tb;
            kd += a * b * w * pw(tt, b - 1.0) * sec2;
            let c = a * b * w * w * sec2;
            kdd.add(c * 2.0 * tb);
            if b != 1.0 {
                kdd.add_singular(b, c * (b - 1.0) * sec2, pw(tt, b - 2.0));
            }
        }
        KappaEval {
            k,
            kd,
            kdd: kdd.value(),
        }
    }

    fn mu(&self, s: f64) -> f64 {
        if let Some(m) = mu_outside(s, self.tau) {
            return m;
        }
        if let [(a, b)] = *self.terms {
            let x = (s / a).powf(1.0 / b);
            let c = self.tau / FRAC_PI_2;
            return if x <= 1.0 {
                c * x.atan()
            } else {
                below_tau(self.tau - c * (1.0 / x).atan(), self.tau)
            };
        }
        invert_kappa(self.tau, s, |t| {
            let e = self.eval(t);
            (e.k, e.kd)
        })
    }
}
