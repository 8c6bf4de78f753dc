//! The prescribed-time transform (eq. 19) with the switching of eqs. 26p–26pp.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::matrix::add_mass_times;
use super::switching::{Phase, SwitchClock, Switching};
use super::{Controller, ControllerStatus, FusedGains, FusedItc, FusedLaw, Itc, Simulated};
use crate::error::{Error, Result};
use crate::mapping::TimeScale;
use crate::plant::{EulerLagrange, TwoLinkTrig};
use nalgebra::{DMatrix, DVector};

/// `‖[q − q_d; q̇]‖`, the state test of eq. 26pp.
#[inline]
pub(crate) fn error_norm(q: &[f64], qd: &[f64], goal: &[f64]) -> f64 {
    let mut s = 0.0;
    for (q, g) in q.iter().zip(goal) {
        s += (q - g) * (q - g);
    }
    for v in qd {
        s += v * v;
    }
    s.sqrt()
}

/// The PTC of Theorem 1 (eq. 19) with the switching rule of eq. 26p, for any ITC `f`, any
/// time-scale function `κ ∈ K1(τ)` and any nominal model:
///
/// `h(q̇, q, t) = κ̇²(Δt) f(q̇/κ̇(Δt), q) + [κ̈(Δt)/κ̇(Δt)] M(q) q̇ + [1 − κ̇²(Δt)] g(q)`
///
/// with `Δt = t − t0` while the state is in `S(ε, σ)`, `Δt = Δt_s` once it has left (latched), and
/// `h = f(q̇, q)` for `t ≥ t0 + τ` when no switching happened. `M` and `g` come from the nominal
/// model, which the controller owns. Evaluation never allocates.
#[derive(Debug, Clone)]
pub struct PrescribedTime<P, F, K> {
    model: P,
    itc: F,
    kappa: K,
    clock: SwitchClock,
    goal: Vec<f64>,
    qd_scaled: Vec<f64>,
    m: DMatrix<f64>,
    g: DVector<f64>,
    status: ControllerStatus,
    /// The ITC written for a two-link nominal model's one-pass evaluation, if it can be.
    fused_itc: Option<FusedItc>,
}

impl<P: EulerLagrange, F: Itc<P>, K: TimeScale> PrescribedTime<P, F, K> {
    /// Builds the PTC. Checks that the model and the ITC have the same number of degrees of
    /// freedom, that `κ` is class K1 (Definition 1.2; its `τ` is the PTC's horizon), that `t0`
    /// is finite and that the switching parameters are admissible (`ε ∈ (0, τ)`, `σ ≥ 0`; state
    /// switching needs an ITC with a goal).
    pub fn new(model: P, itc: F, kappa: K, t0: f64, switching: Switching) -> Result<Self> {
        let n = model.dof();
        if itc.dof() != n {
            return Err(Error::dim("itc (degrees of freedom)", n, itc.dof()));
        }
        crate::mapping::check_k1(&kappa)?;
        let clock = SwitchClock::new(t0, kappa.tau(), switching)?;
        let goal = match itc.goal() {
            Some(g) => g.to_vec(),
            None if switching.sigma.is_some() => {
                return Err(Error::param(
                    "switching.sigma",
                    switching.sigma.unwrap_or_default(),
                    "unset: state switching needs an ITC with a goal q_d",
                ))
            }
            None => vec![0.0; n],
        };
        if goal.len() != n {
            return Err(Error::dim("itc goal q_d", n, goal.len()));
        }
        let fused_itc = fused_itc(&itc);
        Ok(Self {
            model,
            itc,
            kappa,
            clock,
            goal,
            qd_scaled: vec![0.0; n],
            m: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            status: ControllerStatus {
                kappa_dot: 1.0,
                ..Default::default()
            },
            fused_itc,
        })
    }

