//! URDF manipulators against independent references: Pinocchio 4.1 values for the Panda and a
//! double pendulum, the textbook planar two-link formulas, error cases, joint locking and a
//! zero-allocation check.

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};
use ptc::plant::urdf::{JointType, Robot, RobotModel};
use ptc::plant::EulerLagrange;
use ptc::Error;
use serde::Deserialize;

// ---------------------------------------------------------------- allocation counting

use crate::common;
use common::allocations as allocations_on_this_thread;

// ---------------------------------------------------------------- reference data

#[derive(Deserialize)]
struct Reference {
    model: String,
    joints: Vec<String>,
    nq: usize,
    gravity: [f64; 3],
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct Sample {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    M: Vec<Vec<f64>>,
    C: Vec<Vec<f64>>,
    g: Vec<f64>,
    nle: Vec<f64>,
    tau: Vec<f64>,
}

fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../reference")
}

fn load_reference(file: &str) -> Reference {
    let text = std::fs::read_to_string(reference_dir().join(file)).expect("reference file");
    serde_json::from_str(&text).expect("reference JSON")
}

fn load_model(file: &str) -> RobotModel {
    RobotModel::from_urdf_file(reference_dir().join(file)).expect("reference URDF")
}

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    let n = rows.len();
    DMatrix::from_fn(n, rows[0].len(), |i, j| rows[i][j])
}

/// `‖a − b‖ / max(‖b‖, 1)` (Frobenius / Euclidean).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let nb: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    d / nb.max(1.0)
}

#[derive(Default, Debug)]
struct MaxErr {
    m: f64,
    c: f64,
    cv: f64,
    cv_from_c: f64,
    g: f64,
    nle: f64,
    tau: f64,
    /// `M(q) a` by the Newton–Euler pass (`mass_times`) against Pinocchio's `M` times `a`.
    ma: f64,
}

fn compare_with_pinocchio(robot: &mut Robot, r: &Reference) -> MaxErr {
    let n = robot.dof();
    assert_eq!(n, r.nq);
    assert_eq!(robot.model().joint_names(), r.joints, "joint order");
    assert_eq!(robot.model().gravity().as_slice(), &r.gravity);
    let mut e = MaxErr::default();
    let mut m = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let mut g = vec![0.0; n];
    let mut nle = vec![0.0; n];
    let mut cv = vec![0.0; n];
    let mut tau = vec![0.0; n];
    let mut ma = vec![0.0; n];
    for s in &r.samples {
        robot.mass_matrix(&s.q, &mut m);
        robot.coriolis_matrix(&s.q, &s.v, &mut c);
        robot.gravity(&s.q, &mut g);
        robot.nonlinear_effects(&s.q, &s.v, &mut nle);
        robot.coriolis_times_velocity(&s.q, &s.v, &mut cv);
        robot.inverse_dynamics(&s.q, &s.v, &s.a, &mut tau);
        assert!(
            robot.mass_times(&s.q, &s.a, &mut ma),
            "a URDF model provides M(q) v"
        );
        let m_ref = matrix(&s.M);
        let c_ref = matrix(&s.C);
        let v = DVector::from_column_slice(&s.v);
        let cv_ref = &c_ref * &v;
        let cv_mine = &c * &v;
        e.m = e.m.max(rel(m.as_slice(), m_ref.as_slice()));
        e.c = e.c.max(rel(c.as_slice(), c_ref.as_slice()));
        e.cv = e.cv.max(rel(&cv, cv_ref.as_slice()));
        e.cv_from_c = e.cv_from_c.max(rel(cv_mine.as_slice(), cv_ref.as_slice()));
        e.g = e.g.max(rel(&g, &s.g));
        e.nle = e.nle.max(rel(&nle, &s.nle));
        e.tau = e.tau.max(rel(&tau, &s.tau));
        let ma_ref = &m_ref * DVector::from_column_slice(&s.a);
        e.ma = e.ma.max(rel(&ma, ma_ref.as_slice()));
    }
    e
}

