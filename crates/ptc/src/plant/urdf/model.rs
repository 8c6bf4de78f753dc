//! [`RobotModel`]: the immutable description of a fixed-base manipulator parsed from URDF.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

#[cfg(not(feature = "std"))]
use alloc::collections::BTreeMap as HashMap;
#[cfg(feature = "std")]
use std::collections::HashMap;
#[cfg(feature = "std")]
use std::path::Path;

#[cfg_attr(not(feature = "std"), allow(unused_imports))]
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::spatial::skew;
use crate::error::{Error, Result};

/// Kind of a URDF joint supported by the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the axis, within `[lower, upper]`.
    Revolute,
    /// Unlimited rotation about the axis.
    Continuous,
    /// Translation along the axis, within `[lower, upper]`.
    Prismatic,
    /// No motion; the child link is merged into its parent body.
    Fixed,
}

impl JointType {
    /// `true` for joints that add a degree of freedom.
    #[must_use]
    pub fn is_moving(self) -> bool {
        !matches!(self, JointType::Fixed)
    }

    /// The URDF spelling (`revolute`, `continuous`, `prismatic`, `fixed`).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
        }
    }
}

impl core::fmt::Display for JointType {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Joint limits. Continuous joints have `lower = −∞`, `upper = +∞`, and so do revolute and
/// prismatic joints without a `<limit>` element (which the URDF format requires for them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Maximum effort (N·m or N); `0` when the URDF gives none.
    pub effort: f64,
    /// Maximum velocity (rad/s or m/s); `0` when the URDF gives none.
    pub velocity: f64,
}

/// One URDF joint as parsed (after any [`RobotModel::lock_joints`]).
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// Joint name.
    pub name: String,
    /// Joint type.
    pub joint_type: JointType,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame (= child link frame at zero position) in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
    /// The joint this one mimics (URDF `<mimic joint=...>`), if any. The model treats every
    /// moving joint as independent; a scenario refuses a moving mimic joint (lock it instead).
    pub mimic: Option<String>,
}

/// One URDF link's inertial data.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInfo {
    /// Link name.
    pub name: String,
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the link frame axes.
    pub inertia: Matrix3<f64>,
}

/// Kind of motion of a body's joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Motion1 {
    /// About a general axis (Rodrigues' formula).
    Revolute,
    /// About the joint frame's axis `k` (0, 1, 2 for `x`, `y`, `z`), positive or negative
    /// (`sign` ±1): the joint rotation mixes the two other columns (cyclic after `k`) of the placement.
    RevoluteAxis {
        k: usize,
        sign: f64,
    },
    Prismatic,
}

/// [`Motion1::RevoluteAxis`] for an axis along `±x`, `±y` or `±z` of the joint frame (exactly:
/// the other two components zero), else [`Motion1::Revolute`]. `axis` is a unit vector.
fn revolute_kind(axis: &Vector3<f64>) -> Motion1 {
    for k in 0..3 {
        let a = axis[k];
        if (a == 1.0 || a == -1.0) && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0 {
            return Motion1::RevoluteAxis { k, sign: a };
        }
    }
    Motion1::Revolute
}

/// A moving body: the links rigidly attached (through fixed joints) to the child of one moving joint.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    /// Parent body (`None` = the fixed base).
    pub parent: Option<usize>,
    /// One past the last body of this body's subtree (bodies are in depth-first order).
    pub subtree_end: usize,
    pub kind: Motion1,
    /// Placement of the joint frame in the parent body frame: rotation and translation.
    pub rot_pl: Matrix3<f64>,
    pub trans_pl: Vector3<f64>,
    /// Joint axis in the parent body frame (`rot_pl * axis`).
    pub axis_parent: Vector3<f64>,
    /// `rot_pl [a]` and `rot_pl [a]²` (Rodrigues' formula terms).
    pub rk: Matrix3<f64>,
    pub rk2: Matrix3<f64>,
    /// Mass, centre of mass and inertia about it, in the body frame (fixed children merged).
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia_com: Matrix3<f64>,
}

