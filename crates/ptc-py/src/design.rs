//! Design tools: Algorithm 1 ([`ptc::design::design_ptc`]) and Theorem 3's assessment
//! ([`ptc::study::assess_scenario`]) on a scenario, returned as numbers and arrays.

use crate::convert::{rows, value_to_py};
use crate::scenario::Scenario;
use crate::{guard, lib_err, ptc_error};
use numpy::PyArray1;
use ptc::design::{design_ptc, Assessment as LibAssessment, Branch, DesignOptions, DesignReport};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn opt_finite(x: Option<f64>, field: &str) -> PyResult<Option<f64>> {
    match x {
        Some(v) if !v.is_finite() => Err(ptc_error(
            format!("{field}: invalid value {v}, expected a finite number"),
            Some(field),
        )),
        _ => Ok(x),
    }
}

/// The result of Algorithm 1: the numbers of each step and the designed scenario.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct Design {
    report: DesignReport,
    scenario: Scenario,
}

/// Runs Algorithm 1 on a scenario's nominal model and ITC: the time-scale function, `ε` and `σ`
/// for the prescribed time `tau` (default: the scenario's), within `torque_limit` (N·m, per
/// joint, before switching) and reaching `accuracy` (`‖[q − q_d; q̇]‖` at switching).
#[pyfunction]
#[pyo3(signature = (scenario, tau=None, torque_limit=None, accuracy=None, itc_horizon=None))]
pub fn design(
    py: Python<'_>,
    scenario: PyRef<'_, Scenario>,
    tau: Option<f64>,
    torque_limit: Option<f64>,
    accuracy: Option<f64>,
    itc_horizon: Option<f64>,
) -> PyResult<Design> {
    let built = scenario.built()?;
    let mut o = DesignOptions::new(opt_finite(tau, "tau")?.unwrap_or(built.spec().ptc.tau));
    o.t0 = built.ptc_t0();
    o.torque_limit = opt_finite(torque_limit, "torque_limit")?;
    o.accuracy = opt_finite(accuracy, "accuracy")?;
    o.itc_horizon = opt_finite(itc_horizon, "itc_horizon")?;
    let report = py.detach(|| {
        guard("Algorithm 1", || {
            design_ptc(
                built.nominal().clone(),
                built.itc().clone(),
                built.q0(),
                built.dq0(),
                &o,
            )
            .map(|d| d.report)
            .map_err(lib_err)
        })
    })?;
    let designed = Scenario {
        spec: built.spec().with_designed_ptc(&report),
    };
    Ok(Design {
        report,
        scenario: designed,
    })
}

fn mapping_py<'py>(py: Python<'py>, m: &ptc::mapping::MappingSpec) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(m)
        .map_err(|e| ptc_error(format!("cannot convert the mapping: {e}"), None))?;
    value_to_py(py, &v)
}

fn assumption_py<'py>(
    py: Python<'py>,
    a: &ptc::design::Assumption1Check,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("holds", a.holds)?;
    d.set_item("t_tilde", a.t_tilde)?;
    d.set_item("horizon", a.horizon)?;
    Ok(d)
}

