//! Avoidance of fixed obstacles in the workspace by Khatib's repulsive potential, an ITC term.
//!
//! The robot is represented by [`LinkSegment`]s: segments (or points) fixed on its links, swept by a
//! sphere of radius `r` (capsules). Each [`Obstacle`] is a sphere or a capsule with an influence
//! distance `ρ0` and a gain `η`. For every obstacle and every segment it acts on, the clearance `ρ`
//! is the distance between the two surfaces (closest points of the two core segments minus both
//! radii), and the potential is
//!
//! `U = ½ η (1/ρ − 1/ρ0)²` for `ρ < ρ0`, else `0`,
//!
//! whose force on the closest point of the link segment is `F = −∇U = η (1/ρ − 1/ρ0)/ρ² n`, `n` the
//! unit vector from the obstacle's closest point to the link's, mapped to the joints by the
//! transpose of the point Jacobian: `τ = Jᵀ F = −∂U/∂q` (the workspace analogue of eq. 37).
//!
//! The term depends on `q` only, so the prescribed-time transform (eq. 19) keeps it unchanged in
//! shape: `κ̇² f(q̇/κ̇, q)` scales it by `κ̇²`, and the PTC follows the same obstacle-free path as
//! the ITC, faster (Theorem 1, item 5).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::Itc;
use crate::error::{check_finite, check_positive, Error, Result};
use crate::plant::{EulerLagrange, Kinematics, PointForce};
use nalgebra::{DMatrix, Vector3};

/// The geometry of an obstacle, in world coordinates (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObstacleShape {
    /// A ball of radius `radius > 0` around `center`.
    Sphere {
        /// Centre.
        center: Vector3<f64>,
        /// Radius (`> 0`).
        radius: f64,
    },
    /// The points within `radius > 0` of the segment from `a` to `b` (a cylinder with hemispherical
    /// caps; `a = b` is a sphere).
    Capsule {
        /// One end of the axis.
        a: Vector3<f64>,
        /// The other end of the axis.
        b: Vector3<f64>,
        /// Radius (`> 0`).
        radius: f64,
    },
}

impl ObstacleShape {
    /// The core segment `(a, b)` and the radius.
    fn core(&self) -> (Vector3<f64>, Vector3<f64>, f64) {
        match *self {
            ObstacleShape::Sphere { center, radius } => (center, center, radius),
            ObstacleShape::Capsule { a, b, radius } => (a, b, radius),
        }
    }
}

/// A fixed obstacle with its repulsive potential `U = ½ η (1/ρ − 1/ρ0)²`.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Geometry.
    pub shape: ObstacleShape,
    /// Influence distance `ρ0 > 0` (m): the potential acts where the clearance is below `ρ0`.
    pub influence: f64,
    /// Gain `η > 0` (N·m² · m, so that `F` is in N).
    pub gain: f64,
    /// The links whose segments the obstacle acts on (indices of
    /// [`Kinematics::link_name`]); empty: every segment.
    pub links: Vec<usize>,
}

impl Obstacle {
    /// A sphere acting on every segment.
    #[must_use]
    pub fn sphere(center: [f64; 3], radius: f64, influence: f64, gain: f64) -> Self {
        Self {
            shape: ObstacleShape::Sphere {
                center: Vector3::from(center),
                radius,
            },
            influence,
            gain,
            links: Vec::new(),
        }
    }

    /// A capsule (segment `a`–`b` swept by a sphere) acting on every segment.
    #[must_use]
    pub fn capsule(a: [f64; 3], b: [f64; 3], radius: f64, influence: f64, gain: f64) -> Self {
        Self {
            shape: ObstacleShape::Capsule {
                a: Vector3::from(a),
                b: Vector3::from(b),
                radius,
            },
            influence,
            gain,
            links: Vec::new(),
        }
    }

    /// The same obstacle acting only on the segments of these links.
    #[must_use]
    pub fn acting_on(mut self, links: Vec<usize>) -> Self {
        self.links = links;
        self
    }

