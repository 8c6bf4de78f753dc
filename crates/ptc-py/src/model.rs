//! Models: `ptc.Robot` (the library's Euler–Lagrange models: URDF manipulators through RNEA/CRBA,
//! the paper's two-link arm) and `ptc.Model` (a model from Python functions `M(q)`, `C(q, q̇)`,
//! `g(q)`, simulated by the library's integrators through a callback into Python).

use crate::convert::{matrix, read_vec, vec_arg};
use crate::study::Case;
use crate::{guard, lib_err, ptc_error};
use nalgebra::{DMatrix, Vector3};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use ptc::plant::urdf::Robot as UrdfRobot;
use ptc::plant::{AnyPlant, EulerLagrange, TwoLinkPaper};
use ptc::scenario::{BuiltScenario, ControllerKind, LockSpec, PlantSpec};
use ptc::sim::disturbance::Disturbance;
use ptc::sim::simulate;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// An Euler–Lagrange model `M(q)q̈ + C(q, q̇)q̇ + g(q) = u` of the library.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct Robot {
    plant: Mutex<AnyPlant>,
    n: usize,
    name: String,
    joints: Vec<String>,
    spec: Option<PlantSpec>,
    pub(crate) base_dir: PathBuf,
}

impl Robot {
    pub(crate) fn new(plant: AnyPlant, spec: Option<PlantSpec>, base_dir: PathBuf) -> Self {
        let joints = match &plant {
            AnyPlant::Robot(r) => r
                .model()
                .joint_names()
                .into_iter()
                .map(String::from)
                .collect(),
            _ => (1..=plant.dof()).map(|i| format!("q{i}")).collect(),
        };
        Robot {
            n: plant.dof(),
            name: plant.name().to_string(),
            plant: Mutex::new(plant),
            joints,
            spec,
            base_dir,
        }
    }

    /// The model's `[plant]` table, as JSON.
    pub(crate) fn spec_value(&self) -> PyResult<serde_json::Value> {
        let spec = self.spec.as_ref().ok_or_else(|| {
            ptc_error(
                "model: this model has no scenario description (use Robot.from_urdf or Robot.two_link_paper)",
                Some("model"),
            )
        })?;
        serde_json::to_value(spec)
            .map_err(|e| ptc_error(format!("cannot convert the model: {e}"), None))
    }

    /// Degrees of freedom.
    pub(crate) fn n(&self) -> usize {
        self.n
    }

    pub(crate) fn plant(&self) -> AnyPlant {
        self.lock().clone()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, AnyPlant> {
        self.plant.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[pymethods]
impl Robot {
    /// A manipulator from a URDF file (`builtin:NAME` for the library's built-in models), with
    /// joints locked at fixed values (`{"joint name": value}`) and optionally another gravity
    /// vector (m/s², in the root frame).
    #[staticmethod]
    #[pyo3(signature = (path, lock=None, gravity=None))]
    fn from_urdf(
        path: PathBuf,
        lock: Option<&Bound<'_, PyDict>>,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let file = if path.to_string_lossy().starts_with("builtin:") {
            path.to_string_lossy().to_string()
        } else {
            std::path::absolute(&path)
                .unwrap_or(path.clone())
                .display()
                .to_string()
        };
        let mut locks = Vec::new();
        if let Some(l) = lock {
            for (k, v) in l.iter() {
                let joint: String = k.extract()?;
                let value: f64 = v.extract().map_err(|_| {
                    ptc_error(
                        format!("lock.{joint}: expected a joint value (rad or m), got {v}"),
                        Some("lock"),
                    )
                })?;
                locks.push(LockSpec { joint, value });
            }
        }
        let g = match gravity {
            Some(g) => {
                let v = vec_arg(g, "gravity", 3)?;
                Some([v[0], v[1], v[2]])
            }
            None => None,
        };
        let spec = PlantSpec::Urdf {
            file: file.clone(),
            lock: locks,
            gravity: g,
        };
        guard("loading the URDF", || {
            let model = ptc::scenario::load_urdf(&file, std::path::Path::new("."))
                .map_err(|e| lib_err(e.within("file")))?;
            let mut model = match &spec {
                PlantSpec::Urdf { lock, .. } if !lock.is_empty() => {
                    let l: Vec<(&str, f64)> =
                        lock.iter().map(|l| (l.joint.as_str(), l.value)).collect();
                    model
                        .lock_joints(&l)
                        .map_err(|e| lib_err(e.within("lock")))?
                }
                _ => model,
            };
            if let Some(g) = g {
                model.set_gravity(Vector3::new(g[0], g[1], g[2]));
            }
            let plant = AnyPlant::Robot(Box::new(UrdfRobot::new(model)));
            Ok(Robot::new(plant, Some(spec.clone()), PathBuf::new()))
        })
    }

    /// The paper's printed two-link arm (eqs. 33–35).
    #[staticmethod]
    #[pyo3(signature = (g0=9.81))]
    fn two_link_paper(g0: f64) -> PyResult<Self> {
        let p = TwoLinkPaper::new(g0).map_err(|e| lib_err(e.within("g0")))?;
        Ok(Robot::new(
            AnyPlant::Paper(p),
            Some(PlantSpec::TwoLinkPaper { g0 }),
            PathBuf::new(),
        ))
    }

    /// Degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.n
    }
    /// The model's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
    /// The names of the moving joints, in the order of `q`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joints.clone()
    }

