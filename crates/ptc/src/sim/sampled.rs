//! Sampled-data simulation: the controller reads the (measured) state every `T` seconds and its
//! torque is held until the next sample (zero-order hold), possibly some samples late, while the
//! plant is integrated in between to the simulation's tolerances.

use super::disturbance::Disturbance;
use super::failure::{Failure, StateComponent};
use super::integrate::{Dopri5, OdeSystem, Stepper};
use super::options::{CancelFlag, Integrator, SimOptions};
use super::solution::{Solution, Status, Trajectory};
use crate::control::Simulated;
use crate::error::{check_all_finite, check_finite, check_positive, Error, Result};
use crate::plant::{EulerLagrange, ForwardDynamics};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// How the controller obtains the joint velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VelocitySource {
    /// Measured (the true `q̇`, plus the velocity noise).
    Measured,
    /// Estimated from the measured positions by the backward difference
    /// `(q_m(t_j) − q_m(t_{j−1}))/(t_j − t_{j−1})`, then, if `filter` is set, a first-order low-pass
    /// filter with that time constant (s), discretised by backward Euler. The estimate is 0 at
    /// the first sample.
    BackwardDifference {
        /// Time constant of the low-pass filter (s), `> 0`; `None`: no filter.
        filter: Option<f64>,
    },
}

/// A sampled control loop: period, computational delay, sensors and timing.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampling {
    /// Sample period `T` (s), `> 0`.
    pub period: f64,
    /// Computational delay in whole samples: the torque computed at sample `j` is applied from
    /// sample `j + delay` on. Until the first result arrives the controller's first torque
    /// (computed at `t0`) is applied.
    pub delay: usize,
    /// Encoder resolution per joint (rad or m): the measured position is rounded to a multiple
    /// of it. Empty: no quantisation; one entry: the same for every joint.
    pub resolution: Vec<f64>,
    /// Where the velocities come from.
    pub velocity: VelocitySource,
    /// Standard deviation of the position measurement noise (rad or m), `≥ 0`.
    pub position_noise: f64,
    /// Standard deviation of the velocity measurement noise (rad/s), `≥ 0`
    /// ([`VelocitySource::Measured`] only).
    pub velocity_noise: f64,
    /// Timing jitter: sample `j` is taken at `t0 + jT + δ_j` with `δ_j` uniform in
    /// `[−jitter, jitter]` (s), `0 ≤ jitter < T/2`.
    pub jitter: f64,
    /// Seed of the noise and the jitter.
    pub seed: u64,
}

impl Sampling {
    /// A loop at period `period` with exact sensors and timing, no delay.
    #[must_use]
    pub fn ideal(period: f64) -> Self {
        Self {
            period,
            delay: 0,
            resolution: Vec::new(),
            velocity: VelocitySource::Measured,
            position_noise: 0.0,
            velocity_noise: 0.0,
            jitter: 0.0,
            seed: 0,
        }
    }

    /// Checks that a run from `t0` to `t_end` has at most 1e9 samples (field `sampling.period`).
    pub fn check_span(&self, t0: f64, t_end: f64) -> Result<()> {
        if (t_end - t0) / self.period > 1e9 {
            return Err(Error::param(
                "sampling.period",
                self.period,
                format!("at least (t_end − t0)/1e9 = {:e} s", (t_end - t0) / 1e9),
            ));
        }
        Ok(())
    }