/// Where a URDF link sits: on which body (`None` = the base) and its pose in that body's frame.
#[derive(Debug, Clone)]
pub(crate) struct LinkFrame {
    pub body: Option<usize>,
    pub rot: Matrix3<f64>,
    pub trans: Vector3<f64>,
    /// The link's frame is its body's (`rot = 1`, `trans = 0`, e.g. the child link of a moving
    /// joint): its world pose is the body's, without a product.
    pub is_body_frame: bool,
}

/// An immutable fixed-base manipulator model (kinematic tree) built from a URDF.
///
/// Moving joints (revolute, continuous, prismatic) are numbered in depth-first order from the root
/// link, children in the order their joints appear in the file; fixed joints are merged into their
/// parent body (inertias combined). Floating and planar joints are rejected.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    root: String,
    links: Vec<LinkInfo>,
    joints: Vec<JointInfo>,
    /// Indices into `joints` of the moving joints, in dof order.
    moving: Vec<usize>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) link_frames: Vec<LinkFrame>,
    gravity: Vector3<f64>,
}

#[cfg(feature = "std")]
fn pose_to_iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    // in bounds: urdf-rs holds `xyz` and `rpy` as `[f64; 3]`
    let r = Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The largest accepted link mass (kg).
#[cfg(feature = "std")]
const MAX_MASS: f64 = 1e9;
/// The largest accepted entry of a link's inertia matrix (kg·m²).
#[cfg(feature = "std")]
const MAX_INERTIA: f64 = 1e12;
/// The largest accepted coordinate of an origin (m) and angle (rad).
#[cfg(feature = "std")]
const MAX_COORDINATE: f64 = 1e4;
/// The deepest element nesting accepted in a URDF document (a URDF needs 4 or 5).
pub const MAX_URDF_DEPTH: usize = 64;

/// An origin's `xyz` and `rpy`: finite and within [`MAX_COORDINATE`].
#[cfg(feature = "std")]
fn check_pose(what: &str, p: &urdf_rs::Pose) -> Result<()> {
    for (part, v) in [("xyz", &p.xyz), ("rpy", &p.rpy)] {
        if v.iter().any(|x| !x.is_finite()) {
            return err(format!("{what}: {part} has a non-finite entry"));
        }
        if v.iter().any(|x| x.abs() > MAX_COORDINATE) {
            return err(format!(
                "{what}: {part} has an entry beyond ±{MAX_COORDINATE:e}"
            ));
        }
    }
    Ok(())
}

/// What [`prescan`] learns from the raw document that the parsed form does not keep: the joints
/// that have a `<limit>` element.
#[cfg(feature = "std")]
struct Prescan {
    joints_with_limit: std::collections::HashSet<String>,
}

/// Reads the document once as plain XML (no recursion): refuses nesting deeper than
/// [`MAX_URDF_DEPTH`] (the URDF parser recurses per level) and notes which joints have a
/// `<limit>`.
#[cfg(feature = "std")]
fn prescan(text: &str) -> Result<Prescan> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0usize;
    let mut joint: Option<String> = None;
    let mut joint_depth = 0usize;
    let mut with_limit = std::collections::HashSet::new();
    loop {
        let ev = reader
            .read_event()
            .map_err(|e| Error::Model(format!("malformed URDF: {e}")))?;
        let (start, empty) = match &ev {
            Event::Start(e) => (Some(e), false),
            Event::Empty(e) => (Some(e), true),
            Event::End(_) => {
                if joint.is_some() && depth == joint_depth {
                    joint = None;
                }
                depth = depth.saturating_sub(1);
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        if let Some(e) = start {
            // no overflow: `depth` and `joint_depth` stay <= MAX_URDF_DEPTH (refused below)
            let level = depth + 1;
            if level > MAX_URDF_DEPTH {
                return err(format!(
                    "malformed URDF: elements nested deeper than {MAX_URDF_DEPTH} levels"
                ));
            }
            match e.local_name().as_ref() {
                b"joint" if level == 2 && !empty => {
                    let name = e
                        .try_get_attribute("name")
                        .ok()
                        .flatten()
                        .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()));
                    joint = name;
                    joint_depth = level;
                }
                b"limit" if level == joint_depth + 1 => {
                    if let Some(j) = &joint {
                        with_limit.insert(j.clone());
                    }
                }
                _ => {}
            }
            if !empty {
                depth = level;
            }
        }
    }
    Ok(Prescan {
        joints_with_limit: with_limit,
    })
}

