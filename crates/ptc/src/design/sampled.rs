//! Design for a control period: is the PTC stable when it runs in a sampled loop of period `T`
//! (zero-order hold, `k` samples of delay), after switching and along the gain schedule before it,
//! and which `ε` keeps it so?
//!
//! The plant is linearised at the goal, `ẋ = A x + B u` with `x = [q − q_d; q̇]`, and discretised
//! exactly for a zero-order hold: `x_{j+1} = Φ x_j + Γ u_j`, `[Φ Γ; 0 I] = exp([A B; 0 0] T)`. The
//! controller at a frozen time `t` is linearised there too, `u = u_d + K(t) x` (for the PTC of
//! eq. 19 the gains grow with `κ̇(t)`, and after switching they stay at `K(t_s)`, eq. 26p). With
//! `u_j = K x_{j−k}` the sampled closed loop is linear with the state
//! `[x_j; x_{j−1}; …; x_{j−k}]`; it is stable when its spectral radius is below 1.

use super::lyapunov::eigenvalues;
use crate::control::Simulated;
use crate::error::{check_positive, Error, Result};
use crate::plant::{EulerLagrange, ForwardDynamics};
use nalgebra::DMatrix;

/// The exact zero-order-hold discretisation of `ẋ = A x + B u` for the period `t`: `(Φ, Γ)` with
/// `Φ = e^{AT}`, `Γ = ∫₀ᵀ e^{As} ds B` (from the exponential of the block matrix `[A B; 0 0] T`).
#[must_use]
pub fn zoh_discretize(a: &DMatrix<f64>, b: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (nx, nu) = (a.nrows(), b.ncols());
    let mut m = DMatrix::zeros(nx + nu, nx + nu);
    m.view_mut((0, 0), (nx, nx)).copy_from(&(a * t));
    m.view_mut((0, nx), (nx, nu)).copy_from(&(b * t));
    let e = m.exp();
    (
        e.view((0, 0), (nx, nx)).into_owned(),
        e.view((0, nx), (nx, nu)).into_owned(),
    )
}

/// The sampled closed loop `x_{j+1} = Φ x_j + Γ K x_{j−delay}` as one matrix on the state
/// `[x_j; x_{j−1}; …; x_{j−delay}]`.
#[must_use]
pub fn sampled_closed_loop(
    phi: &DMatrix<f64>,
    gamma: &DMatrix<f64>,
    k: &DMatrix<f64>,
    delay: usize,
) -> DMatrix<f64> {
    let nx = phi.nrows();
    let gk = gamma * k;
    if delay == 0 {
        return phi + gk;
    }
    let dim = nx * (delay + 1);
    let mut m = DMatrix::zeros(dim, dim);
    m.view_mut((0, 0), (nx, nx)).copy_from(phi);
    m.view_mut((0, delay * nx), (nx, nx)).copy_from(&gk);
    for i in 1..=delay {
        for r in 0..nx {
            m[(i * nx + r, (i - 1) * nx + r)] = 1.0;
        }
    }
    m
}

/// The spectral radius `max |λ|` of a square matrix.
#[must_use]
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    eigenvalues(m).iter().map(|l| l.norm()).fold(0.0, f64::max)
}

/// The plant `M q̈ + C q̇ + g = u` linearised at rest at `q_goal` under the torque `u_eq`:
/// `(A, B)` with `x = [q − q_d; q̇]` (central differences of the forward dynamics).
pub fn linearize_plant<P: EulerLagrange + ?Sized>(
    plant: &mut P,
    q_goal: &[f64],
    u_eq: &[f64],
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = plant.dof();
    if q_goal.len() != n || u_eq.len() != n {
        return Err(Error::dim("goal", n, q_goal.len()));
    }
    let mut fd = ForwardDynamics::new(n);
    let mut acc = |q: &[f64], qd: &[f64], u: &[f64], out: &mut [f64]| -> Result<()> {
        if fd.acceleration(plant, q, qd, u, out) {
            Ok(())
        } else {
            Err(Error::Numerical {
                context: "linearisation of the plant".into(),
                reason: format!("inertia matrix not positive definite at q = {q:?}"),
            })
        }
    };
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    let (mut ap, mut am) = (vec![0.0; n], vec![0.0; n]);
    let (mut q, mut qd, mut u) = (q_goal.to_vec(), vec![0.0; n], u_eq.to_vec());
    for j in 0..2 * n {
        let h = 1e-6 * if j < n { q_goal[j].abs().max(1.0) } else { 1.0 };
        let set = |s: f64, q: &mut [f64], qd: &mut [f64]| {
            if j < n {
                q[j] = q_goal[j] + s;
            } else {
                qd[j - n] = s;
            }
        };
        set(h, &mut q, &mut qd);
        acc(&q, &qd, &u, &mut ap)?;
        set(-h, &mut q, &mut qd);
        acc(&q, &qd, &u, &mut am)?;
        set(0.0, &mut q, &mut qd);
        for i in 0..n {
            a[(n + i, j)] = (ap[i] - am[i]) / (2.0 * h);
        }
    }
    for j in 0..n {
        let h = 1e-6 * u_eq[j].abs().max(1.0);
        u[j] = u_eq[j] + h;
        acc(&q, &qd, &u, &mut ap)?;
        u[j] = u_eq[j] - h;
        acc(&q, &qd, &u, &mut am)?;
        u[j] = u_eq[j];
        for i in 0..n {
            b[(n + i, j)] = (ap[i] - am[i]) / (2.0 * h);
        }
    }
    Ok((a, b))
}

