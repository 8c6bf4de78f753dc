//! Infinite-time controllers (ITCs) `u = f(q̇, q)` and the prescribed-time transform (eqs. 19, 26p).
//!
//! An ITC is anything implementing [`Itc`]; terms compose by addition ([`ItcSum`], or the `+`-like
//! [`Compose::plus`]), so eq. 36 is written as `PdGravity + JointLimits`. A controller used in a loop
//! implements [`Controller`], and [`Simulated`] for a simulation: [`PrescribedTime`] (eq. 19 with the
//! switching of eq. 26p), the closed forms [`GainScheduledPd`] (Corollary 1) and
//! [`FeedbackLinearizingPtc`] (Corollary 2), and [`ItcController`], which runs an ITC on its own.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use crate::plant::EulerLagrange;

mod computed_torque;
mod corollaries;
pub mod fixed;
mod fused;
mod joint_limits;
mod matrix;
mod obstacles;
mod pd_gravity;
mod prescribed;
mod switching;

pub use computed_torque::ComputedTorque;
pub use corollaries::{FeedbackLinearizingPtc, GainScheduledPd};
pub use fused::{FusedGains, FusedItc, FusedLaw};
pub use joint_limits::{JointLimit, JointLimits};
pub use matrix::check_negative_definite;
pub use obstacles::{
    closest_points_segments, link_by_name, LinkSegment, Obstacle, ObstacleAvoidance, ObstacleShape,
};
pub use pd_gravity::PdGravity;
pub use prescribed::{ItcController, PrescribedTime};
pub use switching::{Phase, SwitchClock, Switching};

/// An infinite-time controller `u = f(q̇, q)` for the nominal model `P` (Section II, eq. 3's `f`).
///
/// Implementations *add* their torque to `out`, so terms compose without scratch buffers; they must
/// not allocate.
pub trait Itc<P: EulerLagrange + ?Sized>: Send {
    /// Number of degrees of freedom.
    fn dof(&self) -> usize;
    /// The goal `q_d` the ITC stabilises, if it has one (used by state switching, eq. 26pp).
    fn goal(&self) -> Option<&[f64]>;
    /// Adds `f(q̇, q)` to `out`. `model` is the nominal model (for `g`, `M`, `C` as needed).
    fn add_torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]);
    /// Writes `f(q̇, q)` into `out`.
    fn torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        self.add_torque(model, q, qd, out);
    }
    /// The state matrix `Q` of the nominal closed loop, `d/dt [q − q_d; q̇] = Q [q − q_d; q̇]`,
    /// when this ITC makes it exactly linear (Corollary 2's computed torque: `[[0, I], [P, D]]`),
    /// else `None` (the default). The design tools use it instead of a numerical linearisation,
    /// and an exactly linear closed loop needs no numerical check of Assumption 1.
    fn exact_closed_loop_matrix(&self) -> Option<nalgebra::DMatrix<f64>> {
        None
    }
    /// Adds this ITC, summed after what `f` holds, to a two-joint ITC that a closed loop of
    /// two-link models evaluates in one pass; `false` (the default) if it cannot be written so
    /// (`f` is then left to be discarded).
    fn fuse_into(&self, f: &mut FusedItc) -> bool {
        let _ = f;
        false
    }
}

/// Composition of ITC terms by addition: `a.plus(b)` is `f = f_a + f_b` (e.g. eq. 36 = PD + g + γ).
pub trait Compose: Sized {
    /// The sum of this ITC term and `other`.
    fn plus<B>(self, other: B) -> ItcSum<Self, B> {
        ItcSum { a: self, b: other }
    }
}

impl<T> Compose for T {}

/// The sum `f = f_a + f_b` of two ITC terms. The goal is `a`'s, or `b`'s if `a` has none.
#[derive(Debug, Clone)]
pub struct ItcSum<A, B> {
    /// First term.
    pub a: A,
    /// Second term.
    pub b: B,
}

impl<P: EulerLagrange + ?Sized, A: Itc<P>, B: Itc<P>> Itc<P> for ItcSum<A, B> {
    fn dof(&self) -> usize {
        self.a.dof()
    }
    fn goal(&self) -> Option<&[f64]> {
        self.a.goal().or_else(|| self.b.goal())
    }
    fn add_torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.a.add_torque(model, q, qd, out);
        self.b.add_torque(model, q, qd, out);
    }
    fn fuse_into(&self, f: &mut FusedItc) -> bool {
        self.a.fuse_into(f) && self.b.fuse_into(f)
    }
}

