//! [`RobotData`]: the mutable workspace of the rigid-body algorithms.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::model::RobotModel;
use super::spatial::{Force, Motion, SpatialInertia};

/// Pre-allocated scratch space for the algorithms on one [`RobotModel`] (the Pinocchio `Data`).
///
/// All quantities are expressed in the world frame at the world origin. Create it once with
/// [`RobotData::new`]; the algorithms then never allocate.
///
/// Every field that depends on the configuration `kin_q` and outlives one algorithm's call (a
/// cache) is exchanged by [`RobotData::exchange`]; a new one must be added there too.
#[derive(Debug, Clone)]
pub struct RobotData {
    /// World rotation of each body frame.
    pub(crate) rot: Vec<Matrix3<f64>>,
    /// World position of each body frame origin.
    pub(crate) pos: Vec<Vector3<f64>>,
    /// Joint motion subspace (one column per joint) in the world frame.
    pub(crate) s: Vec<Motion>,
    /// Body spatial inertia in the world frame.
    pub(crate) y: Vec<SpatialInertia>,
    /// World position of each body's centre of mass, current with the first moments
    /// (`h_valid`): read when the whole inertias follow the gravity torque's pass at the same `q`,
    /// and by `M(q) v`.
    pub(crate) com: Vec<Vector3<f64>>,
    /// Composite (subtree) inertia.
    pub(crate) ycrb: Vec<SpatialInertia>,
    /// Spatial velocities, accelerations and forces.
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    pub(crate) f: Vec<Force>,
    /// Coriolis matrix workspace: `v × S`, `B` (6×6) and `dF/dv` columns.
    pub(crate) dj: Vec<Motion>,
    pub(crate) b: Vec<Matrix6<f64>>,
    pub(crate) dfdv: Vec<Force>,
    /// Wrenches of point forces summed by body, then by subtree (`add_point_forces`).
    pub(crate) wrench: Vec<Force>,
    /// Configuration at which `rot`, `pos`, `s` (and `y` when `y_valid`) were computed.
    pub(crate) kin_q: Vec<f64>,
    /// `sin qᵢ`, `cos qᵢ` of every joint at `kin_q` (computed two at a time).
    pub(crate) sin_cos: Vec<(f64, f64)>,
    pub(crate) kin_valid: bool,
    /// `y` is current for `kin_q`.
    pub(crate) y_valid: bool,
    /// The masses and first moments of `y` (`m`, `h`, not `i`) are current for `kin_q`: what the
    /// gravity torque needs.
    pub(crate) h_valid: bool,
    /// Gravity torque `g(q)` at `kin_q`, valid while `g_valid` (reset when the kinematics change).
    pub(crate) g: Vec<f64>,
    pub(crate) g_valid: bool,
    /// Number of kinematics updates so far; a link frame in `link_rt` is current when its entry
    /// in `link_epoch` equals it.
    pub(crate) epoch: u64,
    /// World rotation and position of each link (order of `RobotModel::links`), computed on
    /// demand.
    pub(crate) link_rt: Vec<(Matrix3<f64>, Vector3<f64>)>,
    pub(crate) link_epoch: Vec<u64>,
}

impl RobotData {
    /// Allocates the workspace for `model`.
    #[must_use]
    pub fn new(model: &RobotModel) -> Self {
        let n = model.dof();
        RobotData {
            rot: vec![Matrix3::identity(); n],
            pos: vec![Vector3::zeros(); n],
            s: vec![Motion::ZERO; n],
            y: vec![SpatialInertia::ZERO; n],
            com: vec![Vector3::zeros(); n],
            ycrb: vec![SpatialInertia::ZERO; n],
            v: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            f: vec![Force::ZERO; n],
            dj: vec![Motion::ZERO; n],
            b: vec![Matrix6::zeros(); n],
            dfdv: vec![Force::ZERO; n],
            wrench: vec![Force::ZERO; n],
            kin_q: vec![0.0; n],
            sin_cos: vec![(0.0, 1.0); n],
            kin_valid: false,
            y_valid: false,
            h_valid: false,
            g: vec![0.0; n],
            g_valid: false,
            epoch: 0,
            link_rt: vec![(Matrix3::identity(), Vector3::zeros()); model.link_frames.len()],
            link_epoch: vec![u64::MAX; model.link_frames.len()],
        }
    }

    /// Exchanges the configuration-dependent state (poses, motion subspaces, `sin`/`cos`, masses,
    /// first moments, centres of mass, inertias, gravity torque, their configuration and flags)
    /// with `other`, a workspace of the same model, when `other` holds it for `q` bit for bit and
    /// this one does not; `true` if it did. Each workspace then holds what
    /// `update_kinematics`, `update_first_moments`, `update_dynamics` and the gravity torque would
    /// compute at its configuration, so the results of every algorithm stay the same bits; the
    /// links' poses are computed again on demand (both epochs move on).
    pub(crate) fn exchange(&mut self, other: &mut RobotData, q: &[f64]) -> bool {
        let same = |a: &[f64]| {
            a.len() == q.len() && a.iter().zip(q).all(|(a, b)| a.to_bits() == b.to_bits())
        };
        if !other.kin_valid
            || !same(&other.kin_q)
            || (self.kin_valid && same(&self.kin_q))
            || other.s.len() != self.s.len()
        {
            return false;
        }
        core::mem::swap(&mut self.rot, &mut other.rot);
        core::mem::swap(&mut self.pos, &mut other.pos);
        core::mem::swap(&mut self.s, &mut other.s);
        core::mem::swap(&mut self.y, &mut other.y);
        core::mem::swap(&mut self.com, &mut other.com);
        core::mem::swap(&mut self.kin_q, &mut other.kin_q);
        core::mem::swap(&mut self.sin_cos, &mut other.sin_cos);
        core::mem::swap(&mut self.g, &mut other.g);
        core::mem::swap(&mut self.kin_valid, &mut other.kin_valid);
        core::mem::swap(&mut self.y_valid, &mut other.y_valid);
        core::mem::swap(&mut self.h_valid, &mut other.h_valid);
        core::mem::swap(&mut self.g_valid, &mut other.g_valid);
        self.epoch += 1;
        other.epoch += 1;
        true
    }

    /// Number of degrees of freedom this workspace was made for.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.s.len()
    }
}
