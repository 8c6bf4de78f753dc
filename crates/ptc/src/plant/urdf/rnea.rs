//! Recursive Newton–Euler algorithm: inverse dynamics `τ = M(q)a + C(q̇,q)q̇ + g(q)` and its parts.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::data::RobotData;
use super::kinematics::{update_dynamics, update_first_moments};
use super::model::RobotModel;
use super::spatial::{Force, Motion};
use nalgebra::Vector3;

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
    if v.is_none() {
        // at rest only the masses and first moments enter (`forward_static`), and without
        // velocities the centres of mass and the body-frame inertias do (`forward_acc`)
        update_first_moments(model, data, q);
    } else {
        update_dynamics(model, data, q);
    }
    let a0 = Motion {
        w: Vector3::zeros(),
        v: if with_gravity {
            -model.gravity()
        } else {
            Vector3::zeros()
        },
    };
    // One monomorphised forward pass per case, so that the per-body loop has no branches on
    // what is zero.
    match (v, a) {
        (Some(v), Some(a)) => forward::<true>(model, data, v, a, &a0),
        (Some(v), None) => forward::<false>(model, data, v, &[], &a0),
        (None, Some(a)) => forward_acc(model, data, a, &a0),
        (None, None) => forward_static(model, data, &a0),
    }
    backward(model, data, tau);
}

/// Forward pass with velocities: body velocities `v_i = v_λ + S_i q̇_i`, accelerations
/// `a_i = a_λ + v_i × S_i q̇_i + S_i q̈_i` (from `a0` at the base) and forces
/// `f_i = Y_i a_i + v_i ×* Y_i v_i`. `ACC` false: `qdd` is zero (and not read).
#[inline]
fn forward<const ACC: bool>(
    model: &RobotModel,
    data: &mut RobotData,
    qd: &[f64],
    qdd: &[f64],
    a0: &Motion,
) {
    // every per-body slice re-sliced to `n`, so that only the parents' indices are checked
    let n = model.dof();
    let (v, a, f) = (&mut data.v[..n], &mut data.a[..n], &mut data.f[..n]);
    let ins = data.s[..n].iter().zip(&data.y[..n]).zip(&qd[..n]);
    for (i, (body, ((s, y), &qdi))) in model.bodies[..n].iter().zip(ins).enumerate() {
        let (vp, ap) = match body.parent {
            Some(p) => (v[p], a[p]),
            None => (Motion::ZERO, *a0),
        };
        let sq = s.scale(qdi);
        let vi = vp.add(&sq);
        let mut ai = ap.add(&vi.cross_motion(&sq));
        if ACC {
            ai = ai.add(&s.scale(qdd[i]));
        }
        f[i] = y.apply(&ai).add(&vi.cross_force(&y.apply(&vi)));
        v[i] = vi;
        a[i] = ai;
    }
}

/// Forward pass without velocities (`q̇ = 0`): accelerations `a_i = a_λ + S_i q̈_i` and forces
/// `f_i = Y_i a_i`, the world inertia `Y_i` applied without forming its rotational part: with
/// `a_i = (ω̇, v̇)` at the world origin, the body's centre of mass `c` and first moment `h = m c`,
/// `f = m v̇ − h × ω̇` and `n = R I_c Rᵀ ω̇ + c × f` (`I_c` the inertia about the centre of mass in
/// the body frame, `R` the body's rotation), the moment `I_o ω̇ + h × v̇` about the origin of
/// [`super::spatial::SpatialInertia::apply`] by the parallel-axis theorem. Only the masses,
/// centres of mass and first moments need be current (`update_first_moments`): `M(q) v` at the
/// configuration of the gravity torque, as eq. 19's `M(q) q̇` is, adds no whole inertias.
#[inline]
fn forward_acc(model: &RobotModel, data: &mut RobotData, qdd: &[f64], a0: &Motion) {
    // every per-body slice re-sliced to `n`, so that only the parents' indices are checked
    let n = model.dof();
    let (a, out) = (&mut data.a[..n], &mut data.f[..n]);
    let frames = data.rot[..n].iter().zip(&data.com[..n]);
    let ins = data.s[..n]
        .iter()
        .zip(&data.y[..n])
        .zip(frames)
        .zip(&qdd[..n]);
    for (i, (body, (((s, y), (rot, c)), &qddi))) in model.bodies[..n].iter().zip(ins).enumerate() {
        let ap = match body.parent {
            Some(p) => a[p],
            None => *a0,
        };
        let ai = ap.add(&s.scale(qddi));
        let f = ai.v * y.m + ai.w.cross(&y.h);
        let moment = rot * (body.inertia_com * rot.tr_mul(&ai.w)) + c.cross(&f);
        a[i] = ai;
        out[i] = Force { n: moment, f };
    }
}

