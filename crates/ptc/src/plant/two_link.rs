//! The formulas of the two built-in two-link models ([`super::TwoLinkPaper`],
//! [`super::TwoLinkPlanar`]) on plain values: the models evaluate them through their trait
//! methods, and a closed loop of two-link models evaluates them all at once
//! ([`TwoLinkConstants`]), with the same operations in the same order.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

/// `sin` and `cos` of `q1`, `q2` and `q1 + q2`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TwoLinkTrig {
    /// `sin q1`, `cos q1`.
    pub s1: f64,
    /// `cos q1`.
    pub c1: f64,
    /// `sin q2`.
    pub s2: f64,
    /// `cos q2`.
    pub c2: f64,
    /// `sin(q1 + q2)`.
    pub s12: f64,
    /// `cos(q1 + q2)`.
    pub c12: f64,
}

impl TwoLinkTrig {
    /// The values at `(q1, q2)`: `sin`/`cos` of `q1` and `q1 + q2` at once ([`sin_cos2`]),
    /// `q2`'s from the angle-difference identities.
    #[inline]
    #[must_use]
    pub fn new(q1: f64, q2: f64) -> Self {
        let ([s1, s12], [c1, c12]) = sin_cos2([q1, q1 + q2]);
        // q2 = (q1 + q2) − q1 by the angle-difference identities: two angles, not three
        Self {
            s1,
            c1,
            s2: s12 * c1 - c12 * s1,
            c2: c12 * c1 + s12 * s1,
            s12,
            c12,
        }
    }
}

/// Beyond this `|x|` [`sin_cos2`] takes the library `sin_cos` (a Cody–Waite reduction by `π/2`
/// in three parts stays accurate well past it).
const SIN_COS2_MAX: f64 = 1e6;

/// `sin` and `cos` of two angles at once, on two SIMD lanes (`wide::f64x2`, Agner Fog's
/// vector-class-library polynomials; within 2 ulp of the correctly rounded values, as a test
/// checks), or through the library `sin_cos` where an angle is non-finite or `|x| ≥ 10⁶`.
#[inline(always)]
#[must_use]
pub(crate) fn sin_cos2(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    if x[0].abs() < SIN_COS2_MAX && x[1].abs() < SIN_COS2_MAX {
        let (s, c) = sin_cos_lanes(wide::f64x2::new(x));
        (s.to_array(), c.to_array())
    } else {
        let ((s0, c0), (s1, c1)) = (x[0].sin_cos(), x[1].sin_cos());
        ([s0, s1], [c0, c1])
    }
}