#[pymethods]
impl Design {
    /// The designed scenario (`[ptc]` replaced by the design; the name gets `-designed`).
    #[getter]
    fn scenario(&self) -> Scenario {
        self.scenario.clone()
    }
    /// `τ` (s).
    #[getter]
    fn tau(&self) -> f64 {
        self.report.tau
    }
    /// `t0` (s).
    #[getter]
    fn t0(&self) -> f64 {
        self.report.t0
    }
    /// `"exponential"` (step 2, eq. A-7) or `"family-search"` (steps 3–4).
    #[getter]
    fn branch(&self) -> &'static str {
        match self.report.branch {
            Branch::Exponential => "exponential",
            Branch::FamilySearch => "family-search",
        }
    }
    /// The chosen time-scale function (a dict of `[ptc.mapping]`).
    #[getter]
    fn mapping<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        mapping_py(py, &self.report.mapping)
    }
    /// Whether the linearised ITC closed loop is Hurwitz.
    #[getter]
    fn exponentially_stable(&self) -> bool {
        self.report.exponentially_stable
    }
    /// The eigenvalues of the linearised closed loop `Q`, as complex numbers.
    #[getter]
    fn eigenvalues(&self) -> Vec<(f64, f64)> {
        self.report
            .linearization
            .eigenvalues
            .iter()
            .map(|c| (c.re, c.im))
            .collect()
    }
    /// `‖X‖₂` of eq. A-2 (None unless `Q` is Hurwitz).
    #[getter]
    fn x_norm(&self) -> Option<f64> {
        self.report.godunov.as_ref().map(|g| g.x_norm)
    }
    /// Step 5: `ε` (s).
    #[getter]
    fn epsilon(&self) -> f64 {
        self.report.epsilon
    }
    /// How `ε` was chosen.
    #[getter]
    fn epsilon_rule(&self) -> &str {
        &self.report.epsilon_rule
    }
    /// Step 5: `σ`, if state switching is used.
    #[getter]
    fn sigma(&self) -> Option<f64> {
        self.report.sigma
    }
    /// Assumption 1 for the chosen function: `holds`, `t_tilde`, `horizon`.
    #[getter]
    fn assumption<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        assumption_py(py, &self.report.assumption)
    }
    /// Every candidate tried: `mapping` and `holds`.
    #[getter]
    fn candidates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for c in &self.report.candidates {
            let d = assumption_py(py, &c.assumption)?;
            d.set_item("mapping", mapping_py(py, &c.mapping)?)?;
            l.append(d)?;
        }
        Ok(l)
    }
    /// Horizon of the ITC run used for Assumption 1 (s).
    #[getter]
    fn itc_horizon(&self) -> f64 {
        self.report.itc_horizon
    }
    /// The predicted switching time (s).
    #[getter]
    fn t_switch(&self) -> Option<f64> {
        self.report.t_switch()
    }
    /// The predicted `‖[q − q_d; q̇]‖` at switching.
    #[getter]
    fn error_at_switch(&self) -> f64 {
        self.report.error_at_switch()
    }
    /// The predicted peak torque before switching: `value` (N·m), `joint` (1-based), `at` (s),
    /// `per_joint`.
    #[getter]
    fn peak_torque<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.report.peak_torque();
        let d = PyDict::new(py);
        d.set_item("value", p.value)?;
        d.set_item("joint", p.joint + 1)?;
        d.set_item("at", p.at)?;
        d.set_item("per_joint", p.per_joint.clone())?;
        Ok(d)
    }
    /// The predicted PTC up to switching (Theorem 3).
    #[getter]
    fn predicted(&self) -> Assessment {
        Assessment::from_lib(self.report.predicted.clone(), None)
    }
    /// Notes on choices and their consequences.
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.report.notes.clone()
    }
    /// The report as text (what `ptc design` prints).
    fn __str__(&self) -> String {
        self.report.to_string()
    }
    fn __repr__(&self) -> String {
        format!(
            "Design(tau={}, branch={:?}, epsilon={}, sigma={:?})",
            self.report.tau,
            self.branch(),
            self.report.epsilon,
            self.report.sigma
        )
    }
}

/// The PTC predicted from one nominal ITC run (Theorem 3) with the torque bound of the Remark
/// after it, and (from `ptc.assess`) its comparison with a direct simulation.
#[pyclass(module = "ptc._ptc", frozen)]
pub struct Assessment {
    a: LibAssessment,
    cmp: Option<(ptc::design::Comparison, Option<f64>, f64)>,
}

impl Assessment {
    fn from_lib(
        a: LibAssessment,
        cmp: Option<(ptc::design::Comparison, Option<f64>, f64)>,
    ) -> Self {
        Assessment { a, cmp }
    }
}

