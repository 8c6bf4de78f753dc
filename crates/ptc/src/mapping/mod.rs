//! Time-scale functions (Definition 1, Lemma 1, Section IV-A).
//!
//! A time-scale function `κ ∈ K(τ)` maps the PTC's finite horizon `[0, τ)` onto the ITC's infinite
//! time `[0, ∞)`; its inverse `μ = κ⁻¹ ∈ M(τ)` maps back. Class `K1` adds `κ̇(0) = 1` and `κ̈ ≥ 0`.
//! Every function here gives `κ, κ̇, κ̈` in closed form and `μ, μ̇, μ̈` in closed form where one
//! exists, otherwise by a safeguarded root-finder.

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
pub trait TimeScale: Send + Sync + std::fmt::Debug {
    /// The horizon `τ` (s): `κ(t) → ∞` as `t → τ`.
    fn tau(&self) -> f64;
    /// `κ, κ̇, κ̈` at `t ∈ [0, τ)`.
    fn eval(&self, t: f64) -> KappaEval;
    /// `μ(s) = κ⁻¹(s)` for `s ∈ [0, ∞)`.
    fn mu(&self, s: f64) -> f64;
    /// `κ(t)`.
    fn kappa(&self, t: f64) -> f64 {
        self.eval(t).k
    }
    /// `κ̇(t)`.
    fn kappa_dot(&self, t: f64) -> f64 {
        self.eval(t).kd
    }
    /// `κ̈(t)`.
    fn kappa_ddot(&self, t: f64) -> f64 {
        self.eval(t).kdd
    }
    /// `μ, μ̇, μ̈` at `s`, from Lemma 1.1: `μ̇ = 1/κ'(μ)`, `μ̈ = −κ''(μ) μ̇³`.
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

/// Checks Definition 1.2 (class K1). Placeholder until the full check lands.
pub fn check_k1<K: TimeScale + ?Sized>(k: &K) -> crate::Result<()> {
    let kd0 = k.eval(0.0).kd;
    if (kd0 - 1.0).abs() > 1e-9 {
        return Err(crate::Error::NotClassK1(format!("κ̇(0) = {kd0}, must be 1")));
    }
    Ok(())
}