    /// The nominal model.
    #[must_use]
    pub fn model(&self) -> &P {
        &self.model
    }
    /// The nominal model, mutably.
    pub fn model_mut(&mut self) -> &mut P {
        &mut self.model
    }
    /// The ITC `f`.
    #[must_use]
    pub fn itc(&self) -> &F {
        &self.itc
    }
    /// The time-scale function `κ`.
    #[must_use]
    pub fn kappa(&self) -> &K {
        &self.kappa
    }
    /// The switching clock.
    #[must_use]
    pub fn clock(&self) -> &SwitchClock {
        &self.clock
    }
    /// The goal `q_d` used by the state test.
    #[must_use]
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }
    /// What the last evaluation used: `κ̇`, `κ̈/κ̇`, whether the gains are frozen, and `t_s`.
    #[must_use]
    pub fn status(&self) -> ControllerStatus {
        self.status
    }

    /// Starts a new manoeuvre at `t0` (e.g. when a robot controller is activated): the PTC then
    /// converges by `t0 + τ`. Clears the switching latch; does not allocate. Errors (field `t0`)
    /// unless `t0` is finite.
    pub fn restart(&mut self, t0: f64) -> Result<()> {
        self.clock.restart(t0)
    }

    /// Eq. 19's scaled branch, `κ̇² f(q̇/κ̇, q) + (κ̈/κ̇) M(q) q̇ + (1 − κ̇²) g(q)`, for any `n`.
    #[inline]
    fn scaled(&mut self, kd: f64, ratio: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let kd2 = kd * kd;
        let inv = 1.0 / kd;
        for (s, v) in self.qd_scaled.iter_mut().zip(qd) {
            *s = v * inv;
        }
        self.itc.torque(&mut self.model, q, &self.qd_scaled, out);
        for o in out.iter_mut() {
            *o *= kd2;
        }
        // `M(q) q̇` without forming `M` where the model can (URDF: O(n)), else through `M`
        // (`g` serves as its scratch before it receives `g(q)`).
        add_mass_times(
            &mut self.model,
            q,
            qd,
            ratio,
            &mut self.m,
            self.g.as_mut_slice(),
            out,
        );
        self.model.gravity(q, self.g.as_mut_slice());
        let gk = 1.0 - kd2;
        for (o, g) in out.iter_mut().zip(self.g.iter()) {
            *o += gk * g;
        }
    }

    /// [`Self::scaled`] for `N` degrees of freedom known at compile time: the same operations
    /// in the same order (bit-identical results) on stack arrays, unrolled, without bounds checks.
    #[inline]
    fn scaled_fixed<const N: usize>(
        &mut self,
        kd: f64,
        ratio: f64,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) {
        if qd.len() != N || out.len() != N {
            return self.scaled(kd, ratio, q, qd, out);
        }
        let (Ok(qd), Ok(out)) = (<&[f64; N]>::try_from(qd), <&mut [f64; N]>::try_from(out)) else {
            return;
        };
        if self.m.len() != N * N {
            return self.scaled(kd, ratio, q, qd, out);
        }
        let qs = scaled_velocity(kd, qd);
        self.itc.torque(&mut self.model, q, &qs, out);
        self.model.mass_matrix(q, &mut self.m);
        let mut g = [0.0; N];
        self.model.gravity(q, &mut g);
        eq19_fixed(kd, ratio, qd, self.m.as_slice(), &g, out);
    }

    /// The branch of eq. 19 / 26p in `phase` (`κ̇` and `κ̈/κ̇` evaluated), recorded in the
    /// status.
    #[inline]
    fn gains(&mut self, phase: Phase) -> FusedGains {
        let gains = match phase {
            Phase::Final => {
                self.status.kappa_dot = 1.0;
                self.status.kddot_over_kdot = 0.0;
                self.status.switched = true;
                FusedGains::Itc
            }
            Phase::Scaled { dt, frozen } => {
                let e = self.kappa.eval(dt);
                let kd = e.kd;
                let ratio = e.kdd / e.kd;
                self.status.kappa_dot = kd;
                self.status.kddot_over_kdot = ratio;
                self.status.switched = frozen;
                FusedGains::Scaled { kd, ratio }
            }
        };
        self.status.t_switch = self.clock.t_switch();
        gains
    }

    /// Eq. 19 / 26p evaluated in the given branch (in one pass for a two-link nominal model
    /// and an ITC that can be written so: the same bits).
    #[inline]
    fn eval_phase(&mut self, phase: Phase, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let gains = self.gains(phase);
        if fused_torque(&self.model, self.fused_itc.as_ref(), gains, q, qd, out) {
            return;
        }
        match gains {
            FusedGains::Itc => self.itc.torque(&mut self.model, q, qd, out),
            FusedGains::Scaled { kd, ratio } => match self.goal.len() {
                1 => self.scaled_fixed::<1>(kd, ratio, q, qd, out),
                2 => self.scaled_fixed::<2>(kd, ratio, q, qd, out),
                3 => self.scaled_fixed::<3>(kd, ratio, q, qd, out),
                _ => self.scaled(kd, ratio, q, qd, out),
            },
        }
    }
}

impl<P: EulerLagrange, F: Itc<P>, K: TimeScale> Controller for PrescribedTime<P, F, K> {
    fn dof(&self) -> usize {
        self.goal.len()
    }
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let en = if self.clock.sigma().is_some() {
            error_norm(q, qd, &self.goal)
        } else {
            f64::INFINITY
        };
        let phase = self.clock.update(t, en);
        self.eval_phase(phase, q, qd, out);
    }
    fn reset(&mut self) {
        self.clock.reset();
    }
}