    /// Validates the parameters for `n` joints; errors name the field (`sampling.period`, ...).
    pub fn validate(&self, n: usize) -> Result<()> {
        check_positive("sampling.period", self.period)?;
        if self.delay > 1000 {
            return Err(Error::param(
                "sampling.delay",
                self.delay,
                "at most 1000 samples",
            ));
        }
        if !(self.resolution.is_empty() || self.resolution.len() == 1 || self.resolution.len() == n)
        {
            return Err(Error::dim(
                "sampling.resolution (none, one, or one per joint)",
                n,
                self.resolution.len(),
            ));
        }
        for (i, r) in self.resolution.iter().enumerate() {
            if !(r.is_finite() && *r >= 0.0) {
                return Err(Error::param(
                    format!("sampling.resolution[{i}]"),
                    r,
                    "a finite number >= 0",
                ));
            }
        }
        if let VelocitySource::BackwardDifference { filter: Some(tf) } = self.velocity {
            check_positive("sampling.filter", tf)?;
        }
        for (f, x) in [
            ("sampling.position_noise", self.position_noise),
            ("sampling.velocity_noise", self.velocity_noise),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(Error::param(f, x, "a finite number >= 0"));
            }
        }
        check_finite("sampling.jitter", self.jitter)?;
        if !(self.jitter >= 0.0 && self.jitter < 0.5 * self.period) {
            return Err(Error::param(
                "sampling.jitter",
                self.jitter,
                format!("in [0, period/2) = [0, {})", 0.5 * self.period),
            ));
        }
        Ok(())
    }
}

/// The plant under a held torque: `y = [q; q̇]`, `ẏ = [q̇; M⁻¹(u + d − C q̇ − g)]`, `u` constant.
struct HeldTorque<'a, Pl: ?Sized, D: ?Sized> {
    plant: &'a mut Pl,
    disturbance: &'a D,
    fd: ForwardDynamics,
    u: Vec<f64>,
    d: Vec<f64>,
    tau: Vec<f64>,
    singular: bool,
    /// The plant's constants if it is a built-in two-link model (evaluated in one pass).
    two_link: Option<crate::plant::TwoLinkConstants>,
}

impl<Pl: EulerLagrange + ?Sized, D: Disturbance + ?Sized> OdeSystem for HeldTorque<'_, Pl, D> {
    fn dim(&self) -> usize {
        2 * self.u.len()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.u.len();
        let (q, qd) = y.split_at(n);
        self.disturbance.eval(t, &mut self.d);
        for i in 0..n {
            self.tau[i] = self.u[i] + self.d[i];
        }
        dy[..n].copy_from_slice(qd);
        if let (Some(p), [q1, q2], [v1, v2], [t1, t2], [a1, a2]) =
            (&self.two_link, q, qd, &self.tau[..], &mut dy[n..])
        {
            let trig = crate::plant::TwoLinkTrig::new(*q1, *q2);
            [*a1, *a2] = p
                .acceleration(&trig, &[*v1, *v2], &[*t1, *t2])
                .unwrap_or_else(|| {
                    self.singular = true;
                    [f64::NAN; 2]
                });
            return;
        }
        if !self
            .fd
            .acceleration(self.plant, q, qd, &self.tau, &mut dy[n..])
        {
            self.singular = true;
            dy[n..].fill(f64::NAN);
        }
    }
}

/// The sensors and the clock of a sampled loop.
struct Sensors<'a> {
    s: &'a Sampling,
    rng: ChaCha8Rng,
    q_prev: Vec<f64>,
    t_prev: f64,
    v_filt: Vec<f64>,
    first: bool,
}

impl Sensors<'_> {
    /// The measured `(q, q̇)` of the true state `y` at the sample instant `t`.
    fn measure(&mut self, t: f64, y: &[f64], qm: &mut [f64], vm: &mut [f64]) {
        let n = qm.len();
        for i in 0..n {
            let mut q = y[i];
            if self.s.position_noise > 0.0 {
                let z: f64 = self.rng.sample(StandardNormal);
                q += self.s.position_noise * z;
            }
            let r = match self.s.resolution.len() {
                0 => 0.0,
                1 => self.s.resolution[0],
                _ => self.s.resolution[i],
            };
            qm[i] = if r > 0.0 { (q / r).round() * r } else { q };
        }
        match self.s.velocity {
            VelocitySource::Measured => {
                for i in 0..n {
                    let mut v = y[n + i];
                    if self.s.velocity_noise > 0.0 {
                        let z: f64 = self.rng.sample(StandardNormal);
                        v += self.s.velocity_noise * z;
                    }
                    vm[i] = v;
                }
            }
            VelocitySource::BackwardDifference { filter } => {
                for i in 0..n {
                    let raw = if self.first {
                        0.0
                    } else {
                        (qm[i] - self.q_prev[i]) / (t - self.t_prev)
                    };
                    vm[i] = match filter {
                        Some(tf) if !self.first => {
                            let h = t - self.t_prev;
                            self.v_filt[i] += h / (tf + h) * (raw - self.v_filt[i]);
                            self.v_filt[i]
                        }
                        _ => {
                            self.v_filt[i] = raw;
                            raw
                        }
                    };
                }
            }
        }
        self.q_prev.copy_from_slice(qm);
        self.t_prev = t;
        self.first = false;
    }

    /// The instant of sample `j ≥ 1`.
    fn instant(&mut self, t0: f64, j: u64) -> f64 {
        let nominal = t0 + j as f64 * self.s.period;
        if self.s.jitter > 0.0 {
            nominal + self.rng.gen_range(-self.s.jitter..=self.s.jitter)
        } else {
            nominal
        }
    }
}

