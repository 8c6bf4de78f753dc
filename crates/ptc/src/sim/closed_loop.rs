//! The closed-loop problem `M(q)q̈ + C(q̇,q)q̇ + g(q) = h(q̇, q, t) + d(t)` and its solution.

use super::disturbance::Disturbance;
use super::integrate::{
    hermite, Dopri5, Exprb32, OdeSystem, Rk4, Rodas4, SolverStats, Stepper, Tolerances,
};
use crate::control::Controller;
use crate::error::{check_all_finite, check_finite, check_positive, Error, Result};
use crate::plant::{EulerLagrange, ForwardDynamics};

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4) throughout.
    Dopri5,
    /// Adaptive Rosenbrock (Rodas4, L-stable) throughout.
    Rodas4,
    /// Adaptive exponential Rosenbrock method `exprb32` (order 3, Jacobian reused) throughout.
    Exprb32,
    /// Fixed-step classical RK4 with step `h` (s): how a sampled real-time loop sees the plant.
    Rk4 {
        /// Step size (s).
        h: f64,
    },
    /// Dormand–Prince 5(4) while the PTC's gains are moving, then the exponential Rosenbrock
    /// method `exprb32` once they are frozen: after switching the closed loop is stiff (eigenvalues
    /// near −2000 1/s in the paper's example) but its Jacobian hardly changes, and a disturbance
    /// kink every 10 ms restarts the stiff transient, which `exprb32` integrates exactly in one
    /// step where Dormand–Prince or Rodas4 need eight to ten. The default.
    Auto,
}

/// Options of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Initial time `t0` (s).
    pub t0: f64,
    /// Final time (s), `> t0`.
    pub t_end: f64,
    /// Integration method.
    pub method: Method,
    /// Tolerances of the adaptive methods.
    pub tol: Tolerances,
    /// Spacing of the output grid (s), `> 0`; the output holds `t0, t0 + dt, ...` and `t_end`.
    pub output_dt: f64,
    /// Largest step of the adaptive methods (s), if any.
    pub max_step: Option<f64>,
    /// The run stops with an error when any state component exceeds this in magnitude.
    pub max_state: f64,
    /// Keep every accepted step (for [`Solution::state_at`], dense output over the whole run).
    pub keep_steps: bool,
    /// Extra output instants, merged into the grid (e.g. `t0 + τ − ε`, `t0 + τ`).
    pub extra_outputs: Vec<f64>,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            t0: 0.0,
            t_end: 50.0,
            method: Method::Auto,
            tol: Tolerances::default(),
            output_dt: 0.01,
            max_step: None,
            max_state: 1e8,
            keep_steps: false,
            extra_outputs: Vec::new(),
        }
    }
}

impl SimOptions {
    /// Validates the options; errors name the field.
    pub fn validate(&self) -> Result<()> {
        check_finite("t0", self.t0)?;
        check_finite("t_end", self.t_end)?;
        if self.t_end <= self.t0 {
            return Err(Error::param(
                "t_end",
                self.t_end,
                format!("> t0 = {}", self.t0),
            ));
        }
        check_positive("tolerances.rtol", self.tol.rtol)?;
        check_positive("tolerances.atol", self.tol.atol)?;
        check_positive("output_dt", self.output_dt)?;
        if (self.t_end - self.t0) / self.output_dt > 1e8 {
            return Err(Error::param(
                "output_dt",
                self.output_dt,
                "at least (t_end − t0)/1e8",
            ));
        }
        if let Some(h) = self.max_step {
            check_positive("max_step", h)?;
        }
        if let Method::Rk4 { h } = self.method {
            check_positive("integrator.h", h)?;
        }
        check_positive("max_state", self.max_state)?;
        check_all_finite("extra_outputs", &self.extra_outputs)?;
        Ok(())
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached `t_end`.
    Completed,
    /// Stopped early; the trajectory up to `t` is kept.
    Failed {
        /// When (s).
        t: f64,
        /// Why.
        reason: String,
    },
}

/// A sampled trajectory: time, state, control and disturbance, row-major with `n` values per row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Degrees of freedom.
    pub n: usize,
    /// Times (s).
    pub t: Vec<f64>,
    /// Positions (rad), `n` per sample.
    pub q: Vec<f64>,
    /// Velocities (rad/s), `n` per sample.
    pub qd: Vec<f64>,
    /// Control torques (N·m), `n` per sample.
    pub u: Vec<f64>,
    /// Disturbance torques (N·m), `n` per sample.
    pub d: Vec<f64>,
}