impl<P: EulerLagrange, F: Itc<P>, K: TimeScale> Simulated for PrescribedTime<P, F, K> {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let phase = self.clock.phase(t);
        self.eval_phase(phase, q, qd, out);
    }
    fn model_mut(&mut self) -> Option<&mut dyn EulerLagrange> {
        Some(&mut self.model)
    }
    fn kinks(&self, out: &mut [f64; 2]) -> usize {
        self.clock.kinks(out)
    }
    fn output_instants(&self, out: &mut [f64; 2]) -> usize {
        self.clock.output_instants(out)
    }
    fn time_invariant_at(&self, t: f64) -> bool {
        self.clock.time_invariant_at(t)
    }
    fn switching_event(&self, t: f64, q: &[f64], qd: &[f64]) -> Option<f64> {
        if self.clock.state_switch_pending(t) {
            self.clock
                .sigma()
                .map(|s| error_norm(q, qd, &self.goal) - s)
        } else {
            None
        }
    }
    fn latch_switch(&mut self, t_s: f64) {
        self.clock.latch(t_s);
    }
    fn switch_time(&self, t: f64) -> Option<f64> {
        self.clock.switch_time(t)
    }
    fn fused_two_link(&self) -> Option<FusedLaw> {
        fused_law(&self.model, self.fused_itc)
    }
    #[inline]
    fn fused_gains(&mut self, t: f64) -> Option<FusedGains> {
        let phase = self.clock.phase(t);
        Some(self.gains(phase))
    }
    fn time_scale(&self) -> Option<(&dyn TimeScale, f64)> {
        Some((&self.kappa, self.clock.t0()))
    }
}

/// The ITC written for a two-link model's one-pass evaluation, if it can be.
fn fused_itc<P: EulerLagrange, F: Itc<P>>(itc: &F) -> Option<FusedItc> {
    let mut f = FusedItc::default();
    (itc.dof() == 2 && itc.fuse_into(&mut f)).then_some(f)
}

/// The fused law of a two-link nominal model (its constants read now: the model may have been
/// replaced through `model_mut`) and a fused ITC.
fn fused_law<P: EulerLagrange>(model: &P, itc: Option<FusedItc>) -> Option<FusedLaw> {
    Some(FusedLaw {
        model: model.two_link_constants()?,
        itc: itc?,
    })
}

/// Writes the law's torque in the branch `gains` in one pass, if the model and the ITC allow
/// it and the slices have two entries; `false` (nothing written) otherwise.
#[inline]
fn fused_torque<P: EulerLagrange>(
    model: &P,
    itc: Option<&FusedItc>,
    gains: FusedGains,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) -> bool {
    let (Some(itc), [q1, q2], [v1, v2], [o1, o2]) = (itc, q, qd, out) else {
        return false;
    };
    let Some(model) = model.two_link_constants() else {
        return false;
    };
    let law = FusedLaw { model, itc: *itc };
    let trig = TwoLinkTrig::new(*q1, *q2);
    [*o1, *o2] = law.torque(gains, &trig, &[*q1, *q2], &[*v1, *v2]);
    true
}

/// An ITC run on its own as a [`Controller`] (`u = f(q̇, q)` for all `t`; time-invariant, without
/// kinks or switching).
#[derive(Debug, Clone)]
pub struct ItcController<P, F> {
    model: P,
    itc: F,
    fused_itc: Option<FusedItc>,
}

impl<P: EulerLagrange, F: Itc<P>> ItcController<P, F> {
    /// Wraps an ITC and its nominal model; their degrees of freedom must agree.
    pub fn new(model: P, itc: F) -> Result<Self> {
        if itc.dof() != model.dof() {
            return Err(Error::dim(
                "itc (degrees of freedom)",
                model.dof(),
                itc.dof(),
            ));
        }
        let fused_itc = fused_itc(&itc);
        Ok(Self {
            model,
            itc,
            fused_itc,
        })
    }
    /// The ITC.
    #[must_use]
    pub fn itc(&self) -> &F {
        &self.itc
    }
    /// The nominal model.
    #[must_use]
    pub fn model(&self) -> &P {
        &self.model
    }
}

impl<P: EulerLagrange, F: Itc<P>> Controller for ItcController<P, F> {
    fn dof(&self) -> usize {
        self.model.dof()
    }
    fn torque(&mut self, _t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let fused = self.fused_itc.as_ref();
        if !fused_torque(&self.model, fused, FusedGains::Itc, q, qd, out) {
            self.itc.torque(&mut self.model, q, qd, out);
        }
    }
}

