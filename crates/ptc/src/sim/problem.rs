//! The closed-loop problem `M(q)q̈ + C(q̇,q)q̇ + g(q) = h(q̇, q, t) + d(t)` (eqs. 1–2 with the
//! control law `u = h`) as an ODE `ẏ = F(t, y)` for the integrators ([`ClosedLoop`]).

use super::disturbance::Disturbance;
use super::integrate::OdeSystem;
use crate::control::{FusedLaw, Simulated};
use crate::error::{Error, Result};
use crate::plant::{EulerLagrange, ForwardDynamics, TwoLinkConstants, TwoLinkTrig};

/// A fused two-link loop ([`ClosedLoop::rhs_two_link`]): the plant's constants and the law.
#[derive(Clone, Copy)]
struct Fused {
    plant: TwoLinkConstants,
    law: FusedLaw,
    /// The law's nominal model is the plant (the same constants).
    same_model: bool,
    /// `u`, `d` and the state of the last evaluation when the fused path made it
    /// ([`ClosedLoop::last_fused`]), in place of the loop's buffers of any length.
    u: [f64; 2],
    d: [f64; 2],
    last_y: [f64; 4],
}

/// The closed loop as an ODE `y = [q; q̇]`, `ẏ = [q̇; M⁻¹(h + d − C q̇ − g)]`.
pub struct ClosedLoop<'a, Pl: ?Sized, C: ?Sized, D: ?Sized> {
    plant: &'a mut Pl,
    pub(super) controller: &'a mut C,
    pub(super) disturbance: &'a D,
    fd: ForwardDynamics,
    u: Vec<f64>,
    d: Vec<f64>,
    /// `ḋ` (for `∂F/∂t`).
    d_rate: Vec<f64>,
    tau: Vec<f64>,
    /// Set when an evaluation met an inertia matrix that is not positive definite.
    pub(super) singular: bool,
    /// `(t, y)` of the last evaluation of `u` and `d`, to reuse them at the same point.
    last_t: f64,
    last_y: Vec<f64>,
    /// A built-in two-link plant under a controller of a two-link nominal model that can be
    /// evaluated in one pass.
    fused: Option<Fused>,
    /// The last evaluation's `u`, `d` and state are the fused loop's ([`Fused::u`]), not those
    /// of the buffers `u`, `d` and `last_y`.
    last_fused: bool,
    /// The plant and the controller's nominal model are one robot (one shared URDF model): the
    /// plant takes over the kinematics the law computed at `q`
    /// ([`EulerLagrange::adopt_kinematics`]).
    share_kinematics: bool,
}