fn assert_all_below(e: &MaxErr, tol: f64) {
    for (what, x) in [
        ("M", e.m),
        ("C", e.c),
        ("C v (RNEA)", e.cv),
        ("C v (matrix)", e.cv_from_c),
        ("g", e.g),
        ("nle", e.nle),
        ("tau", e.tau),
        ("M a", e.ma),
    ] {
        assert!(x <= tol, "{what}: relative error {x:e} > {tol:e}");
    }
}

#[test]
fn panda_matches_pinocchio() {
    let r = load_reference("panda-pinocchio.json");
    assert_eq!(r.model, "panda");
    let mut robot = Robot::new(load_model("panda.urdf"));
    let e = compare_with_pinocchio(&mut robot, &r);
    println!("panda vs Pinocchio: {e:?}");
    assert_all_below(&e, 1e-9);
}

#[test]
fn double_pendulum_matches_pinocchio() {
    let r = load_reference("double-pendulum-pinocchio.json");
    let mut robot = Robot::new(load_model("double_pendulum_simple.urdf"));
    let e = compare_with_pinocchio(&mut robot, &r);
    println!("double pendulum vs Pinocchio: {e:?}");
    assert_all_below(&e, 1e-9);
}

// ---------------------------------------------------------------- textbook two-link arm

/// The URDF's double pendulum turns about the world x axis, so it moves in the y–z plane; `q = 0`
/// points both links straight up (+z, against gravity). Link 1: joint-to-joint length 0.1, centre
/// of mass 0.05 from joint 1, mass 0.2, `I_xx` 0.000177083; link 2: centre of mass 0.1 from joint 2,
/// mass 0.3, `I_xx` 0.001015625. (Offsets along x, the axis, do not enter the planar dynamics.)
struct Textbook {
    l1: f64,
    lc1: f64,
    lc2: f64,
    m1: f64,
    m2: f64,
    i1: f64,
    i2: f64,
    g: f64,
}

const PENDULUM: Textbook = Textbook {
    l1: 0.1,
    lc1: 0.05,
    lc2: 0.1,
    m1: 0.2,
    m2: 0.3,
    i1: 0.000177083,
    i2: 0.001015625,
    g: 9.81,
};

impl Textbook {
    fn m(&self, q: &[f64]) -> DMatrix<f64> {
        let c2 = q[1].cos();
        let m22 = self.i2 + self.m2 * self.lc2 * self.lc2;
        let m12 = m22 + self.m2 * self.l1 * self.lc2 * c2;
        let m11 = self.i1
            + self.m1 * self.lc1 * self.lc1
            + self.i2
            + self.m2 * (self.l1 * self.l1 + self.lc2 * self.lc2 + 2.0 * self.l1 * self.lc2 * c2);
        DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22])
    }
    fn c(&self, q: &[f64], v: &[f64]) -> DMatrix<f64> {
        let h = -self.m2 * self.l1 * self.lc2 * q[1].sin();
        DMatrix::from_row_slice(2, 2, &[h * v[1], h * (v[0] + v[1]), -h * v[0], 0.0])
    }
    /// `∂P/∂q` with `P = g (m1 lc1 cos q1 + m2 (l1 cos q1 + lc2 cos(q1+q2)))`.
    fn g(&self, q: &[f64]) -> Vec<f64> {
        let s1 = q[0].sin();
        let s12 = (q[0] + q[1]).sin();
        vec![
            -self.g * ((self.m1 * self.lc1 + self.m2 * self.l1) * s1 + self.m2 * self.lc2 * s12),
            -self.g * self.m2 * self.lc2 * s12,
        ]
    }
}

