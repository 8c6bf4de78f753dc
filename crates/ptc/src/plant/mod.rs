//! Euler–Lagrange models `M(q)q̈ + C(q̇,q)q̇ + g(q) = u + d` (eqs. 1–2).
//!
//! Every model writes into caller-provided buffers and must not allocate per call, so that the same
//! object serves a 1 kHz control loop and a Monte Carlo study. Models that need scratch space keep it
//! inside (the Pinocchio `Model`/`Data` split: an immutable description shared by `Arc`, and a mutable
//! workspace owned by each evaluator), which is why evaluation takes `&mut self`.

use nalgebra::DMatrix;

mod any;
mod forward;
mod kinematics;
mod two_link_paper;
mod two_link_planar;
pub mod urdf;

pub use any::AnyPlant;
pub use forward::ForwardDynamics;
pub use kinematics::Kinematics;
pub use two_link_paper::TwoLinkPaper;
pub use two_link_planar::{TwoLinkParams, TwoLinkPlanar};

/// An Euler–Lagrange system (eq. 1): inertia `M(q)`, Coriolis/centrifugal matrix `C(q̇,q)` and
/// gravity `g(q)`.
///
/// Vectors are slices of length [`EulerLagrange::dof`]; matrices are `dof × dof` and are overwritten.
pub trait EulerLagrange: Send {
    /// Number of degrees of freedom `n`.
    fn dof(&self) -> usize;
    /// Writes the inertia matrix `M(q)` (symmetric positive definite) into `m`.
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>);
    /// Writes the Coriolis/centrifugal matrix `C(q̇,q)` into `c`.
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>);
    /// Writes the gravity torque `g(q)` into `g`.
    fn gravity(&mut self, q: &[f64], g: &mut [f64]);
    /// Writes `C(q̇,q)q̇` into `out`.
    fn coriolis_times_velocity(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]);
    /// Writes the non-linear effects `C(q̇,q)q̇ + g(q)` into `out`.
    fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]);
    /// A short human-readable name of the model.
    fn name(&self) -> &str;
}

/// `sin`/`cos` of `q1`, `q2` and `q1 + q2` for the two-link models, recomputed only when `q`
/// changes (a controller and a simulator evaluate `M`, `C` and `g` at the same `q` several times).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Trig2 {
    q: [u64; 2],
    valid: bool,
    pub s1: f64,
    pub c1: f64,
    pub s2: f64,
    pub c2: f64,
    pub s12: f64,
    pub c12: f64,
}

/// The cache is not part of a model's value.
impl PartialEq for Trig2 {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The trig values of the last `q` computed on this thread, shared by all two-link models: the
/// true plant and the controller's nominal model are evaluated at the same `q` in every
/// right-hand side of a closed loop, and `sin`/`cos` are a quarter of its cost. A pure function of
/// `q`, so sharing it cannot change a result.
#[derive(Clone, Copy)]
struct SharedTrig {
    valid: bool,
    q: [u64; 2],
    v: [f64; 6],
}

thread_local! {
    static LAST_TRIG: std::cell::Cell<SharedTrig> = const {
        std::cell::Cell::new(SharedTrig {
            valid: false,
            q: [0, 0],
            v: [0.0; 6],
        })
    };
}

impl Trig2 {
    #[inline]
    pub fn at(&mut self, q: &[f64]) -> &Self {
        let key = [q[0].to_bits(), q[1].to_bits()];
        if !self.valid || key != self.q {
            let shared = LAST_TRIG.with(|c| c.get());
            if shared.valid && shared.q == key {
                [self.s1, self.c1, self.s2, self.c2, self.s12, self.c12] = shared.v;
            } else {
                (self.s1, self.c1) = q[0].sin_cos();
                (self.s12, self.c12) = (q[0] + q[1]).sin_cos();
                // q2 = (q1 + q2) − q1 by the angle-difference identities: two sin_cos calls, not
                // three
                self.s2 = self.s12 * self.c1 - self.c12 * self.s1;
                self.c2 = self.c12 * self.c1 + self.s12 * self.s1;
                let v = [self.s1, self.c1, self.s2, self.c2, self.s12, self.c12];
                LAST_TRIG.with(|c| {
                    c.set(SharedTrig {
                        valid: true,
                        q: key,
                        v,
                    })
                });
            }
            self.q = key;
            self.valid = true;
        }
        self
    }
}

impl<T: EulerLagrange + ?Sized> EulerLagrange for Box<T> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        (**self).mass_matrix(q, m)
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        (**self).coriolis_matrix(q, qd, c)
    }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        (**self).gravity(q, g)
    }
    fn coriolis_times_velocity(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        (**self).coriolis_times_velocity(q, qd, out)
    }
    fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        (**self).nonlinear_effects(q, qd, out)
    }
    fn name(&self) -> &str {
        (**self).name()
    }
}
