//! Normalisation of a class-K function to `κ̇(0) = 1` (Definition 1.2).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::{KappaEval, MuEval, TimeScale};
use crate::error::{Error, Result};

/// `κ_s(t) = κ(t)/κ̇(0)`, the class `K(τ)` function `κ` rescaled so that `κ̇_s(0) = 1`
/// (the first condition of class `K1`, Definition 1.2; `κ̈ ≥ 0` is unaffected by the positive
/// scale). Its inverse is `μ_s(s) = μ(κ̇(0) s)`, with `μ̇_s = κ̇(0) μ̇`, `μ̈_s = κ̇(0)² μ̈`
/// (Lemma 1.1). Works with any `K: TimeScale`, including `Box<dyn TimeScale>`.
#[derive(Debug, Clone)]
pub struct Scaled<K> {
    inner: K,
    scale: f64,
}

impl<K: TimeScale> Scaled<K> {
    /// Wraps `inner`; errors (field `kappa_dot(0)`) unless `κ̇(0)` is finite and `> 0`.
    pub fn new(inner: K) -> Result<Self> {
        let scale = inner.kappa_dot(0.0);
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::param(
                "kappa_dot(0)",
                scale,
                "finite and > 0 to normalise κ̇(0) to 1",
            ));
        }
        Ok(Self { inner, scale })
    }

    /// The scale factor `κ̇(0)` of the wrapped function.
    #[must_use]
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The wrapped function `κ`.
    #[must_use]
    pub fn inner(&self) -> &K {
        &self.inner
    }

    /// Unwraps to `κ`.
    #[must_use]
    pub fn into_inner(self) -> K {
        self.inner
    }
}

impl<K: TimeScale> TimeScale for Scaled<K> {
    fn tau(&self) -> f64 {
        self.inner.tau()
    }
    /// `κ(t)/κ̇(0)`, `κ̇(t)/κ̇(0)`, `κ̈(t)/κ̇(0)`.
    fn eval(&self, t: f64) -> KappaEval {
        let e = self.inner.eval(t);
        KappaEval {
            k: e.k / self.scale,
            kd: e.kd / self.scale,
            kdd: e.kdd / self.scale,
        }
    }
    /// `μ(κ̇(0) s)`.
    fn mu(&self, s: f64) -> f64 {
        self.inner.mu(self.scale * s)
    }
    /// `μ(κ̇(0) s)`, `κ̇(0) μ̇(κ̇(0) s)`, `κ̇(0)² μ̈(κ̇(0) s)`.
    fn mu_eval(&self, s: f64) -> MuEval {
        let e = self.inner.mu_eval(self.scale * s);
        MuEval {
            m: e.m,
            md: self.scale * e.md,
            mdd: self.scale * self.scale * e.mdd,
        }
    }
}
