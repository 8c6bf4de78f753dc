//! The simulator: [`simulate`] advances the closed loop from stop to stop (kinks of the controller
//! and the disturbance, the end, for some steppers the output instants), locates and latches the
//! state-switching event, records the outputs, checks the state, and in [`Method::Auto`] changes
//! the integrator.

use super::auto::Selector;
use super::disturbance::Disturbance;
use super::failure::{Failure, StateComponent};
use super::integrate::{
    Dopri5, Exprb32, OdeSystem, Rk4, Rodas4, SolverStats, StepError, Stepper, TimeScaled,
};
use super::options::{CancelFlag, Integrator, Method, SimOptions};
use super::problem::ClosedLoop;
use super::solution::{Solution, Status, StepHistory, Trajectory};
use crate::control::Simulated;
use crate::error::{check_all_finite, Error, Result};
use crate::plant::EulerLagrange;

/// Simulates the closed loop of a true plant, a controller and a disturbance from `[q0; q̇0]`.
///
/// The output grid holds `t0, t0 + output_dt, ...`, `t_end`, the controller's own instants
/// ([`Simulated::output_instants`]: `t0 + τ − ε` and `t0 + τ` for a PTC) and
/// [`SimOptions::extra_outputs`].
///
/// Every kink of the controller (switching time) and of the disturbance (sample instants) is a step
/// boundary; a state-switching event is located on the dense output to 1e-12 s and latched, and the
/// integration restarts there. A failure (non-finite state or torque, step-size collapse, state beyond
/// `max_state`, singular inertia, the step or wall-clock budget running out) stops the run: the result's [`Solution::status`] says when and why and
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
    C: Simulated + ?Sized,
    D: Disturbance + ?Sized,
{
    let mut run = Run::start(plant, controller, disturbance, q0, qd0, opts)?;
    let started = std::time::Instant::now();
    let mut steps: u64 = 0;
    while let Some(stop) = run.next_stop() {
        if let Err(failure) = run.check_budgets(steps, started) {
            run.status = Status::Failed(failure);
            break;
        }
        steps += 1;
        let end = match run.take_step(stop) {
            Ok(end) => end,
            Err(failure) => {
                run.status = Status::Failed(failure);
                break;
            }
        };
        run.record_outputs(end.t);
        if let Err(failure) = run.check_state(end.t) {
            run.status = Status::Failed(failure);
            break;
        }
        run.keep_step(end.t);
        let frozen = run.handle_switching_event(&end);
        run.select_integrator(end.t, frozen)?;
    }
    Ok(run.finish())
}

/// The larger of `a` and `b`, NaN if either is (`f64::max` would drop a NaN torque).
fn max_keep_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Where an accepted step ended.
struct StepEnd {
    /// The end of the step, or the state-switching event that cut it short.
    t: f64,
    /// Whether a state-switching event cut the step short at `t`.
    event: bool,
}

/// The outputs of a run as they are recorded.
struct Recorder {
    /// The output instants, and the index of the next one to record.
    grid: Vec<f64>,
    next: usize,
    trajectory: Trajectory,
    /// Largest `|u_i|` so far.
    max_u: Vec<f64>,
    /// Accepted steps, if kept.
    history: Option<StepHistory>,
    /// For a stepper that spans the disturbance's kinks: for each output instant, the index of
    /// the first at or after it that is not within round-off of a kink (the others are not
    /// stops for it, its dense output being its state there). Formed when such a stepper starts.
    off_kink: Option<Vec<usize>>,
}

/// [`Recorder::off_kink`] of the output instants `grid` and the kinks `times` (both
/// increasing).
fn off_kink_indices(grid: &[f64], times: &[f64]) -> Vec<usize> {
    let mut next = vec![grid.len(); grid.len()];
    let mut k = times.len();
    let mut after = grid.len();
    for (i, &tg) in grid.iter().enumerate().rev() {
        let tol = super::stop_tolerance(tg);
        while k > 0 && times[k - 1] >= tg - tol {
            k -= 1;
        }
        let on_kink = times.get(k).is_some_and(|&tk| tk <= tg + tol);
        if !on_kink {
            after = i;
        }
        next[i] = after;
    }
    next
}

