//! `ptc.Figure`: a figure of `ptc_plot`, rendered to SVG or PNG in memory (embedded font, no
//! display server, no matplotlib).

use crate::ptc_error;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;

/// A figure; Jupyter shows it through `_repr_svg_` / `_repr_png_`.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct Figure {
    pub(crate) fig: ptc_plot::Figure,
}

fn render_err(e: anyhow::Error) -> PyErr {
    ptc_error(format!("cannot render the figure: {e:#}"), None)
}

#[pymethods]
impl Figure {
    /// The figure as SVG text.
    fn to_svg(&self, py: Python<'_>) -> PyResult<String> {
        py.detach(|| ptc_plot::render_svg_string(&self.fig))
            .map_err(render_err)
    }

    /// The figure as PNG bytes.
    fn to_png<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = py
            .detach(|| ptc_plot::render_png_bytes(&self.fig))
            .map_err(render_err)?;
        Ok(PyBytes::new(py, &b))
    }

    fn _repr_svg_(&self, py: Python<'_>) -> PyResult<String> {
        self.to_svg(py)
    }

    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.to_png(py)
    }

    /// Writes the figure; the format follows the extension (`.svg` or `.png`).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let r = match ext.as_deref() {
            Some("svg") => py.detach(|| ptc_plot::render_svg(&self.fig, &path)),
            Some("png") => py.detach(|| ptc_plot::render_png(&self.fig, &path)),
            _ => {
                return Err(ptc_error(
                    format!(
                        "path: invalid value {:?}, expected a file name ending in .svg or .png",
                        path.display().to_string()
                    ),
                    Some("path"),
                ))
            }
        };
        r.map_err(render_err)
    }
}