fn err<T>(msg: String) -> Result<T> {
    Err(Error::Model(msg))
}

#[cfg(feature = "std")]
fn check_link(link: &urdf_rs::Link) -> Result<LinkInfo> {
    let name = &link.name;
    let inr = &link.inertial;
    let mass = inr.mass.value;
    if !mass.is_finite() || mass < 0.0 {
        return err(format!(
            "link `{name}`: mass {mass} must be finite and >= 0"
        ));
    }
    let i = &inr.inertia;
    let vals = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if vals.iter().any(|x| !x.is_finite()) {
        return err(format!("link `{name}`: inertia has a non-finite entry"));
    }
    let ilocal = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let zero_inertia = vals.iter().all(|&x| x == 0.0);
    if mass == 0.0 {
        if !zero_inertia {
            return err(format!(
                "link `{name}`: zero mass with a non-zero inertia matrix"
            ));
        }
    } else {
        // Symmetric by construction; positive definite iff its Cholesky factorisation exists.
        let ok = ilocal.cholesky().is_some();
        if !ok {
            // in bounds: the eigenvalues of a 3×3 matrix are a `Vector3`
            let ev = ilocal.symmetric_eigenvalues();
            return err(format!(
                "link `{name}`: inertia matrix is not positive definite (eigenvalues {:.3e}, {:.3e}, {:.3e})",
                ev[0], ev[1], ev[2]
            ));
        }
    }
    if mass > MAX_MASS || vals.iter().any(|x| x.abs() > MAX_INERTIA) {
        return err(format!(
            "link `{name}`: mass {mass} kg or an inertia entry beyond the largest accepted \
             ({MAX_MASS:e} kg, {MAX_INERTIA:e} kg·m²)"
        ));
    }
    if mass > 0.0 {
        // Principal moments of a physical body satisfy the triangle inequality.
        let ev = ilocal.symmetric_eigenvalues();
        // in bounds: the eigenvalues of a 3×3 matrix are a `Vector3`
        let (a, b, c) = (ev[0], ev[1], ev[2]);
        let slack = 1e-9 * (a + b + c);
        if a + b < c - slack || a + c < b - slack || b + c < a - slack {
            return err(format!(
                "link `{name}`: principal moments of inertia {a:.6e}, {b:.6e}, {c:.6e} violate \
                 the triangle inequality (each at most the sum of the other two), so no mass \
                 distribution has them"
            ));
        }
    }
    let o = &inr.origin;
    check_pose(&format!("link `{name}`: inertial origin"), o)?;
    // in bounds: urdf-rs holds `xyz` and `rpy` as `[f64; 3]`
    let r = Rotation3::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]);
    let rm = *r.matrix();
    Ok(LinkInfo {
        name: name.clone(),
        mass,
        com: Vector3::new(inr.origin.xyz[0], inr.origin.xyz[1], inr.origin.xyz[2]),
        inertia: rm * ilocal * rm.transpose(),
    })
}

