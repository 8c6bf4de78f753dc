//! Controllers of two-link models in a form that a closed loop evaluates in one pass
//! ([`FusedLaw`]): the plant's and the nominal model's `M`, `g` and `C q̇ + g`, the ITC and
//! eq. 19 from one set of `sin`/`cos` values, on plain values, with the same operations in the
//! same order as the controller's own evaluation (so the results are the same bits).

use super::JointLimit;
use crate::plant::{TwoLinkConstants, TwoLinkTrig};

/// The first term of a fused ITC on two joints.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Base2 {
    /// Eq. 36's PD with diagonal gains (+ g).
    Pd {
        p: [f64; 2],
        d: [f64; 2],
        goal: [f64; 2],
        gravity_compensation: bool,
    },
    /// The computed-torque ITC `M(q)(P e + D q̇) + C q̇ + g` (Corollary 2), `P`, `D`
    /// column-major.
    ComputedTorque {
        p: [f64; 4],
        d: [f64; 4],
        goal: [f64; 2],
    },
}

/// An ITC of two joints as a fused closed loop evaluates it: eq. 36's PD with diagonal gains
/// (+ g) or the computed-torque ITC, then eq. 37's joint-limit terms (at most one per joint),
/// summed in that order. Built by [`super::Itc::fuse_into`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FusedItc {
    base: Option<Base2>,
    limits: [Option<JointLimit>; 2],
}

impl FusedItc {
    /// Sets the PD part; `false` if a part is already set (another order of summation) or the
    /// gains are not of two joints.
    pub(crate) fn set_pd(
        &mut self,
        p: &[f64],
        d: &[f64],
        goal: &[f64],
        gravity_compensation: bool,
    ) -> bool {
        let (Ok(p), Ok(d), Ok(goal)) = (p.try_into(), d.try_into(), goal.try_into()) else {
            return false;
        };
        self.set_base(Base2::Pd {
            p,
            d,
            goal,
            gravity_compensation,
        })
    }

    /// Sets the computed-torque part (`p`, `d` column-major `2 × 2`); `false` as
    /// [`Self::set_pd`].
    pub(crate) fn set_computed_torque(&mut self, p: &[f64], d: &[f64], goal: &[f64]) -> bool {
        let (Ok(p), Ok(d), Ok(goal)) = (p.try_into(), d.try_into(), goal.try_into()) else {
            return false;
        };
        self.set_base(Base2::ComputedTorque { p, d, goal })
    }

    fn set_base(&mut self, base: Base2) -> bool {
        if self.base.is_some() || self.limits.iter().any(Option::is_some) {
            return false;
        }
        self.base = Some(base);
        true
    }

    /// Adds a joint-limit term after the PD or computed-torque part; `false` without one, for a joint other
    /// than 0 and 1, or for a joint that has one.
    pub(crate) fn add_limit(&mut self, l: &JointLimit) -> bool {
        if self.base.is_none() {
            return false;
        }
        match self.limits.get_mut(l.joint) {
            Some(slot @ None) => {
                *slot = Some(*l);
                true
            }
            _ => false,
        }
    }

    /// `f(v, q)` of the nominal model `model` with `sin`/`cos` values `t`, `[M11, M12, M22] =
    /// m` of `M(q)` and `g = g(q)`.
    #[inline(always)]
    fn torque(
        &self,
        model: &TwoLinkConstants,
        t: &TwoLinkTrig,
        m: &[f64; 3],
        g: &[f64; 2],
        q: &[f64; 2],
        v: &[f64; 2],
    ) -> [f64; 2] {
        let mut o = [0.0; 2];
        match &self.base {
            Some(Base2::Pd {
                p,
                d,
                goal,
                gravity_compensation,
            }) => {
                for i in 0..2 {
                    o[i] += p[i] * (q[i] - goal[i]) + d[i] * v[i];
                }
                if *gravity_compensation {
                    for i in 0..2 {
                        o[i] += g[i];
                    }
                }
            }
            Some(Base2::ComputedTorque { p, d, goal }) => {
                // as `ComputedTorque::add_torque`: a = P e + D v, then M a + (C v + g), each
                // product accumulated column by column
                let e = [q[0] - goal[0], q[1] - goal[1]];
                let mut a = [0.0; 2];
                add_mat_vec2(&mut a, p, &e);
                add_mat_vec2(&mut a, d, v);
                let [m11, m12, m22] = *m;
                add_mat_vec2(&mut o, &[m11, m12, m12, m22], &a);
                let nle = model.nonlinear_effects_given(t, g, v);
                for i in 0..2 {
                    o[i] += nle[i];
                }
            }
            None => {}
        }
        for (i, l) in self.limits.iter().enumerate() {
            if let Some(l) = l {
                o[i] += l.gamma(q[i]);
            }
        }
        o
    }
}

