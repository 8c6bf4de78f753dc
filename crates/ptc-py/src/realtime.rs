//! `ptc.Controller`: the library's real-time controllers ([`PrescribedTime`], [`ItcController`])
//! for a loop or simulator of the user's own, one `torque(t, q, dq)` call per sample.

use crate::convert::{py_to_value, read_vec};
use crate::model::Robot;
use crate::{guard, lib_err, ptc_error};
use numpy::{PyArray1, PyReadwriteArray1};
use ptc::control::{Controller as _, ItcController, PrescribedTime};
use ptc::mapping::TimeScale;
use ptc::plant::AnyPlant;
use ptc::scenario::{BuiltScenario, ControllerKind, ScenarioItc};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{json, Value};
use std::sync::Mutex;

type Ptc = PrescribedTime<AnyPlant, ScenarioItc, Box<dyn TimeScale>>;

enum Law {
    Ptc(Box<Ptc>),
    Itc(Box<ItcController<AnyPlant, ScenarioItc>>),
}

struct State {
    law: Law,
    n: usize,
    q: Vec<f64>,
    dq: Vec<f64>,
    out: Vec<f64>,
}

impl State {
    fn eval(&mut self, t: f64) {
        let State {
            law, q, dq, out, ..
        } = self;
        match law {
            Law::Ptc(c) => c.torque(t, q, dq, out),
            Law::Itc(c) => c.torque(t, q, dq, out),
        }
    }
}

/// A feedback law `u = h(q̇, q, t)` (the PTC of eq. 19 with the switching of eq. 26p, or the ITC
/// `u = f(q̇, q)`): one `torque` call per control period.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct Controller {
    state: Mutex<State>,
    kind: ControllerKind,
}

/// What a PTC reported about its last evaluation.
#[pyclass(module = "ptc._ptc", frozen, get_all)]
#[derive(Clone)]
pub struct ControllerStatus {
    /// `κ̇` used in the last evaluation (1 after `t0 + τ`).
    kappa_dot: f64,
    /// `κ̈/κ̇` used in the last evaluation (0 after `t0 + τ`).
    kddot_over_kdot: f64,
    /// Whether the gains have been frozen (eq. 26p's second branch).
    switched: bool,
    /// The latched switching time `t_s` (s), if the law has switched.
    t_switch: Option<f64>,
}

#[pymethods]
impl ControllerStatus {
    fn __repr__(&self) -> String {
        format!(
            "ControllerStatus(kappa_dot={}, kddot_over_kdot={}, switched={}, t_switch={})",
            self.kappa_dot,
            self.kddot_over_kdot,
            if self.switched { "True" } else { "False" },
            self.t_switch.map_or("None".to_string(), |t| t.to_string())
        )
    }
}

impl Controller {
    pub(crate) fn from_built(built: &BuiltScenario, kind: ControllerKind) -> PyResult<Self> {
        let law = match kind {
            ControllerKind::Ptc => Law::Ptc(Box::new(built.ptc_controller().map_err(lib_err)?)),
            ControllerKind::Itc => Law::Itc(Box::new(built.itc_controller().map_err(lib_err)?)),
        };
        let n = built.dof();
        Ok(Controller {
            state: Mutex::new(State {
                law,
                n,
                q: vec![0.0; n],
                dq: vec![0.0; n],
                out: vec![0.0; n],
            }),
            kind,
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        // a panic while locked is turned into an error by `guard`; the state stays usable
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn load(st: &mut State, t: f64, q: &Bound<'_, PyAny>, dq: &Bound<'_, PyAny>) -> PyResult<()> {
        if !t.is_finite() {
            return Err(ptc_error(
                format!("t: invalid value {t}, expected a finite time (s)"),
                Some("t"),
            ));
        }
        let n = st.n;
        read_vec(q, "q", n, &mut st.q)?;
        read_vec(dq, "dq", n, &mut st.dq)
    }
}

#[pymethods]
impl Controller {
    /// The torque `u` (N·m) at time `t` (s) for positions `q` (rad) and velocities `dq` (rad/s);
    /// updates the switching latch.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut st = self.lock();
        Self::load(&mut st, t, q, dq)?;
        guard("the controller", || {
            st.eval(t);
            Ok(())
        })?;
        Ok(PyArray1::from_slice(py, &st.out))
    }

    /// Like `torque`, writing into `out` (a float64 array of length `dof`) instead of allocating.
    fn torque_into(
        &self,
        t: f64,
        q: &Bound<'_, PyAny>,
        dq: &Bound<'_, PyAny>,
        mut out: PyReadwriteArray1<'_, f64>,
    ) -> PyResult<()> {
        let mut st = self.lock();
        Self::load(&mut st, t, q, dq)?;
        let mut o = out.as_array_mut();
        if o.len() != st.n {
            return Err(ptc_error(
                format!("out: expected {} values, got {}", st.n, o.len()),
                Some("out"),
            ));
        }
        guard("the controller", || {
            st.eval(t);
            Ok(())
        })?;
        for (dst, src) in o.iter_mut().zip(&st.out) {
            *dst = *src;
        }
        Ok(())
    }

    /// Clears the switching latch (a new manoeuvre from `t0`).
    fn reset(&self) {
        let mut st = self.lock();
        match &mut st.law {
            Law::Ptc(c) => c.reset(),
            Law::Itc(c) => c.reset(),
        }
    }

    /// The PTC's status after the last call (None for an ITC).
    #[getter]
    fn status(&self) -> Option<ControllerStatus> {
        let st = self.lock();
        match &st.law {
            Law::Ptc(c) => {
                let s = c.status();
                Some(ControllerStatus {
                    kappa_dot: s.kappa_dot,
                    kddot_over_kdot: s.kddot_over_kdot,
                    switched: s.switched,
                    t_switch: s.t_switch,
                })
            }
            Law::Itc(_) => None,
        }
    }

    /// Degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.lock().n
    }

    /// `"ptc"` or `"itc"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(kind={:?}, dof={})",
            self.kind.name(),
            self.dof()
        )
    }
}