/// `wide::f64x2::sin_cos` for `|x| < 10⁶` ([`SIN_COS2_MAX`]), with the same operations on the
/// floating-point values in the same order, so the same bits (a test compares them), and less
/// work on the integers: the quadrant `q` of the reduction `y = round(|x|·2/π)` is read off the
/// low bits of the sum `|x|·2/π + 2⁵²` that rounds it (`wide` rounds it so, then rounds `y`
/// again and converts it lane by lane, and checks `q` for overflow, which `|x| < 10⁶` rules out).
// The constants are `wide`'s literals, digit for digit.
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn sin_cos_lanes(x: wide::f64x2) -> (wide::f64x2, wide::f64x2) {
    use wide::{f64x2, u64x2};
    let c = f64x2::splat;
    let xa = x.abs();
    // `t`'s bits are those of 2⁵² plus the integer `y` (`0 ≤ y < 2⁵²`)
    let magic = c(f64::from_bits(0x4330_0000_0000_0000));
    let t = xa * c(2.0 / core::f64::consts::PI) + magic;
    let y = t - magic;
    let r = y.mul_neg_add(
        c(3.06161699786838294307E-17 * 2.),
        y.mul_neg_add(
            c(7.94662735614792836714E-9 * 2.),
            y.mul_neg_add(c(7.853981554508209228515625E-1 * 2.), xa),
        ),
    );
    let r2 = r * r;
    // Agner Fog's `polynomial_5` (as `wide` evaluates it) of the sine's and cosine's coefficients
    #[inline(always)]
    fn poly(x: wide::f64x2, k: [f64; 6]) -> wide::f64x2 {
        let c = wide::f64x2::splat;
        let x2 = x * x;
        let x4 = x2 * x2;
        c(k[3]).mul_add(x, c(k[2])).mul_add(
            x2,
            c(k[5])
                .mul_add(x, c(k[4]))
                .mul_add(x4, c(k[1]).mul_add(x, c(k[0]))),
        )
    }
    let ps = poly(
        r2,
        [
            -1.66666666666666307295E-1,
            8.33333333332211858878E-3,
            -1.98412698295895385996E-4,
            2.75573136213857245213E-6,
            -2.50507477628578072866E-8,
            1.58962301576546568060E-10,
        ],
    );
    let pc = poly(
        r2,
        [
            4.16666666666665929218E-2,
            -1.38888888888730564116E-3,
            2.48015872888517045348E-5,
            -2.75573141792967388112E-7,
            2.08757008419747316778E-9,
            -1.13585365213876817300E-11,
        ],
    );
    let s = (r * r2).mul_add(ps, r);
    let co = (r2 * r2).mul_add(pc, r2.mul_neg_add(c(0.5), c(1.0)));
    let bits = |v: f64x2| -> u64x2 { bytemuck::cast(v) };
    let q: u64x2 = bits(t);
    // an odd quadrant swaps the two; bit 1 of `q` (of `q + 1`) is the sign of the sine (cosine)
    let one = u64x2::splat(1);
    let swap = u64x2::splat(0) - (q & one);
    let (sb, cb) = (bits(s), bits(co));
    let sign = u64x2::splat(1 << 63);
    let flip = (sb ^ cb) & swap;
    let sin = (sb ^ flip) ^ (((q << 62) ^ bits(x)) & sign);
    let cos = (cb ^ flip) ^ (((q + one) & u64x2::splat(2)) << 62);
    (bytemuck::cast(sin), bytemuck::cast(cos))
}

/// The constants of a built-in two-link model, enough to evaluate `M(q)`, `g(q)` and
/// `C(q̇,q)q̇ + g(q)` from a [`TwoLinkTrig`] without the model (see
/// [`super::EulerLagrange::two_link_constants`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum TwoLinkConstants {
    /// The paper's printed model (eqs. 33–35) with gravitational acceleration `g0`.
    Paper {
        /// `g0` (m/s²).
        g0: f64,
    },
    /// The textbook planar arm: `M11 = a + 2b cos q2`, `M12 = d + b cos q2`, `M22 = d`,
    /// `g1 = g0 (w1 cos q1 + w2 cos(q1+q2))`, `g2 = g2c cos(q1+q2)`.
    Planar {
        /// `a = I1 + I2 + m1 lc1² + m2 (l1² + lc2²)`.
        a: f64,
        /// `b = m2 l1 lc2`.
        b: f64,
        /// `d = I2 + m2 lc2²`.
        d: f64,
        /// `g0`.
        g0: f64,
        /// `m1 lc1 + m2 l1`.
        w1: f64,
        /// `m2 lc2`.
        w2: f64,
        /// `g0 m2 lc2`.
        g2c: f64,
    },
}

impl TwoLinkConstants {
    /// `[M11, M12, M22]` of `M(q)` (eq. 33 for the paper's model).
    #[inline]
    #[must_use]
    pub fn mass(&self, t: &TwoLinkTrig) -> [f64; 3] {
        match *self {
            // eq. 33
            Self::Paper { .. } => [
                t.c2 + 2.16,
                0.5 * t.s12 * t.s1 + 0.25 * t.s12 * t.s12 + 0.33,
                0.25 * t.s12 * t.s12 + 0.33,
            ],
            Self::Planar { a, b, d, .. } => [a + 2.0 * b * t.c2, d + b * t.c2, d],
        }
    }

