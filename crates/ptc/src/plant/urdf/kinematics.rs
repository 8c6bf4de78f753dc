//! Forward kinematics (world pose of every body and link), joint motion subspaces and body
//! inertias in the world frame, and point Jacobians.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::{
    DMatrix, Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};

use super::data::RobotData;
use super::model::{Motion1, RobotModel};
use super::spatial::{Motion, SpatialInertia};

#[inline]
fn check_len(what: &str, got: usize, n: usize) {
    assert!(got == n, "`{what}` has length {got}, the model has {n} dof");
}

/// Updates the world poses and motion subspaces of all bodies at `q` (the inertias are left to
/// [`update_dynamics`]).
///
/// Cached: nothing is recomputed when `q` is bit-for-bit the configuration of the previous call.
/// Recomputing invalidates the cached gravity torque.
pub(crate) fn update_kinematics(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    let n = model.dof();
    check_len("q", q.len(), n);
    if data.kin_valid
        && data
            .kin_q
            .iter()
            .zip(q)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    {
        return;
    }
    data.g_valid = false;
    data.epoch += 1;
    for (i, (body, &qi)) in model.bodies.iter().zip(q).enumerate() {
        let (rp, pp) = match body.parent {
            Some(p) => (data.rot[p], data.pos[p]),
            None => (Matrix3::identity(), Vector3::zeros()),
        };
        let (rot, pos, s) = match body.kind {
            Motion1::Revolute => {
                let (sn, cs) = qi.sin_cos();
                let local = body.rot_pl + body.rk * sn + body.rk2 * (1.0 - cs);
                let pos = pp + rp * body.trans_pl;
                let w = rp * body.axis_parent;
                (
                    rp * local,
                    pos,
                    Motion {
                        w,
                        v: pos.cross(&w),
                    },
                )
            }
            Motion1::Prismatic => {
                let pos = pp + rp * (body.trans_pl + body.axis_parent * qi);
                let w = Vector3::zeros();
                (
                    rp * body.rot_pl,
                    pos,
                    Motion {
                        w,
                        v: rp * body.axis_parent,
                    },
                )
            }
        };
        data.rot[i] = rot;
        data.pos[i] = pos;
        data.s[i] = s;
    }
    data.kin_q.copy_from_slice(q);
    data.kin_valid = true;
    data.y_valid = false;
}

/// [`update_kinematics`] and the world inertias of all bodies (needed by the dynamics, not by
/// the kinematics alone), each computed once per configuration.
pub(crate) fn update_dynamics(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    update_kinematics(model, data, q);
    if data.y_valid {
        return;
    }
    for (i, body) in model.bodies.iter().enumerate() {
        let (rot, pos) = (&data.rot[i], &data.pos[i]);
        let c = pos + rot * body.com;
        let ic = rot * body.inertia_com * rot.transpose();
        data.y[i] = SpatialInertia::from_com(body.mass, &c, &ic);
    }
    data.y_valid = true;
}

fn to_iso(rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*pos),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rot)),
    )
}

/// World rotation and position of link `link` (index into [`RobotModel::links`]); kinematics must
/// be up to date. Computed once per kinematics update and then read from `data`.
#[inline]
fn link_rt(model: &RobotModel, data: &mut RobotData, link: usize) -> (Matrix3<f64>, Vector3<f64>) {
    if data.link_epoch[link] == data.epoch {
        return data.link_rt[link];
    }
    let lf = &model.link_frames[link];
    let rt = match lf.body {
        Some(b) => (data.rot[b] * lf.rot, data.pos[b] + data.rot[b] * lf.trans),
        None => (lf.rot, lf.trans),
    };
    data.link_rt[link] = rt;
    data.link_epoch[link] = data.epoch;
    rt
}

/// Writes the world pose of every link (in the order of [`RobotModel::links`]) at `q` into `out`.
///
/// # Panics
/// If `q.len() != dof` or `out.len()` differs from the number of links.
pub fn forward_kinematics(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    out: &mut [Isometry3<f64>],
) {
    assert!(
        out.len() == model.links().len(),
        "`out` has length {}, the model has {} links",
        out.len(),
        model.links().len()
    );
    update_kinematics(model, data, q);
    for (k, o) in out.iter_mut().enumerate() {
        let (r, p) = link_rt(model, data, k);
        *o = to_iso(&r, &p);
    }
}

/// World pose of link `link` (index into [`RobotModel::links`]) at `q`.
///
/// # Panics
/// If `q.len() != dof` or `link` is out of range.
#[must_use]
pub fn link_pose(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
) -> Isometry3<f64> {
    update_kinematics(model, data, q);
    let (r, p) = link_rt(model, data, link);
    to_iso(&r, &p)
}

/// Writes the 3×n Jacobian of the world-frame linear velocity of a point fixed in link `link`
/// (`point` in that link's frame) into `jac`, and returns the point's world position.
///
/// # Panics
/// If `q.len() != dof`, `link` is out of range or `jac` is not 3×n.
pub fn point_jacobian(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
    point: &Vector3<f64>,
    jac: &mut DMatrix<f64>,
) -> Vector3<f64> {
    let n = model.dof();
    assert!(
        jac.nrows() == 3 && jac.ncols() == n,
        "`jac` is {}x{}, expected 3x{n}",
        jac.nrows(),
        jac.ncols()
    );
    update_kinematics(model, data, q);
    let (r, p) = link_rt(model, data, link);
    let x = p + r * point;
    jac.fill(0.0);
    let mut b = model.link_frames[link].body;
    while let Some(k) = b {
        let s = &data.s[k];
        let col = s.v + s.w.cross(&x);
        jac[(0, k)] = col.x;
        jac[(1, k)] = col.y;
        jac[(2, k)] = col.z;
        b = model.bodies[k].parent;
    }
    x
}

/// Writes the world positions of `local` (points in the frame of link `link`) at `q` into `world`.
///
/// # Panics
/// If `q.len() != dof`, `link` is out of range or the two slices differ in length.
pub fn link_points(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
    local: &[Vector3<f64>],
    world: &mut [Vector3<f64>],
) {
    assert!(
        local.len() == world.len(),
        "`local` has {} points, `world` {}",
        local.len(),
        world.len()
    );
    update_kinematics(model, data, q);
    let (r, p) = link_rt(model, data, link);
    let pose = to_iso(&r, &p);
    for (w, l) in world.iter_mut().zip(local) {
        *w = (pose * Point3::from(*l)).coords;
    }
}

/// Adds `Jᵀ f` to `out`: the joint torques of the world-frame force `f` at `point` (in the frame of
/// link `link`), `J` the Jacobian of [`point_jacobian`], without forming `J`: only the joints on
/// the link's path to the root contribute, `τ_k = (s_v,k + s_ω,k × x) · f`.
///
/// # Panics
/// If `q.len()` or `out.len()` differs from the dof or `link` is out of range.
pub fn add_point_force(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    link: usize,
    point: &Vector3<f64>,
    f: &Vector3<f64>,
    out: &mut [f64],
) {
    let n = model.dof();
    assert!(
        out.len() == n,
        "`out` has length {}, the model has {n} dof",
        out.len()
    );
    update_kinematics(model, data, q);
    let (r, p) = link_rt(model, data, link);
    let x = p + r * point;
    let mut b = model.link_frames[link].body;
    while let Some(k) = b {
        let s = &data.s[k];
        let col = s.v + s.w.cross(&x);
        out[k] += col.x * f.x + col.y * f.y + col.z * f.z;
        b = model.bodies[k].parent;
    }
}