#[test]
fn double_pendulum_matches_textbook() {
    let r = load_reference("double-pendulum-pinocchio.json");
    let mut robot = Robot::new(load_model("double_pendulum_simple.urdf"));
    let mut m = DMatrix::zeros(2, 2);
    let mut c = DMatrix::zeros(2, 2);
    let mut g = vec![0.0; 2];
    let mut cv = vec![0.0; 2];
    let mut qs: Vec<(Vec<f64>, Vec<f64>)> = r
        .samples
        .iter()
        .map(|s| (s.q.clone(), s.v.clone()))
        .collect();
    qs.push((vec![0.7, -1.9], vec![2.5, -3.0]));
    qs.push((vec![3.0, 2.0], vec![-1.0, 4.0]));
    for (q, v) in &qs {
        robot.mass_matrix(q, &mut m);
        robot.coriolis_matrix(q, v, &mut c);
        robot.gravity(q, &mut g);
        robot.coriolis_times_velocity(q, v, &mut cv);
        let tm = PENDULUM.m(q);
        let tc = PENDULUM.c(q, v);
        let tg = PENDULUM.g(q);
        let vv = DVector::from_column_slice(v);
        assert!(rel(m.as_slice(), tm.as_slice()) < 1e-9, "M {m} vs {tm}");
        assert!(rel(&g, &tg) < 1e-9, "g {g:?} vs {tg:?}");
        let tcv = &tc * &vv;
        assert!(rel(&cv, tcv.as_slice()) < 1e-9, "C v {cv:?} vs {tcv}");
        let mcv = &c * &vv;
        assert!(rel(mcv.as_slice(), tcv.as_slice()) < 1e-9);
    }
}

// ---------------------------------------------------------------- structural properties

/// `Ṁ − 2C` is skew-symmetric, with `Ṁ = Σ_k ∂M/∂q_k q̇_k` by central differences.
#[test]
fn mdot_minus_two_c_is_skew_symmetric() {
    let mut robot = Robot::new(load_model("panda.urdf"));
    let r = load_reference("panda-pinocchio.json");
    let n = robot.dof();
    let mut mp = DMatrix::zeros(n, n);
    let mut mm = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    for s in r.samples.iter().take(5) {
        let h = 1e-6;
        let qp: Vec<f64> = s.q.iter().zip(&s.v).map(|(q, v)| q + h * v).collect();
        let qm: Vec<f64> = s.q.iter().zip(&s.v).map(|(q, v)| q - h * v).collect();
        robot.mass_matrix(&qp, &mut mp);
        robot.mass_matrix(&qm, &mut mm);
        let mdot = (&mp - &mm) / (2.0 * h);
        robot.coriolis_matrix(&s.q, &s.v, &mut c);
        let n_mat = &mdot - &c * 2.0;
        let skew_err = (&n_mat + n_mat.transpose()).norm() / mdot.norm().max(1.0);
        assert!(skew_err < 1e-6, "Ṁ − 2C not skew: {skew_err:e}");
    }
}

#[test]
fn point_jacobian_matches_finite_differences_of_kinematics() {
    let model = load_model("panda.urdf");
    let link = model.link_index("panda_hand_tcp").unwrap();
    let n_links = model.links().len();
    let mut robot = Robot::new(model);
    let n = robot.dof();
    let q = [0.3, -0.5, 0.2, -1.8, 0.4, 1.6, -0.7, 0.01, 0.03];
    let p = Vector3::new(0.01, -0.02, 0.05);
    let mut jac = DMatrix::zeros(3, n);
    let x = robot.point_jacobian(&q, link, &p, &mut jac);
    let mut poses = vec![Isometry3::identity(); n_links];
    robot.forward_kinematics(&q, &mut poses);
    assert!((poses[link] * nalgebra::Point3::from(p) - nalgebra::Point3::from(x)).norm() < 1e-14);
    for k in 0..n {
        let h = 1e-6;
        let mut qp = q;
        let mut qm = q;
        qp[k] += h;
        qm[k] -= h;
        let xp = robot.link_pose(&qp, link) * nalgebra::Point3::from(p);
        let xm = robot.link_pose(&qm, link) * nalgebra::Point3::from(p);
        let col = (xp - xm) / (2.0 * h);
        for r in 0..3 {
            assert!((col[r] - jac[(r, k)]).abs() < 1e-8, "column {k}");
        }
    }
    // At q = 0 the Panda's flange (link 8) is 0.088 m forward and 0.333+0.316+0.384-0.107 high.
    let z = [0.0; 9];
    let l8 = robot.link_pose(&z, robot.link("panda_link8").unwrap());
    let t = l8.translation.vector;
    assert!(
        (t - Vector3::new(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107)).norm() < 1e-12,
        "{t}"
    );
}

