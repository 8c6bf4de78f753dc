//! Euler–Lagrange models `M(q)q̈ + C(q̇,q)q̇ + g(q) = u + d` (eqs. 1–2).
//!
//! Every model writes into caller-provided buffers and must not allocate per call, so that the same
//! object serves a 1 kHz control loop and a Monte Carlo study. Models that need scratch space keep it
//! inside (the Pinocchio `Model`/`Data` split: an immutable description shared by `Arc`, and a mutable
//! workspace owned by each evaluator), which is why evaluation takes `&mut self`.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::DMatrix;

mod any;
mod forward;
mod kinematics;
mod two_link;
mod two_link_paper;
mod two_link_planar;
pub mod urdf;

pub use any::AnyPlant;
pub use forward::ForwardDynamics;
pub use kinematics::{Kinematics, PointForce};
pub use two_link::{TwoLinkConstants, TwoLinkTrig};
pub use two_link_paper::TwoLinkPaper;
pub use two_link_planar::{TwoLinkParams, TwoLinkPlanar};

/// An Euler–Lagrange system (eq. 1): inertia `M(q)`, Coriolis/centrifugal matrix `C(q̇,q)` and
/// gravity `g(q)`.
///
/// Vectors are slices of length [`EulerLagrange::dof`]; matrices are `dof × dof` and are overwritten
/// entirely (every entry, zeros included).
///
/// A model needs only [`dof`](EulerLagrange::dof), [`mass_matrix`](EulerLagrange::mass_matrix),
/// [`coriolis_matrix`](EulerLagrange::coriolis_matrix) and [`gravity`](EulerLagrange::gravity);
/// the other methods have default implementations in terms of these:
///
/// ```
/// use nalgebra::DMatrix;
/// use ptc::plant::EulerLagrange;
///
/// /// A point mass `m` on a massless rod of length `l`, `q` = angle from the downward vertical.
/// struct Pendulum { m: f64, l: f64 }
///
/// impl EulerLagrange for Pendulum {
///     fn dof(&self) -> usize { 1 }
///     fn mass_matrix(&mut self, _q: &[f64], m: &mut DMatrix<f64>) { m[(0, 0)] = self.m * self.l * self.l }
///     fn coriolis_matrix(&mut self, _q: &[f64], _qd: &[f64], c: &mut DMatrix<f64>) { c[(0, 0)] = 0.0 }
///     fn gravity(&mut self, q: &[f64], g: &mut [f64]) { g[0] = self.m * 9.81 * self.l * q[0].sin() }
/// }
///
/// let mut p = Pendulum { m: 2.0, l: 0.5 };
/// let mut nle = [0.0];
/// p.nonlinear_effects(&[0.3], &[1.0], &mut nle); // C q̇ + g = 0 + 2 · 9.81 · 0.5 · sin 0.3
/// assert!((nle[0] - 9.81 * 0.3f64.sin()).abs() < 1e-12);
/// assert_eq!(p.name(), "euler-lagrange model");
/// ```
///
/// **Cost of the defaults.** [`coriolis_times_velocity`](EulerLagrange::coriolis_times_velocity)
/// forms the whole matrix `C(q̇,q)` and multiplies (`O(n²)`), and
/// [`nonlinear_effects`](EulerLagrange::nonlinear_effects) adds `g(q)` to it. The trait has no
/// storage of its own, so the defaults borrow a scratch matrix and vector kept per thread: they
/// allocate on the first call on each thread (and when `n` changes, or when a default is re-entered
/// from inside a model's own method), not per call. Every model of this library overrides both
/// with closed forms or the recursive Newton–Euler algorithm; override them too when a model is
/// evaluated in a hot loop and `C q̇` has a cheaper form than the product.
pub trait EulerLagrange: Send {
    /// Number of degrees of freedom `n`.
    #[must_use]
    fn dof(&self) -> usize;
    /// Writes the inertia matrix `M(q)` (symmetric positive definite) into `m`.
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>);
    /// Writes the Coriolis/centrifugal matrix `C(q̇,q)` into `c`.
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>);
    /// Writes the gravity torque `g(q)` into `g`.
    fn gravity(&mut self, q: &[f64], g: &mut [f64]);
    /// Writes `C(q̇,q)q̇` into `out`.
    ///
    /// The default evaluates [`coriolis_matrix`](EulerLagrange::coriolis_matrix) into a per-thread
    /// scratch matrix (zeroed first) and multiplies it by `q̇`; see the trait's notes on its cost.
    fn coriolis_times_velocity(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let n = self.dof();
        let mut c = scratch::take_matrix(n);
        self.coriolis_matrix(q, qd, &mut c);
        let c_slice = c.as_slice();
        out[..n].fill(0.0);
        for (j, &v) in qd[..n].iter().enumerate() {
            for (o, cij) in out[..n].iter_mut().zip(&c_slice[j * n..(j + 1) * n]) {
                *o += cij * v;
            }
        }
        scratch::give_back_matrix(c);
    }
    /// Writes `M(q) v` into `out` without forming `M(q)` and returns `true`, for models that can
    /// (a URDF model: one Newton–Euler pass, `O(n)`, where [`mass_matrix`](EulerLagrange::mass_matrix)
    /// takes `O(n²)`). The default writes nothing and returns `false`: the caller forms `M(q)`.
    fn mass_times(&mut self, _q: &[f64], _v: &[f64], _out: &mut [f64]) -> bool {
        false
    }
    /// Writes the non-linear effects `C(q̇,q)q̇ + g(q)` into `out`.
    ///
    /// The default adds [`gravity`](EulerLagrange::gravity) (written into a per-thread scratch
    /// vector) to [`coriolis_times_velocity`](EulerLagrange::coriolis_times_velocity).
    fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let n = self.dof();
        self.coriolis_times_velocity(q, qd, out);
        let mut g = scratch::take_vector(n);
        self.gravity(q, &mut g);
        for (o, g) in out[..n].iter_mut().zip(&g) {
            *o += g;
        }
        scratch::give_back_vector(g);
    }
    /// A short human-readable name of the model. The default is `"euler-lagrange model"`.
    #[must_use]
    fn name(&self) -> &str {
        "euler-lagrange model"
    }
    /// The constants of a built-in two-link model ([`TwoLinkPaper`], [`TwoLinkPlanar`]), with
    /// which a closed loop evaluates the model's `M`, `g` and `C q̇ + g` together with the
    /// controller's in one pass; `None` (the default) for every other model.
    #[must_use]
    fn two_link_constants(&self) -> Option<TwoLinkConstants> {
        None
    }
    /// This model as a URDF robot, if it is one; `None` (the default) for every other model.
    #[must_use]
    fn as_robot(&self) -> Option<&urdf::Robot> {
        None
    }
    /// [`as_robot`](EulerLagrange::as_robot), mutably.
    fn as_robot_mut(&mut self) -> Option<&mut urdf::Robot> {
        None
    }
    /// Exchanges what this model and `other`, a model of the same robot (the same shared
    /// [`urdf::RobotModel`]), hold for their last configurations, where `other` holds them for `q`
    /// and this model does not: this model takes over the bodies' poses, motion subspaces, masses,
    /// centres of mass and first moments (and inertias and gravity torque, where computed) at
    /// `q`, and `other` keeps this model's previous ones, still valid for the configuration they
    /// were computed at. Returns `true` if it did. Nothing is computed or copied; the values are
    /// the ones each model would compute itself, bit for bit (the same model, configurations and
    /// operations). A closed loop whose plant and controller's nominal model are one robot so
    /// evaluates the kinematics once per evaluation ([`crate::sim::ClosedLoop`]). The default
    /// exchanges nothing and returns `false`.
    fn adopt_kinematics(&mut self, other: &mut dyn EulerLagrange, q: &[f64]) -> bool {
        let _ = (other, q);
        false
    }
}