#[cfg(feature = "std")]
fn check_joint(j: &urdf_rs::Joint, has_limit: bool) -> Result<JointInfo> {
    let name = &j.name;
    let joint_type = match j.joint_type {
        urdf_rs::JointType::Revolute => JointType::Revolute,
        urdf_rs::JointType::Continuous => JointType::Continuous,
        urdf_rs::JointType::Prismatic => JointType::Prismatic,
        urdf_rs::JointType::Fixed => JointType::Fixed,
        ref other => {
            let t = format!("{other:?}").to_lowercase();
            return err(format!(
                "joint `{name}`: type `{t}` is not supported (fixed-base manipulators with revolute, continuous, prismatic and fixed joints only)"
            ));
        }
    };
    check_pose(&format!("joint `{name}`: origin"), &j.origin)?;
    let origin = pose_to_iso(&j.origin);
    // in bounds: urdf-rs holds the axis as `[f64; 3]`
    let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
    // Scaled by its largest entry first, so that a huge axis normalises without overflow.
    let amax = a.amax();
    let axis = if !amax.is_finite() {
        if joint_type.is_moving() {
            return err(format!("joint `{name}`: axis has a non-finite entry"));
        }
        Vector3::x()
    } else if amax < 1e-12 {
        if joint_type.is_moving() {
            return err(format!("joint `{name}`: axis has zero length"));
        }
        Vector3::x()
    } else {
        let b = a / amax;
        b / b.norm()
    };
    let l = &j.limit;
    let limits = match joint_type {
        JointType::Continuous => JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: l.effort,
            velocity: l.velocity,
        },
        JointType::Revolute | JointType::Prismatic if !has_limit => JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: l.effort,
            velocity: l.velocity,
        },
        _ => JointLimits {
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
            velocity: l.velocity,
        },
    };
    if matches!(joint_type, JointType::Revolute | JointType::Prismatic)
        && (limits.lower.is_nan() || limits.upper.is_nan() || limits.lower > limits.upper)
    {
        return err(format!(
            "joint `{name}`: lower limit {} is above upper limit {}",
            limits.lower, limits.upper
        ));
    }
    Ok(JointInfo {
        name: name.clone(),
        joint_type,
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        origin,
        axis,
        limits,
        mimic: j.mimic.as_ref().map(|m| m.joint.clone()),
    })
}