    /// The potential `U(ρ) = ½ η (1/ρ − 1/ρ0)²` for `ρ < ρ0`, else `0` (J). The clearance is
    /// clamped below at `ρ0·1e-6`, as in [`JointLimit::gamma`](super::JointLimit::gamma).
    #[must_use]
    pub fn potential(&self, rho: f64) -> f64 {
        if rho >= self.influence {
            return 0.0;
        }
        let r = rho.max(self.influence * 1e-6);
        let w = 1.0 / r - 1.0 / self.influence;
        0.5 * self.gain * w * w
    }

    /// The magnitude of the repulsive force `−dU/dρ = η (1/ρ − 1/ρ0)/ρ²` for `ρ < ρ0`, else `0`
    /// (N), with the clearance clamped as in [`Obstacle::potential`].
    #[must_use]
    pub fn force(&self, rho: f64) -> f64 {
        if rho >= self.influence {
            return 0.0;
        }
        let r = rho.max(self.influence * 1e-6);
        self.gain * (1.0 / r - 1.0 / self.influence) / (r * r)
    }
}

/// A segment from `a` to `b` fixed on link `link` (coordinates in the link's frame, m), swept by a
/// sphere of radius `radius ≥ 0`: the part of the robot the obstacles keep away from. `a = b` is
/// a single control point (a sphere).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSegment {
    /// The link (index of [`Kinematics::link_name`]).
    pub link: usize,
    /// One end, in the link's frame.
    pub a: Vector3<f64>,
    /// The other end, in the link's frame.
    pub b: Vector3<f64>,
    /// Radius of the link around the segment (`≥ 0`).
    pub radius: f64,
}

impl LinkSegment {
    /// A segment on `link`.
    #[must_use]
    pub fn new(link: usize, a: [f64; 3], b: [f64; 3], radius: f64) -> Self {
        Self {
            link,
            a: Vector3::from(a),
            b: Vector3::from(b),
            radius,
        }
    }
    /// A single control point on `link` with a radius.
    #[must_use]
    pub fn point(link: usize, p: [f64; 3], radius: f64) -> Self {
        Self::new(link, p, p, radius)
    }
}

/// The number of a link by name; the error names `field` and lists the model's links.
pub fn link_by_name<K: Kinematics + ?Sized>(model: &K, field: &str, name: &str) -> Result<usize> {
    model.link_index(name).ok_or_else(|| {
        let names: Vec<&str> = (0..model.link_count())
            .map(|k| model.link_name(k))
            .collect();
        Error::param(
            field,
            format!("\"{name}\""),
            if names.is_empty() {
                "a link of the model (this model has no links)".to_string()
            } else {
                format!("one of the model's links: {}", names.join(", "))
            },
        )
    })
}