impl<'a, Pl: EulerLagrange + ?Sized, C: Simulated + ?Sized, D: Disturbance + ?Sized>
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
        let fused = plant
            .two_link_constants()
            .zip(controller.fused_two_link())
            .filter(|_| n == 2)
            .map(|(plant, law)| Fused {
                plant,
                law,
                same_model: plant == law.model,
                u: [0.0; 2],
                d: [0.0; 2],
                last_y: [f64::NAN; 4],
            });
        let share_kinematics = match (
            plant.as_robot(),
            controller.model_mut().and_then(|m| m.as_robot()),
        ) {
            (Some(a), Some(b)) => alloc::sync::Arc::ptr_eq(a.model(), b.model()),
            _ => false,
        };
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
            fused,
            last_fused: false,
            share_kinematics,
        })
    }

    /// Degrees of freedom.
    pub(super) fn n(&self) -> usize {
        self.u.len()
    }

    /// Evaluates `u` and `d` at `(t, y)` into the internal buffers and returns them.
    #[inline]
    pub fn inputs(&mut self, t: f64, y: &[f64]) -> (&[f64], &[f64]) {
        if !self.at_last_point(t, y) {
            self.eval_inputs(t, y);
        }
        let (u, d, _) = self.last_evaluation();
        (u, d)
    }

    /// `u`, `d` and the state of the last evaluation: the fused loop's arrays or the buffers,
    /// whichever it wrote ([`Self::last_fused`]).
    #[inline]
    fn last_evaluation(&self) -> (&[f64], &[f64], &[f64]) {
        match &self.fused {
            Some(f) if self.last_fused => (&f.u, &f.d, &f.last_y),
            _ => (&self.u, &self.d, &self.last_y),
        }
    }

    /// Whether `(t, y)` is the last evaluation's point, bit for bit (4 states compared at once).
    #[inline]
    fn at_last_point(&self, t: f64, y: &[f64]) -> bool {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        if !same(t, self.last_t) {
            return false;
        }
        let (_, _, last) = self.last_evaluation();
        match (y, last) {
            (&[a, b, c, d], &[e, f, g, h]) => {
                // `&` rather than `&&`: one branch for the four comparisons
                same(a, e) & same(b, f) & same(c, g) & same(d, h)
            }
            _ => y.len() == last.len() && y.iter().zip(last).all(|(a, b)| same(*a, *b)),
        }
    }

    /// Evaluates `u` and `d` at `(t, y)` into the internal buffers.
    #[inline(never)]
    fn eval_inputs(&mut self, t: f64, y: &[f64]) {
        if self.fused_inputs(t, y) {
            return;
        }
        let n = self.n();
        self.controller
            .torque_frozen(t, &y[..n], &y[n..], &mut self.u);
        self.disturbance.eval(t, &mut self.d);
        self.last_t = t;
        self.last_y.copy_from_slice(y);
        self.last_fused = false;
    }

    /// [`Self::eval_inputs`] for a fused two-link loop ([`Self::rhs_two_link`]): the law from
    /// the fused gains and one set of `sin`/`cos` values, the same bits as the controller's
    /// `torque_frozen`. `false` (nothing written) where the loop is not fused, the controller
    /// gives no fused branch at `t` or a length is not 2.
    #[inline]
    fn fused_inputs(&mut self, t: f64, y: &[f64]) -> bool {
        let Self {
            fused: Some(Fused {
                law, u, d, last_y, ..
            }),
            controller,
            disturbance,
            last_t,
            last_fused,
            ..
        } = self
        else {
            return false;
        };
        let Ok(&[q1, q2, v1, v2]) = <&[f64; 4]>::try_from(y) else {
            return false;
        };
        let Some(gains) = controller.fused_gains(t) else {
            return false;
        };
        let trig = TwoLinkTrig::new(q1, q2);
        *u = law.torque(gains, &trig, &[q1, q2], &[v1, v2]);
        disturbance.eval(t, d);
        *last_t = t;
        *last_y = [q1, q2, v1, v2];
        *last_fused = true;
        true
    }

    /// `F(t, y)` for any `n`.
    fn rhs_dyn(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.n();
        let (q, qd) = y.split_at(n);
        self.controller.torque_frozen(t, q, qd, &mut self.u);
        self.disturbance.eval(t, &mut self.d);
        self.last_t = t;
        self.last_y.copy_from_slice(y);
        self.last_fused = false;
        for i in 0..n {
            self.tau[i] = self.u[i] + self.d[i];
        }
        self.adopt_kinematics(q);
        dy[..n].copy_from_slice(qd);
        if !self
            .fd
            .acceleration(self.plant, q, qd, &self.tau, &mut dy[n..])
        {
            self.singular = true;
            dy[n..].fill(f64::NAN);
        }
    }
    /// [`Self::rhs_dyn`] for `N` degrees of freedom known at compile time: the same operations
    /// in the same order (bit-identical results) on stack arrays.
    #[inline]
    fn rhs_fixed<const N: usize>(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        if y.len() != 2 * N || dy.len() != 2 * N || self.last_y.len() != 2 * N {
            return self.rhs_dyn(t, y, dy);
        }
        let (q, qd) = y.split_at(N);
        self.controller.torque_frozen(t, q, qd, &mut self.u);
        self.disturbance.eval(t, &mut self.d);
        self.last_t = t;
        for (l, v) in self.last_y.iter_mut().zip(y) {
            *l = *v;
        }
        self.last_fused = false;
        let (Ok(u), Ok(d)) = (
            <&[f64; N]>::try_from(&self.u[..]),
            <&[f64; N]>::try_from(&self.d[..]),
        ) else {
            return self.rhs_dyn(t, y, dy);
        };
        let tau: [f64; N] = std::array::from_fn(|i| u[i] + d[i]);
        self.adopt_kinematics(q);
        let (dq, dqd) = dy.split_at_mut(N);
        for (o, v) in dq.iter_mut().zip(qd) {
            *o = *v;
        }
        if !self
            .fd
            .acceleration_fixed::<N, _>(self.plant, q, qd, &tau, dqd)
        {
            self.singular = true;
            dqd.fill(f64::NAN);
        }
    }

    /// [`Self::rhs_fixed`] for a two-link plant and a fused law (`fused`): the plant's and the
    /// nominal model's `M`, `g` and `C q̇ + g`, the ITC and eq. 19 from one set of `sin`/`cos`
    /// values, with the operations of the separate evaluations in their order (bit-identical
    /// results). `false` (nothing written) if the loop is not fused, the controller gives no
    /// fused branch at `t` or a length is not 2.
    #[inline]
    fn rhs_two_link(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> bool {
        // the fields borrowed apart, so that the constants are read in place
        let Self {
            fused:
                Some(Fused {
                    plant,
                    law,
                    same_model,
                    u,
                    d,
                    last_y,
                }),
            controller,
            disturbance,
            last_t,
            last_fused,
            singular,
            ..
        } = self
        else {
            return false;
        };
        let (Ok(&[q1, q2, v1, v2]), Ok(dy)) =
            (<&[f64; 4]>::try_from(y), <&mut [f64; 4]>::try_from(dy))
        else {
            return false;
        };
        let Some(gains) = controller.fused_gains(t) else {
            return false;
        };
        let (q, qd) = ([q1, q2], [v1, v2]);
        let trig = TwoLinkTrig::new(q1, q2);
        // the plant's `M(q)` and `g(q)`, the nominal model's too where it is the plant (the
        // same constants: the same bits, computed once)
        let (m, g) = (plant.mass(&trig), plant.gravity(&trig));
        *u = if *same_model {
            law.torque_given(gains, &trig, &m, &g, &q, &qd)
        } else {
            law.torque(gains, &trig, &q, &qd)
        };
        disturbance.eval(t, d);
        *last_t = t;
        *last_y = [q1, q2, v1, v2];
        *last_fused = true;
        let tau = [u[0] + d[0], u[1] + d[1]];
        let [a1, a2] = plant
            .acceleration_given(&trig, &m, &g, &qd, &tau)
            .unwrap_or_else(|| {
                *singular = true;
                [f64::NAN; 2]
            });
        *dy = [v1, v2, a1, a2];
        true
    }

    /// The plant takes over the kinematics the controller's model holds for `q`, where they are one
    /// robot ([`Self::share_kinematics`]): the same values, computed once.
    #[inline]
    fn adopt_kinematics(&mut self, q: &[f64]) {
        if self.share_kinematics {
            if let Some(m) = self.controller.model_mut() {
                self.plant.adopt_kinematics(m, q);
            }
        }
    }

    /// Forgets the last evaluation (the controller's state changed, e.g. a latched switch).
    pub(super) fn invalidate(&mut self) {
        self.last_t = f64::NAN;
    }
}