/// Theorem 3 on a scenario: simulates the nominal ITC once, predicts the PTC and its torque bound,
/// simulates the PTC directly on the nominal model and compares (what `ptc assess` reports).
#[pyfunction]
pub fn assess(py: Python<'_>, scenario: PyRef<'_, Scenario>) -> PyResult<Assessment> {
    let built = scenario.built()?;
    let r = py.detach(|| {
        guard("the assessment", || {
            ptc::study::assess_scenario(&built).map_err(lib_err)
        })
    })?;
    let whole = r
        .simulation
        .max_abs_torque
        .iter()
        .copied()
        .fold(0.0, f64::max);
    Ok(Assessment::from_lib(
        r.assessment,
        Some((r.comparison, r.simulation.t_switch, whole)),
    ))
}

#[pymethods]
impl Assessment {
    /// PTC times `s` (s), shape `(N,)`.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.a.s)
    }
    /// The ITC times `κ(s − t0)` (s).
    #[getter]
    fn t_itc<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.a.t_itc)
    }
    /// `κ̇(s − t0)`.
    #[getter]
    fn kappa_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.a.kappa_dot)
    }
    /// Predicted positions (rad), shape `(N, n)`.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        rows(py, &self.a.q, self.a.n)
    }
    /// Predicted velocities (rad/s), shape `(N, n)`.
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        rows(py, &self.a.qd, self.a.n)
    }
    /// Predicted torques (N·m), shape `(N, n)`.
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        rows(py, &self.a.u, self.a.n)
    }
    /// The bound on `‖u‖₂` at each sample (N·m).
    #[getter]
    fn u_bound<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.a.u_bound)
    }
    /// `‖[q − q_d; q̇]‖` of the predicted state.
    #[getter]
    fn error_norm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.a.error_norm)
    }
    /// The predicted switching time (s).
    #[getter]
    fn t_switch_predicted(&self) -> Option<f64> {
        self.a.t_switch
    }
    /// The predicted peak `max_i |u_i|` before switching (N·m).
    #[getter]
    fn predicted_peak_torque(&self) -> f64 {
        self.a.peak.value
    }
    /// Its joint (1-based).
    #[getter]
    fn predicted_peak_joint(&self) -> usize {
        self.a.peak.joint + 1
    }
    /// Its time (s).
    #[getter]
    fn predicted_peak_time(&self) -> f64 {
        self.a.peak.at
    }
    /// The largest torque bound over the samples (N·m).
    #[getter]
    fn torque_bound(&self) -> f64 {
        self.a.bound_peak
    }
    /// The numbers of `ptc assess` (`assess.json`): the prediction, and with `ptc.assess` the
    /// direct simulation's switching time, the largest differences and the simulated peaks.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("tau", self.a.tau)?;
        d.set_item("t_switch_predicted", self.a.t_switch)?;
        d.set_item("predicted_peak_torque", self.a.peak.value)?;
        d.set_item("predicted_peak_joint", self.a.peak.joint + 1)?;
        d.set_item("predicted_peak_time", self.a.peak.at)?;
        d.set_item("predicted_peak_itc_time", self.a.peak.at_itc)?;
        d.set_item("torque_bound", self.a.bound_peak)?;
        if let Some((c, ts, whole)) = &self.cmp {
            d.set_item("t_switch_simulated", *ts)?;
            d.set_item("samples", c.samples)?;
            d.set_item("max_q_error", c.max_q_error)?;
            d.set_item("max_dq_error", c.max_dq_error)?;
            d.set_item("simulated_peak_torque", c.simulated_peak_torque)?;
            d.set_item("simulated_peak_torque_whole_run", *whole)?;
        }
        Ok(d)
    }
    fn __len__(&self) -> usize {
        self.a.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Assessment(samples={}, t_switch_predicted={:?}, predicted_peak_torque={})",
            self.a.len(),
            self.a.t_switch,
            self.a.peak.value
        )
    }
}