impl Recorder {
    /// Records the sample `(t, y)` with the closed loop's inputs there.
    fn sample<Pl, C, D>(&mut self, sys: &mut ClosedLoop<'_, Pl, C, D>, t: f64, y: &[f64])
    where
        Pl: EulerLagrange + ?Sized,
        C: Simulated + ?Sized,
        D: Disturbance + ?Sized,
    {
        let (u, d) = sys.inputs(t, y);
        for (m, u) in self.max_u.iter_mut().zip(u) {
            *m = max_keep_nan(*m, u.abs());
        }
        self.trajectory.push(t, y, u, d);
    }
}

/// A simulation in progress.
struct Run<'a, Pl: ?Sized, C: ?Sized, D: ?Sized> {
    opts: &'a SimOptions,
    sys: ClosedLoop<'a, Pl, C, D>,
    stepper: Engine,
    /// The stepper's [`Stepper::spans_kinks`].
    spans: bool,
    /// The selection policy of [`Method::Auto`], once the gains are frozen.
    selector: Option<Selector>,
    integrators: Vec<(f64, Integrator)>,
    /// Statistics of the steppers replaced so far.
    stats: SolverStats,
    out: Recorder,
    /// The state at the end of the last step.
    y: Vec<f64>,
    /// Work vectors.
    y_work: Vec<f64>,
    dy_work: Vec<f64>,
    status: Status,
}