/// The closest points of the segments `p0`–`p1` and `q0`–`q1`: the parameters `(s, t) ∈ [0, 1]²`
/// of `p0 + s (p1 − p0)` and `q0 + t (q1 − q0)` (Ericson, *Real-Time Collision Detection*, 5.1.9).
/// Degenerate segments (points) are handled.
#[must_use]
pub fn closest_points_segments(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> (f64, f64) {
    let d2 = q1 - q0;
    closest_points_from(p0, p1, q0, &d2, d2.dot(&d2))
}

/// [`closest_points_segments`] with the second segment given by `q0`, its direction `d2 = q1 − q0`
/// and `e = d2 · d2` (an obstacle's, formed once): the same operations in the same order.
#[inline]
fn closest_points_from(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    d2: &Vector3<f64>,
    e: f64,
) -> (f64, f64) {
    const EPS: f64 = 1e-24;
    let d1 = p1 - p0;
    let r = p0 - q0;
    let a = d1.dot(&d1);
    if a <= EPS && e <= EPS {
        return (0.0, 0.0);
    }
    if a <= EPS {
        return (0.0, (d2.dot(&r) / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= EPS {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let f = d2.dot(&r);
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    let mut s = if denom > EPS * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// An obstacle's core segment `c0`–`c1` as the pair geometry reads it: `c0`, the direction
/// `d2 = c1 − c0`, `e = d2 · d2` and the radius (formed once, when the term is built).
#[derive(Debug, Clone, Copy)]
struct Core {
    c0: Vector3<f64>,
    d2: Vector3<f64>,
    e: f64,
    radius: f64,
}

impl Core {
    fn of(shape: &ObstacleShape) -> Self {
        let (c0, c1, radius) = shape.core();
        let d2 = c1 - c0;
        Self {
            c0,
            d2,
            e: d2.dot(&d2),
            radius,
        }
    }
}

/// The closest points of an obstacle–segment pair at a configuration, before the clearance is
/// compared with the influence distance.
#[derive(Debug, Clone, Copy)]
struct Closest {
    /// Clearance `ρ` (m).
    rho: f64,
    /// The parameter of the link segment's closest point (`0` at `a`, `1` at `b`).
    s: f64,
    /// That point in the world.
    p: Vector3<f64>,
    /// The vector from the obstacle's closest point to it, and its length.
    diff: Vector3<f64>,
    d: f64,
}

/// Geometry of one obstacle–segment pair at a configuration.
#[derive(Debug, Clone, Copy)]
struct PairGeometry {
    /// Clearance `ρ` (m).
    rho: f64,
    /// Unit vector from the obstacle towards the link.
    n: Vector3<f64>,
    /// The closest point of the link segment, in the link's frame.
    local: Vector3<f64>,
    /// The same point in the world.
    world: Vector3<f64>,
}

/// Khatib's obstacle-avoidance ITC term: `τ = Σ Jᵀ F` over obstacle–segment pairs, with
/// `F = η (1/ρ − 1/ρ0)/ρ² n = −∇U`, `U = ½ η (1/ρ − 1/ρ0)²` inside the influence distance `ρ0`,
/// `ρ` the clearance between the obstacle and each [`LinkSegment`] (closest points).
///
/// Add it to a stabilising ITC, e.g. `pd.plus(limits).plus(avoidance)` with
/// [`PdGravity`](super::PdGravity) and [`JointLimits`](super::JointLimits) (eq. 36 with a
/// workspace potential). Position-only, so the prescribed-time transform needs no special
/// treatment and the PTC's path equals the ITC's (Theorem 1, item 5). Evaluation does not
/// allocate (the Jacobian and the world segments are preallocated).
#[derive(Debug, Clone)]
pub struct ObstacleAvoidance {
    n: usize,
    obstacles: Vec<Obstacle>,
    segments: Vec<LinkSegment>,
    /// (obstacle, segment) pairs that interact.
    pairs: Vec<(usize, usize)>,
    /// The core of each obstacle ([`Core`]).
    cores: Vec<Core>,
    /// The ends of each segment, `a` then `b`, segment after segment: first in the frames of their
    /// links, then (from index `2 × segments`) in the world at the last evaluated configuration.
    points: Vec<Vector3<f64>>,
    /// The link of each point of `points`' first half (each segment's, twice).
    point_links: Vec<usize>,
    jac: DMatrix<f64>,
    /// The repulsive forces of the pairs within their obstacle's influence (capacity: every pair).
    forces: Vec<PointForce>,
}

impl ObstacleAvoidance {
    /// Builds the term for `model` (`n` = its degrees of freedom). Errors name the entry
    /// (`obstacles[k].radius`, `segments[j].link`, ...): obstacle radius, influence and gain finite
    /// and `> 0`, coordinates finite, segment radius finite and `≥ 0`, links of the model, and each
    /// link an obstacle is restricted to must carry at least one segment.
    pub fn new<K: Kinematics + EulerLagrange + ?Sized>(
        model: &K,
        obstacles: Vec<Obstacle>,
        segments: Vec<LinkSegment>,
    ) -> Result<Self> {
        let n = model.dof();
        let links = model.link_count();
        let check_vec = |field: String, v: &Vector3<f64>| -> Result<()> {
            for (i, x) in v.iter().enumerate() {
                check_finite(&format!("{field}[{i}]"), *x)?;
            }
            Ok(())
        };
        for (j, s) in segments.iter().enumerate() {
            let f = |x: &str| format!("segments[{j}].{x}");
            if s.link >= links {
                return Err(Error::param(
                    f("link"),
                    s.link,
                    format!("a link index in 0..{links}"),
                ));
            }
            check_vec(f("a"), &s.a)?;
            check_vec(f("b"), &s.b)?;
            if !(s.radius.is_finite() && s.radius >= 0.0) {
                return Err(Error::param(f("radius"), s.radius, "a finite number >= 0"));
            }
        }
        let mut pairs = Vec::new();
        for (k, o) in obstacles.iter().enumerate() {
            let f = |x: &str| format!("obstacles[{k}].{x}");
            match &o.shape {
                ObstacleShape::Sphere { center, radius } => {
                    check_vec(f("center"), center)?;
                    check_positive(&f("radius"), *radius)?;
                }
                ObstacleShape::Capsule { a, b, radius } => {
                    check_vec(f("a"), a)?;
                    check_vec(f("b"), b)?;
                    check_positive(&f("radius"), *radius)?;
                }
            }
            check_positive(&f("influence"), o.influence)?;
            check_positive(&f("gain"), o.gain)?;
            for (i, &l) in o.links.iter().enumerate() {
                if l >= links {
                    return Err(Error::param(
                        f(&format!("links[{i}]")),
                        l,
                        format!("a link index in 0..{links}"),
                    ));
                }
                if !segments.iter().any(|s| s.link == l) {
                    return Err(Error::param(
                        f(&format!("links[{i}]")),
                        format!("\"{}\"", model.link_name(l)),
                        "a link that carries at least one segment",
                    ));
                }
            }
            for (j, s) in segments.iter().enumerate() {
                if o.links.is_empty() || o.links.contains(&s.link) {
                    pairs.push((k, j));
                }
            }
        }
        if !obstacles.is_empty() && segments.is_empty() {
            return Err(Error::param(
                "segments",
                "[]",
                "at least one segment on the robot for the obstacles to act on",
            ));
        }
        let mut points: Vec<Vector3<f64>> = segments.iter().flat_map(|s| [s.a, s.b]).collect();
        points.resize(4 * segments.len(), Vector3::zeros());
        let point_links = segments.iter().flat_map(|s| [s.link, s.link]).collect();
        let cores = obstacles.iter().map(|o| Core::of(&o.shape)).collect();
        Ok(Self {
            n,
            points,
            point_links,
            obstacles,
            segments,
            forces: Vec::with_capacity(pairs.len()),
            pairs,
            cores,
            jac: DMatrix::zeros(3, n),
        })
    }

    /// Checks that the goal `q_d` is outside every obstacle's influence: inside it the repulsion
    /// is not zero and `q_d` is not an equilibrium of the ITC. The error names `goal` and the
    /// obstacle.
    pub fn check_goal<K: Kinematics + ?Sized>(
        &mut self,
        model: &mut K,
        goal: &[f64],
    ) -> Result<()> {
        let mut c = vec![0.0; self.obstacles.len()];
        self.clearances(model, goal, &mut c);
        for (k, (c, o)) in c.iter().zip(&self.obstacles).enumerate() {
            if *c < o.influence {
                return Err(Error::param(
                    "goal",
                    format!("{goal:?}"),
                    format!(
                        "outside the influence of obstacles[{k}] (its clearance is {c:.4} m < influence {} m): \
                         else q_d is not an equilibrium of the ITC",
                        o.influence
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that the configuration `q` (e.g. the initial one) does not intersect an obstacle.
    /// The error names `field` and the obstacle.
    pub fn check_collision_free<K: Kinematics + ?Sized>(
        &mut self,
        model: &mut K,
        field: &str,
        q: &[f64],
    ) -> Result<()> {
        let mut c = vec![0.0; self.obstacles.len()];
        self.clearances(model, q, &mut c);
        for (k, c) in c.iter().enumerate() {
            if *c <= 0.0 {
                return Err(Error::param(
                    field,
                    format!("{q:?}"),
                    format!("a configuration that does not intersect obstacles[{k}] (clearance {c:.4} m)"),
                ));
            }
        }
        Ok(())
    }

    /// The obstacles.
    #[must_use]
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }
    /// The link segments.
    #[must_use]
    pub fn segments(&self) -> &[LinkSegment] {
        &self.segments
    }
    /// The interacting `(obstacle, segment)` pairs.
    #[must_use]
    pub fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    fn update_world<K: Kinematics + ?Sized>(&mut self, model: &mut K, q: &[f64]) {
        let m = self.segments.len();
        let (local, world) = self.points.split_at_mut(2 * m);
        model.points_on_links(q, &self.point_links, local, world);
    }

    /// The closest points and the clearance of pair `(k, j)`; world segments must be up to date.
    #[inline]
    fn pair_closest(&self, k: usize, j: usize) -> Closest {
        let core = &self.cores[k];
        let w = 2 * (self.segments.len() + j);
        let (p0, p1) = (&self.points[w], &self.points[w + 1]);
        let (s, t) = closest_points_from(p0, p1, &core.c0, &core.d2, core.e);
        let p = p0 + (p1 - p0) * s;
        let c = core.c0 + core.d2 * t;
        let diff = p - c;
        let d = diff.norm();
        Closest {
            rho: d - core.radius - self.segments[j].radius,
            s,
            p,
            diff,
            d,
        }
    }

    /// Clearance and direction of pair `(k, j)` from its closest points `c`.
    #[inline]
    fn pair_geometry(&self, k: usize, j: usize, c: &Closest) -> PairGeometry {
        let n = if c.d > 1e-12 {
            c.diff / c.d
        } else {
            // Core segments touch: push along the normal of the obstacle's axis, or up.
            let axis = self.cores[k].d2;
            let up = Vector3::z();
            let v = up - axis * (axis.dot(&up) / axis.norm_squared().max(1e-300));
            if v.norm() > 1e-9 {
                v.normalize()
            } else {
                Vector3::x()
            }
        };
        let seg = &self.segments[j];
        PairGeometry {
            rho: c.rho,
            n,
            local: seg.a + (seg.b - seg.a) * c.s,
            world: c.p,
        }
    }

    /// Writes the smallest clearance `ρ` (m) of each obstacle to the segments it acts on at `q`
    /// into `out` (one entry per obstacle; negative when they intersect, `+∞` with no segment).
    ///
    /// # Panics
    /// If `out.len()` is not the number of obstacles (a caller's buffer of the wrong size, like an
    /// out-of-range slice index; this evaluation runs in the control loop and returns no `Result`).
    pub fn clearances<K: Kinematics + ?Sized>(
        &mut self,
        model: &mut K,
        q: &[f64],
        out: &mut [f64],
    ) {
        assert!(
            out.len() == self.obstacles.len(),
            "one clearance per obstacle"
        );
        self.update_world(model, q);
        out.fill(f64::INFINITY);
        for &(k, j) in &self.pairs {
            out[k] = out[k].min(self.pair_closest(k, j).rho);
        }
    }

    /// The total potential `Σ U` (J) at `q`; the term's torque is `−∂U/∂q`.
    pub fn potential<K: Kinematics + ?Sized>(&mut self, model: &mut K, q: &[f64]) -> f64 {
        self.update_world(model, q);
        self.pairs
            .iter()
            .map(|&(k, j)| self.obstacles[k].potential(self.pair_closest(k, j).rho))
            .sum()
    }

    /// Adds `τ = Σ Jᵀ F` at `q` to `out`.
    pub fn add_repulsion<K: Kinematics + ?Sized>(
        &mut self,
        model: &mut K,
        q: &[f64],
        out: &mut [f64],
    ) {
        self.update_world(model, q);
        let mut forces = core::mem::take(&mut self.forces);
        forces.clear();
        for &(k, j) in &self.pairs {
            let c = self.pair_closest(k, j);
            let o = &self.obstacles[k];
            if c.rho < o.influence {
                let g = self.pair_geometry(k, j, &c);
                forces.push(PointForce {
                    link: self.segments[j].link,
                    local: g.local,
                    world: g.world,
                    force: g.n * o.force(g.rho),
                });
            }
        }
        model.add_point_forces(q, &forces, &mut self.jac, &mut out[..self.n]);
        self.forces = forces;
    }
}

impl<P: EulerLagrange + Kinematics + ?Sized> Itc<P> for ObstacleAvoidance {
    fn dof(&self) -> usize {
        self.n
    }
    fn goal(&self) -> Option<&[f64]> {
        None
    }
    fn add_torque(&mut self, model: &mut P, q: &[f64], _qd: &[f64], out: &mut [f64]) {
        self.add_repulsion(model, q, out);
    }
}