/// The controller linearised at the goal at the frozen time `t`: `(u_d, K)` with
/// `u ≈ u_d + K [q − q_d; q̇]` (central differences of [`Simulated::torque_frozen`], relative
/// steps `1e-6`).
pub fn controller_gain<C: Simulated + ?Sized>(
    c: &mut C,
    t: f64,
    q_goal: &[f64],
) -> (Vec<f64>, DMatrix<f64>) {
    let n = q_goal.len();
    let mut u0 = vec![0.0; n];
    let (mut q, mut qd) = (q_goal.to_vec(), vec![0.0; n]);
    c.torque_frozen(t, &q, &qd, &mut u0);
    let mut k = DMatrix::zeros(n, 2 * n);
    let (mut up, mut um) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..2 * n {
        let h = 1e-6 * if j < n { q_goal[j].abs().max(1.0) } else { 1.0 };
        let set = |s: f64, q: &mut [f64], qd: &mut [f64]| {
            if j < n {
                q[j] = q_goal[j] + s;
            } else {
                qd[j - n] = s;
            }
        };
        set(h, &mut q, &mut qd);
        c.torque_frozen(t, &q, &qd, &mut up);
        set(-h, &mut q, &mut qd);
        c.torque_frozen(t, &q, &qd, &mut um);
        set(0.0, &mut q, &mut qd);
        for i in 0..n {
            k[(i, j)] = (up[i] - um[i]) / (2.0 * h);
        }
    }
    (u0, k)
}

/// One point of the gain schedule in a sampled loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SampledPoint {
    /// The frozen time `t` (s).
    pub t: f64,
    /// Spectral radius of the sampled closed loop with the gains of time `t`.
    pub spectral_radius: f64,
}

/// What [`analyze_sampling`] found.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SampledAnalysis {
    /// Sample period `T` (s).
    pub period: f64,
    /// Delay (whole samples).
    pub delay: usize,
    /// The margin: `ε` is chosen for a spectral radius `≤ 1 − margin`.
    pub margin: f64,
    /// The switching time analysed, `t0 + τ − ε` (s).
    pub t_switch: f64,
    /// Spectral radius after switching (gains frozen at `t_switch`).
    pub spectral_radius_after_switch: f64,
    /// The largest spectral radius along the gain schedule from `t0` to `t_switch`.
    pub max_spectral_radius_before_switch: f64,
    /// Whether both are below 1: the loop is (locally) stable at this period.
    pub stable: bool,
    /// The smallest `ε` (s) for which the loop is stable along the whole schedule up to the switch
    /// and has a spectral radius `≤ 1 − margin` after it (the gains frozen at `t0 + τ − ε`; before
    /// the switch the slow modes of the ITC keep the radius near 1, so the margin applies to
    /// the frozen gains). `None` if no switching time achieves it (the period is too long).
    pub smallest_epsilon: Option<f64>,
    /// `κ̇` at `t0 + τ − smallest_epsilon`: the largest gain factor this period allows.
    pub largest_kappa_dot: Option<f64>,
    /// The stability limit: the `ε` (s) at which the frozen gains make the loop unstable
    /// (spectral radius 1); any smaller `ε` is unstable. `None` if the schedule stays stable up
    /// to `t0 + τ(1 − 1e-6)`, or is unstable from `t0`.
    pub unstable_below_epsilon: Option<f64>,
    /// The schedule: spectral radius at frozen times from `t0` towards `t0 + τ`.
    pub schedule: Vec<SampledPoint>,
}

