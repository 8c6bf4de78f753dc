//! Closed forms of the PTC: Corollary 1 (gain-scheduled PD + g, eqs. 24–26) and Corollary 2
//! (feedback-linearising PTC, eqs. A-3, 25_A, 26_A), with the switching of eq. 26p.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::matrix::{add_mass_times, add_mat_vec, check_negative_definite, check_vector};
use super::prescribed::error_norm;
use super::switching::{Phase, SwitchClock, Switching};
use super::{Controller, ControllerStatus, Simulated};
use crate::error::{Error, Result};
use crate::mapping::{check_k1, TimeScale};
use crate::plant::EulerLagrange;
use nalgebra::DMatrix;

/// Shared state of both closed forms.
#[derive(Debug, Clone)]
struct Common<P, K> {
    model: P,
    kappa: K,
    clock: SwitchClock,
    p: DMatrix<f64>,
    d: DMatrix<f64>,
    q_d: Vec<f64>,
    e: Vec<f64>,
    m: DMatrix<f64>,
    mv: Vec<f64>,
    status: ControllerStatus,
}

impl<P: EulerLagrange, K: TimeScale> Common<P, K> {
    fn new(
        model: P,
        p: DMatrix<f64>,
        d: DMatrix<f64>,
        q_d: &[f64],
        kappa: K,
        t0: f64,
        sw: Switching,
    ) -> Result<Self> {
        let n = model.dof();
        check_negative_definite("P", &p, n)?;
        check_negative_definite("D", &d, n)?;
        check_vector("q_d", q_d, n)?;
        check_k1(&kappa)?;
        let clock = SwitchClock::new(t0, kappa.tau(), sw)?;
        Ok(Self {
            model,
            kappa,
            clock,
            p,
            d,
            q_d: q_d.to_vec(),
            e: vec![0.0; n],
            m: DMatrix::zeros(n, n),
            mv: vec![0.0; n],
            status: ControllerStatus {
                kappa_dot: 1.0,
                ..Default::default()
            },
        })
    }

    /// `(κ̇, κ̈/κ̇)` of the branch (`(1, 0)` for the final branch, where `P̃ = P`, `D̃ = D`).
    fn gains(&mut self, phase: Phase) -> (f64, f64) {
        let (kd, ratio, switched) = match phase {
            Phase::Final => (1.0, 0.0, true),
            Phase::Scaled { dt, frozen } => {
                let e = self.kappa.eval(dt);
                (e.kd, e.kdd / e.kd, frozen)
            }
        };
        self.status = ControllerStatus {
            kappa_dot: kd,
            kddot_over_kdot: ratio,
            switched,
            t_switch: self.clock.t_switch(),
        };
        (kd, ratio)
    }

    fn phase_rt(&mut self, t: f64, q: &[f64], qd: &[f64]) -> Phase {
        let en = if self.clock.sigma().is_some() {
            error_norm(q, qd, &self.q_d)
        } else {
            f64::INFINITY
        };
        self.clock.update(t, en)
    }

    fn set_error(&mut self, q: &[f64]) {
        for ((e, q), g) in self.e.iter_mut().zip(q).zip(&self.q_d) {
            *e = q - g;
        }
    }
}

/// The [`Controller`] and [`Simulated`] impls of a closed form with fields `c: Common` and a method
/// `eval(phase, q, qd, out)`, and its inherent `status`.
macro_rules! controller_plumbing {
    ($ty:ident) => {
        impl<P: EulerLagrange, K: TimeScale> $ty<P, K> {
            /// What the last evaluation used: `κ̇`, `κ̈/κ̇`, whether the gains are frozen, and
            /// `t_s`.
            #[must_use]
            pub fn status(&self) -> ControllerStatus {
                self.c.status
            }
        }

        impl<P: EulerLagrange, K: TimeScale> Controller for $ty<P, K> {
            fn dof(&self) -> usize {
                self.c.q_d.len()
            }
            fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
                let phase = self.c.phase_rt(t, q, qd);
                self.eval(phase, q, qd, out);
            }
            fn reset(&mut self) {
                self.c.clock.reset();
            }
        }

        impl<P: EulerLagrange, K: TimeScale> Simulated for $ty<P, K> {
            fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
                let phase = self.c.clock.phase(t);
                self.eval(phase, q, qd, out);
            }
            fn model_mut(&mut self) -> Option<&mut dyn EulerLagrange> {
                Some(&mut self.c.model)
            }
            fn kinks(&self, out: &mut [f64; 2]) -> usize {
                self.c.clock.kinks(out)
            }
            fn output_instants(&self, out: &mut [f64; 2]) -> usize {
                self.c.clock.output_instants(out)
            }
            fn time_invariant_at(&self, t: f64) -> bool {
                self.c.clock.time_invariant_at(t)
            }
            fn switching_event(&self, t: f64, q: &[f64], qd: &[f64]) -> Option<f64> {
                if self.c.clock.state_switch_pending(t) {
                    self.c
                        .clock
                        .sigma()
                        .map(|s| error_norm(q, qd, &self.c.q_d) - s)
                } else {
                    None
                }
            }
            fn latch_switch(&mut self, t_s: f64) {
                self.c.clock.latch(t_s);
            }
            fn switch_time(&self, t: f64) -> Option<f64> {
                self.c.clock.switch_time(t)
            }
            fn time_scale(&self) -> Option<(&dyn crate::mapping::TimeScale, f64)> {
                Some((&self.c.kappa, self.c.clock.t0()))
            }
        }
    };
}