/// Simulates the closed loop with the controller in a sampled loop (see [`Sampling`]): at each
/// sample instant `t_j` the controller's real-time face ([`crate::control::Controller::torque`],
/// which latches switching) is evaluated on the measured state, and its torque is applied, `delay`
/// samples later, until the next sample. The plant is integrated between samples by
/// Dormand–Prince 5(4) to `opts.tol` (the plant alone is not stiff: the stiffness of the
/// continuous closed loop after switching is what the sampling now decides), with the
/// disturbance's kinks as step boundaries.
///
/// The trajectory holds the true state, the applied torque and the disturbance on the output
/// grid. A loop that diverges stops as a failed run ([`Failure::MaxState`], ...) with the
/// trajectory up to then. The budgets of `opts` apply: `max_steps` counts the integration steps
/// beyond one per sample, `max_wall_seconds` the wall-clock time. Returns `Err` only for invalid
/// arguments.
pub fn simulate_sampled<Pl, C, D>(
    plant: &mut Pl,
    controller: &mut C,
    disturbance: &D,
    q0: &[f64],
    qd0: &[f64],
    opts: &SimOptions,
    sampling: &Sampling,
) -> Result<Solution>
where
    Pl: EulerLagrange + ?Sized,
    C: Simulated + ?Sized,
    D: Disturbance + ?Sized,
{
    opts.validate()?;
    let n = plant.dof();
    if q0.len() != n {
        return Err(Error::dim("q0", n, q0.len()));
    }
    if qd0.len() != n {
        return Err(Error::dim("dq0", n, qd0.len()));
    }
    check_all_finite("q0", q0)?;
    check_all_finite("dq0", qd0)?;
    if controller.dof() != n {
        return Err(Error::dim(
            "controller (degrees of freedom)",
            n,
            controller.dof(),
        ));
    }
    if disturbance.dof() != n {
        return Err(Error::dim("disturbance (joints)", n, disturbance.dof()));
    }
    sampling.validate(n)?;
    sampling.check_span(opts.t0, opts.t_end)?;
    controller.reset();
    let started = std::time::Instant::now();
    let dim = 2 * n;
    let mut stepper = Dopri5::new(dim, opts.tol)?;
    if let Some(h) = opts.max_step {
        stepper = stepper.with_max_step(h);
    }
    let two_link = plant.two_link_constants();
    let mut sys = HeldTorque {
        plant,
        disturbance,
        fd: ForwardDynamics::new(n),
        u: vec![0.0; n],
        d: vec![0.0; n],
        tau: vec![0.0; n],
        singular: false,
        two_link,
    };
    let mut sensors = Sensors {
        s: sampling,
        rng: ChaCha8Rng::seed_from_u64(sampling.seed),
        q_prev: vec![0.0; n],
        t_prev: opts.t0,
        v_filt: vec![0.0; n],
        first: true,
    };
    let grid = opts.output_grid(&[]);
    let mut traj = Trajectory::new(n);
    traj.reserve(grid.len());
    let mut max_u = vec![0.0f64; n];
    let (mut qm, mut vm, mut ucmd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // torques computed and not yet applied (delay)
    let mut queue: std::collections::VecDeque<Vec<f64>> = std::collections::VecDeque::new();
    let mut y = [q0, qd0].concat();
    let mut ybuf = vec![0.0; dim];
    let mut dbuf = vec![0.0; n];
    let mut next_out = 0usize;
    let mut status = Status::Completed;
    let mut t = opts.t0;
    let mut j: u64 = 0;
    'samples: while t < opts.t_end - super::stop_tolerance(opts.t_end) || j == 0 {
        // the sample: measure, compute, apply (after the delay)
        sensors.measure(t, &y, &mut qm, &mut vm);
        controller.torque(t, &qm, &vm, &mut ucmd);
        if let Some(bad) = ucmd.iter().position(|v| !v.is_finite()) {
            status = Status::Failed(Failure::NonFiniteTorque { t, joint: bad });
            record_until(
                &mut traj,
                &grid,
                &mut next_out,
                t,
                &y,
                &sys.u,
                disturbance,
                &mut max_u,
                &mut dbuf,
            );
            break;
        }
        if j == 0 {
            sys.u.copy_from_slice(&ucmd);
        }
        queue.push_back(ucmd.clone());
        if queue.len() > sampling.delay {
            if let Some(u) = queue.pop_front() {
                sys.u.copy_from_slice(&u);
            }
        }
        for (m, u) in max_u.iter_mut().zip(&sys.u) {
            *m = m.max(u.abs());
        }
        j += 1;
        let t_next = sensors.instant(opts.t0, j).min(opts.t_end);
        // outputs at the sample instant itself use the torque now applied
        record_until(
            &mut traj,
            &grid,
            &mut next_out,
            t,
            &y,
            &sys.u,
            disturbance,
            &mut max_u,
            &mut dbuf,
        );
        stepper.reset(&mut sys, t, &y);
        while stepper.t() < t_next {
            let tc = stepper.t();
            let tol = super::stop_tolerance(tc);
            let mut stop = t_next;
            let mut next = disturbance.next_kink(tc);
            while let Some(kt) = next {
                if kt > tc + tol {
                    break;
                }
                next = disturbance.next_kink(kt);
            }
            if let Some(kt) = next.filter(|&kt| kt < stop - super::stop_tolerance(stop)) {
                stop = kt;
            }
            if let Err(e) = stepper.step(&mut sys, stop) {
                status = Status::Failed(Failure::from(e));
                break 'samples;
            }
            let t_new = stepper.t();
            // the budgets: steps beyond one per sample, and the wall clock
            if stepper.stats().steps > opts.max_steps.saturating_add(j) {
                status = Status::Failed(Failure::StepBudget {
                    t: t_new,
                    steps: opts.max_steps,
                });
                break 'samples;
            }
            if let Some(w) = opts.max_wall_seconds {
                if started.elapsed().as_secs_f64() > w {
                    status = Status::Failed(Failure::WallBudget {
                        t: t_new,
                        seconds: w,
                    });
                    break 'samples;
                }
            }
            if opts.cancel.as_ref().is_some_and(CancelFlag::is_cancelled) {
                status = Status::Failed(Failure::Cancelled { t: t_new });
                break 'samples;
            }
            while next_out < grid.len() && grid[next_out] <= t_new && grid[next_out] < t_next {
                let tg = grid[next_out];
                stepper.interpolate(tg, &mut ybuf);
                push(&mut traj, tg, &ybuf, &sys.u, disturbance, &mut dbuf);
                next_out += 1;
            }
            let yn = stepper.y();
            if let Some(bad) = yn
                .iter()
                .position(|v| !v.is_finite() || v.abs() > opts.max_state)
            {
                let component = StateComponent::of_index(bad, n);
                let value = yn[bad];
                status = Status::Failed(if value.is_finite() {
                    Failure::MaxState {
                        t: t_new,
                        component,
                        value,
                        max_state: opts.max_state,
                    }
                } else {
                    Failure::NonFiniteState {
                        t: t_new,
                        component,
                        value,
                        max_state: opts.max_state,
                    }
                });
                break 'samples;
            }
            if sys.singular {
                status = Status::Failed(Failure::SingularMass { t: t_new });
                break 'samples;
            }
            if t_new >= t_next - super::stop_tolerance(t_next) {
                break;
            }
        }
        y.copy_from_slice(stepper.y());
        t = t_next;
    }
    if status == Status::Completed {
        // the end of the run
        record_until(
            &mut traj,
            &grid,
            &mut next_out,
            f64::INFINITY,
            &y,
            &sys.u,
            disturbance,
            &mut max_u,
            &mut dbuf,
        );
    }
    let t_last = traj.t.last().copied().unwrap_or(opts.t0);
    Ok(Solution {
        trajectory: traj,
        // one stepper throughout: its statistics are cumulative
        stats: stepper.stats(),
        t_switch: controller.switch_time(t_last),
        status,
        max_abs_torque: max_u,
        steps: None,
        integrators: vec![(opts.t0, Integrator::Dopri5)],
    })
}