impl<P: EulerLagrange + ?Sized> Itc<P> for Box<dyn Itc<P>> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn goal(&self) -> Option<&[f64]> {
        (**self).goal()
    }
    fn add_torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]) {
        (**self).add_torque(model, q, qd, out)
    }
    fn exact_closed_loop_matrix(&self) -> Option<nalgebra::DMatrix<f64>> {
        (**self).exact_closed_loop_matrix()
    }
    fn fuse_into(&self, f: &mut FusedItc) -> bool {
        (**self).fuse_into(f)
    }
}

impl<P: EulerLagrange + ?Sized> Itc<P> for Vec<Box<dyn Itc<P>>> {
    fn dof(&self) -> usize {
        self.first().map_or(0, |f| f.dof())
    }
    fn goal(&self) -> Option<&[f64]> {
        self.iter().find_map(|f| f.goal())
    }
    fn add_torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]) {
        for f in self.iter_mut() {
            f.add_torque(model, q, qd, out);
        }
    }
    /// A single term's; `None` for a sum of several (their sum is not known to be linear).
    fn exact_closed_loop_matrix(&self) -> Option<nalgebra::DMatrix<f64>> {
        match self.as_slice() {
            [f] => f.exact_closed_loop_matrix(),
            _ => None,
        }
    }
}

/// What a prescribed-time controller reports about its last evaluation
/// ([`PrescribedTime::status`], [`GainScheduledPd::status`], [`FeedbackLinearizingPtc::status`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerStatus {
    /// `κ̇` used in the last evaluation (1 after `t0 + τ`).
    pub kappa_dot: f64,
    /// `κ̈/κ̇` used in the last evaluation (0 after `t0 + τ`).
    pub kddot_over_kdot: f64,
    /// Whether the gains have been frozen (eq. 26p's second branch) or the law has become `f`.
    pub switched: bool,
    /// The latched switching time `t_s` (s), if the law has switched.
    pub t_switch: Option<f64>,
}

/// A feedback law `u = h(q̇, q, t)` as a real control loop runs it: one call per sample.
///
/// [`Controller::torque`] evaluates the law and updates its switching latch (eq. 26pp); it must
/// not allocate. What only a simulator needs (evaluation without latching, kinks, events) is
/// [`Simulated`].
pub trait Controller: Send {
    /// Number of degrees of freedom.
    fn dof(&self) -> usize;
    /// Evaluates the law at `(t, q, q̇)` into `out`, latching a switch if the state has left
    /// `S(ε, σ)`. Does not allocate.
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]);
    /// Clears the switching latch (a new manoeuvre from the same `t0`).
    fn reset(&mut self) {}
}