impl Trajectory {
    fn new(n: usize) -> Self {
        Self {
            n,
            ..Default::default()
        }
    }
    fn reserve(&mut self, samples: usize) {
        self.t.reserve(samples);
        for v in [&mut self.q, &mut self.qd, &mut self.u, &mut self.d] {
            v.reserve(samples * self.n);
        }
    }
    fn push(&mut self, t: f64, y: &[f64], u: &[f64], d: &[f64]) {
        self.t.push(t);
        self.q.extend_from_slice(&y[..self.n]);
        self.qd.extend_from_slice(&y[self.n..]);
        self.u.extend_from_slice(u);
        self.d.extend_from_slice(d);
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Positions of sample `k`.
    pub fn q_at(&self, k: usize) -> &[f64] {
        &self.q[k * self.n..(k + 1) * self.n]
    }
    /// Velocities of sample `k`.
    pub fn qd_at(&self, k: usize) -> &[f64] {
        &self.qd[k * self.n..(k + 1) * self.n]
    }
    /// Torques of sample `k`.
    pub fn u_at(&self, k: usize) -> &[f64] {
        &self.u[k * self.n..(k + 1) * self.n]
    }
    /// Disturbances of sample `k`.
    pub fn d_at(&self, k: usize) -> &[f64] {
        &self.d[k * self.n..(k + 1) * self.n]
    }
}

/// Accepted steps `(t, y, ẏ)` for dense output over the whole run (cubic Hermite between steps).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepHistory {
    dim: usize,
    t: Vec<f64>,
    y: Vec<f64>,
    dy: Vec<f64>,
}

impl StepHistory {
    /// State at `t` by cubic Hermite interpolation between accepted steps (clamped to the range).
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        let m = self.t.len();
        let d = self.dim;
        if m == 0 {
            out.fill(f64::NAN);
            return;
        }
        if t <= self.t[0] || m == 1 {
            out.copy_from_slice(&self.y[..d]);
            return;
        }
        if t >= self.t[m - 1] {
            out.copy_from_slice(&self.y[(m - 1) * d..]);
            return;
        }
        let k = self.t.partition_point(|&x| x <= t) - 1;
        let (y0, y1) = (
            &self.y[k * d..(k + 1) * d],
            &self.y[(k + 1) * d..(k + 2) * d],
        );
        let (f0, f1) = (
            &self.dy[k * d..(k + 1) * d],
            &self.dy[(k + 1) * d..(k + 2) * d],
        );
        hermite(self.t[k], self.t[k + 1], y0, f0, y1, f1, t, out);
    }
    /// Times of the accepted steps.
    pub fn times(&self) -> &[f64] {
        &self.t
    }
}

/// The result of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The trajectory on the output grid (up to the failure, if any).
    pub trajectory: Trajectory,
    /// Solver statistics (summed over restarts and methods).
    pub stats: SolverStats,
    /// The latched switching time, if the PTC switched.
    pub t_switch: Option<f64>,
    /// How the run ended.
    pub status: Status,
    /// Largest `|u_i|` seen at accepted steps and output points, per joint (N·m).
    pub max_abs_torque: Vec<f64>,
    /// Accepted steps, if [`SimOptions::keep_steps`].
    pub steps: Option<StepHistory>,
    /// The integrators used, as `(from time (s), name)` in order: one entry for a fixed method;
    /// for [`Method::Auto`] also each change after switching (`"dopri5"`, `"exprb32"`,
    /// `"rodas4"`).
    pub integrators: Vec<(f64, &'static str)>,
}

impl Solution {
    /// `Ok(self)` if the run completed, else the error (the trajectory is lost in this form; use the
    /// fields directly to keep it).
    pub fn into_result(self) -> Result<Self> {
        match &self.status {
            Status::Completed => Ok(self),
            Status::Failed { t, reason } => Err(Error::Simulation {
                t: *t,
                reason: reason.clone(),
            }),
        }
    }