/// Per-thread scratch space of [`EulerLagrange`]'s default methods.
///
/// A buffer is taken out of its slot for the duration of a call and put back afterwards, so no
/// borrow is held while a model's own method runs: a default re-entered from inside that method
/// finds the slot empty and works on a fresh buffer (one allocation), never on the caller's.
mod scratch {
    #[cfg(not(feature = "std"))]
    use crate::prelude::*;
    use core::cell::Cell;
    use nalgebra::DMatrix;

    #[cfg(feature = "std")]
    thread_local! {
        static MATRIX: Cell<Option<DMatrix<f64>>> = const { Cell::new(None) };
        static VECTOR: Cell<Vec<f64>> = const { Cell::new(Vec::new()) };
    }

    /// Without `std` there are no thread-local slots: every take finds the slot empty (a fresh
    /// buffer) and every give-back drops the buffer.
    #[cfg(not(feature = "std"))]
    struct NoSlot<T>(core::marker::PhantomData<T>);
    #[cfg(not(feature = "std"))]
    impl<T> NoSlot<T> {
        fn try_with<R>(&self, _: impl FnOnce(&Cell<T>) -> R) -> Result<R, ()> {
            Err(())
        }
    }
    #[cfg(not(feature = "std"))]
    static MATRIX: NoSlot<Option<DMatrix<f64>>> = NoSlot(core::marker::PhantomData);
    #[cfg(not(feature = "std"))]
    static VECTOR: NoSlot<Vec<f64>> = NoSlot(core::marker::PhantomData);