impl RobotModel {
    #[cfg(feature = "std")]
    /// Parses a URDF file. Meshes and other geometry are ignored.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = crate::error::read_input_file(path).map_err(|e| Error::Model(e.to_string()))?;
        Self::from_urdf_str(&text)
    }

    #[cfg(feature = "std")]
    /// Parses a URDF document held in a string.
    ///
    /// Errors (never panics) on any input: malformed XML, nesting deeper than
    /// [`MAX_URDF_DEPTH`], unsupported joints, non-finite or out-of-range numbers, inertias that
    /// are not positive definite or violate the triangle inequality, trees that are not one tree.
    pub fn from_urdf_str(text: &str) -> Result<Self> {
        let scan = prescan(text)?;
        let robot = urdf_rs::read_from_string(text)
            .map_err(|e| Error::Model(format!("malformed URDF: {e}")))?;
        Self::from_parsed(&robot, |name| scan.joints_with_limit.contains(name))
    }

    #[cfg(feature = "std")]
    /// Builds the model from an already parsed [`urdf_rs::Robot`]. The parsed form does not tell
    /// whether a joint had a `<limit>`: a revolute or prismatic joint is taken with the limits
    /// it holds (`[0, 0]` when there was none); [`RobotModel::from_urdf_str`] knows better.
    pub fn from_urdf(robot: &urdf_rs::Robot) -> Result<Self> {
        Self::from_parsed(robot, |_| true)
    }

    #[cfg(feature = "std")]
    fn from_parsed(robot: &urdf_rs::Robot, has_limit: impl Fn(&str) -> bool) -> Result<Self> {
        let links = robot
            .links
            .iter()
            .map(check_link)
            .collect::<Result<Vec<_>>>()?;
        let joints = robot
            .joints
            .iter()
            .map(|j| check_joint(j, has_limit(&j.name)))
            .collect::<Result<Vec<_>>>()?;
        Self::build(
            robot.name.clone(),
            links,
            joints,
            Vector3::new(0.0, 0.0, -9.81),
        )
    }

    fn build(
        name: String,
        links: Vec<LinkInfo>,
        joints: Vec<JointInfo>,
        gravity: Vector3<f64>,
    ) -> Result<Self> {
        if links.is_empty() {
            return err(format!("robot `{name}` has no links"));
        }
        let mut link_idx: HashMap<&str, usize> = HashMap::new();
        for (k, l) in links.iter().enumerate() {
            if link_idx.insert(l.name.as_str(), k).is_some() {
                return err(format!("link `{}` is defined twice", l.name));
            }
        }
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
        let mut child_of: Vec<usize> = Vec::with_capacity(joints.len());
        for (k, j) in joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), k).is_some() {
                return err(format!("joint `{}` is defined twice", j.name));
            }
            let Some(&p) = link_idx.get(j.parent.as_str()) else {
                return err(format!(
                    "joint `{}`: parent link `{}` does not exist",
                    j.name, j.parent
                ));
            };
            let Some(&c) = link_idx.get(j.child.as_str()) else {
                return err(format!(
                    "joint `{}`: child link `{}` does not exist",
                    j.name, j.child
                ));
            };
            if p == c {
                return err(format!(
                    "joint `{}`: link `{}` is its own parent (kinematic loop)",
                    j.name, j.parent
                ));
            }
            // in bounds: `p` and `c` are link indices from `link_idx` (the enumerate over
            // `links`), `parent_joint` and `children` have one entry per link, and `other` is an
            // earlier `k` of this enumerate over `joints`
            if let Some(other) = parent_joint[c] {
                return err(format!(
                    "link `{}` has two parent joints `{}` and `{}` (kinematic loop or multiple parents)",
                    j.child, joints[other].name, j.name
                ));
            }
            parent_joint[c] = Some(k);
            children[p].push(k);
            child_of.push(c);
        }
        // in bounds: `k < links.len()` (the range), and `parent_joint` has one entry per link
        let roots: Vec<usize> = (0..links.len())
            .filter(|&k| parent_joint[k].is_none())
            .collect();
        if roots.is_empty() {
            return err("no root link: the joints form a kinematic loop".to_string());
        }
        if roots.len() > 1 {
            let names: Vec<String> = roots
                .iter()
                .map(|&k| format!("`{}`", links[k].name))
                .collect();
            return err(format!(
                "several root links {}: the model must be a single connected tree",
                names.join(", ")
            ));
        }
        // in bounds: `roots` is not empty (checked above)
        let root = roots[0];

        // Depth-first traversal, fixed joints merged into their parent body.
        let mut bodies: Vec<Body> = Vec::new();
        let mut moving: Vec<usize> = Vec::new();
        let mut link_frames: Vec<Option<LinkFrame>> = vec![None; links.len()];
        // Accumulated spatial inertia per body in the body frame: (m, m c, I about origin).
        let mut acc: Vec<(f64, Vector3<f64>, Matrix3<f64>)> = Vec::new();

        // Iterative (an explicit stack, no recursion): a chain of any length cannot overflow the
        // stack. `Enter` visits a link (through the joint that leads to it); `Close` ends the
        // subtree of a body.
        enum Task {
            Enter {
                joint: Option<usize>,
                link: usize,
                body: Option<usize>,
                x: Isometry3<f64>,
            },
            Close(usize),
        }
        let mut stack = vec![Task::Enter {
            joint: None,
            link: root,
            body: None,
            x: Isometry3::identity(),
        }];
        while let Some(task) = stack.pop() {
            let (link, body, x) = match task {
                // Indices below: `idx` and `b` are bodies pushed before (with an `acc` entry
                // each), `jk` is a joint index (from `children`), `link` the root or
                // `child_of[jk]` (a link index); `link_frames` and `children` have one entry per
                // link, `child_of` one per joint (the loop over `joints` above ran to the end).
                Task::Close(idx) => {
                    let end = bodies.len();
                    bodies[idx].subtree_end = end;
                    continue;
                }
                Task::Enter {
                    joint: Some(jk),
                    link,
                    body,
                    x,
                } if joints[jk].joint_type.is_moving() => {
                    let j = &joints[jk];
                    let pl = x * j.origin;
                    let rot_pl = *pl.rotation.to_rotation_matrix().matrix();
                    let k = skew(&j.axis);
                    let idx = bodies.len();
                    bodies.push(Body {
                        parent: body,
                        subtree_end: idx + 1,
                        kind: if j.joint_type == JointType::Prismatic {
                            Motion1::Prismatic
                        } else {
                            revolute_kind(&j.axis)
                        },
                        rot_pl,
                        trans_pl: pl.translation.vector,
                        axis_parent: rot_pl * j.axis,
                        rk: rot_pl * k,
                        rk2: rot_pl * k * k,
                        mass: 0.0,
                        com: Vector3::zeros(),
                        inertia_com: Matrix3::zeros(),
                    });
                    acc.push((0.0, Vector3::zeros(), Matrix3::zeros()));
                    moving.push(jk);
                    stack.push(Task::Close(idx));
                    (link, Some(idx), Isometry3::identity())
                }
                Task::Enter {
                    joint: Some(jk),
                    link,
                    body,
                    x,
                } => (link, body, x * joints[jk].origin),
                Task::Enter {
                    joint: None,
                    link,
                    body,
                    x,
                } => (link, body, x),
            };
            let rot = *x.rotation.to_rotation_matrix().matrix();
            let trans = x.translation.vector;
            let is_body_frame = rot == Matrix3::identity() && trans == Vector3::zeros();
            link_frames[link] = Some(LinkFrame {
                body,
                rot,
                trans,
                is_body_frame,
            });
            if let Some(b) = body {
                let li = &links[link];
                if li.mass > 0.0 {
                    let c = trans + rot * li.com;
                    let ic = rot * li.inertia * rot.transpose();
                    let s = super::spatial::SpatialInertia::from_com(li.mass, &c, &ic);
                    let a = &mut acc[b];
                    a.0 += s.m;
                    a.1 += s.h;
                    a.2 += s.i;
                }
            }
            // Reversed, so that the first child in file order is visited first.
            for &jk in children[link].iter().rev() {
                stack.push(Task::Enter {
                    joint: Some(jk),
                    link: child_of[jk],
                    body,
                    x,
                });
            }
        }

        // in bounds: `k` is a position in `link_frames` (one entry per link), `root` a link index
        if let Some(k) = link_frames.iter().position(|f| f.is_none()) {
            return err(format!(
                "link `{}` is not reachable from the root link `{}` (kinematic loop)",
                links[k].name, links[root].name
            ));
        }
        let link_frames: Vec<LinkFrame> = link_frames.into_iter().flatten().collect();

        // Convert accumulated inertias to (mass, com, inertia about com).
        for (b, (m, h, io)) in bodies.iter_mut().zip(acc.iter()) {
            if *m > 0.0 {
                let c = h / *m;
                let cc = c.dot(&c);
                let mut ic = *io;
                // in bounds: `r`, `k` < 3 on a 3×3 matrix and 3-vectors
                for r in 0..3 {
                    for k in 0..3 {
                        let d = if r == k { cc } else { 0.0 };
                        ic[(r, k)] -= m * (d - c[r] * c[k]);
                    }
                }
                b.mass = *m;
                b.com = c;
                b.inertia_com = ic;
            }
        }
        // A moving joint whose whole subtree is massless gives a zero row/column in M.
        // in bounds: `k < b.subtree_end <= bodies.len()` (a body's subtree ends after it, at most
        // at the last body), and `moving` has one entry per body (pushed together)
        for (k, b) in bodies.iter().enumerate() {
            let sub: f64 = bodies[k..b.subtree_end].iter().map(|d| d.mass).sum();
            if sub <= 0.0 {
                let j = &joints[moving[k]];
                return err(format!(
                    "joint `{}`: zero-mass link carries moving joint: child link `{}` and everything attached to it have zero mass and inertia, so M(q) would be singular",
                    j.name, j.child
                ));
            }
        }
        // in bounds: `root` is a link index
        Ok(RobotModel {
            name,
            root: links[root].name.clone(),
            links,
            joints,
            moving,
            bodies,
            link_frames,
            gravity,
        })
    }

    /// The robot's name from the URDF.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Name of the root (base) link.
    #[must_use]
    pub fn root_link(&self) -> &str {
        &self.root
    }

    /// Number of degrees of freedom (moving joints).
    #[must_use]
    pub fn dof(&self) -> usize {
        self.moving.len()
    }

    /// Gravity acceleration vector in the world frame (default `[0, 0, −9.81]`).
    #[must_use]
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Sets the gravity acceleration vector in the world frame.
    pub fn set_gravity(&mut self, g: Vector3<f64>) {
        self.gravity = g;
    }

    /// Builder form of [`RobotModel::set_gravity`].
    #[must_use]
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = g;
        self
    }

    /// The moving joints in dof order.
    #[must_use]
    pub fn joints(&self) -> impl ExactSizeIterator<Item = &JointInfo> + '_ {
        // in bounds: `moving` holds indices into `joints` (set by `build`)
        self.moving.iter().map(move |&k| &self.joints[k])
    }

    /// The `i`-th moving joint (dof order). Panics if `i >= dof()`.
    #[must_use]
    pub fn joint(&self, i: usize) -> &JointInfo {
        // panics on `i >= dof()` (documented); `moving` holds indices into `joints`
        &self.joints[self.moving[i]]
    }

    /// All URDF joints, including fixed ones, in file order.
    #[must_use]
    pub fn all_joints(&self) -> &[JointInfo] {
        &self.joints
    }

    /// Names of the moving joints in dof order.
    #[must_use]
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints().map(|j| j.name.as_str()).collect()
    }

    /// Types of the moving joints in dof order.
    #[must_use]
    pub fn joint_types(&self) -> Vec<JointType> {
        self.joints().map(|j| j.joint_type).collect()
    }

    /// Unit axes (in the joint frames) of the moving joints in dof order.
    #[must_use]
    pub fn joint_axes(&self) -> Vec<Vector3<f64>> {
        self.joints().map(|j| j.axis).collect()
    }

    /// Limits of the moving joints in dof order.
    #[must_use]
    pub fn joint_limits(&self) -> Vec<JointLimits> {
        self.joints().map(|j| j.limits).collect()
    }

    /// Index (dof order) of the moving joint called `name`.
    #[must_use]
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints().position(|j| j.name == name)
    }

    /// All links in file order.
    #[must_use]
    pub fn links(&self) -> &[LinkInfo] {
        &self.links
    }

    /// Link names in file order (the order of [`RobotModel::links`] and of forward kinematics).
    #[must_use]
    pub fn link_names(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }

    /// Index of the link called `name` (for forward kinematics and point Jacobians).
    #[must_use]
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Mass of the link called `name`.
    #[must_use]
    pub fn link_mass(&self, name: &str) -> Option<f64> {
        self.links.iter().find(|l| l.name == name).map(|l| l.mass)
    }

    /// Sum of all link masses, including the base.
    #[must_use]
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum()
    }

    /// Mass moved by the joints (all links except those rigidly attached to the base).
    #[must_use]
    pub fn moving_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Parent moving joint of each moving joint, in dof order (`None` = attached to the base).
    #[must_use]
    pub fn parents(&self) -> Vec<Option<usize>> {
        self.bodies.iter().map(|b| b.parent).collect()
    }

    /// A reduced model in which each listed joint is fixed at the given position (rad or m).
    ///
    /// The remaining moving joints keep their relative order. Errors name a joint that does not
    /// exist, is already fixed, or whose value is outside its limits.
    pub fn lock_joints(&self, locks: &[(&str, f64)]) -> Result<RobotModel> {
        let mut joints = self.joints.clone();
        for &(name, value) in locks {
            let Some(j) = joints.iter_mut().find(|j| j.name == name) else {
                return err(format!("joint `{name}` does not exist (cannot lock it)"));
            };
            if !j.joint_type.is_moving() {
                return err(format!("joint `{name}` is already fixed (cannot lock it)"));
            }
            if !value.is_finite() || value < j.limits.lower || value > j.limits.upper {
                return err(format!(
                    "joint `{name}`: lock value {value} is outside its limits [{}, {}]",
                    j.limits.lower, j.limits.upper
                ));
            }
            let motion = match j.joint_type {
                JointType::Prismatic => Isometry3::from_parts(
                    Translation3::from(j.axis * value),
                    UnitQuaternion::identity(),
                ),
                _ => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_scaled_axis(j.axis * value),
                ),
            };
            j.origin *= motion;
            j.joint_type = JointType::Fixed;
        }
        Self::build(self.name.clone(), self.links.clone(), joints, self.gravity)
    }
}