    /// State `[q; q̇]` at any `t` in the run, from the accepted steps (needs
    /// [`SimOptions::keep_steps`]); `None` otherwise.
    pub fn state_at(&self, t: f64, out: &mut [f64]) -> Option<()> {
        self.steps.as_ref().map(|h| h.state_at(t, out))
    }
}

/// The closed loop as an ODE `y = [q; q̇]`, `ẏ = [q̇; M⁻¹(h + d − C q̇ − g)]`.
pub struct ClosedLoop<'a, Pl: ?Sized, C: ?Sized, D: ?Sized> {
    plant: &'a mut Pl,
    controller: &'a mut C,
    disturbance: &'a D,
    fd: ForwardDynamics,
    u: Vec<f64>,
    d: Vec<f64>,
    /// `ḋ` (for `∂F/∂t`).
    d_rate: Vec<f64>,
    tau: Vec<f64>,
    singular: bool,
    /// `(t, y)` of the last evaluation of `u` and `d`, to reuse them at the same point.
    last_t: f64,
    last_y: Vec<f64>,
}

impl<'a, Pl: EulerLagrange + ?Sized, C: Controller + ?Sized, D: Disturbance + ?Sized>
    ClosedLoop<'a, Pl, C, D>
{
    /// Wraps a true plant, a controller and a disturbance; all must have the same dimension.
    pub fn new(plant: &'a mut Pl, controller: &'a mut C, disturbance: &'a D) -> Result<Self> {
        let n = plant.dof();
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
        Ok(Self {
            plant,
            controller,
            disturbance,
            fd: ForwardDynamics::new(n),
            u: vec![0.0; n],
            d: vec![0.0; n],
            d_rate: vec![0.0; n],
            tau: vec![0.0; n],
            singular: false,
            last_t: f64::NAN,
            last_y: vec![f64::NAN; 2 * n],
        })
    }

    fn n(&self) -> usize {
        self.u.len()
    }

    /// Evaluates `u` and `d` at `(t, y)` into the internal buffers and returns them.
    pub fn inputs(&mut self, t: f64, y: &[f64]) -> (&[f64], &[f64]) {
        if t.to_bits() != self.last_t.to_bits() || y != &self.last_y[..] {
            let n = self.n();
            self.controller
                .torque_frozen(t, &y[..n], &y[n..], &mut self.u);
            self.disturbance.eval(t, &mut self.d);
            self.last_t = t;
            self.last_y.copy_from_slice(y);
        }
        (&self.u, &self.d)
    }

    /// Forgets the last evaluation (the controller's state changed, e.g. a latched switch).
    fn invalidate(&mut self) {
        self.last_t = f64::NAN;
    }
}

impl<Pl: EulerLagrange + ?Sized, C: Controller + ?Sized, D: Disturbance + ?Sized> OdeSystem
    for ClosedLoop<'_, Pl, C, D>
{
    fn dim(&self) -> usize {
        2 * self.n()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.n();
        let (q, qd) = y.split_at(n);
        self.controller.torque_frozen(t, q, qd, &mut self.u);
        self.disturbance.eval(t, &mut self.d);
        self.last_t = t;
        self.last_y.copy_from_slice(y);
        for i in 0..n {
            self.tau[i] = self.u[i] + self.d[i];
        }
        dy[..n].copy_from_slice(qd);
        if !self
            .fd
            .acceleration(self.plant, q, qd, &self.tau, &mut dy[n..])
        {
            self.singular = true;
            dy[n..].fill(f64::NAN);
        }
    }
    /// `∂F/∂t = [0; M(q)⁻¹·ḋ(t)]` where the controller is time-invariant
    /// ([`Controller::time_invariant_at`]) and the disturbance gives its rate; else `false`.
    fn time_derivative(&mut self, t: f64, y: &[f64], dfdt: &mut [f64]) -> bool {
        let n = self.n();
        if !self.controller.time_invariant_at(t) || !self.disturbance.rate(t, &mut self.d_rate) {
            return false;
        }
        dfdt[..n].fill(0.0);
        if !self
            .fd
            .solve_mass(self.plant, &y[..n], &self.d_rate, &mut dfdt[n..])
        {
            self.singular = true;
            dfdt[n..].fill(f64::NAN);
        }
        true
    }
}