    /// `g(q)` (eq. 35 for the paper's model).
    #[inline]
    #[must_use]
    pub fn gravity(&self, t: &TwoLinkTrig) -> [f64; 2] {
        match *self {
            // eq. 35
            Self::Paper { g0 } => [g0 * (1.5 * t.c1 + 0.5 * t.c12), g0 * 0.5 * t.c12],
            Self::Planar {
                g0, w1, w2, g2c, ..
            } => [g0 * (w1 * t.c1 + w2 * t.c12), g2c * t.c12],
        }
    }

    /// `C(q̇,q)q̇` (eq. 34 for the paper's model).
    #[inline]
    #[must_use]
    pub fn coriolis_times_velocity(&self, t: &TwoLinkTrig, qd: &[f64; 2]) -> [f64; 2] {
        let k = match *self {
            Self::Paper { .. } => -t.c12,
            Self::Planar { b, .. } => -b * t.s2,
        };
        [
            k * (qd[1] * qd[0] + (qd[0] + qd[1]) * qd[1]),
            -k * qd[0] * qd[0],
        ]
    }

    /// Solves `M(q) x = b` as [`super::ForwardDynamics::solve_mass`] does for two degrees of
    /// freedom (the same operations); `None` if `M(q)` is not positive definite.
    #[inline]
    #[must_use]
    pub fn solve_mass(&self, t: &TwoLinkTrig, b: &[f64; 2]) -> Option<[f64; 2]> {
        solve_mass_given(&self.mass(t), b)
    }

    /// `q̈ = M(q)⁻¹ (τ − C(q̇,q)q̇ − g(q))` (eq. 2 with `τ = u + d`) as
    /// [`super::ForwardDynamics::acceleration`] computes it for two degrees of freedom (the same
    /// operations); `None` if `M(q)` is not positive definite.
    #[inline]
    #[must_use]
    pub fn acceleration(&self, t: &TwoLinkTrig, qd: &[f64; 2], tau: &[f64; 2]) -> Option<[f64; 2]> {
        self.acceleration_given(t, &self.mass(t), &self.gravity(t), qd, tau)
    }

    /// [`Self::acceleration`] with `[M11, M12, M22] = m` of `M(q)` and `g = g(q)` given, as
    /// [`Self::mass`] and [`Self::gravity`] compute them (the same bits).
    #[inline]
    #[must_use]
    pub fn acceleration_given(
        &self,
        t: &TwoLinkTrig,
        m: &[f64; 3],
        g: &[f64; 2],
        qd: &[f64; 2],
        tau: &[f64; 2],
    ) -> Option<[f64; 2]> {
        let nle = self.nonlinear_effects_given(t, g, qd);
        solve_mass_given(m, &[tau[0] - nle[0], tau[1] - nle[1]])
    }

    /// `C(q̇,q)q̇ + g(q)`.
    #[inline]
    #[must_use]
    pub fn nonlinear_effects(&self, t: &TwoLinkTrig, qd: &[f64; 2]) -> [f64; 2] {
        self.nonlinear_effects_given(t, &self.gravity(t), qd)
    }

    /// [`Self::nonlinear_effects`] with `g = g(q)` given, as [`Self::gravity`] computes it.
    #[inline]
    #[must_use]
    pub fn nonlinear_effects_given(
        &self,
        t: &TwoLinkTrig,
        g: &[f64; 2],
        qd: &[f64; 2],
    ) -> [f64; 2] {
        let c = self.coriolis_times_velocity(t, qd);
        [c[0] + g[0], c[1] + g[1]]
    }
}

/// Solves `M x = b` for `[M11, M12, M22] = m` as [`super::ForwardDynamics::solve_mass`] does for
/// two degrees of freedom (the same operations); `None` if `M` is not positive definite.
#[inline]
#[must_use]
fn solve_mass_given(m: &[f64; 3], b: &[f64; 2]) -> Option<[f64; 2]> {
    let [m11, m12, m22] = *m;
    let det = m11 * m22 - m12 * m12;
    (m11 > 0.0 && det > 0.0).then(|| {
        [
            (m22 * b[0] - m12 * b[1]) / det,
            (m11 * b[1] - m12 * b[0]) / det,
        ]
    })
}