#[test]
fn accessors_describe_the_panda() {
    let model = load_model("panda.urdf");
    assert_eq!(model.name(), "panda");
    assert_eq!(model.dof(), 9);
    assert_eq!(model.root_link(), "panda_link0");
    let types = model.joint_types();
    assert!(types[..7].iter().all(|&t| t == JointType::Revolute));
    assert!(types[7..].iter().all(|&t| t == JointType::Prismatic));
    assert_eq!(model.joint_axes()[8], Vector3::new(0.0, -1.0, 0.0));
    let lim = model.joint_limits()[3];
    assert_eq!(
        (lim.lower, lim.upper, lim.effort, lim.velocity),
        (-3.0718, -0.0698, 87.0, 2.175)
    );
    assert_eq!(model.link_mass("panda_hand"), Some(0.73));
    let total: f64 = [
        0.629769, 4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522, 0.73,
        0.015, 0.015,
    ]
    .iter()
    .sum();
    assert!((model.total_mass() - total).abs() < 1e-12);
    assert!((model.moving_mass() - (total - 0.629769)).abs() < 1e-12);
    assert_eq!(model.link_names().len(), 13);
    assert_eq!(model.all_joints().len(), 12);
    assert_eq!(model.gravity(), Vector3::new(0.0, 0.0, -9.81));
    let moon = model.clone().with_gravity(Vector3::new(0.0, 0.0, -1.62));
    let mut g = vec![0.0; 9];
    let mut g_moon = vec![0.0; 9];
    let q = [0.1, 0.5, -0.3, -1.2, 0.2, 1.0, 0.3, 0.02, 0.02];
    Robot::new(model).gravity(&q, &mut g);
    Robot::new(moon).gravity(&q, &mut g_moon);
    for (a, b) in g.iter().zip(&g_moon) {
        assert!((a * 1.62 / 9.81 - b).abs() < 1e-12);
    }
    let continuous = RobotModel::from_urdf_str(&chain("continuous", "1", "")).unwrap();
    let l = continuous.joint_limits()[0];
    assert!(l.lower == f64::NEG_INFINITY && l.upper == f64::INFINITY);
    assert_eq!(continuous.joint_types(), vec![JointType::Continuous]);
}

// ---------------------------------------------------------------- kinematic trees

/// A tree: base with two branches, a fixed joint in the middle of one. Checks the depth-first,
/// file-order numbering, the fixed-joint merge and the CRBA/RNEA consistency on a tree.
#[test]
fn trees_with_fixed_joints_are_consistent() {
    let urdf = r#"<robot name="tree">
      <link name="base"/>
      <link name="a"><inertial><origin xyz="0.1 0 0.2" rpy="0.1 0.2 0.3"/><mass value="1.0"/>
        <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
      <link name="a_tool"><inertial><origin xyz="0 0.1 0" rpy="0 0 0"/><mass value="0.5"/>
        <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
      <link name="b"><inertial><origin xyz="0 0 0.3" rpy="0 0 0"/><mass value="2.0"/>
        <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial></link>
      <link name="c"><inertial><origin xyz="0.05 0 0.1" rpy="0 0 0"/><mass value="0.7"/>
        <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.001"/></inertial></link>
      <joint name="ja" type="revolute"><parent link="base"/><child link="a"/>
        <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="jb" type="revolute"><parent link="base"/><child link="b"/>
        <origin xyz="0.2 0 0.1" rpy="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="a_fix" type="fixed"><parent link="a"/><child link="a_tool"/><origin xyz="0.3 0 0" rpy="0 0 0.5"/></joint>
      <joint name="jc" type="prismatic"><parent link="a_tool"/><child link="c"/>
        <origin xyz="0 0 0.1" rpy="0 0.2 0"/><axis xyz="1 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
    </robot>"#;
    let model = RobotModel::from_urdf_str(urdf).unwrap();
    assert_eq!(model.joint_names(), vec!["ja", "jc", "jb"]);
    assert_eq!(model.parents(), vec![None, Some(0), None]);
    let mut robot = Robot::new(model);
    let q = [0.4, 0.2, -0.7];
    let v = [1.0, -0.5, 2.0];
    let a = [0.3, 0.9, -1.1];
    let mut m = DMatrix::zeros(3, 3);
    let mut nle = vec![0.0; 3];
    let mut tau = vec![0.0; 3];
    robot.mass_matrix(&q, &mut m);
    robot.nonlinear_effects(&q, &v, &mut nle);
    robot.inverse_dynamics(&q, &v, &a, &mut tau);
    let expect = &m * DVector::from_column_slice(&a) + DVector::from_column_slice(&nle);
    assert!(rel(&tau, expect.as_slice()) < 1e-12);
    // Branches do not couple.
    assert_eq!(m[(0, 2)], 0.0);
    assert_eq!(m[(1, 2)], 0.0);
    assert!(m.clone().cholesky().is_some());
}

