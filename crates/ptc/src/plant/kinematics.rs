//! World positions and point Jacobians of points fixed on a model's links, for workspace terms of
//! an ITC such as obstacle avoidance ([`ObstacleAvoidance`](crate::control::ObstacleAvoidance)).
//!
//! Planar models are embedded in the world plane `z = 0` (their `x`–`y` plane), so every model
//! answers in 3-D and its Jacobians are `3 × n`.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::urdf::Robot;
use super::{AnyPlant, TwoLinkPaper, TwoLinkPlanar};
use nalgebra::{DMatrix, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A world-frame force `force` acting at a point fixed on link `link`: the point in the link's
/// frame (`local`) and in the world (`world`, its position at the configuration the force is
/// applied at, e.g. from [`Kinematics::link_points`]). Models use whichever of the two they need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointForce {
    /// The link the point is fixed on.
    pub link: usize,
    /// The point in the frame of `link`.
    pub local: Vector3<f64>,
    /// The same point in the world frame.
    pub world: Vector3<f64>,
    /// The force, in the world frame.
    pub force: Vector3<f64>,
}

/// Forward kinematics of points fixed on the links of a model.
///
/// Links are numbered `0..link_count()`; a point is given in the frame of its link. Methods take
/// `&mut self` because models may cache their kinematics in a workspace; none allocates.
///
/// Methods panic when `q` does not have the model's dimension, `link ≥ link_count()` or `jac` is not
/// `3 × dof` (validate link names once with [`Kinematics::link_index`]).
pub trait Kinematics {
    /// Number of links that points can be attached to.
    #[must_use]
    fn link_count(&self) -> usize;
    /// The name of link `link`.
    #[must_use]
    fn link_name(&self, link: usize) -> &str;
    /// The number of a link by name, `None` if there is no such link.
    #[must_use]
    fn link_index(&self, name: &str) -> Option<usize> {
        (0..self.link_count()).find(|&k| self.link_name(k) == name)
    }
    /// World pose of the frame of link `link` at `q`.
    #[must_use]
    fn link_pose(&mut self, q: &[f64], link: usize) -> Isometry3<f64>;
    /// Writes the `3 × n` Jacobian `∂x/∂q` of the world position `x` of `point` (in the frame of
    /// `link`) into `jac` and returns `x`.
    fn point_jacobian(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Vector3<f64>;
    /// Writes the world positions of `local` (points in the frame of `link`) at `q` into `world`
    /// (same length): one pose evaluation for all of them.
    fn link_points(
        &mut self,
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
        let pose = self.link_pose(q, link);
        for (w, l) in world.iter_mut().zip(local) {
            *w = (pose * Point3::from(*l)).coords;
        }
    }
    /// Writes the world positions of points on several links at `q` into `world`: `local[k]`, in
    /// the frame of link `links[k]` (the three slices of one length). By default one
    /// [`Kinematics::link_points`] per run of consecutive points on the same link; a URDF model
    /// checks its kinematics once for all of them (the same positions, bit for bit).
    fn points_on_links(
        &mut self,
        q: &[f64],
        links: &[usize],
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        check_points_on_links(links, local, world);
        let mut first = 0;
        while first < links.len() {
            let link = links[first];
            let end = first + links[first..].iter().take_while(|&&l| l == link).count();
            self.link_points(q, link, &local[first..end], &mut world[first..end]);
            first = end;
        }
    }
    /// Adds `Jᵀ f` to `out`: the joint torques of the world-frame force `f` acting at `point` (in
    /// the frame of `link`), `J` the Jacobian of [`Kinematics::point_jacobian`]. `jac` (`3 × dof`)
    /// is scratch space for models that form `J`; `out` has one entry per degree of freedom.
    fn add_point_force(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        f: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        self.point_jacobian(q, link, point, jac);
        for (i, o) in out.iter_mut().enumerate().take(jac.ncols()) {
            *o += jac[(0, i)] * f.x + jac[(1, i)] * f.y + jac[(2, i)] * f.z;
        }
    }
    /// Adds `Σ J_kᵀ f_k` to `out` for several point forces (the joint torques of all of them):
    /// by default one [`Kinematics::add_point_force`] each, at the points' `local` positions; a
    /// URDF model sums the forces' wrenches about the world origin (at their `world` positions)
    /// by body and makes one pass over its tree, the same torques to rounding.
    fn add_point_forces(
        &mut self,
        q: &[f64],
        forces: &[PointForce],
        jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        for pf in forces {
            self.add_point_force(q, pf.link, &pf.local, &pf.force, jac, out);
        }
    }
    /// A natural end-effector point: its link and its position in that link's frame (the tip of
    /// the last link of a planar arm; the origin of the last link of a URDF, or of its `*_tcp`
    /// link when it has one). `None` for a model without links.
    #[must_use]
    fn end_effector_point(&self) -> Option<(usize, Vector3<f64>)>;
}

/// Panics unless the arguments of [`Kinematics::points_on_links`] have one length.
pub(crate) fn check_points_on_links(
    links: &[usize],
    local: &[Vector3<f64>],
    world: &[Vector3<f64>],
) {
    assert!(
        links.len() == local.len() && local.len() == world.len(),
        "`links` has {} entries, `local` {} points, `world` {}",
        links.len(),
        local.len(),
        world.len()
    );
}

/// Pose of a frame rotated by `angle` about `z` with its origin at `(x, y, 0)`.
fn planar_pose(x: f64, y: f64, angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
    )
}

