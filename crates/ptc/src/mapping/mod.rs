//! Time-scale functions (Definition 1, Lemma 1, Section IV-A).
//!
//! A time-scale function `κ ∈ K(τ)` maps the PTC's finite horizon `[0, τ)` onto the ITC's infinite
//! time `[0, ∞)`; its inverse `μ = κ⁻¹ ∈ M(τ)` maps back. Class `K1` adds `κ̇(0) = 1` and `κ̈ ≥ 0`.
//! Every function here gives `κ, κ̇, κ̈` in closed form and `μ, μ̇, μ̈` in closed form where one
//! exists, otherwise by a safeguarded root-finder.
//!
//! Domain conventions shared by every type here: `κ(t) = +∞` (and so are `κ̇`, `κ̈`) for
//! `t ≥ τ`; `t < 0` or NaN is outside the domain and gives NaN; `μ(+∞) = τ`, while `μ(s) < τ`
//! for every finite `s` (at worst the largest double below `τ`); `s < 0` or NaN gives NaN. The PTC only calls `κ` on `[0, τ)`.
//!
//! Accuracy of the numerical inverses: `|μ(κ(t)) − t| ≲ 1e-13 τ`, and `κ(μ(s))` matches `s` to
//! about `1e-13` relative wherever that is representable, i.e. up to the unavoidable
//! `κ̇(μ(s)) · ulp(τ)` that comes from rounding `μ(s)` to a double near `τ`.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

mod check;
mod exponential;
mod fractional;
mod inverse;
mod logarithmic;
mod mean;
mod scaled;
mod spec;
mod sum;
mod tangent;

pub use check::check_k1;
pub use exponential::Exponential;
pub use fractional::FractionalPolynomial;
pub use logarithmic::Logarithmic;
pub use mean::MeanOfM;
pub use scaled::Scaled;
pub use spec::{FracTerm, MappingSpec, TanTerm};
pub use sum::Sum;
pub use tangent::Tangent;

use alloc::sync::Arc;

use crate::error::{Error, Result};

/// The value of `κ` and its first two derivatives at one time (one evaluation, shared work).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KappaEval {
    /// `κ(t)`.
    pub k: f64,
    /// `κ̇(t)`.
    pub kd: f64,
    /// `κ̈(t)`.
    pub kdd: f64,
}

/// The value of `μ = κ⁻¹` and its first two derivatives at one ITC time `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuEval {
    /// `μ(s)`.
    pub m: f64,
    /// `μ̇(s) = 1/κ'(μ(s))` (Lemma 1.1).
    pub md: f64,
    /// `μ̈(s) = −κ''(μ)/κ'(μ)³` (Lemma 1.1).
    pub mdd: f64,
}

/// A time-scale function `κ ∈ K(τ)` and its inverse `μ ∈ M(τ)` (Definition 1).
///
/// Implementations must be cheap to evaluate and must not allocate: the PTC calls
/// [`TimeScale::eval`] once per torque evaluation.
pub trait TimeScale: Send + Sync + core::fmt::Debug {
    /// The horizon `τ` (s): `κ(t) → ∞` as `t → τ`.
    #[must_use]
    fn tau(&self) -> f64;
    /// `κ, κ̇, κ̈` at `t ∈ [0, τ)`.
    #[must_use]
    fn eval(&self, t: f64) -> KappaEval;
    /// `μ(s) = κ⁻¹(s)` for `s ∈ [0, ∞)`.
    #[must_use]
    fn mu(&self, s: f64) -> f64;
    /// `κ(t)`.
    #[must_use]
    fn kappa(&self, t: f64) -> f64 {
        self.eval(t).k
    }
    /// `κ̇(t)`.
    #[must_use]
    fn kappa_dot(&self, t: f64) -> f64 {
        self.eval(t).kd
    }
    /// `κ̈(t)`.
    #[must_use]
    fn kappa_ddot(&self, t: f64) -> f64 {
        self.eval(t).kdd
    }
    /// `μ, μ̇, μ̈` at `s`, from Lemma 1.1: `μ̇ = 1/κ'(μ)`, `μ̈ = −κ''(μ) μ̇³`.
    #[must_use]
    fn mu_eval(&self, s: f64) -> MuEval {
        let m = self.mu(s);
        let e = self.eval(m);
        let md = 1.0 / e.kd;
        MuEval {
            m,
            md,
            mdd: -e.kdd * md * md * md,
        }
    }
}

macro_rules! forward_time_scale {
    ($($ptr:ident),*) => {$(
        /// Forwards to the pointee, so boxed and shared time-scale functions compose
        /// (e.g. in [`Sum`], [`MeanOfM`] and [`Scaled`]).
        impl<T: TimeScale + ?Sized> TimeScale for $ptr<T> {
            fn tau(&self) -> f64 {
                (**self).tau()
            }
            fn eval(&self, t: f64) -> KappaEval {
                (**self).eval(t)
            }
            fn mu(&self, s: f64) -> f64 {
                (**self).mu(s)
            }
            fn kappa(&self, t: f64) -> f64 {
                (**self).kappa(t)
            }
            fn kappa_dot(&self, t: f64) -> f64 {
                (**self).kappa_dot(t)
            }
            fn kappa_ddot(&self, t: f64) -> f64 {
                (**self).kappa_ddot(t)
            }
            fn mu_eval(&self, s: f64) -> MuEval {
                (**self).mu_eval(s)
            }
        }
    )*};
}
forward_time_scale!(Box, Arc);