/// Records a sample; `d` is a scratch buffer for the disturbance.
fn push<D: Disturbance + ?Sized>(
    traj: &mut Trajectory,
    t: f64,
    y: &[f64],
    u: &[f64],
    dist: &D,
    d: &mut [f64],
) {
    dist.eval(t, d);
    traj.push(t, y, u, d);
}

/// Records the output instants up to `t` (inclusive, within round-off) at the state `y`.
#[allow(clippy::too_many_arguments)]
fn record_until<D: Disturbance + ?Sized>(
    traj: &mut Trajectory,
    grid: &[f64],
    next_out: &mut usize,
    t: f64,
    y: &[f64],
    u: &[f64],
    dist: &D,
    max_u: &mut [f64],
    d: &mut [f64],
) {
    while *next_out < grid.len() && grid[*next_out] <= t + super::stop_tolerance(grid[*next_out]) {
        push(traj, grid[*next_out], y, u, dist, d);
        *next_out += 1;
    }
    for (m, u) in max_u.iter_mut().zip(u) {
        *m = m.max(u.abs());
    }
}

#[cfg(test)]
mod tests {
    use super::HeldTorque;
    use crate::plant::{EulerLagrange, ForwardDynamics, TwoLinkPaper, TwoLinkPlanar};
    use crate::sim::disturbance::{integrated_noise, NoiseModel};
    use crate::sim::integrate::OdeSystem;