/// Two-link planar kinematics with lengths `l1` (link 1) and angles measured from the `x` axis,
/// `q2` relative to link 1. Link frames: origin at the link's joint, `x` along the link.
fn two_link_pose(l1: f64, q: &[f64], link: usize) -> Isometry3<f64> {
    match link {
        0 => planar_pose(0.0, 0.0, q[0]),
        1 => planar_pose(l1 * q[0].cos(), l1 * q[0].sin(), q[0] + q[1]),
        _ => panic!("link {link} out of range (a two-link arm has links 0 and 1)"),
    }
}

fn two_link_jacobian(
    l1: f64,
    q: &[f64],
    link: usize,
    point: &Vector3<f64>,
    jac: &mut DMatrix<f64>,
) -> Vector3<f64> {
    assert!(
        q.len() == 2 && jac.nrows() == 3 && jac.ncols() == 2,
        "two-link arm: `q` must have 2 entries and `jac` be 3x2"
    );
    let x = two_link_pose(l1, q, link) * nalgebra::Point3::from(*point);
    // Revolute joints about z: column j is z × (x − p_j), p_j the joint's position.
    let (x0, y0) = (x.x, x.y);
    jac.fill(0.0);
    jac[(0, 0)] = -y0;
    jac[(1, 0)] = x0;
    if link == 1 {
        let (ex, ey) = (l1 * q[0].cos(), l1 * q[0].sin());
        jac[(0, 1)] = -(y0 - ey);
        jac[(1, 1)] = x0 - ex;
    }
    x.coords
}

fn two_link_name(link: usize) -> &'static str {
    match link {
        0 => "link1",
        1 => "link2",
        _ => panic!("link {link} out of range (a two-link arm has links 0 and 1)"),
    }
}

