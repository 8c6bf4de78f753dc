//! `ptc.run_shard` and `ptc.merge_tables`: the library's sweep shards ([`ptc::study::Sweep`])
//! and their merge, with the run table handed to Python through the Arrow PyCapsule interface
//! (`__arrow_c_stream__`, `__arrow_c_schema__`), so that pyarrow, polars and pandas take it
//! without a copy.

use crate::convert::value_to_py;
use crate::scenario::Scenario;
use crate::{guard, lib_err, ptc_error};
use arrow_array::ffi::FFI_ArrowSchema;
use arrow_array::ffi_stream::{FFI_ArrowArrayStream, RecordBatchStreamReader};
use arrow_array::{RecordBatchIterator, RecordBatchReader};
use ptc::study::{self, Shard, Sweep};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyCapsule};
use std::sync::Arc;

/// A run table: one row per simulated case of a sweep (or of one shard of it), failed runs
/// included. An Arrow stream (`pyarrow.table(t)`, `polars.DataFrame(t)`) through
/// `__arrow_c_stream__`.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct RunTable {
    pub(crate) inner: Arc<study::RunTable>,
}

#[pymethods]
impl RunTable {
    /// The Arrow schema as a PyCapsule (`arrow_schema`).
    fn __arrow_c_schema__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyCapsule>> {
        let schema = FFI_ArrowSchema::try_from(self.inner.schema().as_ref())
            .map_err(|e| ptc_error(format!("cannot export the table's schema: {e}"), None))?;
        PyCapsule::new_with_value(py, schema, c"arrow_schema")
    }

    /// The table as an Arrow C stream in a PyCapsule (`arrow_array_stream`); a requested schema
    /// other than the table's own is not supported (it is ignored, as the protocol allows).
    #[pyo3(signature = (requested_schema = None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let batch = self.inner.to_record_batch().map_err(lib_err)?;
        let schema = batch.schema();
        let reader: Box<dyn RecordBatchReader + Send> =
            Box::new(RecordBatchIterator::new(vec![Ok(batch)], schema));
        PyCapsule::new_with_value(py, FFI_ArrowArrayStream::new(reader), c"arrow_array_stream")
    }

    /// Rows.
    fn __len__(&self) -> usize {
        self.inner.rows.len()
    }

    /// `(k, n)`: which shard of how many (`(0, 1)`: the whole study).
    #[getter]
    fn shard(&self) -> (usize, usize) {
        (self.inner.meta.shard.k, self.inner.meta.shard.n)
    }

    /// The parameter columns.
    #[getter]
    fn parameters(&self) -> Vec<String> {
        self.inner.parameters.clone()
    }

    /// The hash of the scenario it is of.
    #[getter]
    fn scenario_hash(&self) -> String {
        self.inner.meta.scenario_hash.clone()
    }

    /// Cases in the whole study (all shards).
    #[getter]
    fn total_runs(&self) -> usize {
        self.inner.meta.total_runs
    }

    /// The summary per point (`points.json` of `ptc run`).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(self.inner.summary())
            .map_err(|e| ptc_error(format!("cannot convert the summary: {e}"), None))?;
        value_to_py(py, &v)
    }

    /// The table as CSV text (`runs.csv` of `ptc run`).
    fn to_csv(&self) -> String {
        self.inner.to_csv()
    }

    /// The table as Parquet bytes (`runs.parquet` of `ptc run`).
    fn to_parquet<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = self.inner.to_parquet().map_err(lib_err)?;
        Ok(PyBytes::new(py, &b))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<RunTable>()
            .is_ok_and(|o| *o.get().inner == *self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "RunTable(shard={}, rows={}, parameters={:?})",
            self.inner.meta.shard,
            self.inner.rows.len(),
            self.inner.parameters
        )
    }
}