/// The stepper of `method`; for [`Method::Auto`], `kind` is the selector's choice.
fn make_stepper(
    method: Method,
    kind: Kind,
    dim: usize,
    opts: &SimOptions,
) -> Result<Box<dyn Stepper>> {
    let h_max = opts.max_step.unwrap_or(f64::INFINITY);
    let kind = match method {
        Method::Rk4 { h } => return Ok(Box::new(Rk4::new(dim, h)?)),
        Method::Rodas4 => Kind::Rodas4,
        Method::Exprb32 => Kind::Exprb32,
        Method::Dopri5 => Kind::Dopri5,
        Method::Auto => kind,
    };
    Ok(match kind {
        Kind::Dopri5 => Box::new(Dopri5::new(dim, opts.tol)?.with_max_step(h_max)),
        Kind::Rodas4 => Box::new(Rodas4::new(dim, opts.tol)?.with_max_step(h_max)),
        Kind::Exprb32 => Box::new(Exprb32::new(dim, opts.tol)?.with_max_step(h_max)),
    })
}

/// Simulates the closed loop of a true plant, a controller and a disturbance from `[q0; q̇0]`.
///
/// Every kink of the controller (switching time) and of the disturbance (sample instants) is a step
/// boundary; a state-switching event is located on the dense output to 1e-12 s and latched, and the
/// integration restarts there. A failure (non-finite state or torque, step-size collapse, state beyond
/// `max_state`, singular inertia) stops the run: the result's [`Solution::status`] says when and why and
/// the trajectory up to then is kept.
///
/// Returns `Err` only for invalid arguments.
pub fn simulate<Pl, C, D>(
    plant: &mut Pl,
    controller: &mut C,
    disturbance: &D,
    q0: &[f64],
    qd0: &[f64],
    opts: &SimOptions,
) -> Result<Solution>
where
    Pl: EulerLagrange + ?Sized,
    C: Controller + ?Sized,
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
    controller.reset();
    let mut sys = ClosedLoop::new(plant, controller, disturbance)?;
    let dim = 2 * n;
    let mut y0 = Vec::with_capacity(dim);
    y0.extend_from_slice(q0);
    y0.extend_from_slice(qd0);

    let mut sel: Option<Selector> = None;
    let mut stepper = make_stepper(opts.method, Kind::Dopri5, dim, opts)?;
    let mut integrators = vec![(opts.t0, stepper_name(opts.method, Kind::Dopri5))];
    let mut stats = SolverStats::default();
    stepper.reset(&mut sys, opts.t0, &y0);

    let mut traj = Trajectory::new(n);
    let mut max_u = vec![0.0f64; n];
    let mut history = opts.keep_steps.then(|| StepHistory {
        dim,
        ..Default::default()
    });
    let mut ybuf = vec![0.0; dim];
    let mut dybuf = vec![0.0; dim];

    let grid = output_grid(opts);
    let mut next_out = 0usize;
    traj.reserve(grid.len());

    let record = |sys: &mut ClosedLoop<Pl, C, D>,
                  t: f64,
                  y: &[f64],
                  traj: &mut Trajectory,
                  max_u: &mut [f64]| {
        let (u, d) = sys.inputs(t, y);
        for (m, u) in max_u.iter_mut().zip(u) {
            *m = m.max(u.abs());
        }
        traj.push(t, y, u, d);
    };

    // initial output and history
    if let Some(h) = history.as_mut() {
        sys.rhs(opts.t0, &y0, &mut dybuf);
        h.t.push(opts.t0);
        h.y.extend_from_slice(&y0);
        h.dy.extend_from_slice(&dybuf);
    }
    record(&mut sys, opts.t0, &y0, &mut traj, &mut max_u);
    next_out += 1;

    let mut status = Status::Completed;
    let mut kinks = [0.0; 2];
    'outer: while stepper.t() < opts.t_end {
        let t = stepper.t();
        // The next stop: the end, the controller's kinks, the disturbance's next sample instant.
        // Stops within `tol` of `t` count as reached, so that two instants one rounding error apart
        // (a switching time and a sample instant, say) do not force a step of 1e-16 s.
        let tol = super::stop_tolerance(t);
        let mut stop = opts.t_end;
        let mut consider = |x: f64| {
            if x > t + tol && x < stop {
                stop = x;
            }
        };
        if let Some(sel) = &sel {
            consider(sel.window_end);
        }
        let k = sys.controller.kinks(&mut kinks);
        for &kt in &kinks[..k] {
            consider(kt);
        }
        let mut next = sys.disturbance.next_kink(t);
        while let Some(kt) = next {
            if kt > t + tol {
                break;
            }
            next = sys.disturbance.next_kink(kt);
        }
        if let Some(kt) = next {
            consider(kt);
        }
        // Output instants as stops (for steppers whose interpolant is weak), unless one is within
        // round-off of a kink, which then stays the stop.
        if stepper.prefers_output_stops() {
            if let Some(&tg) = grid[next_out.min(grid.len())..]
                .iter()
                .find(|&&x| x > t + tol)
            {
                if tg < stop - super::stop_tolerance(stop) {
                    stop = tg;
                }
            }
        }
        if stop - t <= tol {
            // t_end itself is within round-off: done
            break;
        }
        let event_before = sys
            .controller
            .switching_event(t, &stepper.y()[..n], &stepper.y()[n..]);
        if let Err(e) = stepper.step(&mut sys, stop) {
            status = Status::Failed {
                t: stepper.t(),
                reason: e.to_string(),
            };
            break;
        }
        let (t_prev, mut t_new) = (stepper.t_prev(), stepper.t());
        if let Some(sel) = sel.as_mut() {
            if t_new == stop {
                sel.stopped += 1;
            }
        }
        // state-switching event
        let mut event_time = None;
        if let Some(g0) = event_before {
            let y = stepper.y();
            if let Some(g1) = sys.controller.switching_event(t_new, &y[..n], &y[n..]) {
                if g0 >= 0.0 && g1 < 0.0 {
                    let te = locate_event(
                        stepper.as_ref(),
                        &*sys.controller,
                        t_prev,
                        t_new,
                        n,
                        &mut ybuf,
                    );
                    event_time = Some(te);
                    t_new = te;
                }
            }
        }
        // outputs inside (t_prev, t_new]
        while next_out < grid.len() && grid[next_out] <= t_new {
            let tg = grid[next_out];
            stepper.interpolate(tg, &mut ybuf);
            record(&mut sys, tg, &ybuf, &mut traj, &mut max_u);
            next_out += 1;
        }
        // the state at the end of the (possibly truncated) step
        if event_time.is_some() {
            stepper.interpolate(t_new, &mut ybuf);
        } else {
            ybuf.copy_from_slice(stepper.y());
        }
        if let Some(bad) = ybuf
            .iter()
            .position(|v| !v.is_finite() || v.abs() > opts.max_state)
        {
            let what = if bad < n {
                format!("q{}", bad + 1)
            } else {
                format!("dq{}", bad - n + 1)
            };
            status = Status::Failed {
                t: t_new,
                reason: format!(
                    "state {what} = {:e} is non-finite or beyond max_state = {:e}",
                    ybuf[bad], opts.max_state
                ),
            };
            break 'outer;
        }
        if sys.singular {
            status = Status::Failed {
                t: t_new,
                reason: "the plant's inertia matrix M(q) is not positive definite".into(),
            };
            break 'outer;
        }
        {
            let (u, _) = sys.inputs(t_new, &ybuf);
            if let Some(bad) = u.iter().position(|v| !v.is_finite()) {
                status = Status::Failed {
                    t: t_new,
                    reason: format!("torque u{} is non-finite", bad + 1),
                };
                break 'outer;
            }
            for (m, u) in max_u.iter_mut().zip(u) {
                *m = m.max(u.abs());
            }
        }
        if let Some(h) = history.as_mut() {
            sys.rhs(t_new, &ybuf, &mut dybuf);
            h.t.push(t_new);
            h.y.extend_from_slice(&ybuf);
            h.dy.extend_from_slice(&dybuf);
        }
        // switching: latch, restart (and change method in Auto mode)
        let just_frozen = if let Some(te) = event_time {
            sys.controller.latch_switch(te);
            sys.invalidate();
            stepper.reset(&mut sys, te, &ybuf);
            true
        } else {
            sys.controller.switch_time(t_new).is_some()
        };
        if opts.method == Method::Auto {
            let next = match sel.as_mut() {
                None if just_frozen => {
                    let s0 = Selector::start(t_new, opts.t_end, stepper.stats());
                    sel = Some(s0);
                    Some(Kind::Exprb32)
                }
                Some(s) if t_new >= s.window_end && t_new < opts.t_end => {
                    s.next(t_new, opts.t_end, stepper.stats(), dim)
                }
                _ => None,
            };
            if let Some(kind) = next {
                stats += stepper.stats();
                stepper = make_stepper(opts.method, kind, dim, opts)?;
                integrators.push((t_new, stepper_name(opts.method, kind)));
                stepper.reset(&mut sys, t_new, &ybuf);
                if let Some(s) = sel.as_mut() {
                    s.at_start = stepper.stats();
                }
            }
        }
    }
    if status == Status::Completed {
        // output instants within round-off of the end of the run
        let y = stepper.y().to_vec();
        while next_out < grid.len() {
            record(&mut sys, grid[next_out], &y, &mut traj, &mut max_u);
            next_out += 1;
        }
    }
    stats += stepper.stats();
    let t_last = traj.t.last().copied().unwrap_or(opts.t0);
    let t_switch = sys.controller.switch_time(t_last);
    Ok(Solution {
        trajectory: traj,
        stats,
        t_switch,
        status,
        max_abs_torque: max_u,
        steps: history,
        integrators,
    })
}

