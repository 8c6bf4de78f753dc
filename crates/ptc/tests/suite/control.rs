//! Controllers: eq. 19 by hand, closed forms (Corollaries 1, 2) against the generic transform,
//! switching (eqs. 26p, 26pp) and parameter validation.

use nalgebra::DMatrix;
use proptest::prelude::*;
use ptc::control::*;
use ptc::mapping::{FractionalPolynomial, Logarithmic, TimeScale};
use ptc::plant::{EulerLagrange, TwoLinkPaper, TwoLinkPlanar};

const DEG: f64 = std::f64::consts::PI / 180.0;

use crate::common;
use common::{paper_itc, paper_ptc};

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt().max(1e-300);
    num / den
}

/// Eq. 19 written out by hand for the paper's example at one state.
#[test]
fn eq19_by_hand() {
    let (t, q, v) = (10.0, [0.3, 2.8 * DEG], [0.2, -0.1]);
    // κ(t) = 20t/(20 − t): κ̇ = 400/(20 − t)² = 4, κ̈ = 800/(20 − t)³ = 0.8
    let (kd, kdd) = (4.0, 0.8);
    let g0 = 9.81;
    let (c1, c12, s1, s12) = (
        q[0].cos(),
        (q[0] + q[1]).cos(),
        q[0].sin(),
        (q[0] + q[1]).sin(),
    );
    let g = [g0 * (1.5 * c1 + 0.5 * c12), g0 * 0.5 * c12];
    let m = [
        [q[1].cos() + 2.16, 0.5 * s12 * s1 + 0.25 * s12 * s12 + 0.33],
        [0.0, 0.25 * s12 * s12 + 0.33],
    ];
    let m = [m[0], [m[0][1], m[1][1]]];
    // γ2 for q2 > 3° − 0.5°: −η (1/(q_max − q) − 1/ρ)/(q_max − q)²
    let dist = 3.0 * DEG - q[1];
    let gamma2 = -1e-9 * (1.0 / dist - 1.0 / (0.5 * DEG)) / (dist * dist);
    let f = |vs: [f64; 2]| {
        [
            -0.1 * (q[0] - 90.0 * DEG) - vs[0] + g[0],
            -0.1 * (q[1] - 0.0) - vs[1] + g[1] + gamma2,
        ]
    };
    let fs = f([v[0] / kd, v[1] / kd]);
    let mut expected = [0.0; 2];
    for i in 0..2 {
        expected[i] = kd * kd * fs[i]
            + (kdd / kd) * (m[i][0] * v[0] + m[i][1] * v[1])
            + (1.0 - kd * kd) * g[i];
    }
    let mut ptc = paper_ptc(Switching::time(1.0));
    let mut u = [0.0; 2];
    ptc.torque(t, &q, &v, &mut u);
    assert!(rel(&u, &expected) < 1e-14, "{u:?} vs {expected:?}");
    let s = ptc.status();
    assert_eq!(s.kappa_dot, 4.0);
    assert!((s.kddot_over_kdot - 0.2).abs() < 1e-15);
    assert!(!s.switched);
    assert!(gamma2 != 0.0);
}

#[test]
fn time_switching_freezes_gains_at_tau_minus_epsilon() {
    let mut ptc = paper_ptc(Switching::time(1.0));
    let mut u = [0.0; 2];
    let (q, v) = ([1.0, 0.0], [0.1, 0.0]);
    ptc.torque(18.5, &q, &v, &mut u);
    assert!(!ptc.status().switched);
    let mut frozen = [0.0; 2];
    ptc.torque(19.0, &q, &v, &mut frozen);
    let s = ptc.status();
    assert!(s.switched && s.t_switch == Some(19.0));
    assert!((s.kappa_dot - 400.0).abs() < 1e-10 && (s.kddot_over_kdot - 2.0).abs() < 1e-12);
    for t in [19.5, 20.0, 35.0, 1e6] {
        ptc.torque(t, &q, &v, &mut u);
        assert_eq!(u, frozen, "t = {t}");
    }
}