/// `out += A x` for a column-major `2 × 2` matrix, accumulated column by column as
/// `add_mat_vec` does (with its scale 1).
#[inline]
fn add_mat_vec2(out: &mut [f64; 2], a: &[f64; 4], x: &[f64; 2]) {
    for j in 0..2 {
        let xj = x[j] * 1.0;
        for i in 0..2 {
            out[i] += a[j * 2 + i] * xj;
        }
    }
}

/// A controller of a two-link model that a closed loop can evaluate in one pass
/// ([`super::Simulated::fused_two_link`]): its nominal model's constants and its ITC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedLaw {
    /// The nominal model.
    pub model: TwoLinkConstants,
    /// The ITC.
    pub itc: FusedItc,
}

/// The branch of the law at one instant ([`super::Simulated::fused_gains`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FusedGains {
    /// `u = f(q̇, q)`: the ITC itself (an ITC controller, or eq. 19 for `t ≥ t0 + τ` without
    /// switching).
    Itc,
    /// Eq. 19's scaled branch with `κ̇` and `κ̈/κ̇`.
    Scaled {
        /// `κ̇`.
        kd: f64,
        /// `κ̈/κ̇`.
        ratio: f64,
    },
}

impl FusedLaw {
    /// The torque in the branch `gains` at `(q, q̇)`, from the `sin`/`cos` values `t` of `q`:
    /// eq. 19, `κ̇² f(q̇/κ̇, q) + (κ̈/κ̇) M(q) q̇ + (1 − κ̇²) g(q)`, or `f(q̇, q)` itself; the same
    /// bits as the controller's [`super::Simulated::torque_frozen`].
    #[inline(always)]
    #[must_use]
    pub fn torque(
        &self,
        gains: FusedGains,
        t: &TwoLinkTrig,
        q: &[f64; 2],
        qd: &[f64; 2],
    ) -> [f64; 2] {
        let (m, g) = (self.model.mass(t), self.model.gravity(t));
        self.torque_given(gains, t, &m, &g, q, qd)
    }

    /// [`Self::torque`] with the nominal model's `[M11, M12, M22] = m` of `M(q)` and `g = g(q)`
    /// given (as [`TwoLinkConstants::mass`] and [`TwoLinkConstants::gravity`] compute them), e.g.
    /// from a plant with the same constants: the same bits.
    #[inline(always)]
    #[must_use]
    pub fn torque_given(
        &self,
        gains: FusedGains,
        t: &TwoLinkTrig,
        m: &[f64; 3],
        g: &[f64; 2],
        q: &[f64; 2],
        qd: &[f64; 2],
    ) -> [f64; 2] {
        match gains {
            FusedGains::Itc => self.itc.torque(&self.model, t, m, g, q, qd),
            FusedGains::Scaled { kd, ratio } => {
                let qs = super::prescribed::scaled_velocity(kd, qd);
                let mut out = self.itc.torque(&self.model, t, m, g, q, &qs);
                let [m11, m12, m22] = *m;
                super::prescribed::eq19_fixed(kd, ratio, qd, &[m11, m12, m12, m22], g, &mut out);
                out
            }
        }
    }
}