/// The steppers [`Method::Auto`] chooses between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Dopri5,
    Rodas4,
    Exprb32,
}

/// The name of the stepper `make_stepper(method, kind, ..)` builds.
fn stepper_name(method: Method, kind: Kind) -> &'static str {
    match (method, kind) {
        (Method::Rk4 { .. }, _) => "rk4",
        (Method::Dopri5, _) | (Method::Auto, Kind::Dopri5) => "dopri5",
        (Method::Rodas4, _) | (Method::Auto, Kind::Rodas4) => "rodas4",
        (Method::Exprb32, _) | (Method::Auto, Kind::Exprb32) => "exprb32",
    }
}

/// Method selection of [`Method::Auto`] once the gains are frozen.
///
/// `exprb32` runs first. While it needs no more steps than the stops impose (kinks and outputs,
/// at most 1.5 steps per stop plus 4 per window), no method can be cheaper: each needs a step per
/// stop, and an `exprb32` step costs three right-hand-side evaluations against Dormand–Prince's
/// six and Rodas4's six plus an LU decomposition. Otherwise (a smooth, fast input such as a
/// sinusoidal disturbance, for which its embedded error estimate is pessimistic) Rodas4 and then
/// Dormand–Prince are tried on a window each, and the run continues for 5 s with the method of
/// least work per simulated second: right-hand-side evaluations + LU decompositions + (2n + 2)
/// per evaluation of the matrix functions, `n` the state dimension. The count is of work, not of
/// time, so the choice and the results are the same on every machine.
#[derive(Debug)]
struct Selector {
    stage: Stage,
    window_start: f64,
    window_end: f64,
    /// Statistics of the current stepper at the window's start.
    at_start: SolverStats,
    /// Steps of the window that ended on a stop.
    stopped: u64,
    /// Work per second of exprb32, Rodas4 in the last probes.
    cost: [f64; 2],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// exprb32, watched.
    Watch,
    /// Trying Rodas4, then Dormand–Prince.
    ProbeRodas,
    ProbeDopri,
    /// Running the chosen method until the next check.
    Run,
}