/// The `EulerLagrange` methods that both built-in two-link models evaluate through their
/// [`TwoLinkConstants`] (`self.constants()`) and their `sin`/`cos` cache (`self.trig`): `M`,
/// `g`, `C q̇`, `C q̇ + g` and `two_link_constants`.
macro_rules! two_link_dynamics {
    () => {
        fn mass_matrix(&mut self, q: &[f64], m: &mut nalgebra::DMatrix<f64>) {
            let [m11, m12, m22] = self.constants().mass(self.trig.at(q));
            // column-major 2 × 2 storage, written at once
            if let [a11, a21, a12, a22] = m.as_mut_slice() {
                (*a11, *a21, *a12, *a22) = (m11, m12, m12, m22);
            } else {
                m[(0, 0)] = m11;
                m[(0, 1)] = m12;
                m[(1, 0)] = m12;
                m[(1, 1)] = m22;
            }
        }

        fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
            let [g1, g2] = self.constants().gravity(self.trig.at(q));
            g[0] = g1;
            g[1] = g2;
        }

        fn coriolis_times_velocity(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
            let [c1, c2] = self
                .constants()
                .coriolis_times_velocity(self.trig.at(q), &[qd[0], qd[1]]);
            out[0] = c1;
            out[1] = c2;
        }

        fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
            let [n1, n2] = self
                .constants()
                .nonlinear_effects(self.trig.at(q), &[qd[0], qd[1]]);
            out[0] = n1;
            out[1] = n2;
        }

        fn two_link_constants(&self) -> Option<super::TwoLinkConstants> {
            Some(self.constants())
        }
    };
}
pub(super) use two_link_dynamics;

/// The inherent `mass_matrix_into` of both built-in two-link models: `M(q)` into any `2 × 2`
/// matrix (a `DMatrix` or a stack `Matrix2`).
macro_rules! two_link_mass_into {
    () => {
        #[inline]
        pub(crate) fn mass_matrix_into<M: core::ops::IndexMut<(usize, usize), Output = f64>>(
            &mut self,
            q: &[f64],
            m: &mut M,
        ) {
            let [m11, m12, m22] = self.constants().mass(self.trig.at(q));
            m[(0, 0)] = m11;
            m[(0, 1)] = m12;
            m[(1, 0)] = m12;
            m[(1, 1)] = m22;
        }
    };
}
pub(super) use two_link_mass_into;

#[cfg(test)]
mod tests {
    use super::{sin_cos2, sin_cos_lanes, SIN_COS2_MAX};