/// Forward pass at rest (`q̇ = q̈ = 0`): every body has the base acceleration `a0 = (0, a_v)`,
/// so `f_i = Y_i a0 = (h_i × a_v, m_i a_v)` (no velocities or accelerations are stored: nothing
/// reads them after the pass).
#[inline]
fn forward_static(model: &RobotModel, data: &mut RobotData, a0: &Motion) {
    let n = model.dof();
    let av = a0.v;
    for (y, f) in data.y[..n].iter().zip(&mut data.f[..n]) {
        *f = Force {
            n: y.h.cross(&av),
            f: av * y.m,
        };
    }
}

/// Backward pass: `τ_i = S_iᵀ f_i`, `f_λ += f_i`.
#[inline]
fn backward(model: &RobotModel, data: &mut RobotData, tau: &mut [f64]) {
    let n = model.dof();
    let (f, s, bodies, tau) = (
        &mut data.f[..n],
        &data.s[..n],
        &model.bodies[..n],
        &mut tau[..n],
    );
    for i in (0..n).rev() {
        let fi: Force = f[i];
        tau[i] = s[i].dot(&fi);
        if let Some(p) = bodies[i].parent {
            f[p] = f[p].add(&fi);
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

/// `M(q) v` without forming `M(q)`: the RNEA with acceleration `v`, zero velocity and no
/// gravity, `O(n)` (the composite-rigid-body algorithm forms `M` in `O(n²)`), each body's
/// inertia applied in its own frame (the world inertias' rotated part is not formed). Equal to
/// `M(q)` times `v` to rounding, not bit for bit.
///
/// # Panics
/// If a slice length differs from the model's dof.
pub fn mass_times(model: &RobotModel, data: &mut RobotData, q: &[f64], v: &[f64], out: &mut [f64]) {
    rnea_impl(model, data, q, None, Some(v), false, out);
}

/// Gravity torque `g(q)` (RNEA with zero velocity and acceleration), written into `out`.
///
/// # Panics
/// If a slice length differs from the model's dof.
///
/// Cached: a second call at the same configuration (bit for bit) copies the previous result.
pub fn gravity(model: &RobotModel, data: &mut RobotData, q: &[f64], out: &mut [f64]) {
    let n = model.dof();
    assert!(
        out.len() == n,
        "`out` has length {}, the model has {n} dof",
        out.len()
    );
    update_first_moments(model, data, q);
    if !data.g_valid {
        let mut g = core::mem::take(&mut data.g);
        rnea_impl(model, data, q, None, None, true, &mut g);
        data.g = g;
        data.g_valid = true;
    }
    out.copy_from_slice(&data.g);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cached gravity torque is the one a fresh workspace computes, bit for bit, whatever the
    /// order of configurations and of the other algorithms in between; and it equals the RNEA
    /// at rest.
    #[test]
    fn cached_gravity_equals_a_fresh_evaluation() {
        let model = RobotModel::builtin("panda").expect("panda");
        let n = model.dof();
        let mut data = RobotData::new(&model);
        let qs: Vec<Vec<f64>> = (0..4)
            .map(|k| (0..n).map(|i| 0.3 * k as f64 - 0.1 * i as f64).collect())
            .collect();
        let v = vec![0.4; n];
        let (mut g, mut fresh, mut nle, mut rest) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for &k in &[0, 0, 1, 0, 2, 2, 3, 1, 1] {
            let q = &qs[k];
            nonlinear_effects(&model, &mut data, q, &v, &mut nle);
            gravity(&model, &mut data, q, &mut g);
            gravity(&model, &mut RobotData::new(&model), q, &mut fresh);
            rnea(
                &model,
                &mut RobotData::new(&model),
                q,
                &vec![0.0; n],
                &vec![0.0; n],
                &mut rest,
            );
            assert_eq!(g, fresh);
            assert_eq!(g, rest);
            gravity(&model, &mut data, q, &mut g);
            assert_eq!(g, fresh);
        }
    }

    /// The gravity torque computes only the masses and first moments of the world inertias; an
    /// algorithm that needs the whole inertias at the same configuration afterwards computes the
    /// rest and gives what a fresh workspace gives, bit for bit (and the gravity torque after it
    /// too); `M v`, which reads the centres of mass, gives the same after either.
    #[test]
    fn first_moments_then_whole_inertias_equal_a_fresh_evaluation() {
        use crate::plant::urdf::{coriolis::coriolis_matrix, crba::crba};
        use nalgebra::DMatrix;
        let model = RobotModel::builtin("panda").expect("panda");
        let n = model.dof();
        let mut data = RobotData::new(&model);
        let v: Vec<f64> = (0..n).map(|i| 0.3 - 0.1 * i as f64).collect();
        let (mut m, mut m0) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        let (mut c, mut c0) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut fresh = out.clone();
        for k in 0..4 {
            let q: Vec<f64> = (0..n).map(|i| 0.4 * k as f64 - 0.15 * i as f64).collect();
            gravity(&model, &mut data, &q, &mut out[0]);
            match k {
                0 => crba(&model, &mut data, &q, &mut m),
                1 => nonlinear_effects(&model, &mut data, &q, &v, &mut out[1]),
                2 => mass_times(&model, &mut data, &q, &v, &mut out[2]),
                _ => coriolis_matrix(&model, &mut data, &q, &v, &mut c),
            }
            crba(&model, &mut data, &q, &mut m);
            nonlinear_effects(&model, &mut data, &q, &v, &mut out[1]);
            mass_times(&model, &mut data, &q, &v, &mut out[2]);
            coriolis_matrix(&model, &mut data, &q, &v, &mut c);
            gravity(&model, &mut data, &q, &mut out[3]);
            let mut d0 = RobotData::new(&model);
            crba(&model, &mut d0, &q, &mut m0);
            let mut d0 = RobotData::new(&model);
            nonlinear_effects(&model, &mut d0, &q, &v, &mut fresh[1]);
            let mut d0 = RobotData::new(&model);
            mass_times(&model, &mut d0, &q, &v, &mut fresh[2]);
            let mut d0 = RobotData::new(&model);
            coriolis_matrix(&model, &mut d0, &q, &v, &mut c0);
            // a whole-inertia evaluation first, then the gravity torque
            let mut d0 = RobotData::new(&model);
            crba(&model, &mut d0, &q, &mut DMatrix::zeros(n, n));
            gravity(&model, &mut d0, &q, &mut fresh[0]);
            fresh[3] = fresh[0].clone();
            // `M v` after the whole inertias in one pass (which stores the centres of mass
            // that `M v` reads)
            let mut d0 = RobotData::new(&model);
            let mut mv = vec![0.0; n];
            crba(&model, &mut d0, &q, &mut DMatrix::zeros(n, n));
            mass_times(&model, &mut d0, &q, &v, &mut mv);
            assert_eq!(mv, fresh[2], "M v after M at {q:?}");
            assert_eq!(m, m0, "M after g at {q:?}");
            assert_eq!(c, c0, "C after g at {q:?}");
            assert_eq!(out, fresh, "g, nle, M v, g at {q:?}");
        }
    }
}
