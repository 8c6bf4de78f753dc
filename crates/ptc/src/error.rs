//! Typed errors of the library. Every parameter error names the field and the allowed range.

use thiserror::Error;

use crate::sim::Failure;

/// Result alias used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Errors raised by the library.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum Error {
    /// A parameter is outside its allowed range.
    #[error("invalid parameter `{field}` = {value}: must be {allowed}")]
    InvalidParameter {
        /// Name of the offending field, e.g. `tau` or `switching.epsilon`.
        field: String,
        /// The value given, formatted.
        value: String,
        /// The allowed range, in words, e.g. `> 0` or `in (0, tau) = (0, 20)`.
        allowed: String,
    },
    /// Two objects that must agree in size do not.
    #[error("dimension mismatch in `{field}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Name of the offending field.
        field: String,
        /// Expected dimension.
        expected: usize,
        /// Given dimension.
        got: usize,
    },
    /// A time-scale function is not of class K1 (Definition 1.2).
    #[error("time-scale function is not of class K1: {0}")]
    NotClassK1(String),
    /// A matrix that must be Hurwitz (all eigenvalues with negative real part) is not.
    #[error("matrix `{field}` is not Hurwitz: largest real part of its eigenvalues is {max_real_part:e}")]
    NotHurwitz {
        /// Name of the matrix.
        field: String,
        /// Largest real part of its eigenvalues.
        max_real_part: f64,
    },
    /// A numerical procedure failed (root finding, factorisation, ...).
    #[error("numerical failure in {context}: {reason}")]
    Numerical {
        /// Which procedure failed.
        context: String,
        /// Why.
        reason: String,
    },
    /// A robot model (URDF) is malformed or unsupported.
    #[error("robot model: {0}")]
    Model(String),
    /// A simulation stopped early; the trajectory up to the failure is kept by the caller.
    #[error(
        "simulation stopped at t = {} s: {}{failure}",
        .failure.t(),
        .context.as_deref().map(|c| format!("{c}: ")).unwrap_or_default()
    )]
    Simulation {
        /// What was simulated, if the caller said (e.g. `nominal ITC run`).
        context: Option<String>,
        /// When and why it stopped.
        failure: Failure,
    },
    /// Input data (a CSV file, a reference file, ...) is malformed.
    #[error("{0}")]
    Data(String),
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn param(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`Error::DimensionMismatch`].
    pub fn dim(field: impl Into<String>, expected: usize, got: usize) -> Self {
        Error::DimensionMismatch {
            field: field.into(),
            expected,
            got,
        }
    }
}

/// Checks that `x` is finite; the error names `field`.
pub fn check_finite(field: &str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::param(field, x, "a finite number"))
    }
}

/// Checks that `x` is finite and strictly positive; the error names `field`.
pub fn check_positive(field: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Error::param(field, x, "a finite number > 0"))
    }
}

/// Checks that every entry of `v` is finite; the error names `field[i]`.
pub fn check_all_finite(field: &str, v: &[f64]) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::param(format!("{field}[{i}]"), x, "a finite number"));
        }
    }
    Ok(())
}