/// What a simulator needs from a [`Controller`] beyond its real-time face, for
/// [`crate::sim::simulate`].
///
/// An integrator evaluates the law at trial stages that are not on the solution, so it calls
/// [`Simulated::torque_frozen`], which never changes the switching latch; the simulator makes
/// the law's kinks ([`Simulated::kinks`]) step boundaries, locates the state-switching event
/// ([`Simulated::switching_event`]) on the dense output, latches it
/// ([`Simulated::latch_switch`]) and restarts the integration there.
pub trait Simulated: Controller {
    /// Evaluates the law without changing the switching latch. Time switching (`ε`) is a pure
    /// function of `t` and is applied; state switching (`σ`) is applied only once latched. For a
    /// law without a latch this is [`Controller::torque`].
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]);
    /// The instants at which the law has a kink whatever the state (`t0 + τ − ε`, `t0 + τ`), in
    /// increasing order, for a simulator to make step boundaries. Writes up to 2 and returns how many.
    fn kinks(&self, out: &mut [f64; 2]) -> usize {
        let _ = out;
        0
    }
    /// The instants a simulation's output grid holds whatever its spacing, so that the state there
    /// can be read off the trajectory: for a PTC `t0 + τ − ε` (with time switching) and `t0 + τ`,
    /// in increasing order. Writes up to 2 and returns how many; the default is
    /// [`Simulated::kinks`].
    fn output_instants(&self, out: &mut [f64; 2]) -> usize {
        self.kinks(out)
    }
    /// `true` if, from `t` to the next kink, [`Simulated::torque_frozen`] does not depend on time
    /// (the gains are frozen, or there is no time scaling): then `∂u/∂t = 0` and a simulator can
    /// compute `∂F/∂t` exactly. The default, `false`, is always safe.
    fn time_invariant_at(&self, t: f64) -> bool {
        let _ = t;
        false
    }
    /// `‖[q − q_d; q̇]‖ − σ` while a state switch is still possible at `t`, else `None`. The law
    /// switches when this becomes negative.
    fn switching_event(&self, t: f64, q: &[f64], qd: &[f64]) -> Option<f64> {
        let _ = (t, q, qd);
        None
    }
    /// Latches the switching time `t_s` (eq. 26p, `Δt_s = t_s − t0`).
    fn latch_switch(&mut self, t_s: f64) {
        let _ = t_s;
    }
    /// The switching time in effect at `t`: the latched `t_s`, or `t0 + τ − ε` once `t` has reached
    /// it, or `t0 + τ` once the law has become `f`; `None` while the gains still move (and always for
    /// an ITC).
    fn switch_time(&self, t: f64) -> Option<f64> {
        let _ = t;
        None
    }
    /// The law as a closed loop of two-link models evaluates it in one pass (with
    /// [`Simulated::fused_gains`]), when the nominal model is a built-in two-link model and the
    /// ITC can be written as a [`FusedItc`]; `None` (the default) otherwise.
    fn fused_two_link(&self) -> Option<FusedLaw> {
        None
    }
    /// The branch of the fused law at `t`, updating what the controller reports exactly as
    /// [`Simulated::torque_frozen`] at `t` would; `None` (the default) if the law is not fused.
    fn fused_gains(&mut self, t: f64) -> Option<FusedGains> {
        let _ = t;
        None
    }
    /// The time scale `κ` the law follows until its gains are frozen ([`Simulated::switch_time`])
    /// and the `t0` it is applied from (`s = κ(t − t0)`, eq. 19): for a PTC, its own; `None`
    /// (the default) for a law without one. A simulator may integrate the closed loop in the
    /// ITC's time `s` there (Theorem 1).
    fn time_scale(&self) -> Option<(&dyn crate::mapping::TimeScale, f64)> {
        None
    }
    /// The nominal model the law evaluates, if it has one. [`Simulated::torque_frozen`] at
    /// `(t, q, q̇)` leaves it evaluated at `q`, so a closed loop whose plant is the same robot
    /// takes over its kinematics ([`crate::plant::EulerLagrange::adopt_kinematics`]). `None`
    /// (the default): nothing is shared.
    fn model_mut(&mut self) -> Option<&mut dyn crate::plant::EulerLagrange> {
        None
    }
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        (**self).torque(t, q, qd, out)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
}

impl<C: Simulated + ?Sized> Simulated for Box<C> {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        (**self).torque_frozen(t, q, qd, out)
    }
    fn kinks(&self, out: &mut [f64; 2]) -> usize {
        (**self).kinks(out)
    }
    fn output_instants(&self, out: &mut [f64; 2]) -> usize {
        (**self).output_instants(out)
    }
    fn time_invariant_at(&self, t: f64) -> bool {
        (**self).time_invariant_at(t)
    }
    fn switching_event(&self, t: f64, q: &[f64], qd: &[f64]) -> Option<f64> {
        (**self).switching_event(t, q, qd)
    }
    fn latch_switch(&mut self, t_s: f64) {
        (**self).latch_switch(t_s)
    }
    fn switch_time(&self, t: f64) -> Option<f64> {
        (**self).switch_time(t)
    }
    fn fused_two_link(&self) -> Option<FusedLaw> {
        (**self).fused_two_link()
    }
    fn fused_gains(&mut self, t: f64) -> Option<FusedGains> {
        (**self).fused_gains(t)
    }
    fn time_scale(&self) -> Option<(&dyn crate::mapping::TimeScale, f64)> {
        (**self).time_scale()
    }
    fn model_mut(&mut self) -> Option<&mut dyn crate::plant::EulerLagrange> {
        (**self).model_mut()
    }
}
