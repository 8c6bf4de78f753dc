//! `ptc.Scenario`: the library's scenario schema, read from TOML or a nested dict, changed field
//! by field, validated by [`ptc::scenario::Scenario::build`].

use crate::convert::{py_to_value, value_to_py};
use crate::{guard, lib_err, ptc_error};
use ptc::scenario::{self as sc, BuiltScenario, ControllerKind};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use std::path::PathBuf;
use std::sync::Arc;

/// A scenario: every parameter of a run (the schema of `ptc run`'s TOML files).
#[pyclass(module = "ptc._ptc")]
#[derive(Clone)]
pub struct Scenario {
    pub(crate) spec: sc::Scenario,
}

/// The names of the built-in scenarios.
#[pyfunction]
pub fn builtin_names() -> Vec<&'static str> {
    sc::builtin_names()
}

impl Scenario {
    /// Builds (validates) the scenario.
    pub(crate) fn built(&self) -> PyResult<Arc<BuiltScenario>> {
        guard("building the scenario", || {
            self.spec.clone().build().map(Arc::new).map_err(lib_err)
        })
    }

    fn value(&self) -> PyResult<Value> {
        serde_json::to_value(&self.spec)
            .map_err(|e| ptc_error(format!("cannot convert the scenario: {e}"), None))
    }

    /// A scenario from a JSON value of the schema (errors name the field); keeps `base_dir`.
    fn from_value(value: Value, base_dir: PathBuf) -> PyResult<sc::Scenario> {
        let mut s: sc::Scenario = serde_path_to_error::deserialize(value).map_err(|e| {
            let field = e.path().to_string();
            let field = if field == "." { String::new() } else { field };
            lib_err(ptc::Error::Parse {
                field,
                message: e.into_inner().to_string(),
            })
        })?;
        s.base_dir = base_dir;
        Ok(s)
    }

    /// Replaces the spec by `value` after checking that it parses and builds.
    fn replace(&mut self, value: Value) -> PyResult<()> {
        let spec = Self::from_value(value, self.spec.base_dir.clone())?;
        let candidate = Scenario { spec };
        candidate.built()?;
        *self = candidate;
        Ok(())
    }
}

/// Sets `value` at a dotted path (`ptc.tau`, `itc.goal[0]`, `ptc.switching.epsilon`) of a JSON
/// object, creating missing object members (optional fields that were absent).
fn set_path(root: &mut Value, path: &str, value: Value) -> PyResult<()> {
    let bad = |why: String| ptc_error(format!("{path}: {why}"), Some(path));
    if path.is_empty() {
        return Err(bad("an empty field name".into()));
    }
    let mut cur = root;
    let parts: Vec<&str> = path.split('.').collect();
    let mut value = Some(value);
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        let (name, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (*part, ""),
        };
        let mut idx = Vec::new();
        for s in indices.split('[').skip(1) {
            let n: usize = s
                .strip_suffix(']')
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| bad(format!("cannot read the index in `{part}`")))?;
            idx.push(n);
        }
        let obj = cur
            .as_object_mut()
            .ok_or_else(|| bad(format!("`{name}` is not inside a table")))?;
        if last && idx.is_empty() {
            obj.insert(name.to_string(), value.take().unwrap_or(Value::Null));
            return Ok(());
        }
        cur = obj
            .entry(name.to_string())
            .or_insert_with(|| Value::Object(Default::default()));
        for (j, &i) in idx.iter().enumerate() {
            let arr = cur
                .as_array_mut()
                .ok_or_else(|| bad(format!("`{name}` is not a list")))?;
            let len = arr.len();
            let slot = arr
                .get_mut(i)
                .ok_or_else(|| bad(format!("index {i} is out of range (length {len})")))?;
            if last && j + 1 == idx.len() {
                *slot = value.take().unwrap_or(Value::Null);
                return Ok(());
            }
            cur = slot;
        }
    }
    Ok(())
}

