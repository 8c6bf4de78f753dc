//! The matrix functions `φ_k(c·hJ)` of a 4 × 4 Jacobian through its eigendecomposition
//! `J = V·Λ·V⁻¹` ([`EigenPhi4`]): decomposed once per Jacobian, then each step size costs eight
//! scalar `φ_k` of complex arguments instead of a scaling-and-squaring run, and in the
//! eigenvectors' coordinates (`V⁻¹x`, [`EigenPhi4::modal`]; back by [`EigenPhi4::unmodal`])
//! each `φ_k` is a diagonal. For the closed loop of two degrees of freedom in the ITC's time,
//! where the Jacobian is kept for many steps but each step has its own size.
//!
//! The eigenvalues come from nalgebra's real Schur decomposition, the eigenvectors from inverse
//! iteration with a shift of `1e-14·‖J‖`. A Jacobian whose eigenvalues are not distinct, whose
//! eigenvector matrix is ill-conditioned (`‖V‖_F·‖V⁻¹‖_F > 1e6`) or whose decomposition leaves a
//! residual `‖JV − VΛ‖_F > 1e-11·‖J‖_F` is refused, and the caller falls back to scaling and
//! squaring ([`super::phi::PhiFunctions`]).

use core::ops::{Add, Mul, Sub};

use nalgebra::{Complex, SMatrix, SVector, Schur};

/// A complex number of `f64` parts.
pub(super) type C64 = Complex<f64>;

/// `1/k!` for `k ≤ 25`.
const INV_FACT: [f64; 26] = {
    let mut t = [1.0; 26];
    let mut k = 1;
    while k < 26 {
        t[k] = t[k - 1] / k as f64;
        k += 1;
    }
    t
};

/// `φ₁(z) … φ₄(z)` of a complex `z`: for `|z| < 1`, `φ₄` from its Taylor series (terms to
/// `z^16`, below 1e-19 relative) and the stable recurrence `φ_{k−1}(z) = z·φ_k(z) + 1/(k−1)!`
/// downwards; else the recurrence `φ_k(z) = (φ_{k−1}(z) − 1/(k−1)!)/z` upwards from `e^z`. A real
/// `z` takes real arithmetic: the real parts of the complex operations on `z + 0i`, so the same
/// values (the reciprocal as `x/(x·x)`, as the complex one takes it), at a quarter of the work.
pub(crate) fn phi_scalars(z: C64) -> [C64; 4] {
    if z.im == 0.0 {
        let x = z.re;
        return phi_branches(x, x * x < 1.0, |x| (x / (x * x), x.exp())).map(|p| C64::new(p, 0.0));
    }
    phi_complex(z)
}

/// [`phi_scalars`] in complex arithmetic, for a `z` of any imaginary part.
fn phi_complex(z: C64) -> [C64; 4] {
    phi_branches(z, z.norm_sqr() < 1.0, |z| (z.inv(), z.exp()))
}

/// The two branches of [`phi_scalars`] on a real or complex `z` (`small`: `|z| < 1`), with
/// `1/z` and `e^z` from `inv_exp`.
#[inline(always)]
fn phi_branches<T>(z: T, small: bool, inv_exp: impl FnOnce(T) -> (T, T)) -> [T; 4]
where
    T: Copy + From<f64> + Mul<Output = T> + Add<f64, Output = T> + Sub<f64, Output = T>,
{
    let mut out = [T::from(0.0); 4];
    if small {
        let mut s = T::from(INV_FACT[4 + 16]);
        for j in (0..16).rev() {
            s = s * z + INV_FACT[4 + j];
        }
        out[3] = s;
        for k in (0..3).rev() {
            out[k] = out[k + 1] * z + INV_FACT[k + 1];
        }
    } else {
        let (inv, mut p) = inv_exp(z);
        for (k, o) in out.iter_mut().enumerate() {
            p = (p - INV_FACT[k]) * inv;
            *o = p;
        }
    }
    out
}

