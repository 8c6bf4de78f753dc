//! Obstacle avoidance (Khatib's potential through the Jacobian transpose) and its PTC
//! (Theorem 1, item 5): kinematics, gradients, parameter errors, no allocation per call, and the
//! two scenarios of the command line (`planar-obstacle`, `panda-obstacle`, same parameters).

use nalgebra::{DMatrix, Point3, Vector3};
use ptc::control::*;
use ptc::mapping::{FractionalPolynomial, TimeScale};
use ptc::plant::urdf::Robot;
use ptc::plant::{EulerLagrange, Kinematics, TwoLinkPlanar};
use ptc::sim::disturbance::NoDisturbance;
use ptc::sim::integrate::Tolerances;
use ptc::sim::{simulate, SimOptions, Solution, Status};
use ptc::Error;

// ---------------------------------------------------------------- allocation counting (per thread)

use crate::common;
use common::count;

// ---------------------------------------------------------------- fixtures

const DEG: f64 = std::f64::consts::PI / 180.0;

use common::fixtures::{panda7 as panda, panda_segments};

fn planar_segments() -> Vec<LinkSegment> {
    vec![
        LinkSegment::new(0, [0.0; 3], [1.0, 0.0, 0.0], 0.05),
        LinkSegment::new(1, [0.0; 3], [1.0, 0.0, 0.0], 0.05),
    ]
}

fn fd_check_torque<K: Kinematics + EulerLagrange>(
    model: &mut K,
    av: &mut ObstacleAvoidance,
    q: &[f64],
) -> (f64, f64) {
    let n = q.len();
    let mut tau = vec![0.0; n];
    av.add_torque(model, q, &vec![0.0; n], &mut tau);
    let h = 1e-6;
    let mut err: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for i in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let g = (av.potential(model, &qp) - av.potential(model, &qm)) / (2.0 * h);
        err = err.max((tau[i] + g).abs());
        scale = scale.max(tau[i].abs());
    }
    (err, scale)
}

// ---------------------------------------------------------------- kinematics

#[test]
fn planar_kinematics_match_the_arm_and_finite_differences() {
    let mut arm = TwoLinkPlanar::paper();
    let q = [0.3, -0.8];
    let mut jac = DMatrix::zeros(3, 2);
    for link in 0..2 {
        for s in [0.0, 0.4, 1.0] {
            let x = Kinematics::point_jacobian(
                &mut arm,
                &q,
                link,
                &Vector3::new(s, 0.0, 0.0),
                &mut jac,
            );
            let p = arm.point_on_link(&q, link, s);
            let j = arm.point_jacobian(&q, link, s);
            assert!((x.x - p[0]).abs() < 1e-14 && (x.y - p[1]).abs() < 1e-14 && x.z == 0.0);
            for r in 0..2 {
                for c in 0..2 {
                    assert!((jac[(r, c)] - j[r][c]).abs() < 1e-14, "link {link} s {s}");
                }
            }
            assert_eq!(
                jac.row(2)
                    .iter()
                    .copied()
                    .fold(0.0f64, |a, b| a.max(b.abs())),
                0.0
            );
        }
    }
    // an off-axis point, against finite differences
    let p = Vector3::new(0.3, 0.2, 0.1);
    Kinematics::point_jacobian(&mut arm, &q, 1, &p, &mut jac);
    let h = 1e-7;
    for i in 0..2 {
        let mut qp = q;
        let mut qm = q;
        qp[i] += h;
        qm[i] -= h;
        let xp = arm.link_pose(&qp, 1) * Point3::from(p);
        let xm = arm.link_pose(&qm, 1) * Point3::from(p);
        let d = (xp - xm) / (2.0 * h);
        assert!((d - jac.column(i)).norm() < 1e-8);
    }
    let (l, tip) = arm.end_effector_point().unwrap();
    let e = arm.link_pose(&q, l) * Point3::from(tip);
    let ee = arm.end_effector(&q);
    assert!((e.x - ee[0]).abs() < 1e-14 && (e.y - ee[1]).abs() < 1e-14);
    assert_eq!(arm.link_index("link2"), Some(1));
    assert_eq!(arm.link_index("link3"), None);
}

