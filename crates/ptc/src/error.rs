//! Typed errors of the library. Every parameter error names the field and the allowed range.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use thiserror::Error;

#[cfg(feature = "std")]
use crate::sim::Failure;

/// Result alias used across the crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;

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
    #[cfg(feature = "std")]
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
    /// A scenario (TOML) could not be parsed: a field of the wrong type, an unknown field or
    /// variant, a missing field, malformed TOML.
    #[error("{}{message}", if field.is_empty() { String::new() } else { format!("in `{field}`: ") })]
    Parse {
        /// The path of the field, e.g. `simulation.t_end` or `itc.obstacles[0].shape` (empty
        /// when the text itself is malformed).
        field: String,
        /// What was wrong and what was expected.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// An error raised while building one part of a scenario (a robot model, a time-scale
    /// function, a disturbance file, ...).
    #[error("in [{section}]: {error}")]
    In {
        /// The part, e.g. `plant` or `ptc.mapping`.
        section: String,
        /// The error (shown in this one's message, so not also a `source`).
        error: Box<Error>,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn param(
        field: impl Into<String>,
        value: impl core::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// The error as raised inside the part `section` of a larger input (a scenario): the field
    /// of [`Error::InvalidParameter`], [`Error::DimensionMismatch`] and [`Error::Parse`] gets
    /// the prefix `section.` (`epsilon` inside `ptc` becomes `ptc.epsilon`); other errors are
    /// wrapped in [`Error::In`].
    #[must_use]
    pub fn within(self, section: &str) -> Self {
        let join = |f: String| {
            if f.is_empty() {
                section.to_string()
            } else if f.starts_with(&format!("{section}.")) {
                f
            } else {
                format!("{section}.{f}")
            }
        };
        match self {
            Error::InvalidParameter {
                field,
                value,
                allowed,
            } => Error::InvalidParameter {
                field: join(field),
                value,
                allowed,
            },
            Error::DimensionMismatch {
                field,
                expected,
                got,
            } => Error::DimensionMismatch {
                field: join(field),
                expected,
                got,
            },
            Error::Parse { field, message } => Error::Parse {
                field: join(field),
                message,
            },
            Error::In { section: s, error } => Error::In {
                section: join(s),
                error,
            },
            e => Error::In {
                section: section.to_string(),
                error: Box::new(e),
            },
        }
    }

    /// The error with its field renamed: a field `from`, or one starting with `from.` or
    /// `from[`, gets `to` in place of `from` (the first pair that matches), for a part whose
    /// parameters an input calls by other names (`P` in the control law is `p` in a scenario).
    #[must_use]
    pub fn renamed(self, names: &[(&str, &str)]) -> Self {
        let rename = |f: String| {
            for (from, to) in names {
                if let Some(rest) = f.strip_prefix(from) {
                    if rest.is_empty() || rest.starts_with('.') || rest.starts_with('[') {
                        return format!("{to}{rest}");
                    }
                }
            }
            f
        };
        match self {
            Error::InvalidParameter {
                field,
                value,
                allowed,
            } => Error::InvalidParameter {
                field: rename(field),
                value,
                allowed,
            },
            Error::DimensionMismatch {
                field,
                expected,
                got,
            } => Error::DimensionMismatch {
                field: rename(field),
                expected,
                got,
            },
            Error::NotHurwitz {
                field,
                max_real_part,
            } => Error::NotHurwitz {
                field: rename(field),
                max_real_part,
            },
            Error::In { section, error } => Error::In {
                section,
                error: Box::new(error.renamed(names)),
            },
            e => e,
        }
    }

    /// The name of the field this error is about, if it names one.
    #[must_use]
    pub fn field(&self) -> Option<&str> {
        match self {
            Error::InvalidParameter { field, .. }
            | Error::DimensionMismatch { field, .. }
            | Error::NotHurwitz { field, .. }
            | Error::Parse { field, .. } => Some(field),
            Error::In { error, .. } => error.field(),
            _ => None,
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

/// A stepper's failure is an error in its own right (callers of [`Stepper::step`] may propagate it
/// with `?` into `Box<dyn std::error::Error>`); [`crate::sim::simulate`] reports it as a failed run
/// ([`crate::sim::Status::Failed`], [`Error::Simulation`] from `Solution::into_result`).
///
/// [`Stepper::step`]: crate::sim::integrate::Stepper::step
#[cfg(feature = "std")]
impl std::error::Error for crate::sim::integrate::StepError {}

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
#[allow(clippy::eq_op)] // `x − x` on purpose: `0` or NaN
pub fn check_all_finite(field: &str, v: &[f64]) -> Result<()> {
    // `x − x` is `0` for a finite `x` and NaN otherwise, and a NaN stays in a sum: four sums
    // without a branch (for long tables), then the search for the first offender only if one is
    let mut acc = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x - x;
        }
    }
    let rest: f64 = chunks.remainder().iter().map(|x| x - x).sum();
    if (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest == 0.0 {
        return Ok(());
    }
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::param(format!("{field}[{i}]"), x, "a finite number"));
        }
    }
    Ok(())
}

/// The largest input file [`read_input_file`] reads (64 MiB).
#[cfg(feature = "std")]
pub const MAX_INPUT_FILE_BYTES: u64 = 64 << 20;

/// Reads an input file (a scenario, a URDF, a disturbance table, a reference) as UTF-8 text.
///
/// Only regular files are read: a FIFO, a device or a directory is refused before it is opened
/// (reading a FIFO would block until a writer comes, `/dev/zero` never ends), and so is a file
/// above [`MAX_INPUT_FILE_BYTES`]. Errors are [`Error::Io`] naming the path.
#[cfg(feature = "std")]
pub fn read_input_file(path: &std::path::Path) -> Result<String> {
    let io = |message: String| Error::Io {
        path: path.display().to_string(),
        message,
    };
    let meta = std::fs::metadata(path).map_err(|e| io(e.to_string()))?;
    if !meta.is_file() {
        return Err(io(
            "not a regular file (a FIFO, a device or a directory cannot be read as input)".into(),
        ));
    }
    if meta.len() > MAX_INPUT_FILE_BYTES {
        return Err(io(format!(
            "{} bytes, above the largest input file of {MAX_INPUT_FILE_BYTES} bytes",
            meta.len()
        )));
    }
    let text = std::fs::read(path).map_err(|e| io(e.to_string()))?;
    String::from_utf8(text).map_err(|e| io(format!("not UTF-8 text: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_names_the_first_offender_wherever_it_is() {
        for len in [0usize, 1, 3, 4, 5, 9, 17] {
            let ok: Vec<f64> = (0..len).map(|i| 1e300 * (i as f64 - 3.0)).collect();
            assert!(check_all_finite("v", &ok).is_ok(), "len {len}");
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for at in 0..len {
                    let mut v = ok.clone();
                    v[at] = bad;
                    if at + 2 < len {
                        v[at + 2] = f64::NAN;
                    }
                    let msg = check_all_finite("v", &v).unwrap_err().to_string();
                    assert!(
                        msg.contains(&format!("v[{at}]")),
                        "len {len}, at {at}: {msg}"
                    );
                }
            }
        }
    }
}