    /// The held-torque plant of a two-link model evaluated from its constants is bit-identical
    /// to the model's own `M`, `C q̇ + g` and the workspace's solve.
    #[test]
    fn two_link_held_torque_equals_the_model_path() {
        let d =
            integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 10.0, 3).unwrap();
        fn check<P: EulerLagrange>(mut plant: P, d: &dyn crate::sim::disturbance::Disturbance) {
            let two_link = plant.two_link_constants();
            assert!(two_link.is_some());
            let mut sys = HeldTorque {
                plant: &mut plant,
                disturbance: d,
                fd: ForwardDynamics::new(2),
                u: vec![0.3, -0.2],
                d: vec![0.0; 2],
                tau: vec![0.0; 2],
                singular: false,
                two_link,
            };
            let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
            for k in 0..500 {
                let x = k as f64 * 0.37;
                let t = 0.0191 * k as f64;
                let y = [
                    1.2 * x.sin(),
                    0.8 * (1.3 * x).cos(),
                    0.3 * x.cos(),
                    -2.0 * x.sin(),
                ];
                sys.u = vec![0.3 * x.cos(), -0.2 + 0.01 * x];
                sys.two_link = two_link;
                sys.rhs(t, &y, &mut a);
                sys.two_link = None;
                sys.rhs(t, &y, &mut b);
                assert_eq!(
                    a.map(f64::to_bits),
                    b.map(f64::to_bits),
                    "t = {t}, y = {y:?}"
                );
                assert!(a.iter().all(|v| v.is_finite()));
            }
            assert!(!sys.singular);
        }
        check(TwoLinkPaper::default(), &d);
        check(TwoLinkPlanar::paper(), &d);
    }
}