impl<'a, Pl, C, D> Run<'a, Pl, C, D>
where
    Pl: EulerLagrange + ?Sized,
    C: Simulated + ?Sized,
    D: Disturbance + ?Sized,
{
    /// Validates the arguments, resets the controller, starts the first integrator at `t0` and
    /// records the initial output.
    fn start(
        plant: &'a mut Pl,
        controller: &'a mut C,
        disturbance: &'a D,
        q0: &[f64],
        qd0: &[f64],
        opts: &'a SimOptions,
    ) -> Result<Self> {
        opts.validate()?;
        let n = plant.dof();
        opts.check_output_size(n)?;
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
        let mut y = Vec::with_capacity(dim);
        y.extend_from_slice(q0);
        y.extend_from_slice(qd0);

        let (first, mut stepper) = make_stepper(opts.method, Integrator::Dopri5, dim, opts)?;
        stepper.reset(&mut sys, opts.t0, &y);

        let mut instants = [0.0; 2];
        let k = sys.controller.output_instants(&mut instants);
        let grid = opts.output_grid(&instants[..k]);
        let mut trajectory = Trajectory::new(n);
        trajectory.reserve(grid.len());
        let mut run = Self {
            opts,
            sys,
            spans: stepper.spans_kinks(),
            stepper,
            selector: None,
            integrators: vec![(opts.t0, first)],
            stats: SolverStats::default(),
            out: Recorder {
                grid,
                next: 0,
                trajectory,
                max_u: vec![0.0; n],
                history: opts.keep_steps.then(|| StepHistory::new(dim)),
                off_kink: None,
            },
            y,
            y_work: vec![0.0; dim],
            dy_work: vec![0.0; dim],
            status: Status::Completed,
        };
        // Auto with a PTC whose gains still grow: Dormand–Prince, watched
        if opts.method == Method::Auto
            && run.sys.controller.time_scale().is_some()
            && run.sys.controller.switch_time(opts.t0).is_none()
        {
            run.selector = Some(Selector::growing(opts.t0, opts.t_end, run.stepper.stats()));
        }
        run.note_kinks();
        run.keep_step(opts.t0);
        run.out.sample(&mut run.sys, opts.t0, &run.y);
        run.out.next = 1;
        Ok(run)
    }

    /// The limit of the next step: the end, the controller's kinks, the disturbance's next sample
    /// instant, the end of the selector's window and, for steppers that prefer them, the next
    /// output instant. `None` when the run is done.
    ///
    /// Stops within `stop_tolerance(t)` of `t` count as reached, so that two instants one rounding
    /// error apart (a switching time and a sample instant, say) do not force a step of 1e-16 s.
    ///
    /// A stepper that finds the disturbance's kinks itself ([`Stepper::spans_kinks`]) is given
    /// the stop that follows when the next kink would be the stop, the others as they are (so
    /// that its steps to that kink end where they would end without it).
    #[inline]
    fn next_stop(&self) -> Option<f64> {
        if !self.spans {
            return self.next_stop_with::<true>().0;
        }
        let (stop, on_kink) = self.next_stop_with::<true>();
        if on_kink {
            return self.next_stop_with::<false>().0;
        }
        stop
    }

    /// [`Self::next_stop`] with or without (`KINKS`) the disturbance's kinks, and whether the
    /// stop is its next kink.
    #[inline(always)]
    fn next_stop_with<const KINKS: bool>(&self) -> (Option<f64>, bool) {
        let t = self.stepper.t();
        if t.is_nan() || t >= self.opts.t_end {
            return (None, false);
        }
        let tol = super::stop_tolerance(t);
        let mut stop = self.opts.t_end;
        let mut consider = |x: f64| {
            if x > t + tol && x < stop {
                stop = x;
            }
        };
        let mut kinks = [0.0; 2];
        let k = self.sys.controller.kinks(&mut kinks);
        for &kt in &kinks[..k] {
            consider(kt);
        }
        let mut next = None;
        if KINKS {
            next = self.sys.disturbance.next_kink(t);
            while let Some(kt) = next {
                if kt > t + tol {
                    break;
                }
                next = self.sys.disturbance.next_kink(kt);
            }
            if let Some(kt) = next {
                consider(kt);
            }
        }
        // The end of the selector's trial window, unless it is within round-off of a kink,
        // which then stays the stop (a stop just before a kink would leave the kink within
        // round-off of the next step's start, where it counts as passed).
        if let Some(sel) = &self.selector {
            let w = sel.window_end;
            if w > t + tol && w < stop - super::stop_tolerance(stop) {
                stop = w;
            }
        }
        // Output instants as stops (for steppers whose interpolant is weak), unless one is within
        // round-off of a kink, which then stays the stop.
        if self.stepper.prefers_output_stops() {
            let grid = &self.out.grid;
            let from = self.out.next.min(grid.len());
            let first = match (KINKS, &self.out.off_kink) {
                // without the kinks, the first output instant that is not on one
                (false, Some(off)) => grid[from..]
                    .iter()
                    .position(|&x| x > t + tol)
                    .and_then(|i| grid.get(off[from + i])),
                _ => grid[from..].iter().find(|&&x| x > t + tol),
            };
            if let Some(&tg) = first {
                if tg < stop - super::stop_tolerance(stop) {
                    stop = tg;
                }
            }
        }
        // t_end itself within round-off: done
        let on_kink = next.is_some_and(|k| k.to_bits() == stop.to_bits());
        ((stop - t > tol).then_some(stop), on_kink)
    }

    /// Forms [`Recorder::off_kink`] when the stepper spans the disturbance's kinks.
    fn note_kinks(&mut self) {
        if self.out.off_kink.is_none() && self.spans {
            if let Some((times, _)) = self.sys.disturbance.table() {
                self.out.off_kink = Some(off_kink_indices(&self.out.grid, times));
            }
        }
    }

    /// The step and wall-clock budgets, before a step: `steps` accepted so far since `started`.
    fn check_budgets(&self, steps: u64, started: std::time::Instant) -> Result<(), Failure> {
        let t = self.stepper.t();
        if steps >= self.opts.max_steps {
            return Err(Failure::StepBudget {
                t,
                steps: self.opts.max_steps,
            });
        }
        if let Some(seconds) = self.opts.max_wall_seconds {
            if started.elapsed().as_secs_f64() >= seconds {
                return Err(Failure::WallBudget { t, seconds });
            }
        }
        if self
            .opts
            .cancel
            .as_ref()
            .is_some_and(CancelFlag::is_cancelled)
        {
            return Err(Failure::Cancelled { t });
        }
        Ok(())
    }

    /// One accepted step that ends at or before `stop`, cut short at a state-switching event if
    /// one happens inside; leaves the state at its end in `self.y`.
    fn take_step(&mut self, stop: f64) -> Result<StepEnd, Failure> {
        let n = self.sys.n();
        let event_before = {
            let y = self.stepper.y();
            self.sys
                .controller
                .switching_event(self.stepper.t(), &y[..n], &y[n..])
        };
        self.stepper.step_typed(&mut self.sys, stop)?;
        let (t_prev, t_new) = (self.stepper.t_prev(), self.stepper.t());
        if let Some(sel) = self.selector.as_mut() {
            // a stepper that spans kinks serves the stops they would be: those in the step count
            let table = if self.spans {
                self.sys.disturbance.table().map(|(times, _)| times)
            } else {
                None
            };
            match table {
                Some(times) => {
                    let after =
                        |x: f64| times.partition_point(|&k| k <= x + super::stop_tolerance(x));
                    let (from, to) = (after(t_prev), after(t_new));
                    let on_kink =
                        to > from && (times[to - 1] - t_new).abs() <= super::stop_tolerance(t_new);
                    sel.stopped += (to - from) as u64 + u64::from(t_new == stop && !on_kink);
                }
                None => {
                    if t_new == stop {
                        sel.stopped += 1;
                    }
                }
            }
        }
        let event = event_before.and_then(|g0| self.locate_switching_event(g0, t_prev, t_new));
        match event {
            Some(te) => self.stepper.interpolate(te, &mut self.y),
            None => self.y.copy_from_slice(self.stepper.y()),
        }
        Ok(StepEnd {
            t: event.unwrap_or(t_new),
            event: event.is_some(),
        })
    }

    /// The instant in `(t_prev, t_new]` where the switching event crosses from `g0 ≥ 0` to
    /// negative, if it does in the last step.
    fn locate_switching_event(&mut self, g0: f64, t_prev: f64, t_new: f64) -> Option<f64> {
        let n = self.sys.n();
        let y = self.stepper.y();
        let g1 = self
            .sys
            .controller
            .switching_event(t_new, &y[..n], &y[n..])?;
        (g0 >= 0.0 && g1 < 0.0).then(|| {
            bisect_event(
                &*self.stepper,
                &*self.sys.controller,
                t_prev,
                t_new,
                n,
                &mut self.y_work,
            )
        })
    }

    /// Records the output instants up to `t` from the last step's dense output.
    fn record_outputs(&mut self, t: f64) {
        let out = &mut self.out;
        while out.next < out.grid.len() && out.grid[out.next] <= t {
            let tg = out.grid[out.next];
            if let Some(sel) = self.selector.as_mut() {
                if tg < t - super::stop_tolerance(t) {
                    sel.outputs_inside += 1;
                }
            }
            if tg.to_bits() == self.stepper.t().to_bits() {
                // the step's end itself (the state there, not the dense output's value of it)
                self.y_work.copy_from_slice(self.stepper.y());
            } else {
                self.stepper.interpolate(tg, &mut self.y_work);
            }
            out.sample(&mut self.sys, tg, &self.y_work);
            out.next += 1;
        }
    }

    /// Checks the state at the end of the step (finite, within `max_state`, a positive definite
    /// inertia matrix met on the way, a finite torque) and notes the torque.
    fn check_state(&mut self, t: f64) -> Result<(), Failure> {
        let n = self.sys.n();
        let max_state = self.opts.max_state;
        if let Some(bad) = self
            .y
            .iter()
            .position(|v| !v.is_finite() || v.abs() > max_state)
        {
            let component = StateComponent::of_index(bad, n);
            return Err(Failure::state(t, component, self.y[bad], max_state));
        }
        if self.sys.singular {
            return Err(Failure::SingularMass { t });
        }
        let (u, _) = self.sys.inputs(t, &self.y);
        if let Some(joint) = u.iter().position(|v| !v.is_finite()) {
            return Err(Failure::NonFiniteTorque { t, joint });
        }
        for (m, u) in self.out.max_u.iter_mut().zip(u) {
            *m = max_keep_nan(*m, u.abs());
        }
        Ok(())
    }

    /// Keeps `(t, y, ẏ)` in the step history, if asked to.
    fn keep_step(&mut self, t: f64) {
        if let Some(h) = self.out.history.as_mut() {
            self.sys.rhs(t, &self.y, &mut self.dy_work);
            h.push(t, &self.y, &self.dy_work);
        }
    }

    /// Latches a state-switching event that ended the step and restarts the integrator there.
    /// Returns whether the gains are frozen from the end of the step on.
    fn handle_switching_event(&mut self, end: &StepEnd) -> bool {
        if end.event {
            self.sys.controller.latch_switch(end.t);
            self.sys.invalidate();
            self.stepper.reset(&mut self.sys, end.t, &self.y);
            true
        } else {
            self.sys.controller.switch_time(end.t).is_some()
        }
    }

    /// `true` if the controller's time scale has a finite `κ̇ > 0` at `t`.
    fn time_scale_usable(&self, t: f64) -> bool {
        self.sys.controller.time_scale().is_some_and(|(k, t0)| {
            let kd = if t >= t0 { k.eval(t - t0).kd } else { f64::NAN };
            kd.is_finite() && kd > 0.0
        })
    }

    /// In [`Method::Auto`]: starts the selector of the frozen gains once they are frozen and
    /// changes the integrator when the selector says so.
    fn select_integrator(&mut self, t: f64, frozen: bool) -> Result<()> {
        if self.opts.method != Method::Auto {
            return Ok(());
        }
        let t_end = self.opts.t_end;
        let frozen_selector = self.selector.as_ref().is_some_and(|s| s.frozen);
        let next = match self.selector.as_mut() {
            _ if frozen && !frozen_selector => {
                self.selector = Some(Selector::frozen(t, t_end, self.stepper.stats()));
                Some(Integrator::Exprb2)
            }
            Some(s)
                if (t >= s.window_end || s.probe_lost(&self.stepper.stats(), self.y.len()))
                    && t < t_end =>
            {
                s.next(t, t_end, self.stepper.stats(), self.y.len())
                    // the ITC's time only where κ̇ is finite and positive
                    .filter(|&c| c != Integrator::Exprb43 || self.time_scale_usable(t))
            }
            _ => None,
        };
        if let Some(choice) = next {
            self.stats += self.stepper.stats();
            let (integrator, stepper) =
                make_stepper(self.opts.method, choice, self.y.len(), self.opts)?;
            self.spans = stepper.spans_kinks();
            self.stepper = stepper;
            self.integrators.push((t, integrator));
            self.stepper.reset(&mut self.sys, t, &self.y);
            if let Some(s) = self.selector.as_mut() {
                s.at_start = self.stepper.stats();
            }
            self.note_kinks();
        }
        Ok(())
    }

    /// Records the output instants within round-off of the end of a completed run and assembles
    /// the solution.
    fn finish(mut self) -> Solution {
        if self.status == Status::Completed {
            self.y_work.copy_from_slice(self.stepper.y());
            let out = &mut self.out;
            while out.next < out.grid.len() {
                out.sample(&mut self.sys, out.grid[out.next], &self.y_work);
                out.next += 1;
            }
        }
        self.stats += self.stepper.stats();
        let t_last = self
            .out
            .trajectory
            .t
            .last()
            .copied()
            .unwrap_or(self.opts.t0);
        Solution {
            t_switch: self.sys.controller.switch_time(t_last),
            trajectory: self.out.trajectory,
            stats: self.stats,
            status: self.status,
            max_abs_torque: self.out.max_u,
            steps: self.out.history,
            integrators: self.integrators,
        }
    }
}