// ---------------------------------------------------------------- joint locking

#[test]
fn locking_the_fingers_gives_the_arm_block() {
    let full = load_model("panda.urdf");
    let locked = full
        .lock_joints(&[
            ("panda_finger_joint1", 0.013),
            ("panda_finger_joint2", 0.031),
        ])
        .unwrap();
    assert_eq!(locked.dof(), 7);
    assert_eq!(locked.joint_names(), full.joint_names()[..7].to_vec());
    let mut rf = Robot::new(full);
    let mut rl = Robot::new(locked);
    let mut mf = DMatrix::zeros(9, 9);
    let mut ml = DMatrix::zeros(7, 7);
    let mut gf = vec![0.0; 9];
    let mut gl = vec![0.0; 7];
    let mut nf = vec![0.0; 9];
    let mut nl = vec![0.0; 7];
    let r = load_reference("panda-pinocchio.json");
    for s in &r.samples {
        let mut q = s.q.clone();
        q[7] = 0.013;
        q[8] = 0.031;
        let mut v = s.v.clone();
        v[7] = 0.0;
        v[8] = 0.0;
        rf.mass_matrix(&q, &mut mf);
        rl.mass_matrix(&q[..7], &mut ml);
        let block = mf.view((0, 0), (7, 7)).into_owned();
        assert!(rel(ml.as_slice(), block.as_slice()) < 1e-12);
        rf.gravity(&q, &mut gf);
        rl.gravity(&q[..7], &mut gl);
        assert!(rel(&gl, &gf[..7]) < 1e-12);
        rf.nonlinear_effects(&q, &v, &mut nf);
        rl.nonlinear_effects(&q[..7], &v[..7], &mut nl);
        assert!(rel(&nl, &nf[..7]) < 1e-12);
    }
}

#[test]
fn locking_errors_name_the_joint() {
    let full = load_model("panda.urdf");
    for (locks, needle) in [
        (vec![("nope", 0.0)], "`nope`"),
        (vec![("panda_joint8", 0.0)], "`panda_joint8`"),
        (vec![("panda_finger_joint1", 0.5)], "`panda_finger_joint1`"),
    ] {
        let e = full.lock_joints(&locks).unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
    }
}

// ---------------------------------------------------------------- bad URDFs

/// A two-link chain `base -> l1 -> l2` with a configurable first joint type, link-1 inertial and
/// extra XML.
fn chain(joint_type: &str, l1_mass: &str, extra: &str) -> String {
    format!(
        r#"<robot name="bad">
      <link name="base"/>
      <link name="l1"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="{l1_mass}"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <joint name="j1" type="{joint_type}"><parent link="base"/><child link="l1"/>
        <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      {extra}
    </robot>"#
    )
}

fn model_error(urdf: &str) -> String {
    match RobotModel::from_urdf_str(urdf) {
        Err(e @ Error::Model(_)) => e.to_string(),
        Err(e) => panic!("wrong error kind: {e}"),
        Ok(_) => panic!("accepted a bad URDF"),
    }
}