    /// A zeroed `n × n` matrix, reusing this thread's scratch matrix when it has that shape.
    pub(super) fn take_matrix(n: usize) -> DMatrix<f64> {
        match MATRIX.try_with(Cell::take).ok().flatten() {
            Some(mut c) if c.shape() == (n, n) => {
                c.fill(0.0);
                c
            }
            _ => DMatrix::zeros(n, n),
        }
    }

    /// Returns a matrix from [`take_matrix`] to this thread's slot.
    pub(super) fn give_back_matrix(c: DMatrix<f64>) {
        let _ = MATRIX.try_with(|s| s.set(Some(c)));
    }

    /// A zeroed vector of length `n`, reusing this thread's scratch vector's capacity.
    pub(super) fn take_vector(n: usize) -> Vec<f64> {
        let mut v = VECTOR.try_with(Cell::take).unwrap_or_default();
        v.clear();
        v.resize(n, 0.0);
        v
    }

    /// Returns a vector from [`take_vector`] to this thread's slot.
    pub(super) fn give_back_vector(v: Vec<f64>) {
        let _ = VECTOR.try_with(|s| s.set(v));
    }
}

/// `sin`/`cos` of `q1`, `q2` and `q1 + q2` for the two-link models, recomputed only when `q`
/// changes (a controller and a simulator evaluate `M`, `C` and `g` at the same `q` several times).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Trig2 {
    q: [u64; 2],
    valid: bool,
    t: TwoLinkTrig,
}

/// The cache is not part of a model's value.
impl PartialEq for Trig2 {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The trig values of the last `q` computed on this thread, shared by all two-link models: the
/// true plant and the controller's nominal model are evaluated at the same `q` in every
/// right-hand side of a closed loop that is not evaluated in one pass, and `sin`/`cos` are a
/// quarter of its cost. A pure function of `q`, so sharing it cannot change a result.
#[derive(Clone, Copy)]
struct SharedTrig {
    valid: bool,
    q: [u64; 2],
    t: TwoLinkTrig,
}

const NO_SHARED_TRIG: SharedTrig = SharedTrig {
    valid: false,
    q: [0, 0],
    t: TwoLinkTrig {
        s1: 0.0,
        c1: 0.0,
        s2: 0.0,
        c2: 0.0,
        s12: 0.0,
        c12: 0.0,
    },
};

#[cfg(feature = "std")]
thread_local! {
    static LAST_TRIG: std::cell::Cell<SharedTrig> = const { std::cell::Cell::new(NO_SHARED_TRIG) };
}

/// Without `std` there is no thread-local cache to share: every lookup misses (each model keeps its
/// own cache in its [`Trig2`]).
#[cfg(not(feature = "std"))]
struct NoSharedTrig;
#[cfg(not(feature = "std"))]
impl NoSharedTrig {
    #[inline]
    fn with<R>(&self, f: impl FnOnce(&core::cell::Cell<SharedTrig>) -> R) -> R {
        f(&core::cell::Cell::new(NO_SHARED_TRIG))
    }
}
#[cfg(not(feature = "std"))]
static LAST_TRIG: NoSharedTrig = NoSharedTrig;

impl Trig2 {
    /// The values at `q`.
    #[inline(always)]
    pub fn at(&mut self, q: &[f64]) -> &TwoLinkTrig {
        let key = [q[0].to_bits(), q[1].to_bits()];
        if !self.valid || key != self.q {
            self.update(q, key);
        }
        &self.t
    }

    /// Recomputes (or copies from the thread's last) the values for a new `q`.
    #[inline(never)]
    fn update(&mut self, q: &[f64], key: [u64; 2]) {
        let shared = LAST_TRIG.with(|c| c.get());
        if shared.valid && shared.q == key {
            self.t = shared.t;
        } else {
            self.t = TwoLinkTrig::new(q[0], q[1]);
            let t = self.t;
            LAST_TRIG.with(|c| {
                c.set(SharedTrig {
                    valid: true,
                    q: key,
                    t,
                })
            });
        }
        self.q = key;
        self.valid = true;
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
    fn mass_times(&mut self, q: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        (**self).mass_times(q, v, out)
    }
    fn name(&self) -> &str {
        (**self).name()
    }
    fn two_link_constants(&self) -> Option<TwoLinkConstants> {
        (**self).two_link_constants()
    }
    fn as_robot(&self) -> Option<&urdf::Robot> {
        (**self).as_robot()
    }
    fn as_robot_mut(&mut self) -> Option<&mut urdf::Robot> {
        (**self).as_robot_mut()
    }
    fn adopt_kinematics(&mut self, other: &mut dyn EulerLagrange, q: &[f64]) -> bool {
        (**self).adopt_kinematics(other, q)
    }
}