#[test]
fn state_switching_latches_first_exit() {
    let mut ptc = paper_ptc(Switching::state(1e-3));
    let goal = [90.0 * DEG, 0.0];
    let mut u = [0.0; 2];
    ptc.torque(5.0, &[0.0, 0.0], &[0.0, 0.0], &mut u);
    assert!(!ptc.status().switched);
    ptc.torque(7.25, &[goal[0] + 1e-4, 0.0], &[0.0, 0.0], &mut u);
    let s = ptc.status();
    assert!(s.switched && s.t_switch == Some(7.25));
    let kd = FractionalPolynomial::paper_example().kappa_dot(7.25);
    assert!((s.kappa_dot - kd).abs() < 1e-12);
    // leaving the ball again does not unlatch
    ptc.torque(9.0, &[0.0, 0.0], &[0.0, 0.0], &mut u);
    assert_eq!(ptc.status().t_switch, Some(7.25));
    assert!((ptc.status().kappa_dot - kd).abs() < 1e-12);
    ptc.reset();
    ptc.torque(9.0, &[0.0, 0.0], &[0.0, 0.0], &mut u);
    assert!(!ptc.status().switched);
}

#[test]
fn both_rules_whichever_first_and_final_branch_is_f() {
    let mut ptc = paper_ptc(Switching::both(1.0, 1e-6));
    let mut u = [0.0; 2];
    ptc.torque(19.2, &[0.0, 0.0], &[0.0, 0.0], &mut u);
    assert_eq!(ptc.status().t_switch, Some(19.0));

    // no switching: eq. 19, and f itself from t0 + τ on
    let mut ptc = paper_ptc(Switching::none());
    let mut itc = paper_itc();
    let mut model = TwoLinkPaper::default();
    let (q, v) = ([0.4, 0.01], [0.3, -0.2]);
    let mut f = [0.0; 2];
    itc.torque(&mut model, &q, &v, &mut f);
    for t in [20.0, 21.0, 100.0] {
        ptc.torque(t, &q, &v, &mut u);
        assert_eq!(u, f);
        assert_eq!(ptc.status().kappa_dot, 1.0);
    }
    // at t0 the PTC is f plus κ̈(0) M q̇ (κ̇(0) = 1)
    ptc.torque(0.0, &q, &v, &mut u);
    let mut m = DMatrix::zeros(2, 2);
    model.mass_matrix(&q, &mut m);
    let kdd0 = FractionalPolynomial::paper_example().kappa_ddot(0.0);
    for i in 0..2 {
        let e = f[i] + kdd0 * (m[(i, 0)] * v[0] + m[(i, 1)] * v[1]);
        assert!((u[i] - e).abs() < 1e-12 * e.abs().max(1.0));
    }
}

