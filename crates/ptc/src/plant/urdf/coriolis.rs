//! The Coriolis matrix `C(q̇,q)` with `Ṁ − 2C` skew-symmetric, by the construction of Pinocchio's
//! `computeCoriolisMatrix` (Christoffel-consistent factorisation of the body Coriolis forces).
//!
//! Each body contributes `B_i = ½(v_i ×* Y_i − Y_i v_i×) + ½ h̄_i` with `h_i = Y_i v_i` and
//! `h̄ v = v ×* h`, so that `B_i v_i = v_i ×* Y_i v_i`; `B` and the inertias are accumulated over
//! subtrees as in the CRBA.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::DMatrix;

use super::data::RobotData;
use super::kinematics::update_dynamics;
use super::model::RobotModel;
use super::spatial::{Force, Motion};

/// Writes `C(q̇,q)` into `c` (`n × n`).
///
/// # Panics
/// If a slice length differs from the model's dof or `c` is not `n × n`.
pub fn coriolis_matrix(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    v: &[f64],
    c: &mut DMatrix<f64>,
) {
    let n = model.dof();
    assert!(
        v.len() == n,
        "`v` has length {}, the model has {n} dof",
        v.len()
    );
    assert!(
        c.nrows() == n && c.ncols() == n,
        "`c` is {}x{}, expected {n}x{n}",
        c.nrows(),
        c.ncols()
    );
    update_dynamics(model, data, q);
    c.as_mut_slice().fill(0.0);
    for (i, body) in model.bodies.iter().enumerate() {
        let vp = match body.parent {
            Some(p) => data.v[p],
            None => Motion::ZERO,
        };
        let s = data.s[i];
        let vi = vp.add(&s.scale(v[i]));
        data.v[i] = vi;
        data.dj[i] = vi.cross_motion(&s);
        let y = data.y[i];
        let half_v = vi.scale(0.5);
        let ym = y.to_matrix();
        let h: Force = y.apply(&half_v);
        data.b[i] = half_v.cross_force_matrix() * ym - ym * half_v.cross_motion_matrix()
            + h.bar_cross_matrix();
    }
    data.ycrb.copy_from_slice(&data.y);
    for i in (0..n).rev() {
        let yc = data.ycrb[i];
        let s6 = data.s[i].to_vector();
        let b = data.b[i];
        let bs = b * s6;
        let ydj = yc.apply(&data.dj[i]);
        data.dfdv[i] = Force {
            n: ydj.n + bs.fixed_rows::<3>(0),
            f: ydj.f + bs.fixed_rows::<3>(3),
        };
        let end = model.bodies[i].subtree_end;
        for k in i..end {
            c[(i, k)] = data.s[i].dot(&data.dfdv[k]);
        }
        let ag = yc.apply(&data.s[i]);
        let sb = b.transpose() * s6;
        let mut j = model.bodies[i].parent;
        while let Some(k) = j {
            c[(i, k)] = data.dj[k].dot(&ag) + sb.dot(&data.s[k].to_vector());
            j = model.bodies[k].parent;
        }
        if let Some(p) = model.bodies[i].parent {
            data.ycrb[p].add_assign(&yc);
            let bi = data.b[i];
            data.b[p] += bi;
        }
    }
}