impl<Pl: EulerLagrange + ?Sized, C: Simulated + ?Sized, D: Disturbance + ?Sized> OdeSystem
    for ClosedLoop<'_, Pl, C, D>
{
    fn dim(&self) -> usize {
        2 * self.n()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        match self.n() {
            1 => self.rhs_fixed::<1>(t, y, dy),
            2 => {
                if !self.rhs_two_link(t, y, dy) {
                    self.rhs_fixed::<2>(t, y, dy)
                }
            }
            3 => self.rhs_fixed::<3>(t, y, dy),
            _ => self.rhs_dyn(t, y, dy),
        }
    }
    /// The controller's time scale ([`Simulated::time_scale`]).
    fn time_scale(&self) -> Option<(&dyn crate::mapping::TimeScale, f64)> {
        self.controller.time_scale()
    }
    /// The disturbance's table ([`Disturbance::table`]): `F(t, y) = f(y) + [0; M(q)⁻¹ d(t)]`
    /// wherever the controller is time-invariant ([`OdeSystem::forcing_gain`] checks that).
    fn forcing_table(&self) -> Option<(&[f64], &[f64])> {
        self.disturbance.table()
    }
    /// `M(q)⁻¹` by columns, where the controller is time-invariant from `t` on.
    fn forcing_gain(&mut self, t: f64, y: &[f64], b: &mut [f64]) -> bool {
        let n = self.n();
        if b.len() != n * n || y.len() != 2 * n || !self.controller.time_invariant_at(t) {
            return false;
        }
        if let (Some(Fused { plant, .. }), [q1, q2, ..]) = (&self.fused, y) {
            let trig = TwoLinkTrig::new(*q1, *q2);
            let (Some(c1), Some(c2)) = (
                plant.solve_mass(&trig, &[1.0, 0.0]),
                plant.solve_mass(&trig, &[0.0, 1.0]),
            ) else {
                return false;
            };
            b.copy_from_slice(&[c1[0], c1[1], c2[0], c2[1]]);
            return b.iter().all(|v| v.is_finite());
        }
        // `tau` is scratch between evaluations: the unit vectors
        for j in 0..n {
            self.tau.fill(0.0);
            self.tau[j] = 1.0;
            if !self
                .fd
                .solve_mass(self.plant, &y[..n], &self.tau, &mut b[j * n..(j + 1) * n])
            {
                return false;
            }
        }
        b.iter().all(|v| v.is_finite())
    }
    /// `∂F/∂t = [0; M(q)⁻¹·ḋ(t)]` where the controller is time-invariant
    /// ([`Simulated::time_invariant_at`]) and the disturbance gives its rate; else `false`.
    fn time_derivative(&mut self, t: f64, y: &[f64], dfdt: &mut [f64]) -> bool {
        let n = self.n();
        if !self.controller.time_invariant_at(t) || !self.disturbance.rate(t, &mut self.d_rate) {
            return false;
        }
        dfdt[..n].fill(0.0);
        if let (Some(Fused { plant, .. }), [q1, q2, ..], [r1, r2], [_, _, a1, a2]) =
            (&self.fused, y, &self.d_rate[..], &mut *dfdt)
        {
            // M(q)⁻¹ ḋ from the constants of the two-link plant
            let trig = TwoLinkTrig::new(*q1, *q2);
            [*a1, *a2] = plant.solve_mass(&trig, &[*r1, *r2]).unwrap_or_else(|| {
                self.singular = true;
                [f64::NAN; 2]
            });
            return true;
        }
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

#[cfg(test)]
mod tests {
    use super::ClosedLoop;
    use crate::control::{Compose, JointLimit, JointLimits, PdGravity, PrescribedTime, Switching};
    use crate::mapping::FractionalPolynomial;
    use crate::plant::{TwoLinkPaper, TwoLinkPlanar};
    use crate::sim::disturbance::{integrated_noise, NoiseModel};

    /// The fixed-size right-hand side (eq. 19 branch, PD + g, forward dynamics on stack arrays)
    /// is bit-identical to the dynamic-size one along the gain schedule, before and after the
    /// switch, on both two-link models and with the joint-limit potential active.
    #[test]
    fn fixed_size_path_equals_the_dynamic_one() {
        let d =
            integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 30.0, 7).unwrap();
        let limits = || {
            JointLimits::new(
                2,
                vec![JointLimit {
                    joint: 1,
                    q_min: -0.05,
                    q_max: 0.05,
                    rho: 0.01,
                    eta: 1e-9,
                }],
            )
            .unwrap()
        };
        let pd = || PdGravity::diagonal(&[-0.1, -0.2], &[-1.0, -0.7], &[1.5, 0.0], true).unwrap();
        macro_rules! check {
            ($plant:expr) => {{
                let mut plant = $plant;
                // hidden from the one-pass evaluation, which has a test of its own
                let mut c = PrescribedTime::new(
                    $plant,
                    NoFuse(pd().plus(limits())),
                    FractionalPolynomial::paper_example(),
                    0.0,
                    Switching::time(1.0),
                )
                .unwrap();
                let mut sys = ClosedLoop::new(&mut plant, &mut c, &d).unwrap();
                let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
                let mut checked = 0;
                for k in 0..400 {
                    let t = 0.0713 * k as f64;
                    let x = k as f64 * 0.37;
                    let y = [
                        1.2 * x.sin(),
                        0.045 * (1.3 * x).cos(),
                        0.3 * x.cos(),
                        -0.2 * x.sin(),
                    ];
                    sys.rhs_fixed::<2>(t, &y, &mut a);
                    sys.rhs_dyn(t, &y, &mut b);
                    assert_eq!(
                        a.map(f64::to_bits),
                        b.map(f64::to_bits),
                        "t = {t}, y = {y:?}"
                    );
                    checked += usize::from(a.iter().all(|v| v.is_finite()));
                }
                assert_eq!(checked, 400);
            }};
        }
        check!(TwoLinkPaper::default());
        check!(TwoLinkPlanar::paper());
    }

    /// An ITC that hides that it could be fused: the reference for the one-pass evaluations.
    #[derive(Clone)]
    struct NoFuse<F>(F);
    impl<P: crate::plant::EulerLagrange + ?Sized, F: crate::control::Itc<P>> crate::control::Itc<P>
        for NoFuse<F>
    {
        fn dof(&self) -> usize {
            self.0.dof()
        }
        fn goal(&self) -> Option<&[f64]> {
            self.0.goal()
        }
        fn add_torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]) {
            self.0.add_torque(model, q, qd, out)
        }
    }

    /// The one-pass evaluation of two-link models (plant, nominal model, ITC and eq. 19 from one
    /// set of `sin`/`cos` values) is bit-identical to the separate evaluations, in the closed
    /// loop's right-hand side and `∂F/∂t` and in the controller's own torque, and leaves the
    /// controller's status as they do: both models as plant and as nominal model, PTC (scaled,
    /// frozen and final branches, with and without switching) and ITC controllers, PD with and
    /// without gravity compensation and computed torque, with the joint-limit potential active on
    /// either joint; laws it cannot write are not fused.
    #[test]
    fn fused_two_link_path_equals_the_separate_evaluations() {
        use crate::control::{Controller, Itc, ItcController, Simulated};
        use crate::plant::EulerLagrange;
        let d =
            integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 30.0, 7).unwrap();
        let limit = |joint| JointLimit {
            joint,
            q_min: -0.05,
            q_max: 0.05,
            rho: 0.01,
            eta: 1e-9,
        };
        let pd = |gc| PdGravity::diagonal(&[-0.1, -0.2], &[-1.0, -0.7], &[0.03, 0.0], gc).unwrap();
        let states = |k: usize| {
            let x = k as f64 * 0.37;
            [
                0.045 * x.sin(),
                0.045 * (1.3 * x).cos(),
                0.3 * x.cos(),
                -0.2 * x.sin(),
            ]
        };
        trait StatusOf {
            fn status_of(&self) -> Option<crate::control::ControllerStatus>;
        }
        impl<P: EulerLagrange, F: Itc<P>, K: crate::mapping::TimeScale> StatusOf
            for PrescribedTime<P, F, K>
        {
            fn status_of(&self) -> Option<crate::control::ControllerStatus> {
                Some(self.status())
            }
        }
        impl<P, F> StatusOf for ItcController<P, F> {
            fn status_of(&self) -> Option<crate::control::ControllerStatus> {
                None
            }
        }
        fn ptc<P: EulerLagrange, F: Itc<P>>(
            model: P,
            itc: F,
            switching: Switching,
        ) -> PrescribedTime<P, F, FractionalPolynomial> {
            PrescribedTime::new(
                model,
                itc,
                FractionalPolynomial::paper_example(),
                0.0,
                switching,
            )
            .unwrap()
        }
        fn itc_only<P: EulerLagrange, F: Itc<P>>(
            model: P,
            itc: F,
            _: Switching,
        ) -> ItcController<P, F> {
            ItcController::new(model, itc).unwrap()
        }
        let (mut fused_runs, mut same_models, mut time_derivatives) = (0, 0, 0);
        macro_rules! compare {
            ($plant:expr, $make:ident, $model:expr, $itc:expr, $switching:expr) => {{
                let (mut plant, mut plant_ref) = ($plant, $plant);
                let mut c = $make($model, $itc, $switching);
                let mut c_ref = $make($model, NoFuse($itc), $switching);
                assert!(c.fused_two_link().is_some() && c_ref.fused_two_link().is_none());
                let mut sys = ClosedLoop::new(&mut plant, &mut c, &d).unwrap();
                let mut sys_ref = ClosedLoop::new(&mut plant_ref, &mut c_ref, &d).unwrap();
                assert!(sys.fused.is_some() && sys_ref.fused.is_none());
                fused_runs += 1;
                // the nominal model is the plant: its `M` and `g` are the plant's
                same_models += usize::from(sys.fused.is_some_and(|f| f.same_model));
                let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
                let (mut u, mut u_ref) = ([0.0; 2], [0.0; 2]);
                for k in 0..300 {
                    // across the gain schedule, the switch at 19 s and beyond τ = 20 s
                    let t = 0.0713 * k as f64;
                    let y = states(k);
                    crate::sim::integrate::OdeSystem::rhs(&mut sys, t, &y, &mut a);
                    crate::sim::integrate::OdeSystem::rhs(&mut sys_ref, t, &y, &mut b);
                    assert_eq!(
                        a.map(f64::to_bits),
                        b.map(f64::to_bits),
                        "t = {t}, y = {y:?}"
                    );
                    assert!(a.iter().all(|v| v.is_finite()));
                    assert_eq!(sys.controller.status_of(), sys_ref.controller.status_of());
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    // the inputs at the point just evaluated: those of that evaluation
                    assert!(sys.at_last_point(t, &y) && sys.last_fused);
                    let (u_hit, d_hit) = sys.inputs(t, &y);
                    let got = [u_hit, d_hit].concat();
                    let (u_hit, d_hit) = sys_ref.inputs(t, &y);
                    assert_eq!(bits(&got), bits(&[u_hit, d_hit].concat()), "t = {t}");
                    // after an evaluation by the general path, its buffers hold the inputs
                    let y_gen = states(k + 2000);
                    sys.rhs_fixed::<2>(t, &y_gen, &mut a);
                    assert!(!sys.last_fused);
                    let (u_gen, d_gen) = sys.inputs(t, &y_gen);
                    let got = [u_gen, d_gen].concat();
                    let (u_gen, d_gen) = sys_ref.inputs(t, &y_gen);
                    assert_eq!(bits(&got), bits(&[u_gen, d_gen].concat()), "t = {t}");
                    // the inputs `u` and `d` alone, at a point not evaluated before
                    let y_new = states(k + 1000);
                    let (u_new, d_new) = sys.inputs(t, &y_new);
                    let got = [u_new, d_new].concat();
                    let (u_old, d_old) = sys_ref.inputs(t, &y_new);
                    let want = [u_old, d_old].concat();
                    assert_eq!(bits(&got), bits(&want), "t = {t}, y = {y_new:?}");
                    assert_eq!(sys.controller.status_of(), sys_ref.controller.status_of());
                    // the controller's own torque, in the simulation and in real time
                    sys.controller.torque_frozen(t, &y[..2], &y[2..], &mut u);
                    sys_ref
                        .controller
                        .torque_frozen(t, &y[..2], &y[2..], &mut u_ref);
                    assert_eq!(u.map(f64::to_bits), u_ref.map(f64::to_bits), "t = {t}");
                    sys.controller.torque(t, &y[..2], &y[2..], &mut u);
                    sys_ref.controller.torque(t, &y[..2], &y[2..], &mut u_ref);
                    assert_eq!(u.map(f64::to_bits), u_ref.map(f64::to_bits), "t = {t}");
                    assert_eq!(sys.controller.status_of(), sys_ref.controller.status_of());
                    // ∂F/∂t where the law is time-invariant: M⁻¹ ḋ from the constants
                    let separate = crate::sim::integrate::OdeSystem::time_derivative(
                        &mut sys_ref,
                        t,
                        &y,
                        &mut b,
                    );
                    let together =
                        crate::sim::integrate::OdeSystem::time_derivative(&mut sys, t, &y, &mut a);
                    assert_eq!(separate, together);
                    if together {
                        time_derivatives += 1;
                        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "t = {t}");
                    }
                }
            }};
        }
        for gc in [true, false] {
            for j in [0, 1] {
                let lim = || JointLimits::new(2, vec![limit(j)]).unwrap();
                let time = || Switching::time(1.0);
                let paper = TwoLinkPaper::default;
                let planar = TwoLinkPlanar::paper;
                compare!(paper(), ptc, paper(), pd(gc).plus(lim()), time());
                compare!(planar(), ptc, paper(), pd(gc).plus(lim()), time());
                compare!(paper(), ptc, planar(), pd(gc).plus(lim()), time());
                compare!(planar(), itc_only, planar(), pd(gc).plus(lim()), time());
            }
            // no switching: eq. 19's final branch (u = f) from τ on
            let none = Switching::none();
            compare!(
                TwoLinkPaper::default(),
                ptc,
                TwoLinkPaper::default(),
                pd(gc),
                none
            );
        }
        // the computed-torque ITC (Corollary 2), with full gain matrices, alone and with limits
        let ct = || {
            crate::control::ComputedTorque::new(
                nalgebra::DMatrix::from_row_slice(2, 2, &[-4.0, 0.5, 0.3, -4.0]),
                nalgebra::DMatrix::from_row_slice(2, 2, &[-4.0, -0.2, 0.1, -3.0]),
                &[0.03, 0.0],
            )
            .unwrap()
        };
        let lim = || JointLimits::new(2, vec![limit(1)]).unwrap();
        let time = || Switching::time(1.0);
        let (paper, planar) = (TwoLinkPaper::default, TwoLinkPlanar::paper);
        compare!(planar(), ptc, planar(), ct(), time());
        compare!(paper(), ptc, planar(), ct().plus(lim()), time());
        compare!(planar(), ptc, paper(), ct(), Switching::none());
        compare!(planar(), itc_only, planar(), ct().plus(lim()), time());
        // the same model with another gravity: not the plant's `M` and `g`
        let moon = || TwoLinkPaper::new(1.62).unwrap();
        compare!(paper(), ptc, moon(), pd(true).plus(lim()), time());
        compare!(moon(), itc_only, paper(), ct(), time());
        assert_eq!(fused_runs, 24);
        assert_eq!(same_models, 12);
        assert!(time_derivatives > 1000, "{time_derivatives}");
        // what cannot be written as PD (+ g) then joint limits is not fused
        let mut plant = TwoLinkPaper::default();
        let mut limits_first = ptc(
            TwoLinkPaper::default(),
            JointLimits::new(2, vec![limit(0)]).unwrap().plus(pd(true)),
            Switching::time(1.0),
        );
        assert!(ClosedLoop::new(&mut plant, &mut limits_first, &d)
            .unwrap()
            .fused
            .is_none());
        let full = PdGravity::new(
            nalgebra::DMatrix::from_row_slice(2, 2, &[-0.1, 0.01, 0.01, -0.2]),
            nalgebra::DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -0.7]),
            &[0.03, 0.0],
            true,
        )
        .unwrap();
        let mut not_diagonal = ItcController::new(TwoLinkPaper::default(), full).unwrap();
        assert!(ClosedLoop::new(&mut plant, &mut not_diagonal, &d)
            .unwrap()
            .fused
            .is_none());
        assert_eq!(Controller::dof(&not_diagonal), 2);
    }
}