#[test]
fn bad_urdfs_give_errors_naming_the_element() {
    let link = |name: &str, mass: f64, i: f64| {
        format!(
            r#"<link name="{name}"><inertial><mass value="{mass}"/>
            <inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial></link>"#
        )
    };
    let joint = |name: &str, t: &str, parent: &str, child: &str| {
        format!(
            r#"<joint name="{name}" type="{t}"><parent link="{parent}"/><child link="{child}"/>
            <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
        )
    };
    let cases: Vec<(String, Vec<&str>)> = vec![
        // malformed XML
        (
            "<robot name=\"x\"><link name=\"a\"></robot>".to_string(),
            vec!["malformed"],
        ),
        // missing parent / child
        (
            chain("revolute", "1", &joint("j2", "revolute", "ghost", "l1")),
            vec!["`j2`", "parent link `ghost` does not exist"],
        ),
        (
            chain("revolute", "1", &joint("j2", "revolute", "l1", "phantom")),
            vec!["`j2`", "child link `phantom` does not exist"],
        ),
        // a link with two parents
        (
            chain(
                "revolute",
                "1",
                &format!("{}{}", link("l2", 1.0, 0.01), {
                    let mut s = joint("j2", "revolute", "l1", "l2");
                    s.push_str(&joint("j3", "revolute", "base", "l2"));
                    s
                }),
            ),
            vec!["`l2`", "two parent joints", "`j2`", "`j3`"],
        ),
        // a loop detached from the root
        (
            chain(
                "revolute",
                "1",
                &format!(
                    "{}{}{}{}",
                    link("x", 1.0, 0.01),
                    link("y", 1.0, 0.01),
                    joint("jxy", "revolute", "x", "y"),
                    joint("jyx", "revolute", "y", "x")
                ),
            ),
            vec!["kinematic loop", "not reachable"],
        ),
        // a pure loop: no root
        (
            format!(
                "<robot name=\"r\">{}{}{}{}</robot>",
                link("x", 1.0, 0.01),
                link("y", 1.0, 0.01),
                joint("jxy", "revolute", "x", "y"),
                joint("jyx", "revolute", "y", "x")
            ),
            vec!["no root link", "kinematic loop"],
        ),
        // two roots
        (
            chain("revolute", "1", &link("island", 1.0, 0.01)),
            vec!["several root links", "`island`"],
        ),
        // non-positive-definite inertia
        (
            chain(
                "revolute",
                "1",
                &format!(
                    "{}{}",
                    link("l2", 1.0, -0.01),
                    joint("j2", "revolute", "l1", "l2")
                ),
            ),
            vec!["link `l2`", "not positive definite"],
        ),
        (
            chain(
                "revolute",
                "1",
                r#"<link name="l2"><inertial><mass value="1"/>
                <inertia ixx="0.01" ixy="0.02" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
                <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
                <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            ),
            vec!["link `l2`", "not positive definite"],
        ),
        // negative mass
        (chain("revolute", "-1", ""), vec!["link `l1`", "mass"]),
        // massless link carrying a moving joint, with nothing massive after it
        (
            chain(
                "revolute",
                "1",
                &format!(
                    "{}{}",
                    link("l2", 0.0, 0.0),
                    joint("j2", "revolute", "l1", "l2")
                ),
            ),
            vec!["joint `j2`", "zero-mass link carries moving joint", "`l2`"],
        ),
        // ... also through a fixed joint
        (
            chain(
                "revolute",
                "1",
                &format!(
                    "{}{}{}{}",
                    link("l2", 0.0, 0.0),
                    link("l3", 0.0, 0.0),
                    joint("j2", "prismatic", "l1", "l2"),
                    joint("j3", "fixed", "l2", "l3")
                ),
            ),
            vec!["joint `j2`", "zero-mass link carries moving joint"],
        ),
        // unsupported joints
        (
            chain("floating", "1", ""),
            vec!["joint `j1`", "floating", "not supported"],
        ),
        (
            chain("planar", "1", ""),
            vec!["joint `j1`", "planar", "not supported"],
        ),
        // zero axis
        (
            chain("revolute", "1", "").replace("axis xyz=\"0 0 1\"", "axis xyz=\"0 0 0\""),
            vec!["joint `j1`", "axis"],
        ),
    ];
    for (urdf, needles) in cases {
        let msg = model_error(&urdf);
        for needle in needles {
            assert!(msg.contains(needle), "`{needle}` not in: {msg}");
        }
    }
    // Zero-mass links on fixed joints (tool frames) and massless links followed by massive ones are
    // fine.
    let ok = chain(
        "revolute",
        "1",
        &format!(
            "{}{}{}{}{}{}",
            link("frame", 0.0, 0.0),
            joint("jf", "fixed", "l1", "frame"),
            link("cardan", 0.0, 0.0),
            joint("j2", "revolute", "l1", "cardan"),
            link("l3", 1.0, 0.01),
            joint("j3", "revolute", "cardan", "l3").replace("0 1 0", "1 0 0")
        ),
    );
    let m = RobotModel::from_urdf_str(&ok).unwrap();
    assert_eq!(m.dof(), 3);
    let mut robot = Robot::new(m);
    let mut mm = DMatrix::zeros(3, 3);
    robot.mass_matrix(&[0.1, 0.2, 0.3], &mut mm);
    assert!(mm.cholesky().is_some());
}

