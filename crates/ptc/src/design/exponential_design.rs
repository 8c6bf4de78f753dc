//! Eq. A-7 from an ITC and `τ`: the Lyapunov-based exponential time-scale function.

use super::linearize::{linearize_itc, Linearization};
use super::lyapunov::Godunov;
use crate::control::Itc;
use crate::error::{Error, Result};
use crate::mapping::{Exponential, Scaled, TimeScale};
use crate::plant::EulerLagrange;

/// How `α ∈ (0, 0.5)` of eq. A-7 is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlphaRule {
    /// `α = ‖X‖/τ`: the only member of eq. A-7 with `κ̇(0) = 1`, i.e. `μ ∈ M1(τ)` as Algorithm 1
    /// step 2 asks. Admissible iff `τ > 2‖X‖`. Then `μ(s) = τ(1 − e^{−s/τ})` whatever `‖X‖` is;
    /// `‖X‖` only decides whether this `μ` is covered by the Proposition.
    K1,
    /// A given `α ∈ (0, 0.5)`. The result is of class `K(τ)` only; the PTC needs it normalised
    /// with [`Scaled`], which turns it into `μ_s(s) = τ(1 − e^{−s/τ})` and so loses the decay rate
    /// `α/‖X‖` of eq. A-7 (see [`ExponentialDesign::time_scale`]).
    Fixed(f64),
}

/// The time-scale function of eq. A-7, `μ(s) = τ(1 − exp(−α s/‖X‖))`, designed from the state
/// matrix `Q` of an exponentially stable ITC (the Proposition after Lemma A-1).
#[derive(Debug, Clone, PartialEq)]
pub struct ExponentialDesign {
    /// The Lyapunov solution of eq. A-2 and the constants of Lemma A-1.
    pub godunov: Godunov,
    /// The chosen `α`.
    pub alpha: f64,
    /// Eq. A-7 with that `α`.
    pub mapping: Exponential,
    /// Whether `κ̇(0) = 1` (`α = ‖X‖/τ`), i.e. `κ ∈ K1(τ)` without normalisation.
    pub class_k1: bool,
}

impl ExponentialDesign {
    /// Builds eq. A-7 for the state matrix `q` (Hurwitz) and horizon `τ`.
    ///
    /// Errors: [`Error::NotHurwitz`] (from eq. A-2); with [`AlphaRule::K1`] and `τ ≤ 2‖X‖`, an
    /// [`Error::InvalidParameter`] on `tau` giving `2‖X‖`; with [`AlphaRule::Fixed`], `α ∉ (0, 0.5)`.
    pub fn from_matrix(q: &nalgebra::DMatrix<f64>, tau: f64, rule: AlphaRule) -> Result<Self> {
        let godunov = Godunov::new(q)?;
        let xn = godunov.x_norm;
        let (mapping, class_k1) = match rule {
            AlphaRule::K1 => {
                let m = Exponential::k1(tau, xn).map_err(|_| {
                    Error::param(
                        "tau",
                        tau,
                        format!(
                            "> 2‖X‖ = {:.6} s for a class-K1 member of eq. A-7 (α = ‖X‖/τ < 0.5)",
                            2.0 * xn
                        ),
                    )
                })?;
                (m, true)
            }
            AlphaRule::Fixed(alpha) => {
                let m = Exponential::new(tau, alpha, xn)?;
                let k1 = (m.kappa_dot(0.0) - 1.0).abs() <= 1e-12;
                (m, k1)
            }
        };
        Ok(Self {
            alpha: mapping.alpha(),
            godunov,
            mapping,
            class_k1,
        })
    }

    /// Builds eq. A-7 for `itc` on the nominal `model`, linearising at the goal (numerically; use
    /// [`Self::from_matrix`] with [`Linearization::corollary2`] for the exact `Q`).
    pub fn from_itc<P, F>(
        model: &mut P,
        itc: &mut F,
        goal: &[f64],
        tau: f64,
        rule: AlphaRule,
    ) -> Result<(Self, Linearization)>
    where
        P: EulerLagrange + ?Sized,
        F: Itc<P> + ?Sized,
    {
        let lin = linearize_itc(model, itc, goal)?;
        Ok((Self::from_matrix(&lin.q, tau, rule)?, lin))
    }

    /// `‖X‖₂`.
    pub fn x_norm(&self) -> f64 {
        self.godunov.x_norm
    }

    /// A class-`K1` time-scale function for the PTC: eq. A-7 itself when `κ̇(0) = 1`, else eq. A-7
    /// normalised with [`Scaled`] (which equals `κ(t) = −τ ln(1 − t/τ)`, independent of `α` and
    /// `‖X‖`).
    pub fn time_scale(&self) -> Result<Box<dyn TimeScale>> {
        if self.class_k1 {
            Ok(Box::new(self.mapping))
        } else {
            Ok(Box::new(Scaled::new(self.mapping)?))
        }
    }
}