    /// The joint-space inertia `M(q)`, shape `(n, n)`.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vec_arg(q, "q", self.n)?;
        let mut m = DMatrix::zeros(self.n, self.n);
        self.lock().mass_matrix(&q, &mut m);
        Ok(matrix(py, &m))
    }
    /// The Coriolis matrix `C(q, q̇)` (with `Ṁ − 2C` skew-symmetric), shape `(n, n)`.
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vec_arg(q, "q", self.n)?;
        let dq = vec_arg(dq, "dq", self.n)?;
        let mut c = DMatrix::zeros(self.n, self.n);
        self.lock().coriolis_matrix(&q, &dq, &mut c);
        Ok(matrix(py, &c))
    }
    /// The gravity torque `g(q)`, shape `(n,)`.
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = vec_arg(q, "q", self.n)?;
        let mut g = vec![0.0; self.n];
        self.lock().gravity(&q, &mut g);
        Ok(PyArray1::from_vec(py, g))
    }
    /// `C(q, q̇)q̇ + g(q)`, shape `(n,)`.
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = vec_arg(q, "q", self.n)?;
        let dq = vec_arg(dq, "dq", self.n)?;
        let mut h = vec![0.0; self.n];
        self.lock().nonlinear_effects(&q, &dq, &mut h);
        Ok(PyArray1::from_vec(py, h))
    }

    fn __repr__(&self) -> String {
        format!("Robot(name={:?}, dof={})", self.name, self.n)
    }
}

/// A model from Python functions: `mass_matrix(q) -> (n, n)`, `coriolis_matrix(q, dq) -> (n, n)`,
/// `gravity(q) -> (n,)`, each called with float64 arrays; `name` defaults to `python-model`.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct Model {
    n: usize,
    m: Py<PyAny>,
    c: Py<PyAny>,
    g: Py<PyAny>,
    name: String,
}

#[pymethods]
impl Model {
    #[new]
    #[pyo3(signature = (dof, mass_matrix, coriolis_matrix, gravity, name=None))]
    fn py_new(
        dof: usize,
        mass_matrix: Py<PyAny>,
        coriolis_matrix: Py<PyAny>,
        gravity: Py<PyAny>,
        name: Option<String>,
    ) -> PyResult<Self> {
        let name = name.unwrap_or_else(|| "python-model".into());
        if dof == 0 {
            return Err(ptc_error(
                "dof: invalid value 0, expected at least 1",
                Some("dof"),
            ));
        }
        Python::attach(|py| {
            for (f, field) in [
                (&mass_matrix, "mass_matrix"),
                (&coriolis_matrix, "coriolis_matrix"),
                (&gravity, "gravity"),
            ] {
                if !f.bind(py).is_callable() {
                    return Err(ptc_error(
                        format!("{field}: expected a function, got {}", f.bind(py)),
                        Some(field),
                    ));
                }
            }
            Ok(())
        })?;
        Ok(Model {
            n: dof,
            m: mass_matrix,
            c: coriolis_matrix,
            g: gravity,
            name,
        })
    }
    /// Degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.n
    }
    /// The model's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
    fn __repr__(&self) -> String {
        format!("Model(name={:?}, dof={})", self.name, self.n)
    }
}

/// [`Model`] as an [`EulerLagrange`] model: each evaluation calls back into Python. The first
/// error (an exception, a wrong shape) is kept and the evaluation returns NaN, which stops the
/// simulation; the caller then raises the kept error.
struct PyPlant {
    n: usize,
    m: Py<PyAny>,
    c: Py<PyAny>,
    g: Py<PyAny>,
    name: String,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl PyPlant {
    fn keep(&self, e: PyErr) {
        let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            *slot = Some(e);
        }
    }