impl KappaEval {
    /// All three values NaN (argument outside the domain, `t < 0` or NaN).
    pub(crate) const NAN: Self = Self {
        k: f64::NAN,
        kd: f64::NAN,
        kdd: f64::NAN,
    };
    /// All three values `+∞` (`t ≥ τ`, Definition 1.1: `κ(t) → ∞` as `t → τ⁻`).
    pub(crate) const INF: Self = Self {
        k: f64::INFINITY,
        kd: f64::INFINITY,
        kdd: f64::INFINITY,
    };
    /// The out-of-domain value for `t`, if `t ∉ [0, τ)`.
    #[inline]
    pub(crate) fn outside(t: f64, tau: f64) -> Option<Self> {
        if t.is_nan() || t < 0.0 {
            Some(Self::NAN)
        } else if t >= tau {
            Some(Self::INF)
        } else {
            None
        }
    }
}

/// Validates the horizon `τ` (field `tau`).
pub(crate) fn check_tau(tau: f64) -> Result<f64> {
    if tau.is_finite() && tau > 0.0 {
        Ok(tau)
    } else {
        Err(Error::param("tau", tau, "a finite number > 0 (s)"))
    }
}

/// Validates a strictly positive finite coefficient named `field`.
pub(crate) fn check_coef(field: impl Into<String>, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Error::param(field, x, "a finite number > 0"))
    }
}

/// Checks the exponent `b` of a single-term class-`K1` constructor (field `b`): a term `a t^b ...`
/// of eq. 29 or `a tan^b(...)` of eq. 30p has `κ̇(0) = 0` for `b > 1` and `κ̇(0) = ∞` for `b < 1`,
/// so only `b = 1` can be normalised to `κ̇(0) = 1` (Definition 1.2).
pub(crate) fn check_unit_exponent(b: f64, eq: &str) -> Result<()> {
    if b == 1.0 {
        return Ok(());
    }
    let why = if b > 1.0 {
        "κ̇(0) = 0 for b > 1"
    } else if b < 1.0 {
        "κ̇(0) = ∞ for b < 1"
    } else {
        "b is not a number"
    };
    Err(Error::param(
        "b",
        b,
        format!("1 for a class-K1 map of eq. {eq} ({why}, whatever a is)"),
    ))
}

/// Handles `s ∉ [0, ∞)` for `μ`: NaN for `s < 0` or NaN, `τ` for `s = +∞`.
#[inline]
pub(crate) fn mu_outside(s: f64, tau: f64) -> Option<f64> {
    if s.is_nan() || s < 0.0 {
        Some(f64::NAN)
    } else if s == f64::INFINITY {
        Some(tau)
    } else {
        None
    }
}

/// `x^e` for `x ≥ 0`, with a fast exact path for small integer exponents (`|e| ≤ 8`), which have
/// the same limits at `x = 0` as `powf` (`0^0 = 1`, `0^{−n} = +∞`).
#[inline]
pub(crate) fn pw(x: f64, e: f64) -> f64 {
    if e.fract() == 0.0 && e.abs() <= 8.0 {
        x.powi(e as i32)
    } else {
        x.powf(e)
    }
}

/// Clamps `μ(s)` for finite `s` into `[0, τ)`: where the exact `μ(s)` lies within half an ulp of
/// `τ` the rounded value would be `τ` itself (where `κ = ∞`); return the largest double below `τ`.
#[inline]
pub(crate) fn below_tau(m: f64, tau: f64) -> f64 {
    if m >= tau {
        f64::from_bits(tau.to_bits() - 1)
    } else {
        m
    }
}

/// Accumulates `κ̈` contributions of power-law terms `p · t^{b−2}`, where `t^{b−2}` may overflow
/// (`b < 2` at or near `t = 0`): the infinite term of smallest exponent `b` dominates.
pub(crate) struct KddAcc {
    sum: f64,
    inf_b: f64,
    inf_sign: f64,
}

impl KddAcc {
    pub(crate) fn new() -> Self {
        Self {
            sum: 0.0,
            inf_b: f64::INFINITY,
            inf_sign: 0.0,
        }
    }
    /// Adds `coef · p` where `p = base^{b−2}` (coef finite, sign of `coef` gives the sign of ∞).
    #[inline]
    pub(crate) fn add_singular(&mut self, b: f64, coef: f64, p: f64) {
        if p.is_infinite() {
            if b < self.inf_b {
                self.inf_b = b;
                self.inf_sign = coef.signum();
            }
        } else {
            self.sum += coef * p;
        }
    }
    #[inline]
    pub(crate) fn add(&mut self, x: f64) {
        self.sum += x;
    }
    #[inline]
    pub(crate) fn value(&self) -> f64 {
        if self.inf_sign != 0.0 {
            self.inf_sign * f64::INFINITY
        } else {
            self.sum
        }
    }
}
