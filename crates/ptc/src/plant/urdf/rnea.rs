//! Recursive Newton–Euler algorithm: inverse dynamics `τ = M(q)a + C(q̇,q)q̇ + g(q)` and its parts.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::data::RobotData;
use super::kinematics::update_kinematics;
use super::model::RobotModel;
use super::spatial::{Force, Motion};

/// The general RNEA: `v = None` means zero velocity, `a = None` zero acceleration; gravity is
/// included when `with_gravity`.
pub(crate) fn rnea_impl(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    with_gravity: bool,
    tau: &mut [f64],
) {
    let n = model.dof();
    assert!(
        tau.len() == n,
        "`tau` has length {}, the model has {n} dof",
        tau.len()
    );
    if let Some(v) = v {
        assert!(
            v.len() == n,
            "`v` has length {}, the model has {n} dof",
            v.len()
        );
    }
    if let Some(a) = a {
        assert!(
            a.len() == n,
            "`a` has length {}, the model has {n} dof",
            a.len()
        );
    }
    update_kinematics(model, data, q);
    let a0 = Motion {
        w: nalgebra::Vector3::zeros(),
        v: if with_gravity {
            -model.gravity()
        } else {
            nalgebra::Vector3::zeros()
        },
    };
    for (i, body) in model.bodies.iter().enumerate() {
        let (vp, ap) = match body.parent {
            Some(p) => (data.v[p], data.a[p]),
            None => (Motion::ZERO, a0),
        };
        let s = data.s[i];
        let (vi, mut ai) = match v {
            Some(v) => {
                let sq = s.scale(v[i]);
                let vi = vp.add(&sq);
                (vi, ap.add(&vi.cross_motion(&sq)))
            }
            None => (Motion::ZERO, ap),
        };
        if let Some(a) = a {
            ai = ai.add(&s.scale(a[i]));
        }
        let y = &data.y[i];
        let mut f = y.apply(&ai);
        if v.is_some() {
            f = f.add(&vi.cross_force(&y.apply(&vi)));
        }
        data.v[i] = vi;
        data.a[i] = ai;
        data.f[i] = f;
    }
    for i in (0..n).rev() {
        let fi: Force = data.f[i];
        tau[i] = data.s[i].dot(&fi);
        if let Some(p) = model.bodies[i].parent {
            data.f[p] = data.f[p].add(&fi);
        }
    }
}

/// Inverse dynamics `τ = M(q)a + C(q̇,q)q̇ + g(q)` by RNEA, written into `tau`.
///
/// # Panics
/// If a slice length differs from the model's dof.
pub fn rnea(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    tau: &mut [f64],
) {
    rnea_impl(model, data, q, Some(v), Some(a), true, tau);
}

/// Non-linear effects `C(q̇,q)q̇ + g(q)` (RNEA with zero acceleration), written into `out`.
///
/// # Panics
/// If a slice length differs from the model's dof.
pub fn nonlinear_effects(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    v: &[f64],
    out: &mut [f64],
) {
    rnea_impl(model, data, q, Some(v), None, true, out);
}

/// Coriolis and centrifugal torques `C(q̇,q)q̇` (RNEA without gravity and acceleration).
///
/// # Panics
/// If a slice length differs from the model's dof.
pub fn coriolis_times_velocity(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    v: &[f64],
    out: &mut [f64],
) {
    rnea_impl(model, data, q, Some(v), None, false, out);
}

/// Gravity torque `g(q)` (RNEA with zero velocity and acceleration), written into `out`.
///
/// # Panics
/// If a slice length differs from the model's dof.
pub fn gravity(model: &RobotModel, data: &mut RobotData, q: &[f64], out: &mut [f64]) {
    rnea_impl(model, data, q, None, None, true, out);
}