    fn call_matrix(
        &self,
        f: &Py<PyAny>,
        field: &str,
        q: &[f64],
        qd: Option<&[f64]>,
        out: &mut DMatrix<f64>,
    ) {
        let n = self.n;
        let r = Python::attach(|py| -> PyResult<()> {
            let qa = PyArray1::from_slice(py, q);
            let res = match qd {
                Some(qd) => f.call1(py, (qa, PyArray1::from_slice(py, qd)))?,
                None => f.call1(py, (qa,))?,
            };
            let res = res.bind(py);
            if let Ok(a) = res.extract::<PyReadonlyArray2<'_, f64>>() {
                if a.shape() != [n, n] {
                    return Err(ptc_error(
                        format!(
                            "{field}: returned an array of shape {:?}, expected ({n}, {n})",
                            a.shape()
                        ),
                        Some(field),
                    ));
                }
                let v = a.as_array();
                for i in 0..n {
                    for j in 0..n {
                        out[(i, j)] = v[[i, j]];
                    }
                }
                return Ok(());
            }
            let rows: Vec<Vec<f64>> = res.extract().map_err(|_| {
                ptc_error(
                    format!("{field}: returned {res}, expected an ({n}, {n}) array of floats"),
                    Some(field),
                )
            })?;
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                return Err(ptc_error(
                    format!("{field}: returned a matrix that is not {n}×{n}"),
                    Some(field),
                ));
            }
            for (i, r) in rows.iter().enumerate() {
                for (j, x) in r.iter().enumerate() {
                    out[(i, j)] = *x;
                }
            }
            Ok(())
        });
        if let Err(e) = r {
            self.keep(e);
            out.fill(f64::NAN);
        }
    }
}

impl EulerLagrange for PyPlant {
    fn dof(&self) -> usize {
        self.n
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        self.call_matrix(&self.m, "mass_matrix", q, None, m);
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        self.call_matrix(&self.c, "coriolis_matrix", q, Some(qd), c);
    }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        let n = self.n;
        let r = Python::attach(|py| -> PyResult<()> {
            let res = self.g.call1(py, (PyArray1::from_slice(py, q),))?;
            let mut v = Vec::with_capacity(n);
            read_vec(res.bind(py), "gravity (returned)", n, &mut v)?;
            g.copy_from_slice(&v);
            Ok(())
        });
        if let Err(e) = r {
            self.keep(e);
            g.fill(f64::NAN);
        }
    }
    fn name(&self) -> &str {
        &self.name
    }
}

/// Simulates one case of `built` on `plant` (None: the scenario's true plant).
pub(crate) fn simulate_case(
    py: Python<'_>,
    built: Arc<BuiltScenario>,
    kind: ControllerKind,
    plant: Option<&Bound<'_, PyAny>>,
    disturbed: bool,
    seed: u64,
) -> PyResult<Case> {
    let n = built.dof();
    let mut ctrl = built.controller(kind).map_err(lib_err)?;
    let opts = built.sim_options().clone();
    let d: Box<dyn Disturbance> = if disturbed {
        built.disturbance(seed).map_err(lib_err)?
    } else {
        Box::new(built.no_disturbance())
    };
    let check_dof = |m: usize| {
        if m == n {
            Ok(())
        } else {
            Err(ptc_error(
                format!("plant: the model has {m} degrees of freedom, the scenario {n}"),
                Some("plant"),
            ))
        }
    };
    let start = Instant::now();
    let solution = if let Some(model) = plant.and_then(|p| p.cast::<Model>().ok()) {
        let m = model.get();
        check_dof(m.n)?;
        let error = Arc::new(Mutex::new(None));
        let mut p = PyPlant {
            n: m.n,
            m: m.m.clone_ref(py),
            c: m.c.clone_ref(py),
            g: m.g.clone_ref(py),
            name: m.name.clone(),
            error: error.clone(),
        };
        // the GIL stays held: every evaluation calls into Python
        let sol = guard("the simulation", || {
            simulate(&mut p, &mut ctrl, &d, built.q0(), built.dq0(), &opts).map_err(lib_err)
        })?;
        if let Some(e) = error.lock().unwrap_or_else(|p| p.into_inner()).take() {
            return Err(e);
        }
        sol
    } else {
        let mut p = match plant {
            None => built.plant().clone(),
            Some(obj) => {
                let r = obj.cast::<Robot>().map_err(|_| {
                    ptc_error(
                        format!("plant: expected a ptc.Robot, a ptc.Model or None, got {obj}"),
                        Some("plant"),
                    )
                })?;
                check_dof(r.get().n)?;
                r.get().plant()
            }
        };
        let b = built.clone();
        py.detach(move || {
            guard("the simulation", || {
                simulate(&mut p, &mut ctrl, &d, b.q0(), b.dq0(), &opts).map_err(lib_err)
            })
        })?
    };
    let name = format!(
        "{}-{}",
        kind.name(),
        if disturbed { "disturbed" } else { "nominal" }
    );
    Ok(Case::new(
        name,
        kind.name(),
        disturbed,
        None,
        disturbed.then_some(seed),
        solution,
        start.elapsed().as_secs_f64(),
        &built,
    ))
}