/// `a` is `conj(b)` bit for bit, and not real.
#[inline]
fn is_conjugate(a: C64, b: C64) -> bool {
    a.im != 0.0 && a.re.to_bits() == b.re.to_bits() && a.im.to_bits() == (-b.im).to_bits()
}

/// The eigendecomposition of a 4 × 4 Jacobian and the scalar `φ_k` of one step size.
#[derive(Debug, Clone)]
pub(crate) struct EigenPhi4 {
    v: SMatrix<C64, 4, 4>,
    w: SMatrix<C64, 4, 4>,
    lambda: [C64; 4],
    /// `φ_k(hλᵢ)`, `k = 1..4`, and `φ_k(hλᵢ/2)`, `k = 1, 2`, for the step size set last.
    full: [[C64; 4]; 4],
    half: [[C64; 4]; 2],
}

impl EigenPhi4 {
    pub(crate) fn new() -> Self {
        let z = C64::new(0.0, 0.0);
        Self {
            v: SMatrix::zeros(),
            w: SMatrix::zeros(),
            lambda: [z; 4],
            full: [[z; 4]; 4],
            half: [[z; 4]; 2],
        }
    }

    /// Decomposes the column-major 4 × 4 matrix `j`; `false` if it is refused (see the module).
    pub(crate) fn decompose(&mut self, j: &[f64]) -> bool {
        if j.len() != 16 || !j.iter().all(|x| x.is_finite()) {
            return false;
        }
        let jr = SMatrix::<f64, 4, 4>::from_column_slice(j);
        let scale = jr.norm();
        if scale.is_nan() || scale <= 0.0 {
            return false;
        }
        let Some(schur) = Schur::try_new(jr, f64::EPSILON, 10_000) else {
            return false;
        };
        let lam = schur.complex_eigenvalues();
        let jc = jr.map(|x| C64::new(x, 0.0));
        let shift = C64::new(1e-14 * scale, 1e-14 * scale);
        for i in 0..4 {
            for k in 0..i {
                if (lam[k] - lam[i]).norm() <= 1e-8 * scale {
                    return false;
                }
            }
            let a = jc - SMatrix::<C64, 4, 4>::identity() * (lam[i] + shift);
            let lu = a.lu();
            let mut x = SVector::<C64, 4>::from_fn(|r, _| C64::new(1.0, 0.25 * r as f64));
            for _ in 0..2 {
                let Some(y) = lu.solve(&x) else {
                    return false;
                };
                let n = y.norm();
                if !(n.is_finite() && n > 0.0) {
                    return false;
                }
                x = y.unscale(n);
            }
            self.v.set_column(i, &x);
            self.lambda[i] = lam[i];
        }
        let Some(w) = self.v.try_inverse() else {
            return false;
        };
        self.w = w;
        let cond = self.v.norm() * self.w.norm();
        let vl = SMatrix::<C64, 4, 4>::from_fn(|r, c| self.v[(r, c)] * self.lambda[c]);
        let resid = (jc * self.v - vl).norm();
        cond.is_finite() && cond <= 1e6 && resid <= 1e-11 * scale * self.v.norm()
    }

    /// The scalar `φ_k` for the step size `h`.
    pub(crate) fn set_step(&mut self, h: f64) {
        for i in 0..4 {
            // The conjugate of the previous eigenvalue (a complex pair, as a real matrix has)
            // has the conjugate values: the same operations with the imaginary parts negated,
            // so the same bits (`phi_of_conjugate_is_conjugate_of_phi`).
            let (f, g): ([C64; 4], [C64; 2]) =
                if i > 0 && is_conjugate(self.lambda[i], self.lambda[i - 1]) {
                    (
                        self.full.map(|row| row[i - 1].conj()),
                        self.half.map(|row| row[i - 1].conj()),
                    )
                } else {
                    let z = self.lambda[i] * h;
                    let g = phi_scalars(z * 0.5);
                    (phi_scalars(z), [g[0], g[1]])
                };
            for (row, fk) in self.full.iter_mut().zip(f) {
                row[i] = fk;
            }
            for (row, gk) in self.half.iter_mut().zip(g) {
                row[i] = gk;
            }
        }
    }

