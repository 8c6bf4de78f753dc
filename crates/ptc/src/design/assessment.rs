//! Output assessment (Theorem 3 and its Corollary): the PTC predicted from one ITC run.
//!
//! For the nominal plant and `κ ∈ K1(τ)`, the PTC trajectory before switching is the ITC trajectory
//! re-timed (Theorems 1 and 3): at PTC time `s` (relative to `t0`), with `t = κ(s)`,
//! `q_PTC(s) = q_ITC(t)` and `q̇_PTC(s) = κ̇(s) q̇_ITC(t)`. Any output maps the same way,
//! `V(q̇, q, s) = W(q̇/κ̇(s), q, κ(s))`, and back, `W(q̇, q, t) = V(q̇/μ̇(t), q, μ(t))`. After the
//! switching time of eq. 26p the gains are frozen and the mapping no longer holds.

use super::bounds::{normalized_torque_bound, peak_torque, ptc_torque_in_itc_time, PeakTorque};
use super::response::{simulate_itc, ItcResponse};
use crate::control::{Itc, Switching};
use crate::error::{check_all_finite, check_finite, Error, Result};
use crate::mapping::TimeScale;
use crate::plant::EulerLagrange;
use crate::sim::integrate::Tolerances;

/// The PTC state at PTC time `s` from the ITC state at `t = κ(s)` (Theorem 1):
/// `q_PTC = q_ITC`, `q̇_PTC = κ̇(s) q̇_ITC`. Writes `q̇_PTC` into `qd_out`.
pub fn ptc_velocity_from_itc(qd_itc: &[f64], kappa_dot: f64, qd_out: &mut [f64]) {
    for (o, v) in qd_out.iter_mut().zip(qd_itc) {
        *o = kappa_dot * v;
    }
}

/// The inverse of [`ptc_velocity_from_itc`]: `q̇_ITC = q̇_PTC/κ̇(s)` (`q` is unchanged).
pub fn itc_velocity_from_ptc(qd_ptc: &[f64], kappa_dot: f64, qd_out: &mut [f64]) {
    for (o, v) in qd_out.iter_mut().zip(qd_ptc) {
        *o = v / kappa_dot;
    }
}

/// Theorem 3: the PTC output `V(q̇, q, s) = W(q̇/κ̇(s), q, κ(s))` of an ITC output `W(q̇, q, t)`
/// (times relative to `t0`). With `W` a Lyapunov function of the ITC, `V` is one of the PTC
/// (the Corollary after Theorem 3).
pub fn ptc_output<'a, R, W>(
    kappa: &'a dyn TimeScale,
    mut w: W,
) -> impl FnMut(&[f64], &[f64], f64) -> R + 'a
where
    W: FnMut(&[f64], &[f64], f64) -> R + 'a,
{
    let mut buf = Vec::new();
    move |qd: &[f64], q: &[f64], s: f64| {
        let e = kappa.eval(s);
        buf.resize(qd.len(), 0.0);
        itc_velocity_from_ptc(qd, e.kd, &mut buf);
        w(&buf, q, e.k)
    }
}

/// Theorem 3, inverse: the ITC output `W(q̇, q, t) = V(q̇/μ̇(t), q, μ(t))` of a PTC output
/// `V(q̇, q, s)` (times relative to `t0`).
pub fn itc_output<'a, R, V>(
    kappa: &'a dyn TimeScale,
    mut v: V,
) -> impl FnMut(&[f64], &[f64], f64) -> R + 'a
where
    V: FnMut(&[f64], &[f64], f64) -> R + 'a,
{
    let mut buf = Vec::new();
    move |qd: &[f64], q: &[f64], t: f64| {
        let m = kappa.mu_eval(t);
        buf.resize(qd.len(), 0.0);
        for (o, x) in buf.iter_mut().zip(qd) {
            *o = x / m.md;
        }
        v(&buf, q, m.m)
    }
}

/// Why the predicted PTC switched (eq. 26pp).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwitchKind {
    /// Time switching at `t0 + τ − ε`.
    Time,
    /// State switching: `‖[q − q_d; q̇]‖ < σ`.
    State,
}