/// Merges `patch` into `base` (objects recursively; anything else replaces).
fn merge(base: &mut Value, patch: Value) {
    match (base, patch) {
        (Value::Object(b), Value::Object(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(slot, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, p) => *b = p,
    }
}

#[pymethods]
impl Scenario {
    /// A built-in scenario by name (`paper-fig2`, ...).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        sc::Scenario::builtin(name)
            .map(|spec| Scenario { spec })
            .map_err(lib_err)
    }

    /// Reads a scenario file (TOML); relative paths in it are resolved against its directory.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        sc::Scenario::from_file(path)
            .map(|spec| Scenario { spec })
            .map_err(lib_err)
    }

    /// Parses TOML text; relative paths are resolved against `base_dir` (default: the current
    /// directory).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml(text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let mut spec = sc::Scenario::from_toml_str(text).map_err(lib_err)?;
        spec.base_dir = base_dir.unwrap_or_default();
        Ok(Scenario { spec })
    }

    /// A scenario from a nested dict of the schema (as `to_dict` returns).
    #[staticmethod]
    #[pyo3(signature = (data, base_dir=None))]
    fn from_dict(data: &Bound<'_, PyDict>, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let v = py_to_value(data.as_any(), "")?;
        Ok(Scenario {
            spec: Self::from_value(v, base_dir.unwrap_or_default())?,
        })
    }

    /// The scenario as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        self.spec.to_toml().map_err(lib_err)
    }

    /// The scenario as a nested dict of the schema.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        value_to_py(py, &self.value()?)
    }

    /// Sets one field by its dotted path (`"ptc.tau"`, `"itc.goal[0]"`); the changed scenario
    /// must parse and build, else `PtcError` names the field and nothing changes.
    fn set(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut v = self.value()?;
        set_path(&mut v, path, py_to_value(value, path)?)?;
        self.replace(v)
    }

    /// Merges a nested dict into the scenario (tables recursively, other values replace); the
    /// result must parse and build, else `PtcError` names the field and nothing changes.
    fn update(&mut self, changes: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut v = self.value()?;
        merge(&mut v, py_to_value(changes.as_any(), "")?);
        self.replace(v)
    }

    /// Checks every part (ranges, dimensions, consistency) as `ptc run` does.
    fn validate(&self) -> PyResult<()> {
        self.built().map(|_| ())
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.spec.name.clone()
    }

    /// The directory relative file paths are resolved against.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.spec.base_dir.clone()
    }

    /// Degrees of freedom (builds the scenario).
    #[getter]
    fn dof(&self) -> PyResult<usize> {
        Ok(self.built()?.dof())
    }

    /// The prescribed instant `t0 + τ` (s).
    #[getter]
    fn t_tau(&self) -> f64 {
        self.spec.ptc_t0() + self.spec.ptc.tau
    }

    /// Runs the study (its cases and Monte Carlo runs) in parallel with the GIL released.
    #[pyo3(signature = (runs=None, seed=None, threads=None, full_output_runs=None))]
    fn run(
        &self,
        py: Python<'_>,
        runs: Option<usize>,
        seed: Option<u64>,
        threads: Option<usize>,
        full_output_runs: Option<usize>,
    ) -> PyResult<crate::study::StudyResult> {
        let mut s = self.clone();
        if let Some(r) = runs {
            s.spec.monte_carlo.runs = r;
        }
        if let Some(seed) = seed {
            s.spec.monte_carlo.seed = seed;
        }
        let built = s.built()?;
        crate::study::run_study(py, built, threads, full_output_runs)
    }

    /// Simulates one case on `plant` (a `Robot`, a Python `Model`, or None for the scenario's
    /// true plant) with the scenario's controller, options and disturbance.
    #[pyo3(signature = (controller="ptc", plant=None, disturbed=false, seed=0))]
    fn simulate(
        &self,
        py: Python<'_>,
        controller: &str,
        plant: Option<&Bound<'_, PyAny>>,
        disturbed: bool,
        seed: u64,
    ) -> PyResult<crate::study::Case> {
        let kind = controller_kind(controller)?;
        let built = self.built()?;
        crate::model::simulate_case(py, built, kind, plant, disturbed, seed)
    }

    /// The scenario's ITC or PTC as a real-time controller.
    #[pyo3(signature = (kind="ptc"))]
    fn controller(&self, kind: &str) -> PyResult<crate::realtime::Controller> {
        let kind = controller_kind(kind)?;
        crate::realtime::Controller::from_built(&*self.built()?, kind)
    }

    /// The scenario's true plant (or, with `nominal=True`, the controller's nominal model).
    #[pyo3(signature = (nominal=false))]
    fn plant(&self, nominal: bool) -> PyResult<crate::model::Robot> {
        let b = self.built()?;
        let spec = if nominal {
            self.spec.nominal.clone().unwrap_or(self.spec.plant.clone())
        } else {
            self.spec.plant.clone()
        };
        Ok(crate::model::Robot::new(
            if nominal { b.nominal() } else { b.plant() }.clone(),
            Some(spec),
            self.spec.base_dir.clone(),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, tau={}, plant={})",
            self.spec.name,
            self.spec.ptc.tau,
            serde_json::to_value(&self.spec.plant)
                .ok()
                .and_then(|v| v.get("model").cloned())
                .unwrap_or(Value::Null)
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, Scenario>>()
            .is_ok_and(|o| o.spec == self.spec)
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }
}

/// `"itc"` or `"ptc"`.
pub(crate) fn controller_kind(s: &str) -> PyResult<ControllerKind> {
    match s {
        "itc" => Ok(ControllerKind::Itc),
        "ptc" => Ok(ControllerKind::Ptc),
        _ => Err(ptc_error(
            format!("controller: invalid value {s:?}, expected \"itc\" or \"ptc\""),
            Some("controller"),
        )),
    }
}
