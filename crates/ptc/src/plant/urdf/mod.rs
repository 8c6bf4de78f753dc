//! Manipulators from URDF: rigid-body algorithms (CRBA, RNEA) over kinematic trees.
//!
//! The split follows Pinocchio: [`RobotModel`] is the immutable description parsed from a URDF
//! (joints, links, inertias; fixed joints merged into their parent bodies), [`RobotData`] is the
//! workspace of the algorithms, and [`Robot`] bundles an `Arc<RobotModel>` with a `RobotData` and
//! implements [`EulerLagrange`](crate::plant::EulerLagrange). One algorithm per module:
//!
//! - [`kinematics`]: forward kinematics and point Jacobians,
//! - [`crba`]: the inertia matrix `M(q)`,
//! - [`rnea`]: inverse dynamics, `C(q̇,q)q̇ + g(q)`, `C(q̇,q)q̇`, `g(q)`,
//! - [`coriolis`]: the Coriolis matrix `C(q̇,q)` with `Ṁ − 2C` skew-symmetric.
//!
//! All spatial quantities are computed in the world frame. Joint order (the order of `q`) is the
//! depth-first order of the moving joints from the root link, children in file order; it matches
//! Pinocchio's for the reference models.
//!
//! ```no_run
//! use ptc::plant::{urdf::RobotModel, urdf::Robot, EulerLagrange};
//! let model = RobotModel::from_urdf_file("reference/panda.urdf")?
//!     .lock_joints(&[("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)])?;
//! let mut robot = Robot::new(model);
//! let mut m = nalgebra::DMatrix::zeros(7, 7);
//! robot.mass_matrix(&[0.0; 7], &mut m);
//! # Ok::<(), ptc::Error>(())
//! ```

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

mod builtin;
pub mod coriolis;
pub mod crba;
mod data;
pub mod kinematics;
mod model;
#[cfg(feature = "serde")]
pub mod reference;
pub mod rnea;
mod robot;
mod spatial;

/// The `nalgebra` crate used in this module's API (for crates that do not depend on it directly).
#[doc(no_inline)]
pub use nalgebra;

pub use builtin::BUILTIN_URDF;
pub use data::RobotData;
pub use model::{JointInfo, JointLimits, JointType, LinkInfo, RobotModel, MAX_URDF_DEPTH};
pub use robot::Robot;