/// The PTC predicted from one ITC run (Theorem 3), on a grid of PTC times up to the (predicted)
/// switching time, with the torque of the Remark after Theorem 3 and its bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// Degrees of freedom.
    pub n: usize,
    /// Start time `t0` of the PTC (s).
    pub t0: f64,
    /// The horizon `τ` (s).
    pub tau: f64,
    /// PTC times `s` (absolute, s).
    pub s: Vec<f64>,
    /// The ITC times `t = κ(s − t0)` (s).
    pub t_itc: Vec<f64>,
    /// `κ̇(s − t0)`.
    pub kappa_dot: Vec<f64>,
    /// `κ̈(s − t0)`.
    pub kappa_ddot: Vec<f64>,
    /// Predicted PTC positions `q_ITC(κ)` (row-major).
    pub q: Vec<f64>,
    /// Predicted PTC velocities `κ̇ q̇_ITC(κ)` (row-major).
    pub qd: Vec<f64>,
    /// Predicted PTC torque `h(s) = l(κ(s))` (row-major, N·m).
    pub u: Vec<f64>,
    /// `‖l̃‖ = ‖h − g‖` (N·m).
    pub l_tilde_norm: Vec<f64>,
    /// The Remark's bound `κ̇²‖f̃‖ + κ̈‖M‖‖q̇_ITC‖` on `‖l̃‖` (N·m).
    pub l_tilde_bound: Vec<f64>,
    /// `‖g‖ + ` the bound on `‖l̃‖`: a bound on `‖h‖₂ ≥ max_i |h_i|` (N·m).
    pub u_bound: Vec<f64>,
    /// `‖[q − q_d; q̇]‖` of the predicted PTC state (the state test of eq. 26pp).
    pub error_norm: Vec<f64>,
    /// The predicted switching time `t_s` (absolute), if it falls on the grid's span.
    pub t_switch: Option<f64>,
    /// Why it switched.
    pub switch_kind: Option<SwitchKind>,
    /// The peak of the predicted torque over the samples (before switching).
    pub peak: PeakTorque,
    /// The largest [`Assessment::u_bound`] over the samples.
    pub bound_peak: f64,
    /// The ITC samples used (one per PTC sample, at `t_itc`).
    pub itc: ItcResponse,
}

/// How well an [`Assessment`] (the PTC predicted from one ITC run, Theorem 3) matches a direct
/// simulation of the PTC, on their common samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Samples compared (the assessment's instants that are output instants of the simulation).
    pub samples: usize,
    /// Largest `|q_pred − q_sim|` (rad).
    pub max_q_error: f64,
    /// Largest `|q̇_pred − q̇_sim|` (rad/s).
    pub max_dq_error: f64,
    /// The simulated peak `max_i |u_i|` on the same samples (N·m).
    pub simulated_peak_torque: f64,
}

impl Assessment {
    /// Compares the prediction with a simulated PTC trajectory on their common samples (instants
    /// equal to `1e-9` relative).
    #[must_use]
    pub fn compare(&self, tr: &crate::sim::Trajectory) -> Comparison {
        let mut c = Comparison {
            samples: 0,
            max_q_error: 0.0,
            max_dq_error: 0.0,
            simulated_peak_torque: 0.0,
        };
        for k in 0..self.len() {
            let s = self.s[k];
            let j = tr.t.partition_point(|&t| t < s - 1e-12);
            if j >= tr.len() || (tr.t[j] - s).abs() > 1e-9 * s.abs().max(1.0) {
                continue;
            }
            c.samples += 1;
            for i in 0..self.n {
                c.max_q_error = c.max_q_error.max((self.q_at(k)[i] - tr.q_at(j)[i]).abs());
                c.max_dq_error = c
                    .max_dq_error
                    .max((self.qd_at(k)[i] - tr.qd_at(j)[i]).abs());
                c.simulated_peak_torque = c.simulated_peak_torque.max(tr.u_at(j)[i].abs());
            }
        }
        c
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.s.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.s.is_empty()
    }
    /// Predicted `q` at sample `k`.
    pub fn q_at(&self, k: usize) -> &[f64] {
        &self.q[k * self.n..(k + 1) * self.n]
    }
    /// Predicted `q̇` at sample `k`.
    pub fn qd_at(&self, k: usize) -> &[f64] {
        &self.qd[k * self.n..(k + 1) * self.n]
    }
    /// Predicted torque at sample `k`.
    pub fn u_at(&self, k: usize) -> &[f64] {
        &self.u[k * self.n..(k + 1) * self.n]
    }
    /// Theorem 3: the PTC output `V` at every sample, from an ITC output `W(q̇_ITC, q, t)`
    /// evaluated on the ITC run at `t = κ(s − t0)` (e.g. a Lyapunov function of the ITC).
    pub fn map_output<R>(&self, mut w: impl FnMut(&[f64], &[f64], f64) -> R) -> Vec<R> {
        (0..self.len())
            .map(|k| w(self.itc.qd_at(k), self.itc.q_at(k), self.t_itc[k]))
            .collect()
    }
}

