//! The fractional-polynomial time-scale function of eq. 29.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::inverse::invert_kappa;
use super::{
    below_tau, check_coef, check_tau, check_unit_exponent, mu_outside, pw, KappaEval, KddAcc,
    TimeScale,
};
use crate::error::{Error, Result};

/// Fractional-polynomial time-scale function (eq. 29):
/// `κ(t) = Σ_i a_i t^{b_i} / (τ − t)^{c_i}` with all `a_i, b_i, c_i > 0`, a class `K(τ)` function.
///
/// It is of class `K1` (Definition 1.2) e.g. for one term with `b = 1` and `a = τ^c`
/// ([`FractionalPolynomial::k1`], [`FractionalPolynomial::paper_example`]). At `t = 0` the derivatives are the exact limits:
/// a `b < 1` term gives `κ̇(0) = +∞`, a `b = 1` term contributes `a/τ^c`, `b > 1` contributes 0;
/// `κ̈(0)` is `−∞` if the smallest `b` with `b < 2, b ≠ 1` is below 1, `+∞` if it is in `(1, 2)`.
///
/// `μ = κ⁻¹` is in closed form for a single term with `b = c`
/// (`κ = a (t/(τ−t))^b`, `μ(s) = τ r/(1+r)`, `r = (s/a)^{1/b}`; for `b = c = 1`,
/// `μ(s) = τ s/(a + s)`), otherwise it is found by a safeguarded Newton iteration.
/// `t ≥ τ` gives `+∞`, `t < 0` gives NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct FractionalPolynomial {
    tau: f64,
    terms: Box<[(f64, f64, f64)]>,
    /// `a·τ` of a single term with `b = c = 1` (the paper's example), whose `κ̇` and `κ̈` are in
    /// closed form without powers: the value [`TimeScale::eval`] multiplies by.
    power_one: Option<f64>,
}

/// [`FractionalPolynomial::power_one`] of these terms.
fn power_one(tau: f64, terms: &[(f64, f64, f64)]) -> Option<f64> {
    match *terms {
        [(a, b, c)] if b == 1.0 && c == 1.0 => Some(a * tau),
        _ => None,
    }
}

impl FractionalPolynomial {
    /// [`TimeScale::eval`] inside `[0, τ)` as the sum over the terms (eq. 29).
    #[inline(never)]
    fn eval_sum(&self, t: f64) -> KappaEval {
        let h = self.tau - t;
        let (mut k, mut kd) = (0.0, 0.0);
        let mut kdd = KddAcc::new();
        for &(a, b, c) in self.terms.iter() {
            let g = pw(h, -c);
            let gp = c * g / h;
            let gpp = (c + 1.0) * gp / h;
            let tb1 = pw(t, b - 1.0);
            k += a * pw(t, b) * g;
            kd += a * tb1 * (b * g + t * gp);
            kdd.add(a * tb1 * (2.0 * b * gp + t * gpp));
            if b != 1.0 {
                kdd.add_singular(b, a * b * (b - 1.0) * g, pw(t, b - 2.0));
            }
        }
        KappaEval {
            k,
            kd,
            kdd: kdd.value(),
        }
    }

    /// Builds eq. 29 from `τ > 0` and the terms `(a_i, b_i, c_i)`, each `> 0` and finite, at least
    /// one term. Errors name the field, e.g. `terms[0].a`.
    pub fn new(tau: f64, terms: &[(f64, f64, f64)]) -> Result<Self> {
        let tau = check_tau(tau)?;
        if terms.is_empty() {
            return Err(Error::param("terms", "[]", "at least one term (a, b, c)"));
        }
        for (i, &(a, b, c)) in terms.iter().enumerate() {
            check_coef(format!("terms[{i}].a"), a)?;
            check_coef(format!("terms[{i}].b"), b)?;
            check_coef(format!("terms[{i}].c"), c)?;
        }
        Ok(Self {
            tau,
            terms: terms.into(),
            power_one: power_one(tau, terms),
        })
    }