/// Analyses a prescribed-time controller in a sampled loop of period `period` with `delay`
/// samples of delay (see the module's documentation).
///
/// `schedule` must follow the gain schedule up to close to `t0 + τ` (a PTC whose own switch is
/// later than any `ε` of interest, e.g. `ε = 1e-9 τ`); `kappa_dot(t)` gives `κ̇(t − t0)` for the
/// report; `epsilon` is the scenario's `ε`. `plant` is linearised at the goal under the
/// controller's torque there.
#[allow(clippy::too_many_arguments)]
pub fn analyze_sampling<P, C>(
    plant: &mut P,
    schedule: &mut C,
    kappa_dot: impl Fn(f64) -> f64,
    goal: &[f64],
    t0: f64,
    tau: f64,
    epsilon: f64,
    period: f64,
    delay: usize,
    margin: f64,
) -> Result<SampledAnalysis>
where
    P: EulerLagrange + ?Sized,
    C: Simulated + ?Sized,
{
    check_positive("sample_period", period)?;
    check_positive("tau", tau)?;
    if !(epsilon > 0.0 && epsilon < tau) {
        return Err(Error::param(
            "switching.epsilon",
            epsilon,
            format!("in (0, tau) = (0, {tau}): the analysis needs the time switch"),
        ));
    }
    if !(0.0..1.0).contains(&margin) {
        return Err(Error::param("margin", margin, "in [0, 1)"));
    }
    if delay > 100 {
        return Err(Error::param("delay", delay, "at most 100 samples"));
    }
    let (u_eq, _) = controller_gain(schedule, t0, goal);
    let (a, b) = linearize_plant(plant, goal, &u_eq)?;
    let (phi, gamma) = zoh_discretize(&a, &b, period);
    let mut rho_at = |t: f64| -> f64 {
        let (_, k) = controller_gain(schedule, t, goal);
        if k.iter().any(|x| !x.is_finite()) {
            return f64::INFINITY;
        }
        spectral_radius(&sampled_closed_loop(&phi, &gamma, &k, delay))
    };
    // frozen times from t0 to t0 + τ(1 − 1e-6), denser towards τ where the gains grow
    let points = 300;
    let mut sched = Vec::with_capacity(points + 1);
    for i in 0..=points {
        let r = 10f64.powf(-6.0 * i as f64 / points as f64);
        let t = t0 + tau * (1.0 - r);
        sched.push(SampledPoint {
            t,
            spectral_radius: rho_at(t),
        });
    }
    let t_switch = t0 + tau - epsilon;
    let after = rho_at(t_switch);
    let before = sched
        .iter()
        .filter(|p| p.t <= t_switch)
        .map(|p| p.spectral_radius)
        .fold(after, f64::max);
    // ε: the latest frozen time whose radius is within 1 − margin, with a stable schedule before
    let limit = 1.0 - margin;
    let unstable_from = sched
        .iter()
        .position(|p| p.spectral_radius >= 1.0 || p.spectral_radius.is_nan())
        .unwrap_or(sched.len());
    let unstable_below_epsilon = match unstable_from {
        0 => None,
        i if i == sched.len() => None,
        i => {
            let (mut lo, mut hi) = (sched[i - 1].t, sched[i].t);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if rho_at(mid) < 1.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Some(t0 + tau - hi)
        }
    };
    let smallest_epsilon = match sched[..unstable_from]
        .iter()
        .rposition(|p| p.spectral_radius <= limit)
    {
        None => None,
        Some(i) if i == points => Some(t0 + tau - sched[points].t),
        Some(i) => {
            let (mut lo, mut hi) = (sched[i].t, sched[i + 1].t);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if rho_at(mid) <= limit {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Some(t0 + tau - lo)
        }
    };
    Ok(SampledAnalysis {
        period,
        delay,
        margin,
        t_switch,
        spectral_radius_after_switch: after,
        max_spectral_radius_before_switch: before,
        stable: after < 1.0 && before < 1.0,
        smallest_epsilon,
        largest_kappa_dot: smallest_epsilon.map(|e| kappa_dot(tau - e)),
        unstable_below_epsilon,
        schedule: sched,
    })
}
