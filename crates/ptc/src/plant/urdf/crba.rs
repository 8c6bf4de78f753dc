//! Composite-rigid-body algorithm: the joint-space inertia matrix `M(q)`.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::DMatrix;

use super::data::RobotData;
use super::kinematics::update_dynamics;
use super::model::RobotModel;

/// Writes `M(q)` (full symmetric `n × n`) into `m` by the composite-rigid-body algorithm.
///
/// # Panics
/// If `q.len() != dof` or `m` is not `n × n`.
pub fn crba(model: &RobotModel, data: &mut RobotData, q: &[f64], m: &mut DMatrix<f64>) {
    let n = model.dof();
    assert!(
        m.nrows() == n && m.ncols() == n,
        "`m` is {}x{}, expected {n}x{n}",
        m.nrows(),
        m.ncols()
    );
    update_dynamics(model, data, q);
    // Column-major storage: entry (i, k) at i + k n.
    let ms = m.as_mut_slice();
    ms.fill(0.0);
    // the per-body slices re-sliced to `n`, so that `i < n` needs no check
    let (s, bodies, ycrb) = (&data.s[..n], &model.bodies[..n], &mut data.ycrb[..n]);
    ycrb.copy_from_slice(&data.y[..n]);
    for i in (0..n).rev() {
        let si = s[i];
        let f = ycrb[i].apply(&si);
        // column `i` (entries `(k, i)`) and the columns before it (entries `(i, k)`, `k < i`):
        // a body's ancestors come before it in the depth-first order
        let (before, col) = ms.split_at_mut(i * n);
        let col = &mut col[..n];
        col[i] = si.dot(&f);
        let parent = bodies[i].parent;
        let mut j = parent;
        while let Some(k) = j {
            let mij = s[k].dot(&f);
            col[k] = mij;
            before[i + k * n] = mij;
            j = bodies[k].parent;
        }
        if let Some(p) = parent {
            let yi = ycrb[i];
            ycrb[p].add_assign(&yi);
        }
    }
}
