//! The closed-loop problem `M(q)q̈ + C(q̇,q)q̇ + g(q) = h(q̇, q, t) + d(t)` (eqs. 1–2 with the
//! control law `u = h`) as an ODE `ẏ = F(t, y)` for the integrators ([`ClosedLoop`]).

use super::disturbance::Disturbance;
use super::integrate::OdeSystem;
use crate::control::Simulated;
use crate::error::{Error, Result};
use crate::plant::{EulerLagrange, ForwardDynamics};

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

    /// Degrees of freedom.
    pub(super) fn n(&self) -> usize {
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

    /// `F(t, y)` for any `n`.
    fn rhs_dyn(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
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
        let (Ok(u), Ok(d)) = (
            <&[f64; N]>::try_from(&self.u[..]),
            <&[f64; N]>::try_from(&self.d[..]),
        ) else {
            return self.rhs_dyn(t, y, dy);
        };
        let tau: [f64; N] = std::array::from_fn(|i| u[i] + d[i]);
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
            2 => self.rhs_fixed::<2>(t, y, dy),
            3 => self.rhs_fixed::<3>(t, y, dy),
            _ => self.rhs_dyn(t, y, dy),
        }
    }
    /// `∂F/∂t = [0; M(q)⁻¹·ḋ(t)]` where the controller is time-invariant
    /// ([`Simulated::time_invariant_at`]) and the disturbance gives its rate; else `false`.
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
                let mut c = PrescribedTime::new(
                    $plant,
                    pd().plus(limits()),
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
}