/// Predicts the nominal PTC of eq. 19/26p from a single simulation of the nominal ITC
/// (Theorem 3): the ITC is simulated from `(q0, q̇0)` and sampled exactly at `κ(s_k − t0)` for the
/// PTC times `s_grid` (sorted, `≥ t0`), which are kept up to the switching time — `t0 + τ − ε`
/// (added to the grid if the grid reaches it) or, with state switching, the first `s` where the
/// predicted `‖[q − q_d; q̇]‖ < σ` (linearly interpolated). Without switching the grid is cut
/// before `t0 + τ`. `κ` must be of class `K1` (so both runs start from the same state).
///
/// Errors: invalid arguments, no ITC goal, a failed ITC simulation.
#[allow(clippy::too_many_arguments)]
pub fn assess<P, F>(
    model: &P,
    itc: &mut F,
    kappa: &dyn TimeScale,
    t0: f64,
    switching: Switching,
    q0: &[f64],
    qd0: &[f64],
    s_grid: &[f64],
    tol: Tolerances,
) -> Result<Assessment>
where
    P: EulerLagrange + Clone,
    F: Itc<P> + ?Sized,
{
    check_finite("t0", t0)?;
    check_all_finite("s_grid", s_grid)?;
    crate::mapping::check_k1(kappa)?;
    let tau = kappa.tau();
    let n = model.dof();
    if s_grid.windows(2).any(|w| w[1] < w[0]) {
        return Err(Error::param(
            "s_grid",
            "unsorted",
            "sorted in increasing order",
        ));
    }
    if let Some(&s) = s_grid.first() {
        if s < t0 {
            return Err(Error::param("s_grid[0]", s, format!("≥ t0 = {t0}")));
        }
    }
    let t_time = switching.epsilon.map(|e| tau - e);
    if let Some(e) = switching.epsilon {
        if !(e > 0.0 && e < tau) {
            return Err(Error::param(
                "switching.epsilon",
                e,
                format!("in (0, tau) = (0, {tau})"),
            ));
        }
    }
    let mut ds: Vec<f64> = s_grid
        .iter()
        .map(|s| s - t0)
        .filter(|&d| match t_time {
            Some(end) => d <= end,
            None => d < tau,
        })
        .collect();
    if let Some(end) = t_time {
        let reaches = s_grid.last().is_some_and(|&s| s - t0 >= end);
        if reaches && ds.last().is_none_or(|&d| d < end) {
            ds.push(end);
        }
    }
    if ds.is_empty() {
        return Err(Error::param(
            "s_grid",
            "empty before switching",
            "at least one PTC time in [t0, t0 + τ − ε]",
        ));
    }
    let t_k: Vec<f64> = ds.iter().map(|&d| kappa.kappa(d)).collect();
    check_all_finite("κ(s_grid)", &t_k)?;
    let horizon = t_k.last().copied().unwrap_or(0.0).max(1e-9);
    let resp = simulate_itc(model, itc, q0, qd0, horizon, horizon, &t_k, tol)?;
    let mut idx = Vec::with_capacity(t_k.len());
    for &t in &t_k {
        let k = resp.nearest(t).unwrap_or(0);
        if (resp.t[k] - t).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(Error::Numerical {
                context: "output assessment (Theorem 3)".into(),
                reason: format!("ITC sample at t = {t} missing (nearest {})", resp.t[k]),
            });
        }
        idx.push(k);
    }
    let mut itc_s = resp.select(&idx);
    let goal = itc_s.goal.clone();
    let m = ds.len();
    let mut a = Assessment {
        n,
        t0,
        tau,
        s: Vec::with_capacity(m),
        t_itc: Vec::with_capacity(m),
        kappa_dot: Vec::with_capacity(m),
        kappa_ddot: Vec::with_capacity(m),
        q: Vec::with_capacity(m * n),
        qd: Vec::with_capacity(m * n),
        u: Vec::with_capacity(m * n),
        l_tilde_norm: Vec::with_capacity(m),
        l_tilde_bound: Vec::with_capacity(m),
        u_bound: Vec::with_capacity(m),
        error_norm: Vec::with_capacity(m),
        t_switch: None,
        switch_kind: None,
        peak: PeakTorque {
            value: 0.0,
            joint: 0,
            at: t0,
            at_itc: None,
            per_joint: vec![0.0; n],
            norm: 0.0,
        },
        bound_peak: 0.0,
        itc: itc_s.clone(),
    };
    let mut qd_p = vec![0.0; n];
    let mut h = vec![0.0; n];
    let mut kept = m;
    for k in 0..m {
        let e = kappa.eval(ds[k]);
        ptc_velocity_from_itc(itc_s.qd_at(k), e.kd, &mut qd_p);
        let q = itc_s.q_at(k);
        let err = (q
            .iter()
            .zip(&goal)
            .map(|(q, g)| (q - g) * (q - g))
            .sum::<f64>()
            + qd_p.iter().map(|v| v * v).sum::<f64>())
        .sqrt();
        if let Some(sigma) = switching.sigma {
            if err < sigma && t_time.is_none_or(|end| ds[k] < end) {
                let ts = match a.error_norm.last() {
                    Some(&prev) if k > 0 && prev > err => {
                        let w = ((prev - sigma) / (prev - err)).clamp(0.0, 1.0);
                        ds[k - 1] + w * (ds[k] - ds[k - 1])
                    }
                    _ => ds[k],
                };
                a.t_switch = Some(t0 + ts);
                a.switch_kind = Some(SwitchKind::State);
                kept = k;
                break;
            }
        }
        ptc_torque_in_itc_time(
            itc_s.f_at(k),
            itc_s.g_at(k),
            itc_s.m_qd_at(k),
            e.kd,
            e.kdd,
            &mut h,
        );
        let g = itc_s.g_at(k);
        let lt = h
            .iter()
            .zip(g)
            .map(|(h, g)| (h - g) * (h - g))
            .sum::<f64>()
            .sqrt();
        let bound = normalized_torque_bound(
            itc_s.f_tilde_norm(k),
            itc_s.m_norm[k],
            itc_s.qd_norm(k),
            e.kd,
            e.kdd,
        );
        let g_norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        a.s.push(t0 + ds[k]);
        a.t_itc.push(t_k[k]);
        a.kappa_dot.push(e.kd);
        a.kappa_ddot.push(e.kdd);
        a.q.extend_from_slice(q);
        a.qd.extend_from_slice(&qd_p);
        a.u.extend_from_slice(&h);
        a.l_tilde_norm.push(lt);
        a.l_tilde_bound.push(bound);
        a.u_bound.push(bound + g_norm);
        a.error_norm.push(err);
    }
    if a.t_switch.is_none() {
        if let Some(end) = t_time {
            if ds.last().is_some_and(|&d| d >= end) {
                a.t_switch = Some(t0 + end);
                a.switch_kind = Some(SwitchKind::Time);
            }
        }
    }
    if kept < m {
        let keep: Vec<usize> = (0..kept).collect();
        itc_s = itc_s.select(&keep);
        a.itc = itc_s;
    }
    if let Some(p) = peak_torque(&a.s, Some(&a.t_itc), &a.u, n) {
        a.peak = p;
    }
    a.bound_peak = a.u_bound.iter().copied().fold(0.0, f64::max);
    Ok(a)
}