/// The integrator `method` runs (for [`Method::Auto`], the selector's `choice`, which is never
/// RK4) and its stepper.
fn make_stepper(
    method: Method,
    choice: Integrator,
    dim: usize,
    opts: &SimOptions,
) -> Result<(Integrator, Engine)> {
    let h_max = opts.max_step.unwrap_or(f64::INFINITY);
    let boxed = |s: Box<dyn Stepper>| Engine::Dyn(s);
    Ok(match (method, choice) {
        (Method::Rk4 { h }, _) => (Integrator::Rk4, boxed(Box::new(Rk4::new(dim, h)?))),
        (Method::Dopri5, _) | (Method::Auto, Integrator::Dopri5 | Integrator::Rk4) => (
            Integrator::Dopri5,
            Engine::Dopri5(Box::new(Dopri5::new(dim, opts.tol)?.with_max_step(h_max))),
        ),
        (Method::Rodas4, _) | (Method::Auto, Integrator::Rodas4) => (
            Integrator::Rodas4,
            boxed(Box::new(Rodas4::new(dim, opts.tol)?.with_max_step(h_max))),
        ),
        (Method::Auto, Integrator::Exprb43) => (
            Integrator::Exprb43,
            boxed(Box::new(TimeScaled::new(dim, opts.tol)?)),
        ),
        (Method::Exprb32, _) | (Method::Auto, Integrator::Exprb32) => (
            Integrator::Exprb32,
            boxed(Box::new(Exprb32::new(dim, opts.tol)?.with_max_step(h_max))),
        ),
        (Method::Exprb2, _) | (Method::Auto, Integrator::Exprb2) => (
            Integrator::Exprb2,
            boxed(Box::new(
                Exprb32::new(dim, opts.tol)?
                    .with_max_step(h_max)
                    .with_local_extrapolation(false),
            )),
        ),
    })
}