    /// The class-`K1` member of eq. 29 with one term (Definition 1.2):
    /// `κ(t) = τ^c t^b/(τ − t)^c` with `b = 1`, i.e. `a = τ^c`, so that `κ̇(0) = a/τ^c = 1`;
    /// `κ̈ = a [2c (τ−t)^{−c−1} + c(c+1) t (τ−t)^{−c−2}] > 0` on `[0, τ)`.
    ///
    /// Only `b = 1` normalises: at `t = 0` a term `a t^b/(τ − t)^c` has `κ̇(0) = 0` for `b > 1`
    /// and `κ̇(0) = +∞` for `b < 1`, whatever `a` is. Errors: field `tau` (finite `> 0`), `b`
    /// (must be 1), `c` (finite `> 0` with `τ^c` a finite positive number).
    ///
    /// `FractionalPolynomial::k1(20.0, 1.0, 1.0)` is [`FractionalPolynomial::paper_example`].
    pub fn k1(tau: f64, b: f64, c: f64) -> Result<Self> {
        let tau = check_tau(tau)?;
        check_unit_exponent(b, "29")?;
        let c = check_coef("c", c)?;
        // the same power as Algorithm 1's candidates (`design::family_candidates`)
        let a = tau.powf(c);
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::param(
                "c",
                c,
                format!("such that a = τ^c is a finite number > 0 (τ = {tau}, τ^c = {a:e})"),
            ));
        }
        Self::new(tau, &[(a, 1.0, c)])
    }

    /// The paper's example (Section IV-A/B): eq. 29 with `n = 1`, `a = 20`, `b = c = 1`,
    /// `τ = 20 s`, i.e. `κ(t) = 20t/(20 − t)`, `κ̇(0) = 1` (class `K1`).
    #[must_use]
    pub fn paper_example() -> Self {
        Self {
            tau: 20.0,
            terms: Box::new([(20.0, 1.0, 1.0)]),
            power_one: Some(20.0 * 20.0),
        }
    }

    /// The terms `(a_i, b_i, c_i)` of eq. 29.
    #[must_use]
    pub fn terms(&self) -> &[(f64, f64, f64)] {
        &self.terms
    }

    #[inline]
    fn k_kd(&self, t: f64) -> (f64, f64) {
        let e = self.eval(t);
        (e.k, e.kd)
    }
}

impl TimeScale for FractionalPolynomial {
    fn tau(&self) -> f64 {
        self.tau
    }

    /// `κ, κ̇, κ̈` of eq. 29 in closed form: with `g = (τ−t)^{−c}`,
    /// `κ̇_i = a t^{b−1}(b g + t g')`, `κ̈_i = a [b(b−1) t^{b−2} g + t^{b−1}(2b g' + t g'')]`.
    // inlined where the closed loop evaluates it (once per right-hand side), the sums of several
    // terms out of line
    #[inline]
    fn eval(&self, t: f64) -> KappaEval {
        if let Some(e) = KappaEval::outside(t, self.tau) {
            return e;
        }
        if let (Some(a_tau), [(a, _, _)]) = (self.power_one, &*self.terms) {
            // the paper's example: κ = a t/(τ − t), κ̇ = a τ/(τ − t)², κ̈ = 2 a τ/(τ − t)³
            let ih = 1.0 / (self.tau - t);
            let kd = a_tau * ih * ih;
            return KappaEval {
                k: a * t * ih,
                kd,
                kdd: 2.0 * kd * ih,
            };
        }
        self.eval_sum(t)
    }

    fn mu(&self, s: f64) -> f64 {
        if let Some(m) = mu_outside(s, self.tau) {
            return m;
        }
        if let [(a, b, c)] = *self.terms {
            if b == c {
                // `x^1 = x` exactly: the paper's example needs no `powf`
                let r = if b == 1.0 {
                    s / a
                } else {
                    (s / a).powf(1.0 / b)
                };
                return if r <= 1.0 {
                    self.tau * r / (1.0 + r)
                } else {
                    below_tau(self.tau - self.tau / (1.0 + r), self.tau)
                };
            }
        }
        invert_kappa(self.tau, s, |t| self.k_kd(t))
    }
}