/// Links `link1` (0) and `link2` (1) in the plane `z = 0`; the end effector is the tip of link 2.
impl Kinematics for TwoLinkPlanar {
    fn link_count(&self) -> usize {
        2
    }
    fn link_name(&self, link: usize) -> &str {
        two_link_name(link)
    }
    fn link_pose(&mut self, q: &[f64], link: usize) -> Isometry3<f64> {
        two_link_pose(self.params().l1, q, link)
    }
    fn point_jacobian(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Vector3<f64> {
        two_link_jacobian(self.params().l1, q, link, point, jac)
    }
    fn end_effector_point(&self) -> Option<(usize, Vector3<f64>)> {
        Some((1, Vector3::new(self.params().l2, 0.0, 0.0)))
    }
}

/// The paper's printed model with the link lengths stated in Section IV-B (`l1 = l2 = 1 m`, angles
/// from the horizontal): links `link1`, `link2` in the plane `z = 0`.
impl Kinematics for TwoLinkPaper {
    fn link_count(&self) -> usize {
        2
    }
    fn link_name(&self, link: usize) -> &str {
        two_link_name(link)
    }
    fn link_pose(&mut self, q: &[f64], link: usize) -> Isometry3<f64> {
        two_link_pose(1.0, q, link)
    }
    fn point_jacobian(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Vector3<f64> {
        two_link_jacobian(1.0, q, link, point, jac)
    }
    fn end_effector_point(&self) -> Option<(usize, Vector3<f64>)> {
        Some((1, Vector3::new(1.0, 0.0, 0.0)))
    }
}

/// Every URDF link (order of [`RobotModel::links`](super::urdf::RobotModel::links)).
impl Kinematics for Robot {
    fn link_count(&self) -> usize {
        self.model().links().len()
    }
    fn link_name(&self, link: usize) -> &str {
        &self.model().links()[link].name
    }
    fn link_index(&self, name: &str) -> Option<usize> {
        self.model().link_index(name)
    }
    fn link_pose(&mut self, q: &[f64], link: usize) -> Isometry3<f64> {
        Robot::link_pose(self, q, link)
    }
    fn point_jacobian(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Vector3<f64> {
        Robot::point_jacobian(self, q, link, point, jac)
    }
    fn link_points(
        &mut self,
        q: &[f64],
        link: usize,
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        Robot::link_points(self, q, link, local, world);
    }
    fn points_on_links(
        &mut self,
        q: &[f64],
        links: &[usize],
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        Robot::points_on_links(self, q, links, local, world);
    }
    fn add_point_force(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        f: &Vector3<f64>,
        _jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        Robot::add_point_force(self, q, link, point, f, out);
    }
    fn add_point_forces(
        &mut self,
        q: &[f64],
        forces: &[PointForce],
        _jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        Robot::add_point_forces(self, q, forces, out);
    }
    fn end_effector_point(&self) -> Option<(usize, Vector3<f64>)> {
        let links = self.model().links();
        let k = links
            .iter()
            .rposition(|l| l.name.ends_with("_tcp"))
            .or_else(|| links.len().checked_sub(1))?;
        Some((k, Vector3::zeros()))
    }
}

impl Kinematics for AnyPlant {
    fn link_count(&self) -> usize {
        match self {
            AnyPlant::Paper(p) => p.link_count(),
            AnyPlant::Planar(p) => p.link_count(),
            AnyPlant::Robot(p) => p.link_count(),
        }
    }
    fn link_name(&self, link: usize) -> &str {
        match self {
            AnyPlant::Paper(p) => p.link_name(link),
            AnyPlant::Planar(p) => p.link_name(link),
            AnyPlant::Robot(p) => p.link_name(link),
        }
    }
    fn link_index(&self, name: &str) -> Option<usize> {
        match self {
            AnyPlant::Paper(p) => p.link_index(name),
            AnyPlant::Planar(p) => p.link_index(name),
            AnyPlant::Robot(p) => Kinematics::link_index(&**p, name),
        }
    }
    fn link_pose(&mut self, q: &[f64], link: usize) -> Isometry3<f64> {
        match self {
            AnyPlant::Paper(p) => p.link_pose(q, link),
            AnyPlant::Planar(p) => p.link_pose(q, link),
            AnyPlant::Robot(p) => Robot::link_pose(p, q, link),
        }
    }
    fn point_jacobian(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Vector3<f64> {
        match self {
            AnyPlant::Paper(p) => Kinematics::point_jacobian(p, q, link, point, jac),
            AnyPlant::Planar(p) => Kinematics::point_jacobian(p, q, link, point, jac),
            AnyPlant::Robot(p) => Robot::point_jacobian(p, q, link, point, jac),
        }
    }
    fn link_points(
        &mut self,
        q: &[f64],
        link: usize,
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        match self {
            AnyPlant::Paper(p) => p.link_points(q, link, local, world),
            AnyPlant::Planar(p) => p.link_points(q, link, local, world),
            AnyPlant::Robot(p) => Robot::link_points(p, q, link, local, world),
        }
    }
    fn points_on_links(
        &mut self,
        q: &[f64],
        links: &[usize],
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        match self {
            AnyPlant::Paper(p) => p.points_on_links(q, links, local, world),
            AnyPlant::Planar(p) => p.points_on_links(q, links, local, world),
            AnyPlant::Robot(p) => Robot::points_on_links(p, q, links, local, world),
        }
    }
    fn add_point_force(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        f: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        match self {
            AnyPlant::Paper(p) => p.add_point_force(q, link, point, f, jac, out),
            AnyPlant::Planar(p) => p.add_point_force(q, link, point, f, jac, out),
            AnyPlant::Robot(p) => Robot::add_point_force(p, q, link, point, f, out),
        }
    }
    fn add_point_forces(
        &mut self,
        q: &[f64],
        forces: &[PointForce],
        jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        match self {
            AnyPlant::Paper(p) => p.add_point_forces(q, forces, jac, out),
            AnyPlant::Planar(p) => p.add_point_forces(q, forces, jac, out),
            AnyPlant::Robot(p) => Robot::add_point_forces(p, q, forces, out),
        }
    }
    fn end_effector_point(&self) -> Option<(usize, Vector3<f64>)> {
        match self {
            AnyPlant::Paper(p) => p.end_effector_point(),
            AnyPlant::Planar(p) => p.end_effector_point(),
            AnyPlant::Robot(p) => p.end_effector_point(),
        }
    }
}

impl<T: Kinematics + ?Sized> Kinematics for Box<T> {
    fn link_count(&self) -> usize {
        (**self).link_count()
    }
    fn link_name(&self, link: usize) -> &str {
        (**self).link_name(link)
    }
    fn link_index(&self, name: &str) -> Option<usize> {
        (**self).link_index(name)
    }
    fn link_pose(&mut self, q: &[f64], link: usize) -> Isometry3<f64> {
        (**self).link_pose(q, link)
    }
    fn point_jacobian(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Vector3<f64> {
        (**self).point_jacobian(q, link, point, jac)
    }
    fn link_points(
        &mut self,
        q: &[f64],
        link: usize,
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        (**self).link_points(q, link, local, world);
    }
    fn points_on_links(
        &mut self,
        q: &[f64],
        links: &[usize],
        local: &[Vector3<f64>],
        world: &mut [Vector3<f64>],
    ) {
        (**self).points_on_links(q, links, local, world);
    }
    fn add_point_force(
        &mut self,
        q: &[f64],
        link: usize,
        point: &Vector3<f64>,
        f: &Vector3<f64>,
        jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        (**self).add_point_force(q, link, point, f, jac, out);
    }
    fn add_point_forces(
        &mut self,
        q: &[f64],
        forces: &[PointForce],
        jac: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        (**self).add_point_forces(q, forces, jac, out);
    }
    fn end_effector_point(&self) -> Option<(usize, Vector3<f64>)> {
        (**self).end_effector_point()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::urdf::RobotModel;

    fn configurations(n: usize) -> Vec<Vec<f64>> {
        let mut x = 0.29_f64;
        (0..20)
            .map(|_| {
                (0..n)
                    .map(|_| {
                        x = (x * 3.3 + 0.17).fract();
                        (x - 0.5) * 4.0
                    })
                    .collect()
            })
            .collect()
    }

    /// `add_point_force` (which walks the link's path without forming `J`) equals `Jᵀ f` from
    /// `point_jacobian` bit for bit; `link_points` equals the pose of `link_pose` to rounding
    /// (the URDF model applies the rotation matrix, `link_pose` its quaternion), and
    /// `add_point_forces` the sum of one `add_point_force` per force (the URDF model sums wrenches
    /// by body), on the URDF model (overridden) and on a planar arm (the trait's defaults, exact).
    fn check<K: Kinematics + crate::plant::EulerLagrange>(model: &mut K, batch_exact: bool) {
        let n = model.dof();
        let mut jac = DMatrix::zeros(3, n);
        let local = [
            Vector3::new(0.01, -0.03, 0.05),
            Vector3::new(-0.2, 0.1, 0.07),
        ];
        let f = Vector3::new(1.5, -0.25, 3.0);
        for q in configurations(n) {
            for link in 0..model.link_count() {
                let mut world = [Vector3::zeros(); 2];
                model.link_points(&q, link, &local, &mut world);
                let pose = model.link_pose(&q, link);
                for (w, l) in world.iter().zip(&local) {
                    let e = (pose * Point3::from(*l)).coords;
                    let scale = pose.translation.vector.norm() + l.norm();
                    assert!(
                        (w - e).amax() <= 4.0 * f64::EPSILON * scale,
                        "link {link} at {q:?}: {w:?} against {e:?}"
                    );
                }
                let mut direct = vec![0.25; n];
                model.add_point_force(&q, link, &local[1], &f, &mut jac, &mut direct);
                let mut j = DMatrix::zeros(3, n);
                model.point_jacobian(&q, link, &local[1], &mut j);
                let expected: Vec<f64> = (0..n)
                    .map(|i| 0.25 + (j[(0, i)] * f.x + j[(1, i)] * f.y + j[(2, i)] * f.z))
                    .collect();
                assert_eq!(direct, expected, "link {link} at {q:?}");
            }
            // Three forces on three links at once, against one `add_point_force` each.
            let links = [
                0,
                model.link_count() / 2,
                model.link_count().saturating_sub(1),
            ];
            let forces: Vec<PointForce> = links
                .iter()
                .enumerate()
                .map(|(k, &link)| {
                    let mut world = [Vector3::zeros()];
                    model.link_points(&q, link, &local[k % 2..k % 2 + 1], &mut world);
                    PointForce {
                        link,
                        local: local[k % 2],
                        world: world[0],
                        force: f * (1.0 + k as f64) - Vector3::new(0.0, 0.5 * k as f64, 0.0),
                    }
                })
                .collect();
            let mut batch = vec![0.25; n];
            model.add_point_forces(&q, &forces, &mut jac, &mut batch);
            let mut one_by_one = vec![0.25; n];
            for pf in &forces {
                model.add_point_force(&q, pf.link, &pf.local, &pf.force, &mut jac, &mut one_by_one);
            }
            let scale: f64 = forces
                .iter()
                .map(|pf| pf.force.norm() * (1.0 + pf.world.norm()))
                .sum();
            for (b, o) in batch.iter().zip(&one_by_one) {
                assert!(
                    (b - o).abs() <= 1e-14 * scale,
                    "at {q:?}: {batch:?} against {one_by_one:?}"
                );
            }
            if batch_exact {
                assert_eq!(batch, one_by_one, "the trait's default is exact");
            }
        }
    }

    #[test]
    fn point_forces_and_link_points_equal_the_jacobian_and_pose() {
        check(
            &mut Robot::new(RobotModel::builtin("panda").expect("panda")),
            false,
        );
        check(&mut TwoLinkPlanar::paper(), true);
        check(
            &mut AnyPlant::Robot(Box::new(Robot::new(
                RobotModel::builtin("panda").expect("panda"),
            ))),
            false,
        );
    }
}