fn gains() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>)> {
    // negative definite P, D = −(A Aᵀ + c I)
    (
        prop::array::uniform4(-2.0..2.0f64),
        prop::array::uniform4(-2.0..2.0f64),
        0.05..3.0f64,
        0.05..3.0f64,
    )
        .prop_map(|(a, b, c, d)| {
            let a = DMatrix::from_row_slice(2, 2, &a);
            let b = DMatrix::from_row_slice(2, 2, &b);
            let i = DMatrix::<f64>::identity(2, 2);
            (
                -(&a * a.transpose() + i.clone() * c),
                -(&b * b.transpose() + i * d),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Corollary 1 equals eq. 19 applied to PD + g, at random states, times and switching rules.
    #[test]
    fn corollary1_equals_transform(
        (p, d) in gains(), q in prop::array::uniform2(-3.0..3.0f64), v in prop::array::uniform2(-3.0..3.0f64),
        qd in prop::array::uniform2(-3.0..3.0f64), t in 0.0..30.0f64, tau in 1.0..25.0f64, sw in 0usize..4,
        paper in any::<bool>(),
    ) {
        let kappa = FractionalPolynomial::new(tau, &[(tau, 1.0, 1.0)]).unwrap();
        let sw = [Switching::none(), Switching::time(0.2 * tau), Switching::state(0.5), Switching::both(0.1 * tau, 0.3)][sw];
        let model: Box<dyn Fn() -> Box<dyn EulerLagrange>> = if paper { Box::new(|| Box::new(TwoLinkPaper::default())) } else { Box::new(|| Box::new(TwoLinkPlanar::paper())) };
        let itc = PdGravity::new(p.clone(), d.clone(), &qd, true).unwrap();
        let mut generic = PrescribedTime::new(model(), itc, kappa.clone(), 0.0, sw).unwrap();
        let mut closed = GainScheduledPd::new(model(), p, d, &qd, kappa, 0.0, sw).unwrap();
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        generic.torque(t, &q, &v, &mut a);
        closed.torque(t, &q, &v, &mut b);
        prop_assert!(rel(&a, &b) < 1e-12, "{a:?} vs {b:?}");
        prop_assert_eq!(generic.status().t_switch, closed.status().t_switch);
    }

    /// Corollary 2 equals eq. 19 applied to computed torque.
    #[test]
    fn corollary2_equals_transform(
        (p, d) in gains(), q in prop::array::uniform2(-3.0..3.0f64), v in prop::array::uniform2(-3.0..3.0f64),
        qd in prop::array::uniform2(-3.0..3.0f64), t in 0.0..30.0f64, tau in 1.0..25.0f64, sw in 0usize..4,
        paper in any::<bool>(), alpha in 0.5..5.0f64,
    ) {
        // a logarithmic map scaled to κ̇(0) = 1: κ = −τ ln(1 − t/τ) (a = τ)
        let _ = alpha;
        let kappa = Logarithmic::new(tau, &[tau]).unwrap();
        let sw = [Switching::none(), Switching::time(0.2 * tau), Switching::state(0.5), Switching::both(0.1 * tau, 0.3)][sw];
        let model: Box<dyn Fn() -> Box<dyn EulerLagrange>> = if paper { Box::new(|| Box::new(TwoLinkPaper::default())) } else { Box::new(|| Box::new(TwoLinkPlanar::paper())) };
        let itc = ComputedTorque::new(p.clone(), d.clone(), &qd).unwrap();
        let mut generic = PrescribedTime::new(model(), itc, kappa, 0.0, sw).unwrap();
        let mut closed = FeedbackLinearizingPtc::new(model(), p, d, &qd, kappa, 0.0, sw).unwrap();
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        generic.torque(t, &q, &v, &mut a);
        closed.torque(t, &q, &v, &mut b);
        prop_assert!(rel(&a, &b) < 1e-12, "{a:?} vs {b:?}");
    }
}

#[test]
fn joint_limit_potential_eq37() {
    let l = JointLimit {
        joint: 0,
        q_min: -1.0,
        q_max: 1.0,
        rho: 0.2,
        eta: 0.5,
    };
    assert_eq!(l.gamma(0.0), 0.0);
    assert_eq!(l.gamma(0.75), 0.0);
    let q = 0.9; // within ρ of q_max
    let expected = -0.5 * (1.0 / 0.1 - 1.0 / 0.2) / (0.1f64 * 0.1);
    assert!((l.gamma(q) - expected).abs() < 1e-12 * expected.abs());
    assert!(l.gamma(-0.95) > 0.0 && l.gamma(0.95) < 0.0);
    // beyond the limits the term stays finite and points back inside
    assert!(l.gamma(1.5).is_finite() && l.gamma(1.5) < 0.0);
    assert!(l.gamma(-1.5).is_finite() && l.gamma(-1.5) > 0.0);
}

#[test]
fn bad_parameters_are_refused_with_field_names() {
    let kappa = FractionalPolynomial::paper_example;
    let itc = paper_itc;
    let e = |r: ptc::Result<_>| -> String {
        match r {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        }
    };
    let s = e(PrescribedTime::new(
        TwoLinkPaper::default(),
        itc(),
        kappa(),
        0.0,
        Switching::time(0.0),
    )
    .map(|_| ()));
    assert!(
        s.contains("switching.epsilon") && s.contains("(0, 20)"),
        "{s}"
    );
    let s = e(PrescribedTime::new(
        TwoLinkPaper::default(),
        itc(),
        kappa(),
        0.0,
        Switching::time(25.0),
    )
    .map(|_| ()));
    assert!(s.contains("switching.epsilon"), "{s}");
    let s = e(PrescribedTime::new(
        TwoLinkPaper::default(),
        itc(),
        kappa(),
        0.0,
        Switching::state(-1.0),
    )
    .map(|_| ()));
    assert!(s.contains("switching.sigma") && s.contains(">= 0"), "{s}");
    let s = e(PrescribedTime::new(
        TwoLinkPaper::default(),
        itc(),
        kappa(),
        f64::NAN,
        Switching::time(1.0),
    )
    .map(|_| ()));
    assert!(s.contains("t0"), "{s}");
    // not class K1: κ̇(0) = 1/20
    let not_k1 = FractionalPolynomial::new(20.0, &[(1.0, 1.0, 1.0)]).unwrap();
    let s = e(PrescribedTime::new(
        TwoLinkPaper::default(),
        itc(),
        not_k1,
        0.0,
        Switching::time(1.0),
    )
    .map(|_| ()));
    assert!(s.contains("K1"), "{s}");
    // P, D not negative definite
    let s = e(PdGravity::diagonal(&[-0.1, 0.2], &[-1.0, -1.0], &[0.0, 0.0], true).map(|_| ()));
    assert!(s.contains("`P`") && s.contains("negative definite"), "{s}");
    let s = e(PdGravity::new(
        DMatrix::from_row_slice(2, 2, &[-1.0, 5.0, -5.0, -1.0]),
        DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 0.5]),
        &[0.0, 0.0],
        true,
    )
    .map(|_| ()));
    assert!(s.contains("`D`"), "{s}");
    let s = e(ComputedTorque::diagonal(&[-1.0, -1.0], &[-1.0], &[0.0, 0.0]).map(|_| ()));
    assert!(s.contains("D"), "{s}");
    let s =
        e(PdGravity::diagonal(&[-1.0, -1.0], &[-1.0, -1.0], &[0.0, f64::NAN], true).map(|_| ()));
    assert!(s.contains("q_d[1]"), "{s}");
    // dimension mismatch between the model and the ITC
    let itc3 = PdGravity::diagonal(&[-1.0; 3], &[-1.0; 3], &[0.0; 3], true).unwrap();
    let s = e(PrescribedTime::new(
        TwoLinkPaper::default(),
        itc3,
        kappa(),
        0.0,
        Switching::time(1.0),
    )
    .map(|_| ()));
    assert!(s.contains("dimension mismatch"), "{s}");
    // joint limits
    let jl = |l: JointLimit| e(JointLimits::new(2, vec![l]).map(|_| ()));
    let base = JointLimit {
        joint: 1,
        q_min: -0.1,
        q_max: 0.1,
        rho: 0.01,
        eta: 1.0,
    };
    let s = jl(JointLimit { q_min: 0.2, ..base });
    assert!(
        s.contains("joint_limits[0].q_max") && s.contains("> q_min"),
        "{s}"
    );
    let s = jl(JointLimit { rho: 0.0, ..base });
    assert!(
        s.contains("joint_limits[0].rho") && s.contains("> 0"),
        "{s}"
    );
    let s = jl(JointLimit { joint: 2, ..base });
    assert!(s.contains("joint_limits[0].joint"), "{s}");
    let s = jl(JointLimit {
        eta: f64::NAN,
        ..base
    });
    assert!(s.contains("eta"), "{s}");
}

#[test]
fn paper_example_mapping_numbers() {
    let k = FractionalPolynomial::paper_example();
    ptc::mapping::check_k1(&k).unwrap();
    let e = k.eval(19.0);
    assert!((e.kd - 400.0).abs() < 1e-10);
    assert!((e.kdd / e.kd - 2.0).abs() < 1e-12);
}

#[test]
fn laws_say_when_they_do_not_depend_on_time() {
    use ptc::control::*;
    use ptc::mapping::FractionalPolynomial;
    use ptc::plant::TwoLinkPaper;
    let deg = std::f64::consts::PI / 180.0;
    let pd = PdGravity::diagonal(&[-0.1, -0.1], &[-1.0, -1.0], &[90.0 * deg, 0.0], true).unwrap();
    let time_sw = PrescribedTime::new(
        TwoLinkPaper::default(),
        pd.clone(),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
    .unwrap();
    assert!(!time_sw.time_invariant_at(10.0));
    assert!(!time_sw.time_invariant_at(18.999));
    assert!(time_sw.time_invariant_at(19.0));
    assert!(time_sw.time_invariant_at(40.0));
    // state switching: time-varying until latched
    let mut state_sw = PrescribedTime::new(
        TwoLinkPaper::default(),
        pd.clone(),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::state(1e-3),
    )
    .unwrap();
    assert!(!state_sw.time_invariant_at(15.0));
    state_sw.latch_switch(15.0);
    assert!(state_sw.time_invariant_at(15.0));
    let itc = ItcController::new(TwoLinkPaper::default(), pd).unwrap();
    assert!(itc.time_invariant_at(3.0));
}

/// A URDF model that hides its `M(q) v` (the trait's default), so that the controllers form
/// `M(q)` by the composite-rigid-body algorithm instead.
struct FormsM(ptc::plant::urdf::Robot);

impl EulerLagrange for FormsM {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        self.0.mass_matrix(q, m);
    }
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        self.0.coriolis_matrix(q, qd, c);
    }
    fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        self.0.gravity(q, g);
    }
    fn coriolis_times_velocity(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.0.coriolis_times_velocity(q, qd, out);
    }
    fn nonlinear_effects(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.0.nonlinear_effects(q, qd, out);
    }
}

