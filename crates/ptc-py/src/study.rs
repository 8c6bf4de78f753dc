//! `Scenario.run`: the library's study ([`ptc::study::run`]) on a rayon pool with the GIL
//! released and its cancellation flag set by Ctrl-C; and the results as NumPy arrays.

use crate::convert::{rows, value_to_py};
use crate::{guard, lib_err, ptc_error};
use numpy::{PyArray1, PyArray2};
use ptc::scenario::BuiltScenario;
use ptc::sim::{Solution, Status};
use ptc::study::{self, CaseRun};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::{mpsc, Arc};
use std::time::Duration;

/// Runs the study of `built` (the library's [`study::run`]) on `threads` threads (all cores if
/// `None`); the calling thread waits with the GIL released and checks for signals every 20 ms,
/// so Ctrl-C sets the study's cancellation flag (no further run starts), waits for the runs in
/// progress and raises `KeyboardInterrupt`.
pub(crate) fn run_study(
    py: Python<'_>,
    built: Arc<BuiltScenario>,
    threads: Option<usize>,
    full_output_runs: Option<usize>,
) -> PyResult<StudyResult> {
    if threads == Some(0) {
        return Err(ptc_error(
            "threads: invalid value 0, expected at least 1 (or None for all cores)",
            Some("threads"),
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| ptc_error(format!("threads: cannot start the thread pool: {e}"), None))?;
    let cancel = ptc::sim::CancelFlag::new();
    let (tx, rx) = mpsc::channel();
    // `detach` needs a `Sync` closure: the receiver behind a mutex
    let rx = std::sync::Mutex::new(rx);
    let recv = |timeout: Option<Duration>| {
        let rx = rx.lock().unwrap_or_else(|p| p.into_inner());
        match timeout {
            Some(t) => rx.recv_timeout(t),
            None => rx.recv().map_err(|_| mpsc::RecvTimeoutError::Disconnected),
        }
    };
    {
        let (built, cancel) = (built.clone(), cancel.clone());
        std::thread::spawn(move || {
            let result = guard("a simulation", || {
                pool.install(|| {
                    study::run(
                        &built,
                        &study::StudyOptions {
                            full_output_runs,
                            cancel: Some(&cancel),
                            ..study::StudyOptions::default()
                        },
                    )
                })
                .map_err(lib_err)
            });
            // the receiver is gone only if the caller was interrupted
            let _ = tx.send(result);
        });
    }
    let result = loop {
        match py.detach(|| recv(Some(Duration::from_millis(20)))) {
            Ok(r) => break r?,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.cancel();
                    // the runs in progress stop at their next step; wait for them, so that no thread
                    // outlives the call
                    let _ = py.detach(|| recv(None));
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(ptc_error("the study's thread stopped unexpectedly", None))
            }
        }
    };
    if result.interrupted {
        return Err(ptc_error("the study was cancelled", None));
    }
    Ok(StudyResult { built, result })
}

/// What a study computed: its cases and the summary (`summary.json` of `ptc run`).
#[pyclass(module = "ptc._ptc", frozen)]
pub struct StudyResult {
    pub(crate) built: Arc<BuiltScenario>,
    pub(crate) result: study::StudyResult,
}

#[pymethods]
impl StudyResult {
    /// The summary as a dict: the same keys and numbers as `ptc run`'s `summary.json`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.result.summary)
            .map_err(|e| ptc_error(format!("cannot convert the summary: {e}"), None))?;
        value_to_py(py, &v)
    }

    /// The Monte Carlo percentiles of `‖q − q_d‖` at `t0 + τ` per controller (`p50`, `p95`,
    /// `max`, `failed_runs`), as in the summary; empty without disturbed runs.
    #[getter]
    fn percentiles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(mc) = &self.result.summary.monte_carlo {
            for (name, p) in [("itc", &mc.itc), ("ptc", &mc.ptc)] {
                if let Some(p) = p {
                    let e = PyDict::new(py);
                    e.set_item("p50", p.p50)?;
                    e.set_item("p95", p.p95)?;
                    e.set_item("max", p.max)?;
                    e.set_item("failed_runs", p.failed_runs)?;
                    d.set_item(name, e)?;
                }
            }
        }
        Ok(d)
    }

    /// The run table of the study (`runs.parquet` of `ptc run`): one row per run, as
    /// `run_shard(scenario, 0, 1)` gives it.
    fn table(&self) -> PyResult<crate::table::RunTable> {
        let t = study::Sweep::new(self.built.spec())
            .and_then(|s| s.table_of_study(&self.built, &self.result))
            .map_err(lib_err)?;
        Ok(crate::table::RunTable { inner: Arc::new(t) })
    }

    /// The written cases: the nominal cases and disturbed run 0, in the summary's order.
    #[getter]
    fn cases(&self) -> Vec<Case> {
        self.result
            .written()
            .map(|c| Case::from_run(c, &self.built))
            .collect()
    }

    /// Every run, nominal first, then the disturbed runs in index order.
    #[getter]
    fn runs(&self) -> Vec<Case> {
        self.result
            .cases
            .iter()
            .map(|c| Case::from_run(c, &self.built))
            .collect()
    }

    /// The names of the written cases (`itc-nominal`, `ptc-disturbed`, ...).
    fn names(&self) -> Vec<String> {
        self.result.written().map(|c| c.case.name()).collect()
    }

    /// The written case named `name`.
    fn __getitem__(&self, key: &str) -> PyResult<Case> {
        let name = key;
        self.result
            .case(name)
            .map(|c| Case::from_run(c, &self.built))
            .ok_or_else(|| {
                pyo3::exceptions::PyKeyError::new_err(format!(
                    "no case {name:?}; the cases are {}",
                    self.names().join(", ")
                ))
            })
    }

    fn __len__(&self) -> usize {
        self.result.written().count()
    }

    /// `error_at_tau` of every disturbed run per controller, in index order (`nan` for a run that
    /// did not reach `t0 + τ`): the sample the Monte Carlo percentiles are taken from.
    fn monte_carlo_errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyDict> {
        let d = PyDict::new(py);
        let goal = self.built.goal();
        let t_tau = self.built.t_tau();
        for kind in &self.built.spec().cases.controllers {
            let v: Vec<f64> = self
                .result
                .cases
                .iter()
                .filter(|c| c.case.disturbed && c.case.controller == *kind)
                .map(|c| study::error_at(&c.solution.trajectory, goal, t_tau).unwrap_or(f64::NAN))
                .collect();
            // a dict of arrays: setting an item only fails for unhashable keys
            let _ = d.set_item(kind.name(), PyArray1::from_vec(py, v));
        }
        d
    }

    /// Fig. 2 of the paper for this study (the library's renderer with its embedded font).
    fn figure(&self) -> PyResult<crate::figure::Figure> {
        guard("drawing the figure", || {
            Ok(crate::figure::Figure {
                fig: ptc_plot::figures::study_fig2(&self.built, &self.result),
            })
        })
    }

    /// The written cases as one pandas DataFrame: a `case` column, then `t`, `q1..qn`,
    /// `dq1..dqn`, `u1..un`, `d1..dn` (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = import_pandas(py)?;
        let frames = PyList::empty(py);
        for c in self.result.written() {
            let df = frame(py, &pd, &c.solution.trajectory)?;
            df.call_method1("insert", (0, "case", c.case.name()))?;
            frames.append(df)?;
        }
        let kw = PyDict::new(py);
        kw.set_item("ignore_index", true)?;
        pd.call_method("concat", (frames,), Some(&kw))
    }

    /// Failed runs, as messages naming the case and its seed.
    fn failures(&self) -> Vec<String> {
        self.result.failures()
    }

    fn __repr__(&self) -> String {
        format!(
            "StudyResult(scenario={:?}, cases=[{}], runs={})",
            self.built.name(),
            self.names().join(", "),
            self.result.cases.len()
        )
    }
}

