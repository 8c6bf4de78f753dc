//! [`Robot`]: a shared [`RobotModel`] plus its own [`RobotData`], implementing [`EulerLagrange`].

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use alloc::sync::Arc;
#[cfg(feature = "std")]
use std::path::Path;

use nalgebra::{DMatrix, Isometry3, Vector3};

use super::data::RobotData;
use super::model::RobotModel;
use super::{coriolis, crba, kinematics, rnea};
use crate::error::{Error, Result};
use crate::plant::kinematics::PointForce;
use crate::plant::EulerLagrange;

/// A URDF manipulator ready for evaluation: an immutable model shared by [`Arc`] and a private
/// workspace. Cloning shares the model and copies the workspace, so each clone can be used from its
/// own thread. No method allocates after construction.
///
/// Methods panic when a slice or matrix does not have the model's dimension.
#[derive(Debug, Clone)]
pub struct Robot {
    model: Arc<RobotModel>,
    data: RobotData,
}

impl Robot {
    /// Wraps a model (taking ownership).
    #[must_use]
    pub fn new(model: RobotModel) -> Self {
        Self::from_arc(Arc::new(model))
    }

    /// Wraps a shared model.
    #[must_use]
    pub fn from_arc(model: Arc<RobotModel>) -> Self {
        let data = RobotData::new(&model);
        Robot { model, data }
    }

    #[cfg(feature = "std")]
    /// Parses a URDF file (see [`RobotModel::from_urdf_file`]).
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        Ok(Self::new(RobotModel::from_urdf_file(path)?))
    }

    #[cfg(feature = "std")]
    /// Parses a URDF string (see [`RobotModel::from_urdf_str`]).
    pub fn from_urdf_str(text: &str) -> Result<Self> {
        Ok(Self::new(RobotModel::from_urdf_str(text)?))
    }

    /// The shared model.
    #[must_use]
    pub fn model(&self) -> &Arc<RobotModel> {
        &self.model
    }

    /// Inverse dynamics `τ = M(q)a + C(q̇,q)q̇ + g(q)` (RNEA).
    pub fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        rnea::rnea(&self.model, &mut self.data, q, qd, qdd, tau);
    }

    /// Writes the world pose of every link (order of [`RobotModel::links`]) into `out`.
    pub fn forward_kinematics(&mut self, q: &[f64], out: &mut [Isometry3<f64>]) {
        kinematics::forward_kinematics(&self.model, &mut self.data, q, out);
    }

    /// World pose of link number `link` (see [`RobotModel::link_index`]).
    #[must_use]
    pub fn link_pose(&mut self, q: &[f64], link: usize) -> Isometry3<f64> {
        kinematics::link_pose(&self.model, &mut self.data, q, link)
    }

    /// Writes the 3×n world-frame linear-velocity Jacobian of the point `point` (in the frame of
    /// link number `link`) into `jac`; returns the point's world position.
    pub fn point_jacobian(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Vector3<f64> {
        kinematics::point_jacobian(&self.model, &mut self.data, q, link, point, jac)
    }

    /// Writes the world positions of `local` (points in the frame of link number `link`) into
    /// `world` (same length).
    pub fn link_points(
        &mut self,
        q: &[f64],
        link: usize,
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        kinematics::link_points(&self.model, &mut self.data, q, link, local, world);
    }

    /// Writes the world positions of points on several links at `q` into `world`: `local[k]` in
    /// the frame of link `links[k]`, with one check of the kinematics for all of them (see
    /// [`Kinematics::points_on_links`](crate::plant::Kinematics::points_on_links)).
    ///
    /// # Panics
    /// If `q.len() != dof`, a link is out of range or the three slices differ in length.
    pub fn points_on_links(
        &mut self,
        q: &[f64],
        links: &[usize],
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        kinematics::points_on_links(&self.model, &mut self.data, q, links, local, world);
    }

    /// Adds `Jᵀ f` to `out`: the joint torques of the world-frame force `f` at `point` (in the frame
    /// of link number `link`), `J` the point Jacobian of [`Robot::point_jacobian`].
    pub fn add_point_force(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        f: &Vector3<f64>,
        out: &mut [f64],
    ) {
        kinematics::add_point_force(&self.model, &mut self.data, q, link, point, f, out);
    }

    /// Adds `Σ J_kᵀ f_k` to `out` for several world-frame point forces at once (one pass over the
    /// tree; see [`Kinematics::add_point_forces`](crate::plant::Kinematics::add_point_forces)).
    pub fn add_point_forces(&mut self, q: &[f64], forces: &[PointForce], out: &mut [f64]) {
        kinematics::add_point_forces(&self.model, &mut self.data, q, forces, out);
    }

    /// Index of a link by name, as an error naming it if it does not exist.
    pub fn link(&self, name: &str) -> Result<usize> {
        self.model
            .link_index(name)
            .ok_or_else(|| Error::Model(format!("link `{name}` does not exist")))
    }
}

impl EulerLagrange for Robot {
    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        crba::crba(&self.model, &mut self.data, q, m);
    }

    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        coriolis::coriolis_matrix(&self.model, &mut self.data, q, qd, c);
    }

    fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        rnea::gravity(&self.model, &mut self.data, q, g);
    }

    fn coriolis_times_velocity(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        rnea::coriolis_times_velocity(&self.model, &mut self.data, q, qd, out);
    }

    fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        rnea::nonlinear_effects(&self.model, &mut self.data, q, qd, out);
    }

    fn mass_times(&mut self, q: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        rnea::mass_times(&self.model, &mut self.data, q, v, out);
        true
    }

    fn name(&self) -> &str {
        self.model.name()
    }

    fn as_robot(&self) -> Option<&Robot> {
        Some(self)
    }

    fn as_robot_mut(&mut self) -> Option<&mut Robot> {
        Some(self)
    }

    /// Exchanges the kinematics with `other` where `other` is a [`Robot`] on the same shared
    /// model (`Arc::ptr_eq`) that holds them for `q` bit for bit, and this one does not already.
    fn adopt_kinematics(&mut self, other: &mut dyn EulerLagrange, q: &[f64]) -> bool {
        match other.as_robot_mut() {
            Some(o) if Arc::ptr_eq(&self.model, &o.model) => self.data.exchange(&mut o.data, q),
            _ => false,
        }
    }
}