/// On the Panda (7 arm joints), eq. 19 on PD + g and on computed torque and both corollaries
/// take `M(q) v` from the model's Newton–Euler pass (`mass_times`); the same controllers on the
/// same model with `M(q)` formed give the same torques to rounding, in the scaled branch
/// (`κ̈/κ̇ ≠ 0`) and after switching.
#[test]
fn urdf_controllers_with_and_without_forming_m_agree() {
    use ptc::plant::urdf::{Robot, RobotModel};
    let robot = || {
        Robot::new(
            RobotModel::builtin("panda")
                .unwrap()
                .lock_joints(&[("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)])
                .unwrap(),
        )
    };
    let n = 7;
    let p = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| -4.0 + 0.3 * i as f64));
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| -2.0 + 0.1 * i as f64));
    let goal = [0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6];
    let kappa = FractionalPolynomial::new(2.0, &[(2.0, 1.0, 1.0)]).unwrap();
    let sw = Switching::time(0.125);
    let pd = PdGravity::new(p.clone(), d.clone(), &goal, true).unwrap();
    let ct = ComputedTorque::new(p.clone(), d.clone(), &goal).unwrap();
    let mut pairs: Vec<(Box<dyn Controller>, Box<dyn Controller>)> = vec![
        (
            Box::new(PrescribedTime::new(robot(), pd.clone(), kappa.clone(), 0.0, sw).unwrap()),
            Box::new(PrescribedTime::new(FormsM(robot()), pd, kappa.clone(), 0.0, sw).unwrap()),
        ),
        (
            Box::new(PrescribedTime::new(robot(), ct.clone(), kappa.clone(), 0.0, sw).unwrap()),
            Box::new(PrescribedTime::new(FormsM(robot()), ct, kappa.clone(), 0.0, sw).unwrap()),
        ),
        (
            Box::new(
                GainScheduledPd::new(robot(), p.clone(), d.clone(), &goal, kappa.clone(), 0.0, sw)
                    .unwrap(),
            ),
            Box::new(
                GainScheduledPd::new(
                    FormsM(robot()),
                    p.clone(),
                    d.clone(),
                    &goal,
                    kappa.clone(),
                    0.0,
                    sw,
                )
                .unwrap(),
            ),
        ),
        (
            Box::new(
                FeedbackLinearizingPtc::new(
                    robot(),
                    p.clone(),
                    d.clone(),
                    &goal,
                    kappa.clone(),
                    0.0,
                    sw,
                )
                .unwrap(),
            ),
            Box::new(
                FeedbackLinearizingPtc::new(FormsM(robot()), p, d, &goal, kappa, 0.0, sw).unwrap(),
            ),
        ),
    ];
    let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
    for (k, (fast, formed)) in pairs.iter_mut().enumerate() {
        for (j, t) in [0.0, 0.4, 1.2, 1.8, 2.5].into_iter().enumerate() {
            let q: Vec<f64> = (0..n)
                .map(|i| goal[i] + 0.3 * ((i + j) as f64).sin())
                .collect();
            let v: Vec<f64> = (0..n).map(|i| 0.8 * ((2 * i + j) as f64).cos()).collect();
            fast.torque(t, &q, &v, &mut a);
            formed.torque(t, &q, &v, &mut b);
            assert!(
                rel(&a, &b) < 1e-13,
                "controller {k} at t = {t}: {a:?} vs {b:?}"
            );
            assert!(a.iter().all(|x| x.is_finite()));
        }
    }
}