/// One simulated case: its trajectory on the output grid as `(N, n)` arrays, the solver's
/// statistics and how it ended.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct Case {
    name: String,
    controller: &'static str,
    disturbed: bool,
    index: Option<usize>,
    seed: Option<u64>,
    solution: Arc<Solution>,
    wall_seconds: f64,
    goal: Vec<f64>,
    t_tau: f64,
}

impl Case {
    fn from_run(c: &CaseRun, built: &BuiltScenario) -> Self {
        Self::new(
            c.case.name(),
            c.case.controller.name(),
            c.case.disturbed,
            c.case.index,
            c.case.seed,
            c.solution.clone(),
            c.wall_seconds,
            built,
        )
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        name: String,
        controller: &'static str,
        disturbed: bool,
        index: Option<usize>,
        seed: Option<u64>,
        solution: Solution,
        wall_seconds: f64,
        built: &BuiltScenario,
    ) -> Self {
        Case {
            name,
            controller,
            disturbed,
            index,
            seed,
            solution: Arc::new(solution),
            wall_seconds,
            goal: built.goal().to_vec(),
            t_tau: built.t_tau(),
        }
    }
}

#[pymethods]
impl Case {
    /// `itc-nominal`, `ptc-disturbed`, ...
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
    /// `"itc"` or `"ptc"`.
    #[getter]
    fn controller(&self) -> &str {
        self.controller
    }
    /// Whether the disturbance was applied.
    #[getter]
    fn disturbed(&self) -> bool {
        self.disturbed
    }
    /// The Monte Carlo index of a disturbed run (None for a nominal case).
    #[getter]
    fn index(&self) -> Option<usize> {
        self.index
    }
    /// The seed of a random disturbance.
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.seed
    }
    /// Output times (s), shape `(N,)`.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.solution.trajectory.t)
    }
    /// Positions (rad), shape `(N, n)`.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tr = &self.solution.trajectory;
        rows(py, &tr.q, tr.n)
    }
    /// Velocities (rad/s), shape `(N, n)`.
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tr = &self.solution.trajectory;
        rows(py, &tr.qd, tr.n)
    }
    /// Control torques (N·m), shape `(N, n)`.
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tr = &self.solution.trajectory;
        rows(py, &tr.u, tr.n)
    }
    /// Disturbance torques (N·m), shape `(N, n)`.
    #[getter]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tr = &self.solution.trajectory;
        rows(py, &tr.d, tr.n)
    }
    /// `completed`, or `failed at t = … s: why`.
    #[getter]
    fn status(&self) -> String {
        self.solution.status.to_string()
    }
    /// Whether the run reached the end.
    #[getter]
    fn completed(&self) -> bool {
        matches!(self.solution.status, Status::Completed)
    }
    /// The latched switching time of the PTC (s).
    #[getter]
    fn t_switch(&self) -> Option<f64> {
        self.solution.t_switch
    }
    /// Wall-clock time of the simulation (s).
    #[getter]
    fn wall_seconds(&self) -> f64 {
        self.wall_seconds
    }
    /// Largest `|u_i|` per joint (N·m).
    #[getter]
    fn max_abs_torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.solution.max_abs_torque)
    }
    /// The solver's statistics: `steps`, `rejected_steps`, `rhs_evaluations`,
    /// `jacobian_evaluations`, `lu_decompositions`, `matrix_functions`, and `integrators` (each
    /// `method` and the time it ran `from`).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.solution.stats;
        let d = PyDict::new(py);
        d.set_item("steps", s.steps)?;
        d.set_item("rejected_steps", s.rejected)?;
        d.set_item("rhs_evaluations", s.rhs_evaluations)?;
        d.set_item("jacobian_evaluations", s.jacobian_evaluations)?;
        d.set_item("lu_decompositions", s.lu_decompositions)?;
        d.set_item("matrix_functions", s.matrix_functions)?;
        let ints = pyo3::types::PyList::empty(py);
        for (from, m) in &self.solution.integrators {
            let e = PyDict::new(py);
            e.set_item("method", m.name())?;
            e.set_item("from", *from)?;
            ints.append(e)?;
        }
        d.set_item("integrators", ints)?;
        Ok(d)
    }
    /// `‖q − q_d‖` at time `t` (s), default `t0 + τ` (None if the run did not reach it).
    #[pyo3(signature = (t=None))]
    fn error_at(&self, t: Option<f64>) -> Option<f64> {
        study::error_at(
            &self.solution.trajectory,
            &self.goal,
            t.unwrap_or(self.t_tau),
        )
    }
    /// The trajectory as a pandas DataFrame: `t`, `q1..qn`, `dq1..dqn`, `u1..un`, `d1..dn`
    /// (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = import_pandas(py)?;
        frame(py, &pd, &self.solution.trajectory)
    }
    /// Samples on the output grid.
    fn __len__(&self) -> usize {
        self.solution.trajectory.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Case(name={:?}, samples={}, status={:?})",
            self.name,
            self.solution.trajectory.len(),
            self.status()
        )
    }
}

fn import_pandas(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    py.import("pandas").map_err(|e| {
        pyo3::exceptions::PyImportError::new_err(format!(
            "to_pandas needs pandas (pip install pandas): {e}"
        ))
    })
}

/// A trajectory as a DataFrame with columns `t`, `q1..`, `dq1..`, `u1..`, `d1..`.
fn frame<'py>(
    py: Python<'py>,
    pd: &Bound<'py, PyModule>,
    tr: &ptc::sim::Trajectory,
) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_slice(py, &tr.t))?;
    let n = tr.n;
    for (name, v) in [("q", &tr.q), ("dq", &tr.qd), ("u", &tr.u), ("d", &tr.d)] {
        for i in 0..n {
            let col: Vec<f64> = v.iter().skip(i).step_by(n.max(1)).copied().collect();
            d.set_item(format!("{name}{}", i + 1), PyArray1::from_vec(py, col))?;
        }
    }
    pd.call_method1("DataFrame", (d,))
}
