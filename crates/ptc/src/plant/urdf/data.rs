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

    /// Takes over `other`'s poses, motion subspaces and (where current) masses, first moments,
    /// centres of mass and inertias, when `other` (a workspace of the same model) holds them for
    /// `q` bit for bit and this one does not; `true` if it did. What is taken is what
    /// `update_kinematics`, `update_first_moments` and `update_dynamics` would compute here, so
    /// the results of every algorithm stay the same bits. The gravity torque and the links' poses
    /// are left to be computed again.
    pub(crate) fn adopt(&mut self, other: &RobotData, q: &[f64]) -> bool {
        let same = |a: &[f64]| {
            a.len() == q.len() && a.iter().zip(q).all(|(a, b)| a.to_bits() == b.to_bits())
        };
        if !other.kin_valid || !same(&other.kin_q) || (self.kin_valid && same(&self.kin_q)) {
            return false;
        }
        if other.s.len() != self.s.len() {
            return false;
        }
        self.rot.copy_from_slice(&other.rot);
        self.pos.copy_from_slice(&other.pos);
        self.s.copy_from_slice(&other.s);
        self.sin_cos.copy_from_slice(&other.sin_cos);
        self.kin_q.copy_from_slice(&other.kin_q);
        self.kin_valid = true;
        self.h_valid = other.h_valid;
        self.y_valid = other.y_valid;
        if other.h_valid || other.y_valid {
            self.y.copy_from_slice(&other.y);
            self.com.copy_from_slice(&other.com);
        }
        self.g_valid = false;
        self.epoch += 1;
        true
    }

    /// Number of degrees of freedom this workspace was made for.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.s.len()
    }
}