// ---------------------------------------------------------------- allocations

#[test]
fn evaluation_does_not_allocate() {
    let model = load_model("panda.urdf");
    let link = model.link_index("panda_hand_tcp").unwrap();
    let mut robot = Robot::new(model);
    let n = robot.dof();
    let mut m = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let mut jac = DMatrix::zeros(3, n);
    let mut nle = vec![0.0; n];
    let mut g = vec![0.0; n];
    let mut tau = vec![0.0; n];
    let p = Vector3::new(0.0, 0.0, 0.05);
    let mut q = [0.1, -0.4, 0.3, -2.0, 0.2, 1.4, 0.5, 0.01, 0.02];
    let v = [0.5, -1.0, 0.7, 0.2, -0.3, 1.1, -0.8, 0.05, -0.02];
    // The PTC of `panda-obstacle` on the arm (fingers held): PD + g, URDF joint limits and an
    // obstacle within reach of two segments, so that the obstacle forces are summed.
    use ptc::control::*;
    use ptc::mapping::FractionalPolynomial;
    let arm = Robot::new(
        load_model("panda.urdf")
            .lock_joints(&[("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)])
            .unwrap(),
    );
    let l = |name: &str| arm.model().link_index(name).unwrap();
    let avoidance = ObstacleAvoidance::new(
        &arm,
        vec![Obstacle::sphere([0.3, 0.3, 0.8], 0.08, 0.3, 1e-3)],
        vec![
            LinkSegment::new(l("panda_link4"), [0.0; 3], [-0.0825, 0.384, 0.0], 0.07),
            LinkSegment::new(l("panda_hand"), [0.0, -0.09, 0.03], [0.0, 0.09, 0.03], 0.03),
        ],
    )
    .unwrap();
    // the sphere acts along the loop below (clearance within its influence of 0.3 m)
    let (mut probe, mut arm_probe, mut clearance) = (avoidance.clone(), arm.clone(), [0.0]);
    for q0 in [0.0, 0.99] {
        let mut qa = q;
        qa[0] = q0;
        probe.clearances(&mut arm_probe, &qa[..7], &mut clearance);
        assert!(
            clearance[0] > 0.0 && clearance[0] < 0.3,
            "clearance {clearance:?}"
        );
    }
    let itc = PdGravity::diagonal(
        &[-4.0; 7],
        &[-6.0; 7],
        &[0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6],
        true,
    )
    .unwrap()
    .plus(JointLimits::from_urdf(arm.model(), 0.15, 1e-3).unwrap())
    .plus(avoidance);
    let kappa = FractionalPolynomial::new(2.0, &[(2.0, 1.0, 1.0)]).unwrap();
    let mut ptc = PrescribedTime::new(arm, itc, kappa, 0.0, Switching::time(0.125)).unwrap();
    let mut u = [0.0; 7];
    let mut mv = vec![0.0; n];
    let before = allocations_on_this_thread();
    for k in 0..100 {
        q[0] = 0.01 * k as f64;
        robot.mass_matrix(&q, &mut m);
        robot.nonlinear_effects(&q, &v, &mut nle);
        robot.point_jacobian(&q, link, &p, &mut jac);
        robot.coriolis_matrix(&q, &v, &mut c);
        robot.gravity(&q, &mut g);
        robot.inverse_dynamics(&q, &v, &v, &mut tau);
        assert!(robot.mass_times(&q, &v, &mut mv));
        ptc.torque(0.02 * k as f64, &q[..7], &v[..7], &mut u);
    }
    let after = allocations_on_this_thread();
    assert_eq!(
        after - before,
        0,
        "evaluation allocated {} times",
        after - before
    );
    // The counter works.
    let boxed = std::hint::black_box(Box::new(1u8));
    drop(boxed);
    assert!(allocations_on_this_thread() > after);
}
