//! Minimal 6D spatial algebra (Featherstone), everything expressed in the world frame at the world
//! origin.
//!
//! Motion vectors are `(ω, v)` (angular, then linear velocity of the body point at the origin),
//! force vectors are `(n, f)` (moment about the origin, then force). As 6-vectors both are ordered
//! angular first.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Skew-symmetric matrix `[a]` with `[a] b = a × b`.
#[inline]
pub(crate) fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// A spatial motion vector (twist): angular part `w`, linear part `v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Motion {
    /// Angular velocity.
    pub w: Vector3<f64>,
    /// Linear velocity of the body-fixed point at the origin.
    pub v: Vector3<f64>,
}

/// A spatial force vector (wrench): moment `n` about the origin, force `f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Force {
    /// Moment about the origin.
    pub n: Vector3<f64>,
    /// Force.
    pub f: Vector3<f64>,
}

impl Motion {
    pub(crate) const ZERO: Motion = Motion {
        w: Vector3::new(0.0, 0.0, 0.0),
        v: Vector3::new(0.0, 0.0, 0.0),
    };

    /// `self × m` (motion cross product).
    #[inline]
    pub(crate) fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// `self ×* f` (force cross product).
    #[inline]
    pub(crate) fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// The power pairing `m · f`.
    #[inline]
    pub(crate) fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }

    /// `self * s`.
    #[inline]
    pub(crate) fn scale(&self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }

    /// `self + o`.
    #[inline]
    pub(crate) fn add(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }

    /// As a 6-vector `(ω, v)`.
    #[inline]
    pub(crate) fn to_vector(self) -> Vector6<f64> {
        Vector6::new(self.w.x, self.w.y, self.w.z, self.v.x, self.v.y, self.v.z)
    }

    /// The 6×6 matrix of `m ↦ self × m`.
    pub(crate) fn cross_motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let sw = skew(&self.w);
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&sw);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&sw);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&self.v));
        x
    }

    /// The 6×6 matrix of `f ↦ self ×* f`.
    pub(crate) fn cross_force_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let sw = skew(&self.w);
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&sw);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&sw);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&self.v));
        x
    }
}

impl Force {
    pub(crate) const ZERO: Force = Force {
        n: Vector3::new(0.0, 0.0, 0.0),
        f: Vector3::new(0.0, 0.0, 0.0),
    };

    /// `self + o`.
    #[inline]
    pub(crate) fn add(&self, o: &Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }

    /// As a 6-vector `(n, f)`.
    #[cfg(test)]
    pub(crate) fn to_vector(self) -> Vector6<f64> {
        Vector6::new(self.n.x, self.n.y, self.n.z, self.f.x, self.f.y, self.f.z)
    }

    /// The 6×6 matrix of `v ↦ v ×* self` (Pinocchio's "force cross matrix" with a sign flip).
    pub(crate) fn bar_cross_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let sf = -skew(&self.f);
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(&self.n)));
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&sf);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&sf);
        x
    }
}

/// A spatial inertia about the origin: mass `m`, first moment `h = m c`, rotational inertia `i`
/// about the origin (`I_c − m [c]²`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SpatialInertia {
    /// Mass.
    pub m: f64,
    /// First moment of mass `m c`.
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin.
    pub i: Matrix3<f64>,
}

impl SpatialInertia {
    pub(crate) const ZERO: SpatialInertia = SpatialInertia {
        m: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass, centre of mass `c` and inertia `ic` about the centre of mass (same frame).
    #[inline]
    pub(crate) fn from_com(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Self {
        let h = c * m;
        SpatialInertia {
            m,
            h,
            i: Self::about_origin(c, &h, ic),
        }
    }

    /// The rotational inertia about the origin of a body with centre of mass `c`, first moment
    /// `h = m c` and inertia `ic` about the centre of mass: `I_c + m (|c|² 1 − c cᵀ)`, computed
    /// as `I_c + (c·h) 1 − c hᵀ` (the rotational part of [`Self::from_com`]).
    #[inline]
    pub(crate) fn about_origin(
        c: &Vector3<f64>,
        h: &Vector3<f64>,
        ic: &Matrix3<f64>,
    ) -> Matrix3<f64> {
        ic + Matrix3::from_diagonal_element(c.dot(h)) - c * h.transpose()
    }

    /// Momentum `Y v`.
    #[inline]
    pub(crate) fn apply(&self, v: &Motion) -> Force {
        Force {
            n: self.i * v.w + self.h.cross(&v.v),
            f: v.v * self.m + v.w.cross(&self.h),
        }
    }

    /// `self += o`.
    #[inline]
    pub(crate) fn add_assign(&mut self, o: &SpatialInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }

    /// The 6×6 matrix (motion `(ω, v)` to force `(n, f)`).
    pub(crate) fn to_matrix(self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let sh = skew(&self.h);
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&sh);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&sh.transpose());
        x.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.m));
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_agree_with_operators() {
        let a = Motion {
            w: Vector3::new(0.3, -1.2, 0.7),
            v: Vector3::new(-0.4, 0.9, 2.0),
        };
        let b = Motion {
            w: Vector3::new(1.1, 0.2, -0.5),
            v: Vector3::new(0.6, -0.8, 0.1),
        };
        let f = Force {
            n: Vector3::new(0.5, 0.25, -1.5),
            f: Vector3::new(-2.0, 0.75, 0.3),
        };
        let y = SpatialInertia::from_com(
            1.7,
            &Vector3::new(0.1, -0.2, 0.3),
            &Matrix3::new(0.4, 0.01, 0.02, 0.01, 0.5, 0.03, 0.02, 0.03, 0.6),
        );
        assert!(
            (a.cross_motion_matrix() * b.to_vector() - a.cross_motion(&b).to_vector()).norm()
                < 1e-14
        );
        assert!(
            (a.cross_force_matrix() * f.to_vector() - a.cross_force(&f).to_vector()).norm() < 1e-14
        );
        assert!(
            (f.bar_cross_matrix() * a.to_vector() - a.cross_force(&f).to_vector()).norm() < 1e-14
        );
        assert!((y.to_matrix() * a.to_vector() - y.apply(&a).to_vector()).norm() < 1e-14);
        assert!((a.cross_force_matrix() + a.cross_motion_matrix().transpose()).norm() < 1e-15);
    }
}
