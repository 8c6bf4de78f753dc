//! The nominal ITC response, simulated once and evaluated for the design tools.

use crate::control::{Controller, Itc, Simulated};
use crate::error::{check_all_finite, Error, Result};
use crate::plant::{EulerLagrange, ForwardDynamics};
use crate::sim::disturbance::NoDisturbance;
use crate::sim::{simulate, Failure, Method, SimOptions, Status};
use nalgebra::DMatrix;

/// The closed loop of the nominal model under an ITC `u = f(q̇, q)` (eq. 1 with `u = f`),
/// sampled at the output times of one simulation, with everything the design tools need at each
/// sample: `q`, `q̇`, `q̈`, `f`, `g(q)`, `M(q)q̇` and `‖M(q)‖₂`. Time is the ITC's own time `t ≥ 0`
/// (`Δt` of Assumption 1). Vectors are row-major, `n` values per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ItcResponse {
    /// Degrees of freedom.
    pub n: usize,
    /// The goal `q_d`.
    pub goal: Vec<f64>,
    /// ITC times (s), from 0.
    pub t: Vec<f64>,
    /// Positions `q(t)`.
    pub q: Vec<f64>,
    /// Velocities `q̇(t)`.
    pub qd: Vec<f64>,
    /// Accelerations `q̈(t)`.
    pub qdd: Vec<f64>,
    /// ITC torque `f(q̇, q)`.
    pub f: Vec<f64>,
    /// Gravity `g(q)`.
    pub g: Vec<f64>,
    /// `M(q) q̇`.
    pub m_qd: Vec<f64>,
    /// `‖M(q)‖₂` (largest eigenvalue of the inertia matrix).
    pub m_norm: Vec<f64>,
}

fn row(v: &[f64], n: usize, k: usize) -> &[f64] {
    &v[k * n..(k + 1) * n]
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl ItcResponse {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// `q` at sample `k`.
    pub fn q_at(&self, k: usize) -> &[f64] {
        row(&self.q, self.n, k)
    }
    /// `q̇` at sample `k`.
    pub fn qd_at(&self, k: usize) -> &[f64] {
        row(&self.qd, self.n, k)
    }
    /// `q̈` at sample `k`.
    pub fn qdd_at(&self, k: usize) -> &[f64] {
        row(&self.qdd, self.n, k)
    }
    /// `f` at sample `k`.
    pub fn f_at(&self, k: usize) -> &[f64] {
        row(&self.f, self.n, k)
    }
    /// `g(q)` at sample `k`.
    pub fn g_at(&self, k: usize) -> &[f64] {
        row(&self.g, self.n, k)
    }
    /// `M(q)q̇` at sample `k`.
    pub fn m_qd_at(&self, k: usize) -> &[f64] {
        row(&self.m_qd, self.n, k)
    }
    /// `‖q̇‖₂` at sample `k`.
    pub fn qd_norm(&self, k: usize) -> f64 {
        norm(self.qd_at(k))
    }
    /// `‖q̈‖₂` at sample `k`.
    pub fn qdd_norm(&self, k: usize) -> f64 {
        norm(self.qdd_at(k))
    }
    /// `‖f‖₂` at sample `k`.
    pub fn f_norm(&self, k: usize) -> f64 {
        norm(self.f_at(k))
    }
    /// `‖f̃‖₂ = ‖f − g‖₂` at sample `k` (the normalised ITC of the Remark after Theorem 3).
    pub fn f_tilde_norm(&self, k: usize) -> f64 {
        self.f_at(k)
            .iter()
            .zip(self.g_at(k))
            .map(|(f, g)| (f - g) * (f - g))
            .sum::<f64>()
            .sqrt()
    }
    /// `‖[q − q_d; q̇]‖₂` at sample `k`.
    pub fn error_norm(&self, k: usize) -> f64 {
        let e: f64 = self
            .q_at(k)
            .iter()
            .zip(&self.goal)
            .map(|(q, g)| (q - g) * (q - g))
            .sum();
        (e + self.qd_at(k).iter().map(|v| v * v).sum::<f64>()).sqrt()
    }
    /// The samples with the given indices, in that order.
    pub fn select(&self, idx: &[usize]) -> ItcResponse {
        let n = self.n;
        let pick = |v: &[f64]| -> Vec<f64> {
            idx.iter()
                .flat_map(|&k| v[k * n..(k + 1) * n].iter().copied())
                .collect()
        };
        ItcResponse {
            n,
            goal: self.goal.clone(),
            t: idx.iter().map(|&k| self.t[k]).collect(),
            q: pick(&self.q),
            qd: pick(&self.qd),
            qdd: pick(&self.qdd),
            f: pick(&self.f),
            g: pick(&self.g),
            m_qd: pick(&self.m_qd),
            m_norm: idx.iter().map(|&k| self.m_norm[k]).collect(),
        }
    }
    /// The index of the sample nearest to `t` (`None` if empty).
    pub fn nearest(&self, t: f64) -> Option<usize> {
        if self.t.is_empty() {
            return None;
        }
        let k = self.t.partition_point(|&x| x < t);
        if k == 0 {
            return Some(0);
        }
        if k >= self.t.len() {
            return Some(self.t.len() - 1);
        }
        Some(if (self.t[k] - t).abs() < (t - self.t[k - 1]).abs() {
            k
        } else {
            k - 1
        })
    }
}

/// Runs an ITC borrowed from the caller on its own copy of the nominal model.
struct BorrowedItc<'a, P, F: ?Sized> {
    model: P,
    itc: &'a mut F,
}

