//! The matrix functions `φ_k(X) = Σ_{j≥0} X^j/(j+k)!` of exponential integrators
//! (`φ_0 = e^X`, `φ_{k}(X) = X·φ_{k+1}(X) + I/k!`), for the small dense matrices of a closed loop.
//!
//! Scaling and squaring (B. Skaflestad and W. M. Wright, "The scaling and modified squaring method
//! for matrix functions related to the exponential", *Appl. Numer. Math.* 59 (2009) 783–799):
//! `X` is scaled by `2^-s` until `‖X‖₁ ≤ 1/2`; `φ_p` of the scaled matrix is summed by Horner's rule
//! from its Taylor series (degree 12, truncation below 1e-17 relative), the lower `φ_k` follow from
//! the recurrence, and `s` doublings
//! `φ_k(2X) = 2^-k·[φ_0(X)·φ_k(X) + Σ_{j=1}^{k} φ_j(X)/(k−j)!]` undo the scaling. Each doubling costs
//! `p + 1` matrix products; nothing is allocated after construction.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, Dyn, OMatrix};

/// Taylor degree at the scaled level.
const DEGREE: usize = 12;
/// Largest 1-norm of the scaled matrix.
const THETA: f64 = 0.5;

/// `1/k!`.
fn inv_fact(k: usize) -> f64 {
    1.0 / (1..=k).map(|i| i as f64).product::<f64>()
}

/// Workspace for [`PhiFunctions::compute`]: `φ_0 .. φ_p` of an `n×n` matrix, of a size known at
/// run time (`D = Dyn`, the default) or at compile time (`D = Const<N>`: stack storage and
/// unrolled products, for the closed loops of few degrees of freedom).
#[derive(Debug, Clone)]
pub(crate) struct PhiFunctions<D: Dim = Dyn>
where
    DefaultAllocator: Allocator<D, D>,
{
    /// `φ_0(X) .. φ_p(X)` after [`PhiFunctions::compute`].
    pub phi: Vec<OMatrix<f64, D, D>>,
    x: OMatrix<f64, D, D>,
    tmp: OMatrix<f64, D, D>,
    acc: OMatrix<f64, D, D>,
}

impl PhiFunctions<Dyn> {
    /// Storage for `φ_0 .. φ_p` of `n×n` matrices (`p ≥ 1`).
    pub fn new(n: usize, p: usize) -> Self {
        Self::with_dim(Dyn(n), p)
    }
}

