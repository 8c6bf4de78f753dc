//! A model chosen at run time (scenario files).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::urdf::Robot;
use super::{EulerLagrange, TwoLinkPaper, TwoLinkPlanar};
use nalgebra::DMatrix;

/// Any of the library's models, dispatched without a trait object.
#[derive(Debug, Clone)]
pub enum AnyPlant {
    /// The paper's printed two-link model.
    Paper(TwoLinkPaper),
    /// The textbook planar two-link arm.
    Planar(TwoLinkPlanar),
    /// A manipulator from URDF.
    Robot(Box<Robot>),
}

macro_rules! dispatch {
    ($self:ident, $p:ident => $e:expr) => {
        match $self {
            AnyPlant::Paper($p) => $e,
            AnyPlant::Planar($p) => $e,
            AnyPlant::Robot($p) => $e,
        }
    };
}

impl EulerLagrange for AnyPlant {
    fn dof(&self) -> usize {
        dispatch!(self, p => p.dof())
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        dispatch!(self, p => p.mass_matrix(q, m))
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        dispatch!(self, p => p.coriolis_matrix(q, qd, c))
    }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        dispatch!(self, p => p.gravity(q, g))
    }
    fn coriolis_times_velocity(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        dispatch!(self, p => p.coriolis_times_velocity(q, qd, out))
    }
    fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        dispatch!(self, p => p.nonlinear_effects(q, qd, out))
    }
    fn mass_times(&mut self, q: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        dispatch!(self, p => p.mass_times(q, v, out))
    }
    fn name(&self) -> &str {
        dispatch!(self, p => p.name())
    }
    fn two_link_constants(&self) -> Option<super::TwoLinkConstants> {
        dispatch!(self, p => p.two_link_constants())
    }
    fn as_robot(&self) -> Option<&Robot> {
        dispatch!(self, p => p.as_robot())
    }
    fn as_robot_mut(&mut self) -> Option<&mut Robot> {
        dispatch!(self, p => p.as_robot_mut())
    }
    fn adopt_kinematics(&mut self, other: &mut dyn EulerLagrange, q: &[f64]) -> bool {
        dispatch!(self, p => p.adopt_kinematics(other, q))
    }
}