/// Corollary 1, the gain-scheduled PD controller with gravity compensation (eqs. 24–26):
/// `u = P̃(t) q_e + D̃(t) q̇ + g(q)` with `P̃ = κ̇²(Δt) P`, `D̃ = κ̇(Δt) D + [κ̈(Δt)/κ̇(Δt)] M(q)` on
/// `[t0, t0 + τ)` and `P̃ = P`, `D̃ = D` afterwards; switching as in eq. 26p.
///
/// It equals [`super::PrescribedTime`] applied to [`super::PdGravity`] with gravity compensation.
#[derive(Debug, Clone)]
pub struct GainScheduledPd<P, K> {
    c: Common<P, K>,
}

impl<P: EulerLagrange, K: TimeScale> GainScheduledPd<P, K> {
    /// Builds the controller; `P`, `D` negative definite, `κ ∈ K1`, switching as in
    /// [`super::PrescribedTime::new`].
    pub fn new(
        model: P,
        p: DMatrix<f64>,
        d: DMatrix<f64>,
        q_d: &[f64],
        kappa: K,
        t0: f64,
        switching: Switching,
    ) -> Result<Self> {
        Ok(Self {
            c: Common::new(model, p, d, q_d, kappa, t0, switching)?,
        })
    }

    fn eval(&mut self, phase: Phase, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let (kd, ratio) = self.c.gains(phase);
        self.c.set_error(q);
        let c = &mut self.c;
        c.model.gravity(q, out);
        add_mat_vec(out, &c.p, &c.e, kd * kd);
        add_mat_vec(out, &c.d, qd, kd);
        if ratio != 0.0 {
            add_mass_times(&mut c.model, q, qd, ratio, &mut c.m, &mut c.mv, out);
        }
    }
}

controller_plumbing!(GainScheduledPd);

/// Corollary 2, the feedback-linearising PTC (eqs. A-3, 25_A, 26_A):
/// `u = C(q̇,q) q̇ + g(q) + M(q) (P̃(t) q_e + D̃(t) q̇)` with `P̃ = κ̇²(Δt) P`,
/// `D̃ = κ̇(Δt) D + [κ̈(Δt)/κ̇(Δt)] I` on `[t0, t0 + τ)` and `P̃ = P`, `D̃ = D` afterwards; switching
/// as in eq. 26p.
///
/// It equals [`super::PrescribedTime`] applied to [`super::ComputedTorque`].
#[derive(Debug, Clone)]
pub struct FeedbackLinearizingPtc<P, K> {
    c: Common<P, K>,
    a: Vec<f64>,
}

impl<P: EulerLagrange, K: TimeScale> FeedbackLinearizingPtc<P, K> {
    /// Builds the controller; `P`, `D` negative definite, `κ ∈ K1`, switching as in
    /// [`super::PrescribedTime::new`].
    pub fn new(
        model: P,
        p: DMatrix<f64>,
        d: DMatrix<f64>,
        q_d: &[f64],
        kappa: K,
        t0: f64,
        switching: Switching,
    ) -> Result<Self> {
        let n = q_d.len();
        if model.dof() != n {
            return Err(Error::dim("q_d", model.dof(), n));
        }
        Ok(Self {
            c: Common::new(model, p, d, q_d, kappa, t0, switching)?,
            a: vec![0.0; n],
        })
    }

    fn eval(&mut self, phase: Phase, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let (kd, ratio) = self.c.gains(phase);
        self.c.set_error(q);
        let c = &mut self.c;
        self.a.fill(0.0);
        add_mat_vec(&mut self.a, &c.p, &c.e, kd * kd);
        add_mat_vec(&mut self.a, &c.d, qd, kd);
        for (a, v) in self.a.iter_mut().zip(qd) {
            *a += ratio * v;
        }
        c.model.nonlinear_effects(q, qd, out);
        add_mass_times(&mut c.model, q, &self.a, 1.0, &mut c.m, &mut c.mv, out);
    }
}

controller_plumbing!(FeedbackLinearizingPtc);