/// A PTC from parts: the ITC (a dict of the scenario's `[itc]` table), the time-scale function
/// (a dict of `[ptc.mapping]`), `τ`, `t0`, the switching `ε`/`σ` and the nominal model (a
/// `Robot` from a URDF or a built-in model). Built and validated by the library's scenario
/// layer, so errors name the field as in a scenario file (`itc.p`, `ptc.mapping.terms[0].a`).
/// With `kind = "itc"` the ITC on its own.
#[pyfunction]
#[pyo3(signature = (model, itc, mapping, tau, t0=0.0, epsilon=None, sigma=None, scale_to_k1=false, kind="ptc"))]
#[allow(clippy::too_many_arguments)]
pub fn prescribed_time(
    model: PyRef<'_, Robot>,
    itc: &Bound<'_, PyDict>,
    mapping: &Bound<'_, PyDict>,
    tau: f64,
    t0: f64,
    epsilon: Option<f64>,
    sigma: Option<f64>,
    scale_to_k1: bool,
    kind: &str,
) -> PyResult<Controller> {
    let kind = crate::scenario::controller_kind(kind)?;
    let plant = model.spec_value()?;
    let itc_v = py_to_value(itc.as_any(), "itc")?;
    let goal = itc_v
        .get("goal")
        .cloned()
        .ok_or_else(|| ptc_error("itc.goal: missing field `goal`", Some("itc.goal")))?;
    let n = model.n();
    let num = |x: f64, f: &str| -> PyResult<Value> {
        serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| {
                ptc_error(
                    format!("{f}: invalid value {x}, expected a finite number"),
                    Some(f),
                )
            })
    };
    let mut ptc_v = json!({
        "tau": num(tau, "tau")?,
        "t0": num(t0, "t0")?,
        "mapping": py_to_value(mapping.as_any(), "ptc.mapping")?,
        "scale_to_k1": scale_to_k1,
        "switching": {},
    });
    if let Some(e) = epsilon {
        ptc_v["switching"]["epsilon"] = num(e, "epsilon")?;
    }
    if let Some(s) = sigma {
        ptc_v["switching"]["sigma"] = num(s, "sigma")?;
    }
    let t_end = if tau.is_finite() && t0.is_finite() {
        t0 + 2.0 * tau.abs() + 1.0
    } else {
        1.0
    };
    let spec = json!({
        "name": "controller",
        "plant": plant,
        "initial": { "q": goal, "dq": vec![0.0; n] },
        "itc": itc_v,
        "ptc": ptc_v,
        "simulation": { "t0": num(t0, "t0")?, "t_end": num(t_end, "tau")? },
        "cases": { "controllers": [kind.name()], "nominal": true, "disturbed": false },
    });
    let scenario: ptc::scenario::Scenario =
        serde_path_to_error::deserialize(spec).map_err(|e| {
            lib_err(ptc::Error::Parse {
                field: e.path().to_string(),
                message: e.into_inner().to_string(),
            })
        })?;
    let mut scenario = scenario;
    scenario.base_dir = model.base_dir.clone();
    let built = guard("building the controller", || {
        scenario.build().map_err(lib_err)
    })?;
    Controller::from_built(&built, kind)
}
