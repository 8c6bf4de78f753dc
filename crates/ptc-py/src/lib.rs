//! Python bindings of `ptc` (the extension module `ptc._ptc`; the package `ptc` is its typed
//! facade).
//!
//! This crate only converts types: scenarios go through [`ptc::scenario`], studies through
//! [`ptc::study`], controllers, models and design tools through the library's own types, and
//! figures through [`ptc_plot`]. Library errors become `ptc.PtcError` (a `ValueError`) with the
//! library's message, which names the field; a panic is caught at the boundary and reported the
//! same way, so that none reaches Python.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

mod convert;
mod design;
mod figure;
mod model;
mod realtime;
mod scenario;
mod study;
mod table;

create_exception!(
    ptc,
    PtcError,
    PyValueError,
    "Invalid input or a failed computation; the message names the field, the value and what is allowed."
);

/// `ptc.PtcError` with `message`; `field` (if any) is set as the exception's `field` attribute.
pub(crate) fn ptc_error(message: impl Into<String>, field: Option<&str>) -> PyErr {
    let message = message.into();
    Python::attach(|py| {
        let err = PtcError::new_err(message);
        // `field` is informative; a failure to set it must not hide the error itself.
        let _ = err.value(py).setattr("field", field);
        err
    })
}

/// A library error as `ptc.PtcError`.
pub(crate) fn lib_err(e: ptc::Error) -> PyErr {
    ptc_error(e.to_string(), e.field())
}

/// Runs `f`, turning a panic into `ptc.PtcError` so that it never unwinds into Python.
pub(crate) fn guard<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| payload.downcast_ref::<&str>().copied())
                .unwrap_or("unknown panic");
            Err(ptc_error(format!("{what} failed: {msg}"), None))
        }
    }
}

/// The extension module `ptc._ptc`.
#[pymodule]
fn _ptc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PtcError", m.py().get_type::<PtcError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<study::StudyResult>()?;
    m.add_class::<study::Case>()?;
    m.add_class::<figure::Figure>()?;
    m.add_class::<realtime::Controller>()?;
    m.add_class::<realtime::ControllerStatus>()?;
    m.add_class::<model::Robot>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<design::Design>()?;
    m.add_class::<design::Assessment>()?;
    m.add_class::<table::RunTable>()?;
    m.add_function(wrap_pyfunction!(table::run_shard, m)?)?;
    m.add_function(wrap_pyfunction!(table::merge_tables, m)?)?;
    m.add_function(wrap_pyfunction!(table::study_from_table, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(realtime::prescribed_time, m)?)?;
    m.add_function(wrap_pyfunction!(design::design, m)?)?;
    m.add_function(wrap_pyfunction!(design::assess, m)?)?;
    Ok(())
}