impl<P: EulerLagrange, F: Itc<P>> Simulated for ItcController<P, F> {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.torque(t, q, qd, out);
    }
    fn model_mut(&mut self) -> Option<&mut dyn EulerLagrange> {
        Some(&mut self.model)
    }
    fn time_invariant_at(&self, _t: f64) -> bool {
        true
    }
    fn fused_two_link(&self) -> Option<FusedLaw> {
        fused_law(&self.model, self.fused_itc)
    }
    fn fused_gains(&mut self, _t: f64) -> Option<FusedGains> {
        Some(FusedGains::Itc)
    }
}

/// The ITC's argument in eq. 19, `q̇/κ̇`, on fixed-size storage.
#[inline]
pub(crate) fn scaled_velocity<const N: usize>(kd: f64, qd: &[f64; N]) -> [f64; N] {
    let inv = 1.0 / kd;
    core::array::from_fn(|i| qd[i] * inv)
}

/// The rest of eq. 19 on fixed-size storage, with `out` holding the ITC's `f(q̇/κ̇, q)` on entry:
/// `out ← κ̇² out + (κ̈/κ̇) M(q) q̇ + (1 − κ̇²) g(q)`; `m` is `M(q)` column-major (`N × N`
/// values), `ratio` is `κ̈/κ̇`. The one evaluation of these terms for every fixed-size path
/// ([`PrescribedTime`] for 1–3 degrees of freedom, [`super::fixed::FixedPrescribedTime`]).
#[inline]
pub(crate) fn eq19_fixed<const N: usize>(
    kd: f64,
    ratio: f64,
    qd: &[f64; N],
    m: &[f64],
    g: &[f64; N],
    out: &mut [f64; N],
) {
    let kd2 = kd * kd;
    for o in out.iter_mut() {
        *o *= kd2;
    }
    for j in 0..N {
        let xj = qd[j] * ratio;
        let col = &m[j * N..(j + 1) * N];
        for i in 0..N {
            out[i] += col[i] * xj;
        }
    }
    let gk = 1.0 - kd2;
    for i in 0..N {
        out[i] += gk * g[i];
    }
}

#[cfg(test)]
mod tests {
    use crate::control::{
        Compose, Itc, JointLimit, JointLimits, PdGravity, PrescribedTime, Switching,
    };
    use crate::mapping::{FractionalPolynomial, TimeScale};
    use crate::plant::TwoLinkPaper;

    /// Eq. 19's branch on stack arrays is bit-identical to the dynamic-size one, and so is the
    /// PD + g term under it.
    #[test]
    fn fixed_size_branch_equals_the_dynamic_one() {
        let jl = JointLimits::new(
            2,
            vec![JointLimit {
                joint: 1,
                q_min: -0.05,
                q_max: 0.05,
                rho: 0.01,
                eta: 1e-9,
            }],
        )
        .unwrap();
        let pd = PdGravity::diagonal(&[-0.1, -0.2], &[-1.0, -0.7], &[1.5, 0.0], true).unwrap();
        let kappa = FractionalPolynomial::paper_example();
        let mut c = PrescribedTime::new(
            TwoLinkPaper::default(),
            pd.clone().plus(jl),
            kappa.clone(),
            0.0,
            Switching::time(1.0),
        )
        .unwrap();
        let mut model = TwoLinkPaper::default();
        let mut pd = pd;
        for k in 0..300 {
            let t = 0.0631 * k as f64;
            let x = k as f64 * 0.41;
            let q = [1.2 * x.sin(), 0.045 * (1.3 * x).cos()];
            let qd = [0.3 * x.cos(), -0.2 * x.sin()];
            let e = kappa.eval(t);
            let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
            c.scaled_fixed::<2>(e.kd, e.kdd / e.kd, &q, &qd, &mut a);
            c.scaled(e.kd, e.kdd / e.kd, &q, &qd, &mut b);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "t = {t}");
            assert!(a.iter().all(|v| v.is_finite()));
            let (mut a, mut b) = ([0.5; 2], [0.5; 2]);
            pd.add_torque_fixed::<2, _>(&mut model, &q, &qd, &mut a);
            pd.add_torque_dyn(&mut model, &q, &qd, &mut b);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "t = {t}");
            Itc::<TwoLinkPaper>::add_torque(&mut pd, &mut model, &q, &qd, &mut b);
            assert_ne!(a, b, "the PD + g term was added");
        }
    }
}
