//! Forward kinematics (world pose of every body and link), joint motion subspaces and body
//! inertias in the world frame, and point Jacobians.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::{DMatrix, Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::data::RobotData;
use super::model::{Motion1, RobotModel};
use super::spatial::{Force, Motion, SpatialInertia};
use crate::plant::kinematics::PointForce;
use crate::plant::two_link::sin_cos2;

#[inline]
fn check_len(what: &str, got: usize, n: usize) {
    assert!(got == n, "`{what}` has length {got}, the model has {n} dof");
}

/// Updates the world poses and motion subspaces of all bodies at `q` (the inertias are left to
/// [`update_dynamics`]).
///
/// Cached: nothing is recomputed when `q` is bit-for-bit the configuration of the previous call.
/// Recomputing invalidates the cached gravity torque.
#[inline]
pub(crate) fn update_kinematics(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    check_len("q", q.len(), model.dof());
    if data.kin_valid
        && data
            .kin_q
            .iter()
            .zip(q)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    {
        return;
    }
    compute_kinematics(model, data, q);
}

/// The work of [`update_kinematics`] after its cache check (kept out of line, so that the
/// check inlines into its callers).
#[inline(never)]
fn compute_kinematics(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    data.g_valid = false;
    data.epoch += 1;
    // every joint's `sin`/`cos`, two lanes at a time (a prismatic joint's go unused)
    let mut pairs = q.chunks_exact(2);
    let mut out = data.sin_cos.chunks_exact_mut(2);
    for (qq, o) in (&mut pairs).zip(&mut out) {
        let (s, c) = sin_cos2([qq[0], qq[1]]);
        o[0] = (s[0], c[0]);
        o[1] = (s[1], c[1]);
    }
    if let ([qi], [o]) = (pairs.remainder(), out.into_remainder()) {
        let (s, c) = sin_cos2([*qi, 0.0]);
        *o = (s[0], c[0]);
    }
    for (i, ((body, &qi), &(sn, cs))) in model.bodies.iter().zip(q).zip(&data.sin_cos).enumerate() {
        let (rp, pp) = match body.parent {
            Some(p) => (data.rot[p], data.pos[p]),
            None => (Matrix3::identity(), Vector3::zeros()),
        };
        let (rot, pos, s) = match body.kind {
            Motion1::Revolute => {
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
            Motion1::RevoluteAxis { k, sign } => {
                let local = match k {
                    0 => axis_rotation::<0>(&body.rot_pl, sign * sn, cs),
                    1 => axis_rotation::<1>(&body.rot_pl, sign * sn, cs),
                    _ => axis_rotation::<2>(&body.rot_pl, sign * sn, cs),
                };
                let rot = rp * local;
                let pos = pp + rp * body.trans_pl;
                // the joint axis is column `k` of the joint frame, which the rotation about it
                // leaves alone: `rp (rot_pl e_k sign)` is `(rot e_k) sign` (the same products
                // and sums; a product by ±1 is exact)
                let w = rot.column(k) * sign;
                (
                    rot,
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
    data.h_valid = false;
}

/// [`update_kinematics`] and the world inertias of all bodies (needed by the dynamics, not by
/// the kinematics alone), each computed once per configuration.
#[inline]
pub(crate) fn update_dynamics(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    update_kinematics(model, data, q);
    if !data.y_valid {
        compute_inertias(model, data);
    }
}

/// The world inertias of [`update_dynamics`] (out of line, as [`compute_kinematics`]).
#[inline(never)]
fn compute_inertias(model: &RobotModel, data: &mut RobotData) {
    if data.h_valid {
        // the rest of `SpatialInertia::from_com`, from the centres of mass and first moments of
        // `compute_first_moments`
        for (i, body) in model.bodies.iter().enumerate() {
            let ic = rotate_symmetric(&data.rot[i], &body.inertia_com);
            data.y[i].i = SpatialInertia::about_origin(&data.com[i], &data.y[i].h, &ic);
        }
    } else {
        // all of it in one pass (`compute_first_moments` and the rest would store and reload
        // the centres of mass and first moments)
        let n = model.dof();
        let frames = data.rot[..n].iter().zip(&data.pos[..n]);
        let outs = data.y[..n].iter_mut().zip(&mut data.com[..n]);
        for ((body, (rot, pos)), (y, com)) in model.bodies.iter().zip(frames).zip(outs) {
            let c = pos + rot * body.com;
            *com = c;
            *y = SpatialInertia::from_com(body.mass, &c, &rotate_symmetric(rot, &body.inertia_com));
        }
        data.h_valid = true;
    }
    data.y_valid = true;
}

/// [`update_kinematics`] and the masses and first moments of the world inertias (`m`, `h`), all
/// that the gravity torque needs: the rotated inertias `R I Rᵀ`, most of the inertias' work, are
/// left to [`update_dynamics`], which computes `h` by the same operations (the same bits).
#[inline]
pub(crate) fn update_first_moments(model: &RobotModel, data: &mut RobotData, q: &[f64]) {
    update_kinematics(model, data, q);
    if !data.h_valid {
        compute_first_moments(model, data);
    }
}

/// The work of [`update_first_moments`] (out of line, as [`compute_kinematics`]).
#[inline(never)]
fn compute_first_moments(model: &RobotModel, data: &mut RobotData) {
    let n = model.dof();
    let frames = data.rot[..n].iter().zip(&data.pos[..n]);
    let outs = data.y[..n].iter_mut().zip(&mut data.com[..n]);
    for ((body, (rot, pos)), (y, com)) in model.bodies.iter().zip(frames).zip(outs) {
        let c = pos + rot * body.com;
        // `SpatialInertia::from_com`'s `m` and `h`; `i` stays stale until `compute_inertias`
        *com = c;
        y.m = body.mass;
        y.h = c * body.mass;
    }
    data.h_valid = true;
}

/// `P R_K(θ)` for the rotation `R_K` by `θ` (`sn = sin θ`, `cs = cos θ`) about axis `K` of the
/// joint frame: columns `I`, `J` (cyclic after `K`) of `P` turn in their plane, column `K` stays.
#[inline(always)]
fn axis_rotation<const K: usize>(p: &Matrix3<f64>, sn: f64, cs: f64) -> Matrix3<f64> {
    let (i, j) = ((K + 1) % 3, (K + 2) % 3);
    let mut r = *p;
    for row in 0..3 {
        let (a, b) = (p[(row, i)], p[(row, j)]);
        r[(row, i)] = a * cs + b * sn;
        r[(row, j)] = b * cs - a * sn;
    }
    r
}

/// `R I Rᵀ` for a symmetric `I`: the upper triangle from `A = R I`, mirrored (exactly symmetric).
#[inline]
fn rotate_symmetric(r: &Matrix3<f64>, i: &Matrix3<f64>) -> Matrix3<f64> {
    let a = r * i;
    let e =
        |p: usize, q: usize| a[(p, 0)] * r[(q, 0)] + a[(p, 1)] * r[(q, 1)] + a[(p, 2)] * r[(q, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

fn to_iso(rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*pos),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rot)),
    )
}

/// A world rotation and position.
type Pose = (Matrix3<f64>, Vector3<f64>);

/// World rotation and position of link `link` (index into [`RobotModel::links`]); kinematics must
/// be up to date. Computed once per kinematics update and then read from `data`.
#[inline]
fn link_rt(model: &RobotModel, data: &mut RobotData, link: usize) -> Pose {
    let lf = &model.link_frames[link];
    if let (Some(b), true) = (lf.body, lf.is_body_frame) {
        // the body's own frame: nothing to form or keep
        return (data.rot[b], data.pos[b]);
    }
    if data.link_epoch[link] == data.epoch {
        return data.link_rt[link];
    }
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

/// Writes the world positions of `local` (points in the frame of link `link`) at `q` into `world`:
/// `p + R l` with the link's world rotation `R` and position `p` (the matrices themselves, not the
/// quaternion of [`link_pose`]; the two agree to rounding).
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
    for (w, l) in world.iter_mut().zip(local) {
        *w = p + r * l;
    }
}

/// Writes the world positions of points on several links at `q` into `world`: `local[k]` in the
/// frame of link `links[k]`, `p + R l` as [`link_points`], with one check of the kinematics for
/// all of them (each link's pose computed once per configuration, as there).
///
/// # Panics
/// If `q.len() != dof`, a link is out of range or the three slices differ in length.
pub fn points_on_links(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    links: &[usize],
    local: &[Vector3<f64>],
    world: &mut [Vector3<f64>],
) {
    crate::plant::kinematics::check_points_on_links(links, local, world);
    update_kinematics(model, data, q);
    // one pose for each run of points on the same link
    let n = links.len().min(local.len()).min(world.len());
    let mut i = 0;
    while i < n {
        let link = links[i];
        let (r, p) = link_rt(model, data, link);
        loop {
            world[i] = p + r * local[i];
            i += 1;
            if i >= n || links[i] != link {
                break;
            }
        }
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
    check_len("out", out.len(), n);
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

/// Adds `Σ J_kᵀ f_k` to `out` for world-frame forces `f_k` at world points `x_k` on links `link_k`
/// (`J_k` the Jacobian of [`point_jacobian`] at the point): each force becomes the wrench
/// `(x_k × f_k, f_k)` about the world origin on its link's body, and one pass from the leaves to
/// the root sums the wrenches of each subtree `W_i` and adds `τ_i = S_iᵀ W_i`. The same torques as
/// one [`add_point_force`] per force, `(s_v + s_ω × x) · f = s_v · f + s_ω · (x × f)`, to rounding.
///
/// # Panics
/// If `q.len()` or `out.len()` differs from the dof or a link is out of range.
pub fn add_point_forces(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    forces: &[PointForce],
    out: &mut [f64],
) {
    let n = model.dof();
    check_len("out", out.len(), n);
    update_kinematics(model, data, q);
    let w = &mut data.wrench[..n];
    w.fill(Force::ZERO);
    for pf in forces {
        if let Some(b) = model.link_frames[pf.link].body {
            let wb = &mut w[b];
            wb.n += pf.world.cross(&pf.force);
            wb.f += pf.force;
        }
    }
    for i in (0..n).rev() {
        let wi = w[i];
        out[i] += data.s[i].dot(&wi);
        if let Some(p) = model.bodies[i].parent {
            w[p] = w[p].add(&wi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::urdf::{crba::crba, rnea::nonlinear_effects};

    /// The joint rotations specialised to axes along `±x`, `±y`, `±z` give the poses, joint
    /// axes, `M(q)` and `C q̇ + g` of Rodrigues' formula (the same model with every revolute
    /// joint taken as general) to rounding, for every such axis and a general one.
    #[test]
    fn axis_rotations_equal_rodrigues() {
        let axes = [
            "1 0 0",
            "0 -1 0",
            "0 0 1",
            "-1 0 0",
            "0 1 0",
            "0 0 -1",
            "0.6 0 0.8",
        ];
        let mut urdf = String::from(r#"<robot name="axes"><link name="l0"/>"#);
        for (k, axis) in axes.iter().enumerate() {
            urdf += &format!(
                r#"<link name="l{c}"><inertial><origin xyz="0.05 -0.02 0.1" rpy="0.2 -0.1 0.3"/>
                   <mass value="{m}"/><inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.025"
                   iyz="0.0015" izz="0.015"/></inertial></link>
                   <joint name="j{c}" type="revolute"><parent link="l{k}"/><child link="l{c}"/>
                   <origin xyz="0.1 0.02 0.2" rpy="{r} 0.4 -0.3"/><axis xyz="{axis}"/>
                   <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#,
                c = k + 1,
                m = 1.0 + 0.1 * k as f64,
                r = 0.5 - 0.2 * k as f64,
            );
        }
        urdf += "</robot>";
        let special = RobotModel::from_urdf_str(&urdf).unwrap();
        let kinds: Vec<Motion1> = special.bodies.iter().map(|b| b.kind).collect();
        assert!(matches!(kinds[0], Motion1::RevoluteAxis { k: 0, sign, .. } if sign == 1.0));
        assert!(matches!(kinds[1], Motion1::RevoluteAxis { k: 1, sign, .. } if sign == -1.0));
        assert!(matches!(kinds[5], Motion1::RevoluteAxis { k: 2, sign, .. } if sign == -1.0));
        assert_eq!(kinds[6], Motion1::Revolute);
        let mut general = special.clone();
        for b in &mut general.bodies {
            b.kind = Motion1::Revolute;
        }
        let n = axes.len();
        let (mut ds, mut dg) = (RobotData::new(&special), RobotData::new(&general));
        let (mut ms, mut mg) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        let (mut hs, mut hg) = (vec![0.0; n], vec![0.0; n]);
        let v: Vec<f64> = (0..n).map(|i| 0.7 - 0.3 * i as f64).collect();
        for t in [-2.9, -0.4, 0.0, 1.3, 2.5] {
            let q: Vec<f64> = (0..n).map(|i| t + 0.37 * i as f64).collect();
            update_kinematics(&special, &mut ds, &q);
            update_kinematics(&general, &mut dg, &q);
            for i in 0..n {
                assert!(
                    (ds.rot[i] - dg.rot[i]).amax() < 1e-14,
                    "rotation {i} at {q:?}"
                );
                assert!(
                    (ds.pos[i] - dg.pos[i]).amax() < 1e-14,
                    "position {i} at {q:?}"
                );
                assert!((ds.s[i].w - dg.s[i].w).amax() < 1e-14, "axis {i} at {q:?}");
                assert!((ds.s[i].v - dg.s[i].v).amax() < 1e-14, "axis {i} at {q:?}");
            }
            crba(&special, &mut ds, &q, &mut ms);
            crba(&general, &mut dg, &q, &mut mg);
            assert!((&ms - &mg).amax() < 1e-13 * mg.amax(), "M at {q:?}");
            assert_eq!(ms, ms.transpose(), "M is symmetric");
            nonlinear_effects(&special, &mut ds, &q, &v, &mut hs);
            nonlinear_effects(&general, &mut dg, &q, &v, &mut hg);
            let scale = hg.iter().fold(1.0_f64, |a, x| a.max(x.abs()));
            for (a, b) in hs.iter().zip(&hg) {
                assert!(
                    (a - b).abs() < 1e-13 * scale,
                    "C q̇ + g at {q:?}: {hs:?} against {hg:?}"
                );
            }
        }
    }
}