#[test]
fn robot_point_jacobian_matches_finite_differences() {
    let mut r = panda();
    let q = [0.1, -0.4, 0.3, -2.0, 0.2, 1.4, 0.5];
    let link = r.link_index("panda_hand").unwrap();
    let p = Vector3::new(0.01, 0.05, 0.08);
    let mut jac = DMatrix::zeros(3, 7);
    Kinematics::point_jacobian(&mut r, &q, link, &p, &mut jac);
    let h = 1e-7;
    for i in 0..7 {
        let mut qp = q;
        let mut qm = q;
        qp[i] += h;
        qm[i] -= h;
        let xp = Kinematics::link_pose(&mut r, &qp, link) * Point3::from(p);
        let xm = Kinematics::link_pose(&mut r, &qm, link) * Point3::from(p);
        let d = (xp - xm) / (2.0 * h);
        assert!((d - jac.column(i)).norm() < 1e-7, "column {i}");
    }
    let (l, _) = r.end_effector_point().unwrap();
    assert_eq!(r.link_name(l), "panda_hand_tcp");
}

// ---------------------------------------------------------------- geometry and potential

/// Points on several links at once are the points of each link alone, bit for bit, on a URDF
/// model (one kinematics check for all) and on a two-link arm (the trait's default), with links
/// repeated out of order and a configuration change in between.
#[test]
fn points_on_links_equal_each_link_s_points() {
    fn check<K: Kinematics>(model: &mut K, links: &[usize], qs: &[Vec<f64>]) {
        let local: Vec<Vector3<f64>> = (0..links.len())
            .map(|k| Vector3::new(0.1 * k as f64, -0.05, 0.02 * k as f64 - 0.1))
            .collect();
        let mut world = vec![Vector3::zeros(); links.len()];
        for q in qs {
            model.points_on_links(q, links, &local, &mut world);
            for (k, (&link, l)) in links.iter().zip(&local).enumerate() {
                let mut one = [Vector3::zeros()];
                model.link_points(q, link, std::slice::from_ref(l), &mut one);
                assert_eq!(world[k], one[0], "point {k} on link {link} at {q:?}");
            }
        }
    }
    let mut robot = panda();
    let n = robot.dof();
    let last = robot.link_count() - 1;
    let qs: Vec<Vec<f64>> = (0..3)
        .map(|k| (0..n).map(|i| 0.3 * k as f64 - 0.2 * i as f64).collect())
        .collect();
    check(&mut robot, &[last, last, 2, 5, 5, 2, 0, last], &qs);
    let mut arm = TwoLinkPlanar::paper();
    let qs = [vec![0.3, -0.7], vec![1.1, 0.4]];
    check(&mut arm, &[1, 1, 0, 1, 0, 0], &qs);
}

