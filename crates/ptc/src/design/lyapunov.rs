//! The Lyapunov equation `XQ + QᵀX = −I` (eq. A-2) and Godunov's bound (Lemma A-1).

use crate::error::{Error, Result};
use nalgebra::{Complex, DMatrix, DVector};

/// The eigenvalues of a real square matrix (complex, in the order the real Schur form gives them).
pub fn eigenvalues(q: &DMatrix<f64>) -> Vec<Complex<f64>> {
    if q.nrows() == 0 {
        return Vec::new();
    }
    q.complex_eigenvalues().iter().copied().collect()
}

/// The spectral abscissa `max_i Re λ_i(Q)` (`−∞` for an empty matrix).
pub fn spectral_abscissa(eigenvalues: &[Complex<f64>]) -> f64 {
    eigenvalues
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The spectral norm `‖A‖₂` (largest singular value), the norm used throughout Lemma A-1 and eq. A-7.
pub fn norm2(a: &DMatrix<f64>) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.clone().svd(false, false).singular_values.max()
}

/// Checks that `q` is square and finite; the error names `field`.
fn check_square(field: &str, q: &DMatrix<f64>) -> Result<()> {
    if q.nrows() != q.ncols() || q.nrows() == 0 {
        return Err(Error::dim(
            format!(
                "{field} (rows×cols = {}×{}, must be square)",
                q.nrows(),
                q.ncols()
            ),
            q.nrows().max(1),
            q.ncols(),
        ));
    }
    for (k, x) in q.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::param(
                format!("{field}[{},{}]", k % q.nrows(), k / q.nrows()),
                x,
                "a finite number",
            ));
        }
    }
    Ok(())
}

/// Checks that `q` is Hurwitz (every eigenvalue has a negative real part); returns its
/// eigenvalues. The error is [`Error::NotHurwitz`] with the largest real part.
pub fn check_hurwitz(field: &str, q: &DMatrix<f64>) -> Result<Vec<Complex<f64>>> {
    check_square(field, q)?;
    let ev = eigenvalues(q);
    let a = spectral_abscissa(&ev);
    if a.is_nan() || a >= 0.0 {
        return Err(Error::NotHurwitz {
            field: field.to_string(),
            max_real_part: a,
        });
    }
    Ok(ev)
}

/// Solves the Lyapunov equation of eq. A-2, `XQ + QᵀX = −I`, for a Hurwitz `Q` (any real square
/// matrix, not only Corollary 2's block form).
///
/// The equation is vectorised, `(Qᵀ ⊗ I + I ⊗ Qᵀ) vec X = −vec I`, and solved by LU with partial
/// pivoting — `n² × n²`, fine for the `2·dof` state matrices of manipulators (`n ≤ 30` or so).
/// The solution is symmetrised (it is symmetric positive definite for Hurwitz `Q`).
///
/// Errors: [`Error::NotHurwitz`] (field `Q`) if an eigenvalue has a real part `≥ 0` — then the
/// equation has no positive-definite solution; [`Error::Numerical`] if the linear system is
/// singular to working precision.
pub fn solve_lyapunov(q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check_hurwitz("Q", q)?;
    let n = q.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let qt = q.transpose();
    let k = qt.kronecker(&eye) + eye.kronecker(&qt);
    let mut rhs = DVector::<f64>::zeros(n * n);
    for i in 0..n {
        rhs[i * n + i] = -1.0;
    }
    let x = k.lu().solve(&rhs).ok_or_else(|| Error::Numerical {
        context: "Lyapunov equation XQ + QᵀX = −I (eq. A-2)".into(),
        reason: "the vectorised system is singular".into(),
    })?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

/// Godunov's bound (Lemma A-1) for a Hurwitz `Q`:
/// `‖exp(Qt)‖₂ ≤ sqrt(2‖X⁻¹‖‖X‖) · exp(−t/(2‖X‖))`, with `X` from eq. A-2.
#[derive(Debug, Clone, PartialEq)]
pub struct Godunov {
    /// The solution `X` of eq. A-2 (symmetric positive definite).
    pub x: DMatrix<f64>,
    /// `‖X‖₂` (its largest eigenvalue).
    pub x_norm: f64,
    /// `‖X⁻¹‖₂` (the reciprocal of its smallest eigenvalue).
    pub x_inv_norm: f64,
    /// The eigenvalues of `Q`.
    pub eigenvalues: Vec<Complex<f64>>,
}

impl Godunov {
    /// Solves eq. A-2 for `Q` and computes the constants of Lemma A-1 (errors as
    /// [`solve_lyapunov`]).
    pub fn new(q: &DMatrix<f64>) -> Result<Self> {
        let x = solve_lyapunov(q)?;
        let ev = x.clone().symmetric_eigenvalues();
        let (lmin, lmax) = (ev.min(), ev.max());
        if !(lmin > 0.0 && lmax.is_finite()) {
            return Err(Error::Numerical {
                context: "Lyapunov equation XQ + QᵀX = −I (eq. A-2)".into(),
                reason: format!(
                    "solution is not positive definite (eigenvalues in [{lmin:e}, {lmax:e}])"
                ),
            });
        }
        Ok(Self {
            x,
            x_norm: lmax,
            x_inv_norm: 1.0 / lmin,
            eigenvalues: eigenvalues(q),
        })
    }

    /// The constant `sqrt(2‖X⁻¹‖‖X‖)` of Lemma A-1.
    pub fn constant(&self) -> f64 {
        (2.0 * self.x_inv_norm * self.x_norm).sqrt()
    }

    /// The decay rate `1/(2‖X‖)` of Lemma A-1 (1/s).
    pub fn rate(&self) -> f64 {
        0.5 / self.x_norm
    }

    /// The bound `sqrt(2‖X⁻¹‖‖X‖) exp(−t/(2‖X‖))` on `‖exp(Qt)‖₂` at `t ≥ 0` (Lemma A-1).
    pub fn bound(&self, t: f64) -> f64 {
        self.constant() * (-t * self.rate()).exp()
    }
}