/// Runs shard `k` of `n` of the scenario's sweep (a scenario without `[sweep]` is one point) on
/// `threads` threads (all cores if `None`) with the GIL released, and returns its run table.
#[pyfunction]
#[pyo3(signature = (scenario, k = 0, n = 1, threads = None))]
pub fn run_shard(
    py: Python<'_>,
    scenario: &Scenario,
    k: usize,
    n: usize,
    threads: Option<usize>,
) -> PyResult<RunTable> {
    let shard = Shard::new(k, n).map_err(lib_err)?;
    if threads == Some(0) {
        return Err(ptc_error(
            "threads: invalid value 0, expected at least 1 (or None for all cores)",
            Some("threads"),
        ));
    }
    let spec = scenario.spec.clone();
    let table = py.detach(move || {
        guard("a sweep shard", || {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
                .map_err(|e| ptc_error(format!("threads: cannot start the pool: {e}"), None))?;
            pool.install(|| {
                Sweep::new(&spec)
                    .and_then(|s| s.run(shard, None, None))
                    .map_err(lib_err)
            })
        })
    })?;
    Ok(RunTable {
        inner: Arc::new(table),
    })
}

/// Reads a run table from any object with `__arrow_c_stream__` (a `pyarrow.Table`, a
/// `RunTable`, ...).
fn import(obj: &Bound<'_, PyAny>) -> PyResult<study::RunTable> {
    let capsule = obj.call_method0("__arrow_c_stream__").map_err(|_| {
        ptc_error(
            "tables: each must be an Arrow table (with __arrow_c_stream__), e.g. from \
             ptc.run_shard or pyarrow.table",
            Some("tables"),
        )
    })?;
    let capsule = capsule
        .cast::<PyCapsule>()
        .map_err(|_| ptc_error("__arrow_c_stream__ did not return a capsule", None))?;
    let ptr = capsule.pointer_checked(Some(c"arrow_array_stream"))?;
    // SAFETY: a capsule named `arrow_array_stream` holds an `ArrowArrayStream` (the Arrow
    // PyCapsule interface); `from_raw` moves it out and leaves a released stream behind, which
    // the capsule's destructor then ignores.
    let reader = unsafe { RecordBatchStreamReader::from_raw(ptr.as_ptr().cast()) }
        .map_err(|e| ptc_error(format!("cannot read the Arrow stream: {e}"), None))?;
    let schema = reader.schema();
    let batches = reader
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| ptc_error(format!("cannot read the Arrow stream: {e}"), None))?;
    study::RunTable::from_record_batches(&schema, &batches).map_err(lib_err)
}

/// Merges the tables of shards `0..n` of one study (`ptc merge`): the table of the whole study,
/// exactly as `run_shard(scenario, 0, 1)` gives it. Refuses missing, duplicated or mismatched
/// shards with `PtcError`.
#[pyfunction]
pub fn merge_tables(tables: Vec<Bound<'_, PyAny>>) -> PyResult<RunTable> {
    let parts = tables.iter().map(import).collect::<PyResult<Vec<_>>>()?;
    let names: Vec<String> = (0..parts.len()).map(|i| format!("tables[{i}]")).collect();
    let merged = study::merge(parts, &names).map_err(lib_err)?;
    Ok(RunTable {
        inner: Arc::new(merged),
    })
}

/// The study of a scenario without `[sweep]` from its whole-study run table (for instance
/// [`merge_tables`] of its shards): the library's [`study::from_table`], with the GIL released.
/// The runs the study's files draw (the nominal cases and disturbed runs `0..figure_runs`) are
/// simulated again — deterministic, so they are the shards' runs bit for bit — and the summary's
/// Monte Carlo percentiles come from the table's rows; `StudyResult.runs` holds those runs only.
#[pyfunction]
pub fn study_from_table(
    py: Python<'_>,
    scenario: &Scenario,
    table: &Bound<'_, PyAny>,
) -> PyResult<crate::study::StudyResult> {
    let t = match table.cast::<RunTable>() {
        Ok(r) => r.get().inner.as_ref().clone(),
        Err(_) => import(table)?,
    };
    let built = scenario.built()?;
    let b = built.clone();
    let result = py.detach(move || {
        guard("a study from its table", || {
            study::from_table(&b, &t).map_err(lib_err)
        })
    })?;
    Ok(crate::study::StudyResult { built, result })
}