impl<P: EulerLagrange, F: Itc<P> + ?Sized> Controller for BorrowedItc<'_, P, F> {
    fn dof(&self) -> usize {
        self.model.dof()
    }
    fn torque(&mut self, _t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.itc.torque(&mut self.model, q, qd, out);
    }
}

impl<P: EulerLagrange, F: Itc<P> + ?Sized> Simulated for BorrowedItc<'_, P, F> {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.torque(t, q, qd, out);
    }
    fn model_mut(&mut self) -> Option<&mut dyn EulerLagrange> {
        Some(&mut self.model)
    }
    fn time_invariant_at(&self, _t: f64) -> bool {
        true
    }
}

/// Default tolerances of the design simulations (tighter than a plain run's: the design tools
/// compare quantities that decay by many orders of magnitude).
pub const DESIGN_TOLERANCES: crate::sim::integrate::Tolerances =
    crate::sim::integrate::Tolerances {
        rtol: 1e-10,
        atol: 1e-12,
    };

/// Simulates the nominal closed loop `M q̈ + C q̇ + g = f(q̇, q)` from `(q0, q̇0)` at ITC time 0 to
/// `horizon`, sampling at every `output_dt` and at each of `times` exactly (the integrator's dense
/// output), and evaluates `q̈`, `f`, `g`, `M q̇` and `‖M‖` at every sample.
///
/// `model` is the nominal model (copied for the simulation); `itc` is borrowed (its internal
/// buffers are used). Errors: invalid arguments, the ITC has no goal, or the simulation failed
/// ([`Error::Simulation`] with the time and reason).
#[allow(clippy::too_many_arguments)]
pub fn simulate_itc<P, F>(
    model: &P,
    itc: &mut F,
    q0: &[f64],
    qd0: &[f64],
    horizon: f64,
    output_dt: f64,
    times: &[f64],
    tol: crate::sim::integrate::Tolerances,
) -> Result<ItcResponse>
where
    P: EulerLagrange + Clone,
    F: Itc<P> + ?Sized,
{
    let n = model.dof();
    let goal = itc
        .goal()
        .ok_or_else(|| {
            Error::param(
                "itc.goal",
                "none",
                "an ITC with a goal q_d (the design tools measure the error to it)",
            )
        })?
        .to_vec();
    if goal.len() != n {
        return Err(Error::dim("itc goal q_d", n, goal.len()));
    }
    check_all_finite("times", times)?;
    let opts = SimOptions {
        t0: 0.0,
        t_end: horizon,
        method: Method::Auto,
        tol,
        output_dt,
        extra_outputs: times.to_vec(),
        ..SimOptions::default()
    };
    let mut plant = model.clone();
    let mut ctrl = BorrowedItc {
        model: model.clone(),
        itc,
    };
    let sol = simulate(&mut plant, &mut ctrl, &NoDisturbance { n }, q0, qd0, &opts)?;
    if let Status::Failed(failure) = sol.status {
        return Err(Error::Simulation {
            context: Some("nominal ITC run".into()),
            failure,
        });
    }
    let tr = sol.trajectory;
    let len = tr.len();
    let mut m = DMatrix::zeros(n, n);
    let mut fd = ForwardDynamics::new(n);
    let (mut qdd, mut g, mut m_qd, mut m_norm) = (
        vec![0.0; len * n],
        vec![0.0; len * n],
        vec![0.0; len * n],
        vec![0.0; len],
    );
    for k in 0..len {
        let (q, qd, f) = (tr.q_at(k), tr.qd_at(k), tr.u_at(k));
        let r = k * n..(k + 1) * n;
        if !fd.acceleration(&mut plant, q, qd, f, &mut qdd[r.clone()]) {
            return Err(Error::Simulation {
                context: Some("nominal ITC run".into()),
                failure: Failure::SingularMass { t: tr.t[k] },
            });
        }
        plant.gravity(q, &mut g[r.clone()]);
        plant.mass_matrix(q, &mut m);
        for i in 0..n {
            m_qd[k * n + i] = (0..n).map(|j| m[(i, j)] * qd[j]).sum();
        }
        m_norm[k] = m.clone().symmetric_eigenvalues().max();
    }
    Ok(ItcResponse {
        n,
        goal,
        t: tr.t,
        q: tr.q,
        qd: tr.qd,
        qdd,
        f: tr.u,
        g,
        m_qd,
        m_norm,
    })
}