impl Selector {
    const WINDOW: f64 = 0.25;
    const RECHECK: f64 = 5.0;

    fn window(t: f64, t_end: f64) -> f64 {
        Self::WINDOW.min((t_end - t) / 20.0)
    }

    /// The gains were frozen at `t`: watch exprb32.
    fn start(t: f64, t_end: f64, at_start: SolverStats) -> Self {
        Self {
            stage: Stage::Watch,
            window_start: t,
            window_end: t + Self::window(t, t_end),
            at_start,
            stopped: 0,
            cost: [0.0; 2],
        }
    }

    /// A window ended at `t` with the stepper's statistics `now`; returns the stepper of the next
    /// window if it changes.
    fn next(&mut self, t: f64, t_end: f64, now: SolverStats, dim: usize) -> Option<Kind> {
        let d = |a: u64, b: u64| (a - b) as f64;
        let work = d(now.rhs_evaluations, self.at_start.rhs_evaluations)
            + d(now.lu_decompositions, self.at_start.lu_decompositions)
            + (2 * dim + 2) as f64 * d(now.matrix_functions, self.at_start.matrix_functions);
        let cost = work / (t - self.window_start).max(1e-300);
        let steps = now.steps - self.at_start.steps;
        let stopped = self.stopped;
        self.window_start = t;
        self.at_start = now;
        self.stopped = 0;
        let short = t + Self::window(t, t_end);
        let (stage, end, kind) = match self.stage {
            Stage::Watch if 2 * steps <= 3 * stopped + 8 => {
                (Stage::Watch, t + Self::RECHECK.min(t_end - t), None)
            }
            Stage::Watch => {
                self.cost[0] = cost;
                (Stage::ProbeRodas, short, Some(Kind::Rodas4))
            }
            Stage::ProbeRodas => {
                self.cost[1] = cost;
                (Stage::ProbeDopri, short, Some(Kind::Dopri5))
            }
            Stage::ProbeDopri => {
                let [e, r] = self.cost;
                let best = if e <= r && e <= cost {
                    Kind::Exprb32
                } else if r <= cost {
                    Kind::Rodas4
                } else {
                    Kind::Dopri5
                };
                (
                    Stage::Run,
                    t + Self::RECHECK,
                    (best != Kind::Dopri5).then_some(best),
                )
            }
            Stage::Run => (Stage::Watch, short, Some(Kind::Exprb32)),
        };
        self.stage = stage;
        self.window_end = end;
        kind
    }
}