#[test]
fn closest_points_of_segments_match_brute_force() {
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for case in 0..300 {
        let mut v = || Vector3::new(rnd(), rnd(), rnd());
        let (p0, mut p1, q0, mut q1) = (v(), v(), v(), v());
        if case % 5 == 0 {
            q1 = q0; // a point
        }
        if case % 7 == 0 {
            p1 = p0 + (q1 - q0) * 0.7; // parallel
        }
        let (s, t) = closest_points_segments(&p0, &p1, &q0, &q1);
        let d = ((p0 + (p1 - p0) * s) - (q0 + (q1 - q0) * t)).norm();
        let mut best = f64::INFINITY;
        let m = 400;
        for i in 0..=m {
            let a = p0 + (p1 - p0) * (i as f64 / m as f64);
            // exact closest point of the second segment to `a`
            let e = q1 - q0;
            let tt = if e.norm_squared() > 0.0 {
                ((a - q0).dot(&e) / e.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            best = best.min((a - (q0 + e * tt)).norm());
        }
        assert!(d <= best + 1e-12, "case {case}: {d} > {best}");
        assert!(
            d >= best - (p1 - p0).norm() / m as f64 - 1e-12,
            "case {case}: {d} << {best}"
        );
    }
}

#[test]
fn potential_and_force_follow_khatib() {
    let o = Obstacle::sphere([0.0; 3], 0.1, 0.2, 0.01);
    assert_eq!(o.potential(0.2), 0.0);
    assert_eq!(o.force(0.25), 0.0);
    let rho = 0.05;
    assert!((o.potential(rho) - 0.5 * 0.01 * (20.0f64 - 5.0).powi(2)).abs() < 1e-12);
    assert!((o.force(rho) - 0.01 * (20.0 - 5.0) / (rho * rho)).abs() < 1e-9);
    let h = 1e-7;
    let fd = -(o.potential(rho + h) - o.potential(rho - h)) / (2.0 * h);
    assert!((fd - o.force(rho)).abs() < 1e-4 * o.force(rho));
    // continuous at the influence distance
    assert!(o.force(0.2 - 1e-9) < 1e-5);
    // finite inside the obstacle
    assert!(o.force(-0.1).is_finite() && o.force(-0.1) > 0.0);
}

#[test]
fn torque_is_minus_the_gradient_of_the_potential() {
    // planar arm, sphere and capsule (in the plane z = 0)
    let mut arm = TwoLinkPlanar::paper();
    let mut av = ObstacleAvoidance::new(
        &arm,
        vec![
            Obstacle::sphere([1.3926, 0.9751, 0.0], 0.18, 0.25, 1e-3),
            Obstacle::capsule([0.3, -0.8, 0.0], [0.9, -0.6, 0.0], 0.1, 0.3, 2e-3),
        ],
        planar_segments(),
    )
    .unwrap();
    // configurations with both obstacles' clearances inside their influence but positive
    let mut tested = 0;
    let mut c = [0.0; 2];
    for i in 0..=24 {
        for j in 0..=16 {
            let q = [
                (-60.0 + 5.0 * i as f64) * DEG,
                (20.0 + 5.0 * j as f64) * DEG,
            ];
            av.clearances(&mut arm, &q, &mut c);
            if !c.iter().any(|&c| c > 0.01 && c < 0.2) || c.iter().any(|&c| c <= 0.01) {
                continue;
            }
            let (err, scale) = fd_check_torque(&mut arm, &mut av, &q);
            assert!(scale > 0.0, "inside the influence at {q:?}");
            assert!(err < 1e-6 * scale.max(1.0), "{err} vs {scale} at {q:?}");
            tested += 1;
        }
    }
    assert!(tested >= 10, "{tested} configurations tested");
    // Panda: a sphere and a capsule near the hand and forearm
    let mut r = panda();
    let segs = panda_segments(&r);
    let mut av = ObstacleAvoidance::new(
        &r,
        vec![
            Obstacle::sphere([0.66, 0.0, 0.25], 0.08, 0.15, 1e-3),
            Obstacle::capsule([0.2, -0.3, 0.8], [0.2, 0.3, 0.8], 0.05, 0.2, 1e-3),
        ],
        segs,
    )
    .unwrap();
    let mut tested = 0;
    let mut c = [0.0; 2];
    for i in 0..=36 {
        let q = [-0.9 + 0.05 * i as f64, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
        av.clearances(&mut r, &q, &mut c);
        if c.iter().any(|&c| c <= 0.01) || !c.iter().any(|&c| c < 0.15) {
            continue;
        }
        let (err, scale) = fd_check_torque(&mut r, &mut av, &q);
        assert!(scale > 0.0);
        assert!(err < 1e-6 * scale.max(1.0), "{err} vs {scale} at {q:?}");
        tested += 1;
    }
    assert!(tested >= 4, "{tested} configurations tested");
}

#[test]
fn clearance_is_the_distance_between_surfaces() {
    let mut arm = TwoLinkPlanar::paper();
    // arm along x at q = 0: link 2 spans x ∈ [1, 2]
    let mut av = ObstacleAvoidance::new(
        &arm,
        vec![Obstacle::sphere([1.5, 0.5, 0.0], 0.2, 0.1, 1.0).acting_on(vec![1])],
        planar_segments(),
    )
    .unwrap();
    assert_eq!(av.pairs(), &[(0, 1)]);
    let mut c = [0.0];
    av.clearances(&mut arm, &[0.0, 0.0], &mut c);
    assert!((c[0] - (0.5 - 0.2 - 0.05)).abs() < 1e-14);
    // outside the influence: no torque
    let mut tau = [0.0; 2];
    av.add_torque(&mut arm, &[0.0, 0.0], &[0.0; 2], &mut tau);
    assert_eq!(tau, [0.0, 0.0]);
}

// ---------------------------------------------------------------- errors

#[test]
fn bad_parameters_are_typed_errors() {
    let arm = TwoLinkPlanar::paper();
    let bad =
        |o: Obstacle, field: &str| match ObstacleAvoidance::new(&arm, vec![o], planar_segments()) {
            Err(Error::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
            other => panic!("expected an error on {field}, got {other:?}"),
        };
    bad(
        Obstacle::sphere([1.0, 1.0, 0.0], 0.0, 0.2, 1.0),
        "obstacles[0].radius",
    );
    bad(
        Obstacle::sphere([1.0, 1.0, 0.0], -1.0, 0.2, 1.0),
        "obstacles[0].radius",
    );
    bad(
        Obstacle::sphere([1.0, 1.0, 0.0], 0.1, 0.0, 1.0),
        "obstacles[0].influence",
    );
    bad(
        Obstacle::sphere([1.0, 1.0, 0.0], 0.1, 0.2, -1.0),
        "obstacles[0].gain",
    );
    bad(
        Obstacle::sphere([1.0, 1.0, 0.0], 0.1, 0.2, f64::INFINITY),
        "obstacles[0].gain",
    );
    bad(
        Obstacle::sphere([f64::NAN, 1.0, 0.0], 0.1, 0.2, 1.0),
        "obstacles[0].center[0]",
    );
    bad(
        Obstacle::capsule([0.0; 3], [1.0, f64::NAN, 0.0], 0.1, 0.2, 1.0),
        "obstacles[0].b[1]",
    );
    bad(
        Obstacle::sphere([1.0, 1.0, 0.0], 0.1, 0.2, 1.0).acting_on(vec![5]),
        "obstacles[0].links[0]",
    );
    let seg_err = |s: LinkSegment, field: &str| match ObstacleAvoidance::new(
        &arm,
        vec![Obstacle::sphere([1.0; 3], 0.1, 0.2, 1.0)],
        vec![s],
    ) {
        Err(Error::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
        other => panic!("expected an error on {field}, got {other:?}"),
    };
    seg_err(LinkSegment::point(2, [0.0; 3], 0.1), "segments[0].link");
    seg_err(LinkSegment::point(0, [0.0; 3], -0.1), "segments[0].radius");
    seg_err(
        LinkSegment::point(0, [0.0, f64::NAN, 0.0], 0.1),
        "segments[0].a[1]",
    );
    // an obstacle restricted to a link without segments
    match ObstacleAvoidance::new(
        &arm,
        vec![Obstacle::sphere([1.0; 3], 0.1, 0.2, 1.0).acting_on(vec![1])],
        vec![LinkSegment::point(0, [1.0, 0.0, 0.0], 0.0)],
    ) {
        Err(Error::InvalidParameter { field, value, .. }) => {
            assert_eq!(field, "obstacles[0].links[0]");
            assert!(value.contains("link2"));
        }
        other => panic!("{other:?}"),
    }
    // obstacles without any segment
    assert!(ObstacleAvoidance::new(
        &arm,
        vec![Obstacle::sphere([1.0; 3], 0.1, 0.2, 1.0)],
        vec![]
    )
    .is_err());
    // unknown link names
    let r = panda();
    match link_by_name(&r, "link_segments[3].link", "panda_link9") {
        Err(Error::InvalidParameter {
            field,
            value,
            allowed,
        }) => {
            assert_eq!(field, "link_segments[3].link");
            assert!(value.contains("panda_link9"));
            assert!(allowed.contains("panda_hand_tcp"));
        }
        other => panic!("{other:?}"),
    }
    assert!(link_by_name(&arm, "x", "link3").is_err());
    assert_eq!(link_by_name(&arm, "x", "link1").unwrap(), 0);
}

// ---------------------------------------------------------------- allocation

#[test]
fn obstacle_ptc_does_not_allocate() {
    let r = panda();
    let goal = [0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6];
    let itc = panda_itc(&r, &goal);
    let mut ptc = PrescribedTime::new(
        r.clone(),
        itc,
        FractionalPolynomial::new(2.0, &[(2.0, 1.0, 1.0)]).unwrap(),
        0.0,
        Switching::time(0.125),
    )
    .unwrap();
    let mut u = [0.0; 7];
    let v = [0.5, -1.0, 0.7, 0.2, -0.3, 1.1, -0.8];
    ptc.torque(0.0, &[0.0, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785], &v, &mut u);
    let n = count(|| {
        for k in 0..2000 {
            let t = k as f64 * 0.001;
            let q = [-0.9 + 0.0009 * k as f64, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
            ptc.torque(t, &q, &v, &mut u);
            ptc.torque_frozen(t, &q, &v, &mut u);
        }
    });
    assert_eq!(
        n, 0,
        "{n} allocations in 2000 PTC evaluations with obstacle avoidance"
    );
    assert!(u.iter().all(|x| x.is_finite()));
    // and on the planar arm
    let mut arm = TwoLinkPlanar::paper();
    let mut av = ObstacleAvoidance::new(
        &arm,
        vec![Obstacle::sphere([1.3926, 0.9751, 0.0], 0.18, 0.25, 1e-3)],
        planar_segments(),
    )
    .unwrap();
    let mut c = [0.0];
    let mut tau = [0.0; 2];
    let n = count(|| {
        for k in 0..2000 {
            let q = [0.35 - 0.00035 * k as f64, 1.3];
            av.add_torque(&mut arm, &q, &[0.0; 2], &mut tau);
            av.clearances(&mut arm, &q, &mut c);
        }
    });
    assert_eq!(n, 0);
}

// ---------------------------------------------------------------- the scenarios

/// `scenarios/panda-obstacle.toml`'s ITC: PD + g, the URDF joint limits (eq. 37, ρ = 0.15,
/// η = 1e-3) and the sphere.
fn panda_itc(r: &Robot, goal: &[f64]) -> ItcSum<ItcSum<PdGravity, JointLimits>, ObstacleAvoidance> {
    let pd = PdGravity::diagonal(
        &[-4.0, -5.0, -3.0, -2.0, -0.5, -0.5, -0.2],
        &[-6.0, -7.5, -4.5, -3.0, -0.25, -0.3, -0.08],
        goal,
        true,
    )
    .unwrap();
    pd.plus(panda_limits(r)).plus(panda_avoidance(r))
}

fn panda_limits(r: &Robot) -> JointLimits {
    let limits = r
        .model()
        .joint_limits()
        .iter()
        .enumerate()
        .map(|(i, l)| JointLimit {
            joint: i,
            q_min: l.lower,
            q_max: l.upper,
            rho: 0.15,
            eta: 1e-3,
        })
        .collect();
    JointLimits::new(7, limits).unwrap()
}

fn panda_avoidance(r: &Robot) -> ObstacleAvoidance {
    ObstacleAvoidance::new(
        r,
        vec![Obstacle::sphere([0.66, 0.0, 0.25], 0.08, 0.15, 1e-3)],
        panda_segments(r),
    )
    .unwrap()
}

fn planar_avoidance(arm: &TwoLinkPlanar) -> ObstacleAvoidance {
    ObstacleAvoidance::new(
        arm,
        vec![Obstacle::sphere([1.3926, 0.9751, 0.0], 0.18, 0.25, 1e-3)],
        planar_segments(),
    )
    .unwrap()
}

fn opts(t_end: f64, extra: Vec<f64>) -> SimOptions {
    SimOptions {
        t_end,
        tol: Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        },
        keep_steps: true,
        extra_outputs: extra,
        ..SimOptions::default()
    }
}

fn run<P: EulerLagrange, C: Simulated>(
    plant: &mut P,
    c: &mut C,
    q0: &[f64],
    o: &SimOptions,
) -> Solution {
    let n = q0.len();
    let s = simulate(plant, c, &NoDisturbance { n }, q0, &vec![0.0; n], o).unwrap();
    assert_eq!(s.status, Status::Completed);
    s
}

fn err_at(s: &Solution, goal: &[f64], t: f64) -> f64 {
    let mut y = vec![0.0; 2 * goal.len()];
    s.state_at(t, &mut y).unwrap();
    y.iter()
        .zip(goal)
        .map(|(q, g)| (q - g).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn min_clearance<K: Kinematics>(
    s: &Solution,
    av: &mut ObstacleAvoidance,
    model: &mut K,
    t_end: f64,
) -> f64 {
    let n = s.trajectory.n;
    let mut y = vec![0.0; 2 * n];
    let mut c = vec![0.0; av.obstacles().len()];
    let mut m = f64::INFINITY;
    for k in 0..=4000 {
        s.state_at(t_end * k as f64 / 4000.0, &mut y).unwrap();
        av.clearances(model, &y[..n], &mut c);
        m = c.iter().copied().fold(m, f64::min);
    }
    m
}

/// `q_PTC(t) = q_ITC(κ(t))` before switching, on a fine grid, from the dense outputs.
fn max_path_difference(
    ptc: &Solution,
    itc: &Solution,
    kappa: &dyn TimeScale,
    t_s: f64,
    n: usize,
) -> f64 {
    let mut yp = vec![0.0; 2 * n];
    let mut yi = vec![0.0; 2 * n];
    let mut worst: f64 = 0.0;
    for k in 0..=2000 {
        let t = t_s * k as f64 / 2000.0 * (1.0 - 1e-12);
        ptc.state_at(t, &mut yp).unwrap();
        itc.state_at(kappa.kappa(t), &mut yi).unwrap();
        for i in 0..n {
            worst = worst.max((yp[i] - yi[i]).abs());
        }
    }
    worst
}

#[test]
fn planar_obstacle_ptc_follows_the_itc_path_and_avoids_the_disc() {
    let q0 = [20.0 * DEG, 70.0 * DEG];
    let goal = [-20.0 * DEG, 70.0 * DEG];
    let (tau, eps) = (3.0, 0.15);
    let kappa = FractionalPolynomial::new(tau, &[(tau, 1.0, 1.0)]).unwrap();
    let t_s = tau - eps;
    let pd = || PdGravity::diagonal(&[-2.0, -0.6], &[-4.0, -1.2], &goal, true).unwrap();
    let mut arm = TwoLinkPlanar::paper();
    let mut av = planar_avoidance(&arm);
    // Without the obstacle term the ITC runs into the disc.
    let mut free = ItcController::new(arm.clone(), pd()).unwrap();
    let s_free = run(&mut arm, &mut free, &q0, &opts(20.0, vec![]));
    let c_free = min_clearance(&s_free, &mut av, &mut arm, 20.0);
    assert!(c_free < -0.05, "the obstacle is not in the way: {c_free}");
    // The disc also cuts the straight line between the start and goal end-effector positions.
    let (a, b) = (arm.end_effector(&q0), arm.end_effector(&goal));
    let (a, b) = (Vector3::new(a[0], a[1], 0.0), Vector3::new(b[0], b[1], 0.0));
    let c = Vector3::new(1.3926, 0.9751, 0.0);
    let (s, _) = closest_points_segments(&a, &b, &c, &c);
    assert!((a + (b - a) * s - c).norm() < 0.18);

    let kappa_ts = kappa.kappa(t_s);
    let mut itc = ItcController::new(arm.clone(), pd().plus(planar_avoidance(&arm))).unwrap();
    let s_itc = run(&mut arm, &mut itc, &q0, &opts(kappa_ts + 1.0, vec![]));
    let mut ptc = PrescribedTime::new(
        arm.clone(),
        pd().plus(planar_avoidance(&arm)),
        kappa.clone(),
        0.0,
        Switching::time(eps),
    )
    .unwrap();
    let s_ptc = run(&mut arm, &mut ptc, &q0, &opts(10.0, vec![t_s, tau]));
    assert_eq!(s_ptc.t_switch, Some(t_s));

    let d = max_path_difference(&s_ptc, &s_itc, &kappa, t_s, 2);
    assert!(d < 1e-6, "q_PTC(t) − q_ITC(κ(t)) = {d} rad");
    let c_itc = min_clearance(&s_itc, &mut av, &mut arm, 20.0);
    let c_ptc = min_clearance(&s_ptc, &mut av, &mut arm, 10.0);
    assert!(c_itc > 0.05 && c_ptc > 0.05, "clearances {c_itc}, {c_ptc}");
    // The PTC is at the goal by τ − ε; the ITC is far from it at τ, and converges later.
    eprintln!(
        "planar-obstacle: path difference {d:.2e} rad, clearance free {c_free:.4} m, ITC \
         {c_itc:.4} m, PTC {c_ptc:.4} m; error PTC at t_s {:.2e}, ITC at tau {:.3}",
        err_at(&s_ptc, &goal, t_s),
        err_at(&s_itc, &goal, tau)
    );
    assert!(err_at(&s_ptc, &goal, t_s) < 1e-6);
    assert!(err_at(&s_ptc, &goal, 10.0) < 1e-6);
    assert!(err_at(&s_itc, &goal, tau) > 0.2);
    assert!(err_at(&s_itc, &goal, 20.0) < 1e-3);
}

#[test]
fn panda_obstacle_ptc_follows_the_itc_path_and_avoids_the_sphere() {
    let q0 = [-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
    let goal = [0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6];
    let (tau, eps) = (2.0, 0.1);
    let kappa = FractionalPolynomial::new(tau, &[(tau, 1.0, 1.0)]).unwrap();
    let t_s = tau - eps;
    let mut r = panda();
    let mut av = panda_avoidance(&r);
    let pd = || {
        PdGravity::diagonal(
            &[-4.0, -5.0, -3.0, -2.0, -0.5, -0.5, -0.2],
            &[-6.0, -7.5, -4.5, -3.0, -0.25, -0.3, -0.08],
            &goal,
            true,
        )
        .unwrap()
    };
    // Without the obstacle term the hand runs into the sphere.
    let mut free = ItcController::new(r.clone(), pd().plus(panda_limits(&r))).unwrap();
    let s_free = run(&mut r, &mut free, &q0, &opts(5.0, vec![]));
    let c_free = min_clearance(&s_free, &mut av, &mut r, 5.0);
    assert!(c_free < -0.03, "the obstacle is not in the way: {c_free}");

    let kappa_ts = kappa.kappa(t_s);
    let mut itc = ItcController::new(r.clone(), panda_itc(&r, &goal)).unwrap();
    let s_itc = run(&mut r, &mut itc, &q0, &opts(kappa_ts + 1.0, vec![]));
    let mut ptc = PrescribedTime::new(
        r.clone(),
        panda_itc(&r, &goal),
        kappa.clone(),
        0.0,
        Switching::time(eps),
    )
    .unwrap();
    let s_ptc = run(&mut r, &mut ptc, &q0, &opts(5.0, vec![t_s, tau]));

    let d = max_path_difference(&s_ptc, &s_itc, &kappa, t_s, 7);
    assert!(d < 1e-6, "q_PTC(t) − q_ITC(κ(t)) = {d} rad");
    let c_itc = min_clearance(&s_itc, &mut av, &mut r, kappa_ts);
    let c_ptc = min_clearance(&s_ptc, &mut av, &mut r, 5.0);
    assert!(c_itc > 0.02 && c_ptc > 0.02, "clearances {c_itc}, {c_ptc}");
    eprintln!(
        "panda-obstacle: path difference {d:.2e} rad, clearance free {c_free:.4} m, ITC \
         {c_itc:.4} m, PTC {c_ptc:.4} m; error PTC at t_s {:.2e}, ITC at tau {:.3}",
        err_at(&s_ptc, &goal, t_s),
        err_at(&s_itc, &goal, tau)
    );
    assert!(err_at(&s_ptc, &goal, t_s) < 1e-6);
    assert!(err_at(&s_ptc, &goal, 5.0) < 1e-6);
    assert!(err_at(&s_itc, &goal, tau) > 0.3);
    assert!(err_at(&s_itc, &goal, kappa_ts) < 1e-6);
}

/// A plant on the controller's own robot model takes over the kinematics the law computed at `q`
/// (`EulerLagrange::adopt_kinematics`), and only then: not from another robot parsed from the
/// same file, not twice, not at another configuration. What it takes gives the same `M(q)` and
/// `C(q̇,q)q̇ + g(q)` as its own evaluation, bit for bit, and what the model gets back in
/// exchange (the plant's previous configuration's) gives the law's torque there unchanged.
#[test]
fn a_plant_adopts_the_kinematics_of_its_own_model_only() {
    let q = common::fixtures::PANDA7_NEAR[0];
    let q_other = common::fixtures::PANDA7_NEAR[1];
    let v = common::fixtures::PANDA7_V;
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let r = panda();
    let mut ptc = common::fixtures::panda_ptc(&r);
    let mut reference = common::fixtures::panda_ptc(&panda());
    let (mut u, mut u_ref) = ([0.0; 7], [0.0; 7]);
    // the plant evaluated at `q_other` first, then the law at `q`
    let mut shared = r.clone();
    let mut m0 = DMatrix::zeros(7, 7);
    shared.mass_matrix(&q_other, &mut m0);
    ptc.torque_frozen(0.3, &q, &v, &mut u);
    let mut separate = panda();
    let model = Simulated::model_mut(&mut ptc).expect("a PTC has a nominal model");
    assert!(
        !separate.adopt_kinematics(model, &q),
        "another robot's model"
    );
    assert!(
        !shared.adopt_kinematics(model, &q_other),
        "another configuration"
    );
    assert!(shared.adopt_kinematics(model, &q));
    assert!(!shared.adopt_kinematics(model, &q), "already current");
    let (mut m1, mut m2) = (DMatrix::zeros(7, 7), DMatrix::zeros(7, 7));
    let (mut n1, mut n2) = ([0.0; 7], [0.0; 7]);
    shared.mass_matrix(&q, &mut m1);
    shared.nonlinear_effects(&q, &v, &mut n1);
    separate.mass_matrix(&q, &mut m2);
    separate.nonlinear_effects(&q, &v, &mut n2);
    assert_eq!(bits(m1.as_slice()), bits(m2.as_slice()));
    assert_eq!(bits(&n1), bits(&n2));
    // the law, now holding the plant's kinematics at `q_other`, evaluates there as a law on a
    // robot of its own does
    ptc.torque_frozen(0.3, &q_other, &v, &mut u);
    reference.torque_frozen(0.3, &q_other, &v, &mut u_ref);
    assert_eq!(bits(&u), bits(&u_ref));
}

/// A disturbed Panda PTC run (`panda-obstacle`'s law) on a plant that shares the controller's
/// model, and so its kinematics, gives the trajectory of a run on a plant parsed on its own, bit
/// for bit, through Dormand–Prince, `exprb43` in the ITC's time and `exprb2`.
#[test]
fn sharing_the_kinematics_leaves_a_panda_run_unchanged() {
    let q0 = [-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
    let d = ptc::sim::disturbance::integrated_noise(
        ptc::sim::disturbance::NoiseModel::SampledIntegrated,
        7,
        0.1,
        0.01,
        0.0,
        2.5,
        3,
    )
    .unwrap();
    let o = SimOptions {
        t_end: 2.5,
        ..SimOptions::default()
    };
    let r = panda();
    let run = |plant: &mut Robot| {
        let mut ptc = common::fixtures::panda_ptc(&r);
        simulate(plant, &mut ptc, &d, &q0, &[0.0; 7], &o).unwrap()
    };
    let (a, b) = (run(&mut r.clone()), run(&mut panda()));
    assert_eq!(a.status, Status::Completed);
    let methods: Vec<_> = a.integrators.iter().map(|(_, m)| m.name()).collect();
    assert!(methods.len() >= 3, "integrators {methods:?}");
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let (ta, tb) = (&a.trajectory, &b.trajectory);
    assert_eq!(bits(&ta.t), bits(&tb.t));
    assert_eq!(bits(&ta.q), bits(&tb.q));
    assert_eq!(bits(&ta.qd), bits(&tb.qd));
    assert_eq!(bits(&ta.u), bits(&tb.u));
    assert_eq!(a.stats, b.stats);
}
