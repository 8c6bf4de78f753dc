//! Exponential-stability check of an ITC: the nominal closed loop linearised at the goal.

use super::lyapunov::{eigenvalues, norm2, spectral_abscissa};
use crate::control::{ComputedTorque, Itc};
use crate::error::{check_all_finite, Error, Result};
use crate::plant::{EulerLagrange, ForwardDynamics};
use nalgebra::{Complex, DMatrix};

/// How the state matrix `Q` of a [`Linearization`] was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinearizationMethod {
    /// In closed form, e.g. Corollary 2's `Q = [[0, I], [P, D]]`.
    Exact,
    /// By central differences of `[q̇; M⁻¹(f − Cq̇ − g)]` with this relative step.
    FiniteDifference {
        /// Relative step of the central differences.
        step: f64,
    },
}

/// The nominal ITC closed loop `ẏ = F(y)`, `y = [q − q_d; q̇]`, linearised at the goal:
/// `ẏ ≈ Q y`. It is exponentially stable (locally) iff `Q` is Hurwitz, which is what step 2 of
/// Algorithm 1 and the Proposition of eq. A-7 ask for.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    /// The `2n × 2n` state matrix `Q`.
    pub q: DMatrix<f64>,
    /// Its eigenvalues.
    pub eigenvalues: Vec<Complex<f64>>,
    /// How `Q` was obtained.
    pub method: LinearizationMethod,
    /// `‖q̈‖` of the nominal closed loop at `(q_d, 0)`: zero iff the goal is an equilibrium.
    pub equilibrium_residual: f64,
}

impl Linearization {
    /// Wraps a known state matrix (square, finite), e.g. Corollary 2's.
    pub fn from_matrix(q: DMatrix<f64>, method: LinearizationMethod) -> Result<Self> {
        if q.nrows() != q.ncols() || q.nrows() == 0 || !q.nrows().is_multiple_of(2) {
            return Err(Error::dim(
                format!(
                    "Q (rows×cols = {}×{}, must be 2n × 2n)",
                    q.nrows(),
                    q.ncols()
                ),
                q.nrows().max(2),
                q.ncols(),
            ));
        }
        check_all_finite("Q", q.as_slice())?;
        let eigenvalues = eigenvalues(&q);
        Ok(Self {
            q,
            eigenvalues,
            method,
            equilibrium_residual: 0.0,
        })
    }

    /// Corollary 2's closed-loop matrix `Q = [[0, I], [P, D]]` of a computed-torque ITC
    /// (exact for the nominal model: the closed loop is `q̈ = P q_e + D q̇`).
    pub fn corollary2(itc: &ComputedTorque) -> Self {
        let q = itc.closed_loop_matrix();
        let eigenvalues = eigenvalues(&q);
        Self {
            q,
            eigenvalues,
            method: LinearizationMethod::Exact,
            equilibrium_residual: 0.0,
        }
    }

    /// `max Re λ(Q)`.
    pub fn max_real_part(&self) -> f64 {
        spectral_abscissa(&self.eigenvalues)
    }

    /// Tolerance on `max Re λ(Q)` under which the linearisation counts as marginal rather than
    /// unstable: `1e-6 · max(1, ‖Q‖₂)` (finite differences are not exact).
    pub fn marginal_tolerance(&self) -> f64 {
        1e-6 * norm2(&self.q).max(1.0)
    }

    /// Whether `Q` is Hurwitz (every eigenvalue has real part `< −`[`Self::marginal_tolerance`]),
    /// i.e. the ITC is locally exponentially stable.
    pub fn is_hurwitz(&self) -> bool {
        self.max_real_part() < -self.marginal_tolerance()
    }
}

/// Linearises the nominal closed loop of `itc` at its goal `q_d`, `q̇ = 0`, by central differences
/// of `F(y) = [q̇; M(q)⁻¹(f(q̇, q) − C(q̇,q)q̇ − g(q))]` with step `1e-6 · max(1, |y_i|)`.
///
/// Also reports `‖F‖` at the goal ([`Linearization::equilibrium_residual`]): a goal that is not an
/// equilibrium (e.g. PD without gravity compensation under gravity) cannot be stabilised.
///
/// Errors: dimension mismatch of `goal`, non-finite values, or a singular `M` near the goal.
pub fn linearize_itc<P, F>(model: &mut P, itc: &mut F, goal: &[f64]) -> Result<Linearization>
where
    P: EulerLagrange + ?Sized,
    F: Itc<P> + ?Sized,
{
    let n = model.dof();
    if goal.len() != n {
        return Err(Error::dim("goal q_d", n, goal.len()));
    }
    if itc.dof() != n {
        return Err(Error::dim("itc (degrees of freedom)", n, itc.dof()));
    }
    check_all_finite("goal q_d", goal)?;
    let mut fd = ForwardDynamics::new(n);
    let mut u = vec![0.0; n];
    let mut eval = |y: &[f64], out: &mut [f64]| -> Result<()> {
        let (q, qd) = y.split_at(n);
        itc.torque(model, q, qd, &mut u);
        out[..n].copy_from_slice(qd);
        if !fd.acceleration(model, q, qd, &u, &mut out[n..]) {
            return Err(Error::Numerical {
                context: "linearisation of the ITC closed loop".into(),
                reason: format!("inertia matrix not positive definite at q = {q:?}"),
            });
        }
        check_all_finite("closed-loop right-hand side", out)
    };
    let dim = 2 * n;
    let mut y0 = vec![0.0; dim];
    y0[..n].copy_from_slice(goal);
    let mut f0 = vec![0.0; dim];
    eval(&y0, &mut f0)?;
    let residual = f0[n..].iter().map(|a| a * a).sum::<f64>().sqrt();
    let step = 1e-6;
    let mut q = DMatrix::zeros(dim, dim);
    let (mut fp, mut fm, mut y) = (vec![0.0; dim], vec![0.0; dim], y0.clone());
    for j in 0..dim {
        let h = step * y0[j].abs().max(1.0);
        y[j] = y0[j] + h;
        eval(&y, &mut fp)?;
        y[j] = y0[j] - h;
        eval(&y, &mut fm)?;
        y[j] = y0[j];
        for i in 0..dim {
            q[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let eigenvalues = eigenvalues(&q);
    Ok(Linearization {
        q,
        eigenvalues,
        method: LinearizationMethod::FiniteDifference { step },
        equilibrium_residual: residual,
    })
}