    /// The same bits as `wide`'s `sin_cos` it rewrites, on both lanes: over `(−10⁶, 10⁶)` at
    /// every scale, next to every multiple of `π/4` up to `|x| = 785` (where the quadrant and
    /// the rounding of `|x|·2/π` change) and near `10⁶`, for zeros of both signs, subnormal and
    /// tiny angles.
    #[test]
    fn sin_cos_lanes_equals_wide_bit_for_bit() {
        let check = |a: f64, b: f64| {
            let x = wide::f64x2::new([a, b]);
            let (s, c) = sin_cos_lanes(x);
            let (s0, c0) = x.sin_cos();
            for (got, want) in [(s, s0), (c, c0)] {
                for (g, w) in got.to_array().into_iter().zip(want.to_array()) {
                    assert_eq!(
                        g.to_bits(),
                        w.to_bits(),
                        "x = [{a:e}, {b:e}]: {g:e} vs {w:e}"
                    );
                }
            }
        };
        let mut u = 0.123_456_789f64;
        let mut next = || {
            u = (u * 9_301.0 + 0.492_7).fract();
            u
        };
        for _ in 0..300_000 {
            let scale = 10f64.powf(-8.0 + 14.0 * next());
            let (a, b) = ((next() - 0.5) * 2.0 * scale, (next() - 0.5) * 2.0 * scale);
            if a.abs() < SIN_COS2_MAX && b.abs() < SIN_COS2_MAX {
                check(a, b);
            }
        }
        for k in -1_000i64..=1_000 {
            let x0 = k as f64 * core::f64::consts::FRAC_PI_4;
            let mut x = x0;
            for _ in 0..6 {
                x = x.next_down();
            }
            for _ in 0..13 {
                check(x, -x);
                x = x.next_up();
            }
        }
        let mut x = SIN_COS2_MAX;
        for _ in 0..1_000 {
            x = x.next_down();
            check(x, -x);
        }
        for v in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1e-300,
            -1e-18,
        ] {
            check(v, -v);
        }
    }

    /// Distance in units in the last place (same sign assumed; 0 for equal bits).
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// Within 2 ulp of the library `sin_cos` (glibc's, within 1 ulp of the exact values, mostly
    /// correctly rounded) over `[−50, 50]`, each lane on its own.
    #[test]
    fn sin_cos2_is_within_two_ulp_of_the_library() {
        let n = 400_000;
        let (mut worst, mut differ) = (0, 0);
        for i in 0..n {
            let a = -50.0 + 100.0 * (i as f64 + 0.37) / n as f64;
            let b = 0.731 - 0.5 * a;
            let (s, c) = sin_cos2([a, b]);
            for (x, s, c) in [(a, s[0], c[0]), (b, s[1], c[1])] {
                let (s0, c0) = x.sin_cos();
                let d = if s0.abs() < 1e-300 || c0.abs() < 1e-300 {
                    0
                } else {
                    ulps(s, s0).max(ulps(c, c0))
                };
                differ += usize::from(d > 0);
                worst = worst.max(d);
            }
            // a lane does not depend on the other one
            assert_eq!(sin_cos2([a, 0.25]).0[0].to_bits(), s[0].to_bits());
        }
        assert!(worst <= 2, "worst {worst} ulp");
        assert!(differ < n, "{differ} of {} values differ", 2 * n);
    }

    /// Next to the zeros of `sin` and `cos` (multiples of `π/2`, where the relative error of a
    /// reduced argument is largest) the absolute error stays at the rounding of the argument.
    #[test]
    fn sin_cos2_near_multiples_of_half_pi() {
        for k in -40i64..=40 {
            let x0 = k as f64 * core::f64::consts::FRAC_PI_2;
            let mut x = x0.next_down().next_down().next_down();
            for _ in 0..7 {
                x = x.next_up();
                let (s, c) = sin_cos2([x, -x]);
                let (s0, c0) = x.sin_cos();
                for (got, want) in [(s[0], s0), (c[0], c0), (s[1], -s0), (c[1], c0)] {
                    assert!(
                        (got - want).abs() <= 4.5e-16,
                        "x = {x:e}: {got:e} vs {want:e}"
                    );
                }
            }
        }
    }

    /// Non-finite and huge angles take the library's `sin_cos`, bit for bit; zeros keep their
    /// sign.
    #[test]
    fn sin_cos2_edge_cases() {
        for x in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            SIN_COS2_MAX,
            -3e9,
            1e300,
        ] {
            let (s, c) = sin_cos2([x, 0.5]);
            let (s0, c0) = x.sin_cos();
            assert_eq!(
                (s[0].to_bits(), c[0].to_bits()),
                (s0.to_bits(), c0.to_bits()),
                "{x}"
            );
            assert_eq!(s[1].to_bits(), 0.5f64.sin().to_bits());
        }
        let (s, c) = sin_cos2([-0.0, 0.0]);
        assert!(s[0] == 0.0 && s[0].is_sign_negative() && s[1].is_sign_positive());
        assert_eq!(c, [1.0, 1.0]);
    }
}