/// The output instants: `t0, t0 + dt, ...`, `t_end` and the extra outputs inside `[t0, t_end]`,
/// sorted, without duplicates closer than 1e-12 s.
fn output_grid(opts: &SimOptions) -> Vec<f64> {
    let n_out = ((opts.t_end - opts.t0) / opts.output_dt).floor() as usize;
    let mut g: Vec<f64> = (0..=n_out)
        .map(|k| opts.t0 + k as f64 * opts.output_dt)
        .filter(|&t| t <= opts.t_end)
        .collect();
    let mut exact = vec![opts.t_end];
    exact.extend(
        opts.extra_outputs
            .iter()
            .copied()
            .filter(|&t| t >= opts.t0 && t <= opts.t_end),
    );
    for t in exact {
        let tol = 1e-9 * t.abs().max(1.0);
        match g.iter_mut().find(|x| (**x - t).abs() <= tol) {
            Some(x) => *x = t,
            None => g.push(t),
        }
    }
    g.sort_by(|a, b| a.total_cmp(b));
    g.dedup();
    g
}

/// Finds the first `t ∈ (a, b]` where the controller's switching event becomes negative, by
/// bisection on the stepper's dense output (to 1e-12 s or 60 halvings).
fn locate_event<C: Controller + ?Sized>(
    stepper: &dyn Stepper,
    c: &C,
    mut a: f64,
    mut b: f64,
    n: usize,
    buf: &mut [f64],
) -> f64 {
    for _ in 0..80 {
        if b - a <= 1e-12 * b.abs().max(1.0) {
            break;
        }
        let m = 0.5 * (a + b);
        stepper.interpolate(m, buf);
        match c.switching_event(a, &buf[..n], &buf[n..]) {
            Some(g) if g < 0.0 => b = m,
            _ => a = m,
        }
    }
    b
}