    /// The eigenvalues `λᵢ` of `J`.
    pub(crate) fn lambda(&self) -> &[C64; 4] {
        &self.lambda
    }

    /// `φ_k(hλᵢ)` (`φ_k(hλᵢ/2)` for `half`, `k ≤ 2`), `k = 1..4`, for the step size set last.
    pub(crate) fn phi(&self, k: usize, half: bool) -> &[C64; 4] {
        if half {
            &self.half[k - 1]
        } else {
            &self.full[k - 1]
        }
    }

    /// The coordinates `V⁻¹x` of a real 4-vector in the eigenvector basis.
    #[inline]
    pub(crate) fn modal(&self, x: &[f64]) -> [C64; 4] {
        let w = &self.w;
        let x = [x[0], x[1], x[2], x[3]];
        core::array::from_fn(|i| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, xj) in x.iter().enumerate() {
                let wij = w[(i, j)];
                re += wij.re * xj;
                im += wij.im * xj;
            }
            C64::new(re, im)
        })
    }

    /// The real vector `Re(V·c)` of eigenvector coordinates `c` (real when `c` holds a
    /// complex pair's coordinates as conjugates).
    #[inline]
    pub(crate) fn unmodal(&self, c: &[C64; 4], out: &mut [f64]) {
        let v = &self.v;
        for (i, o) in out.iter_mut().enumerate().take(4) {
            let mut re = 0.0;
            for (j, a) in c.iter().enumerate() {
                let vij = v[(i, j)];
                re += vij.re * a.re - vij.im * a.im;
            }
            *o = re;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::integrate::phi::PhiFunctions;
    use nalgebra::DMatrix;

    /// `φ_k(z̄)` is `conj(φ_k(z))` bit for bit on both branches for non-real `z` (what lets
    /// [`EigenPhi4::set_step`] take a complex pair's second member from its first).
    #[test]
    fn phi_of_conjugate_is_conjugate_of_phi() {
        let mut x = 0.37f64;
        for _ in 0..20_000 {
            x = (x * 7.31 + 0.219).fract();
            let re = -40.0 * x + 2.0;
            x = (x * 7.31 + 0.219).fract();
            let im = 30.0 * (x - 0.5) * x;
            for z in [C64::new(re, im), C64::new(re * 0.01, im * 0.02)] {
                let (a, b) = (phi_scalars(z.conj()), phi_scalars(z));
                for k in 0..4 {
                    assert_eq!(a[k].re.to_bits(), b[k].re.to_bits(), "z = {z}, k = {k}");
                    assert_eq!(a[k].im.to_bits(), (-b[k].im).to_bits(), "z = {z}, k = {k}");
                }
            }
        }
        // and the step's values with a pair reused equal those computed one by one
        let mut e = EigenPhi4::new();
        e.lambda = [
            C64::new(-3.0, 20.0),
            C64::new(-3.0, -20.0),
            C64::new(-0.2, 0.0),
            C64::new(-0.1, 0.0),
        ];
        e.set_step(0.037);
        for i in 0..4 {
            let (f, g) = (
                phi_scalars(e.lambda[i] * 0.037),
                phi_scalars(e.lambda[i] * 0.0185),
            );
            for (row, fk) in e.full.iter().zip(f) {
                assert_eq!(row[i], fk);
            }
            for (row, gk) in e.half.iter().zip(g) {
                assert_eq!(row[i], gk);
            }
        }
    }

    /// A real argument takes real arithmetic, with the real parts the complex operations on
    /// `x + 0i` give, bit for bit, on both branches.
    #[test]
    fn real_phis_equal_the_complex_operations() {
        let mut x = 0.61f64;
        for i in 0..20_000 {
            x = (x * 7.31 + 0.219).fract();
            let re = if i % 2 == 0 {
                -60.0 * x + 3.0
            } else {
                2.2 * x - 1.1
            };
            let (a, b) = (
                phi_scalars(C64::new(re, 0.0)),
                phi_complex(C64::new(re, 0.0)),
            );
            for k in 0..4 {
                assert_eq!(a[k].re.to_bits(), b[k].re.to_bits(), "x = {re}, k = {k}");
                assert_eq!(a[k].im, 0.0);
                assert_eq!(b[k].im, 0.0);
            }
        }
    }

    #[test]
    fn scalar_phis_match_their_series_on_both_sides_of_the_switch() {
        for z in [
            C64::new(0.3, 0.4),
            C64::new(-0.99, 0.0),
            C64::new(-1.01, 0.0),
            C64::new(-20.0, 3.0),
            C64::new(2.0, -1.5),
        ] {
            let f = phi_scalars(z);
            for (k, fk) in (1..=4).zip(f) {
                let want = if z.norm() <= 3.0 {
                    // the series, with many terms
                    let mut s = C64::new(0.0, 0.0);
                    let mut term = C64::new(INV_FACT[k], 0.0);
                    for j in 0..200 {
                        s += term;
                        term = term * z / (j + k + 1) as f64;
                    }
                    s
                } else {
                    // the closed form (e^z − Σ_{j<k} z^j/j!)/z^k
                    let mut p = z.exp();
                    let mut zj = C64::new(1.0, 0.0);
                    for inv in &INV_FACT[..k] {
                        p -= zj * *inv;
                        zj *= z;
                    }
                    p / zj
                };
                assert!(
                    (fk - want).norm() <= 1e-13 * want.norm(),
                    "phi_{k}({z}) = {fk}, want {want}"
                );
            }
        }
    }

    #[test]
    fn eigen_phis_equal_scaling_and_squaring() {
        // a non-normal matrix with a complex pair, like an ITC's closed loop in its own time
        let j = [
            0.0, 0.0, -0.3, 0.2, //
            0.0, 0.0, 0.1, -0.9, //
            1.0, 0.0, -1.1, 0.4, //
            0.0, 1.0, 0.5, -5.2,
        ];
        let mut e = EigenPhi4::new();
        assert!(e.decompose(&j));
        let cond = e.v.norm() * e.w.norm();
        println!("cond(V) = {cond}");
        let jm = DMatrix::from_column_slice(4, 4, &j);
        let x = [0.3, -1.0, 2.0, 0.7];
        for h in [0.01, 0.7, 4.0, 30.0] {
            e.set_step(h);
            let mut full = PhiFunctions::new(4, 4);
            let mut half = PhiFunctions::new(4, 2);
            assert!(full.compute(&jm, h) && half.compute(&jm, 0.5 * h));
            for (k, is_half) in [
                (1, false),
                (2, false),
                (3, false),
                (4, false),
                (1, true),
                (2, true),
            ] {
                // Re(V·φ_k(c·hΛ)·V⁻¹x), as the method applies them
                let phi = e.phi(k, is_half);
                let c: [C64; 4] = core::array::from_fn(|i| phi[i] * e.modal(&x)[i]);
                let mut got = [0.0; 4];
                e.unmodal(&c, &mut got);
                let m = if is_half { &half.phi[k] } else { &full.phi[k] };
                let want = m * nalgebra::DVector::from_column_slice(&x);
                let err = (0..4).map(|i| (got[i] - want[i]).abs()).fold(0.0, f64::max);
                // the eigendecomposition's error is about cond(V)·ε (cond 62 here)
                assert!(
                    err <= 1e-12 * want.amax().max(1e-3),
                    "h = {h}, k = {k}, half = {is_half}: {got:?} vs {want}"
                );
            }
        }
        // refused: a Jordan block (repeated eigenvalue), and non-finite entries
        let jordan = [
            -1.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 0.0, -3.0,
        ];
        assert!(!e.decompose(&jordan));
        let mut bad = j;
        bad[5] = f64::NAN;
        assert!(!e.decompose(&bad));
    }
}
