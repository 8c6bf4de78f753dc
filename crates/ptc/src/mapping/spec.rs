//! Time-scale functions as parameters: the one description shared by scenario files and by the
//! design tools (Algorithm 1 writes its choice in this form).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::{Exponential, FractionalPolynomial, Logarithmic, Tangent, TimeScale};
use crate::error::Result;
use core::fmt;

/// A time-scale function `κ` of one of the paper's families, as parameters (so it can be read from
/// and written to a file); [`MappingSpec::build`] makes it for a horizon `τ`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum MappingSpec {
    /// Eq. 29: `κ(t) = Σ a t^b / (τ − t)^c`.
    Fractional {
        /// The terms.
        terms: Vec<FracTerm>,
    },
    /// Eq. 30: `κ(t) = −Σ a_i ln(1 − t/τ)`.
    Logarithmic {
        /// The coefficients `a_i > 0`.
        a: Vec<f64>,
    },
    /// Eq. 30p: `κ(t) = Σ a tan^b(π t / 2τ)`.
    Tangent {
        /// The terms.
        terms: Vec<TanTerm>,
    },
    /// Eq. A-7: `μ(s) = τ(1 − exp(−α s/‖X‖))`, `κ = μ⁻¹`.
    Exponential {
        /// `α ∈ (0, 0.5)`.
        alpha: f64,
        /// `‖X‖₂ > 0` of eq. A-2.
        x_norm: f64,
    },
}

/// One term `a t^b / (τ − t)^c` of eq. 29.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FracTerm {
    /// `a > 0`.
    pub a: f64,
    /// `b > 0`.
    pub b: f64,
    /// `c > 0`.
    pub c: f64,
}

/// One term `a tan^b(π t / 2τ)` of eq. 30p.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct TanTerm {
    /// `a > 0`.
    pub a: f64,
    /// `b > 0`.
    pub b: f64,
}

impl MappingSpec {
    /// Eq. 29 with the single term `a t^b/(τ − t)^c`.
    #[must_use]
    pub fn fractional(a: f64, b: f64, c: f64) -> Self {
        MappingSpec::Fractional {
            terms: vec![FracTerm { a, b, c }],
        }
    }

    /// Eq. 30p with the single term `a tan^b(π t/2τ)`.
    #[must_use]
    pub fn tangent(a: f64, b: f64) -> Self {
        MappingSpec::Tangent {
            terms: vec![TanTerm { a, b }],
        }
    }

    /// Builds the time-scale function for horizon `τ`; errors name the parameter and its range.
    pub fn build(&self, tau: f64) -> Result<Box<dyn TimeScale>> {
        Ok(match self {
            MappingSpec::Fractional { terms } => Box::new(fractional_of(tau, terms)?),
            MappingSpec::Logarithmic { a } => Box::new(Logarithmic::new(tau, a)?),
            MappingSpec::Tangent { terms } => {
                let t: Vec<_> = terms.iter().map(|t| (t.a, t.b)).collect();
                Box::new(Tangent::new(tau, &t)?)
            }
            MappingSpec::Exponential { alpha, x_norm } => {
                Box::new(Exponential::new(tau, *alpha, *x_norm)?)
            }
        })
    }

    /// Eq. 29's fractional polynomial for horizon `τ` as its own type, if this is one (`None`
    /// for the other families): what [`Self::build`] boxes.
    pub fn build_fractional(&self, tau: f64) -> Option<Result<FractionalPolynomial>> {
        match self {
            MappingSpec::Fractional { terms } => Some(fractional_of(tau, terms)),
            _ => None,
        }
    }
}

/// Eq. 29 from the terms of a `fractional` mapping.
fn fractional_of(tau: f64, terms: &[FracTerm]) -> Result<FractionalPolynomial> {
    let t: Vec<_> = terms.iter().map(|t| (t.a, t.b, t.c)).collect();
    FractionalPolynomial::new(tau, &t)
}

impl fmt::Display for MappingSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MappingSpec::Exponential { alpha, x_norm } => write!(
                f,
                "eq. A-7 exponential, α = {alpha:.6}, ‖X‖ = {x_norm:.6} (μ(s) = τ(1 − e^(−αs/‖X‖)))"
            ),
            MappingSpec::Logarithmic { a } => {
                let a: Vec<String> = a.iter().map(|x| x.to_string()).collect();
                if a.len() == 1 {
                    write!(f, "eq. 30 logarithmic, κ(t) = −{} ln(1 − t/τ)", a[0])
                } else {
                    write!(
                        f,
                        "eq. 30 logarithmic, κ(t) = −({}) ln(1 − t/τ)",
                        a.join(" + ")
                    )
                }
            }
            MappingSpec::Fractional { terms } => {
                write!(f, "eq. 29 fractional, κ(t) =")?;
                for (i, t) in terms.iter().enumerate() {
                    let sep = if i == 0 { " " } else { " + " };
                    write!(f, "{sep}{:.6} t^{}/(τ − t)^{}", t.a, t.b, t.c)?;
                }
                Ok(())
            }
            MappingSpec::Tangent { terms } => {
                write!(f, "eq. 30p tangent, κ(t) =")?;
                for (i, t) in terms.iter().enumerate() {
                    let sep = if i == 0 { " " } else { " + " };
                    write!(f, "{sep}{:.6} tan^{}(πt/2τ)", t.a, t.b)?;
                }
                Ok(())
            }
        }
    }
}