impl<D: Dim> PhiFunctions<D>
where
    DefaultAllocator: Allocator<D, D>,
{
    /// Storage for `φ_0 .. φ_p` of matrices of dimension `d` (`p ≥ 1`).
    pub fn with_dim(d: D, p: usize) -> Self {
        assert!(p >= 1, "PhiFunctions::new: p = {p} must be >= 1");
        let z = || OMatrix::<f64, D, D>::zeros_generic(d, d);
        Self {
            phi: (0..=p).map(|_| z()).collect(),
            x: z(),
            tmp: z(),
            acc: z(),
        }
    }

    /// Computes `φ_k(h·A)` for `k = 0..=p` into [`PhiFunctions::phi`]. Returns `false` if `h·A` is
    /// not finite (the results are then meaningless).
    pub fn compute(&mut self, a: &OMatrix<f64, D, D>, h: f64) -> bool {
        let p = self.phi.len() - 1;
        let n = a.nrows();
        // 1-norm of hA and the number of halvings.
        let mut norm = 0.0f64;
        for j in 0..n {
            let c: f64 = a.column(j).iter().map(|v| v.abs()).sum();
            norm = norm.max(c);
        }
        norm *= h.abs();
        if !norm.is_finite() {
            return false;
        }
        let s = if norm > THETA {
            (norm / THETA).log2().ceil() as i32
        } else {
            0
        };
        let scale = h * 0.5f64.powi(s);
        self.x.copy_from(a);
        self.x *= scale;

        // φ_p by Horner: acc = I/(p+m)!, acc = X·acc + I/(p+j)!, j = m−1 .. 0.
        self.acc.fill(0.0);
        self.acc.fill_diagonal(inv_fact(p + DEGREE));
        for j in (0..DEGREE).rev() {
            self.tmp.gemm(1.0, &self.x, &self.acc, 0.0);
            std::mem::swap(&mut self.tmp, &mut self.acc);
            let d = inv_fact(p + j);
            for i in 0..n {
                self.acc[(i, i)] += d;
            }
        }
        self.phi[p].copy_from(&self.acc);
        // φ_k = X·φ_{k+1} + I/k!
        for k in (0..p).rev() {
            let (lo, hi) = self.phi.split_at_mut(k + 1);
            lo[k].gemm(1.0, &self.x, &hi[0], 0.0);
            let d = inv_fact(k);
            for i in 0..n {
                lo[k][(i, i)] += d;
            }
        }
        // Doublings, highest k first (each uses the old φ_0..φ_k).
        for _ in 0..s {
            self.double();
        }
        true
    }

    /// `φ_k(X)` → `φ_k(2X)` for every stored `k`:
    /// `φ_k(2X) = 2^-k·[φ_0(X)·φ_k(X) + Σ_{j=1}^{k} φ_j(X)/(k−j)!]`, highest `k` first.
    pub fn double(&mut self) {
        let p = self.phi.len() - 1;
        for k in (0..=p).rev() {
            self.tmp.gemm(1.0, &self.phi[0], &self.phi[k], 0.0);
            for j in 1..=k {
                let c = inv_fact(k - j);
                self.tmp.zip_apply(&self.phi[j], |t, v| *t += c * v);
            }
            self.tmp *= 0.5f64.powi(k as i32);
            std::mem::swap(&mut self.tmp, &mut self.phi[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// `φ_k(z)` of a scalar by its series (|z| small) or closed form.
    fn phi_scalar(k: usize, z: f64) -> f64 {
        if z.abs() < 0.5 {
            let mut s = 0.0;
            let mut term = 1.0 / (1..=k).map(|i| i as f64).product::<f64>();
            for j in 0..40 {
                s += term;
                term *= z / (j + k + 1) as f64;
            }
            s
        } else {
            // φ_k(z) = (φ_{k-1}(z) − 1/(k−1)!)/z
            let mut v = z.exp();
            for j in 1..=k {
                let f = 1.0 / (1..j).map(|i| i as f64).product::<f64>();
                v = (v - f) / z;
            }
            v
        }
    }

    #[test]
    fn diagonal_matrix_matches_scalar_functions() {
        let d = [-2090.0, -41.0, -0.3, 0.0, 1e-9, 2.5];
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&d));
        let mut w = PhiFunctions::new(6, 3);
        assert!(w.compute(&a, 0.01));
        for k in 0..=3 {
            for (i, &di) in d.iter().enumerate() {
                let want = phi_scalar(k, 0.01 * di);
                let got = w.phi[k][(i, i)];
                assert!(
                    (got - want).abs() <= 1e-13 * want.abs().max(1e-3),
                    "phi_{k}({}) = {got}, want {want}",
                    0.01 * di
                );
            }
        }
    }

    #[test]
    fn matches_the_exponential_of_the_augmented_matrix() {
        // exp([[X, I, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]) has
        // [φ_0(X), φ_1(X), φ_2(X), φ_3(X)] in its first block row (nalgebra's Padé expm).
        let x =
            DMatrix::from_row_slice(3, 3, &[-30.0, 12.0, 0.5, -40.0, -8.0, 3.0, 1.0, -2.0, -0.7]);
        let n = 3;
        let mut big = DMatrix::zeros(4 * n, 4 * n);
        big.view_mut((0, 0), (n, n)).copy_from(&x);
        for b in 0..3 {
            for i in 0..n {
                big[(b * n + i, (b + 1) * n + i)] = 1.0;
            }
        }
        let e = big.exp();
        let mut w = PhiFunctions::new(n, 3);
        assert!(w.compute(&x, 1.0));
        for k in 0..=3 {
            let want = e.view((0, k * n), (n, n));
            let diff = (&w.phi[k] - want).abs().max();
            let scale = want.abs().max();
            assert!(diff <= 1e-12 * scale, "phi_{k}: difference {diff:e}");
        }
        assert!(!w.compute(&x, f64::NAN));
    }
}