/// The stepper of a run: Dormand–Prince held by value, so that its steps call the closed loop's
/// right-hand side directly ([`Dopri5::step_typed`], compiled for the loop's types), or any
/// other stepper behind a trait object.
enum Engine {
    Dopri5(Box<Dopri5>),
    Dyn(Box<dyn Stepper>),
}

impl Engine {
    /// One accepted step to at most `t_limit` ([`Stepper::step`]).
    #[inline]
    fn step_typed<S: OdeSystem>(&mut self, sys: &mut S, t_limit: f64) -> Result<(), StepError> {
        match self {
            Self::Dopri5(d) => d.step_typed(sys, t_limit),
            Self::Dyn(s) => s.step(sys, t_limit),
        }
    }
}

impl core::ops::Deref for Engine {
    type Target = dyn Stepper;
    fn deref(&self) -> &Self::Target {
        match self {
            Self::Dopri5(d) => d.as_ref(),
            Self::Dyn(s) => s.as_ref(),
        }
    }
}

impl core::ops::DerefMut for Engine {
    fn deref_mut(&mut self) -> &mut Self::Target {
        match self {
            Self::Dopri5(d) => d.as_mut(),
            Self::Dyn(s) => s.as_mut(),
        }
    }
}

/// Finds the first `t ∈ (a, b]` where the controller's switching event becomes negative, by
/// bisection on the stepper's dense output (to 1e-12 s or 80 halvings).
fn bisect_event<C: Simulated + ?Sized>(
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

#[cfg(test)]
mod tests {
    use super::off_kink_indices;

    /// Output instants on a kink, within round-off of one, and between kinks: each index
    /// points to the first instant at or after it that is off the kinks.
    #[test]
    fn output_instants_off_the_kinks() {
        let times = [0.0, 0.01, 0.02, 0.03, 0.04];
        let grid = [
            0.0,
            0.01 + 1e-17,
            0.015,
            0.02,
            0.03 - 1e-16,
            0.035,
            0.04,
            0.05,
        ];
        assert_eq!(
            off_kink_indices(&grid, &times),
            vec![2, 2, 2, 5, 5, 5, 7, 7]
        );
        // every instant on a kink: none off them
        assert_eq!(off_kink_indices(&times, &times), vec![5; 5]);
        assert_eq!(off_kink_indices(&grid, &[]), (0..8).collect::<Vec<_>>());
    }
}
