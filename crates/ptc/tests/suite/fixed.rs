//! The heap-free `control::fixed` path: the paper-fig2 PTC evaluated on `[f64; 2]` equals the
//! scenario's `PrescribedTime` before and after switching, and neither building nor evaluating
//! it allocates.

use crate::common;

use common::count;
use ptc::control::fixed::{FixedItc, FixedModel, FixedPd, FixedPrescribedTime};
use ptc::control::{Controller, JointLimit, Switching};
use ptc::mapping::{FractionalPolynomial, TimeScale};
use ptc::plant::{EulerLagrange, TwoLinkPaper, TwoLinkPlanar};
use ptc::scenario::{GainSpec, PlantSpec, Scenario};

fn diag(g: &GainSpec) -> [f64; 2] {
    let m = g.matrix("p", 2).unwrap();
    assert!(
        m[(0, 1)] == 0.0 && m[(1, 0)] == 0.0,
        "paper-fig2 has diagonal gains"
    );
    [m[(0, 0)], m[(1, 1)]]
}

/// The fixed-size PTC built from the scenario's own parameters.
fn fixed_from(
    s: &Scenario,
    switching: Switching,
) -> FixedPrescribedTime<2, TwoLinkPaper, FixedPd<2>, Box<dyn TimeScale>> {
    let built = s.build().unwrap();
    let PlantSpec::TwoLinkPaper { g0 } = s.plant else {
        panic!("paper-fig2 is on the printed two-link model")
    };
    let goal: [f64; 2] = built.goal().try_into().unwrap();
    let mut itc = FixedPd::new(diag(&s.itc.p), diag(&s.itc.d), goal, true).unwrap();
    let limits = built.itc().joint_limits().unwrap().limits();
    assert_eq!(limits.len(), 1);
    for l in limits {
        itc = itc.with_joint_limit(*l).unwrap();
    }
    FixedPrescribedTime::new(
        TwoLinkPaper::new(g0).unwrap(),
        itc,
        built.kappa().unwrap(),
        built.ptc_t0(),
        switching,
    )
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// Deterministic states spread over, and beyond, the joint range, some inside eq. 37's influence
/// zone of joint 2.
fn states() -> Vec<([f64; 2], [f64; 2])> {
    let mut v = Vec::new();
    let mut x = 0.123_456_789_f64;
    let mut next = || {
        x = (x * 3.987_654_321 + 0.314_159).fract();
        x
    };
    for k in 0..200 {
        let q2 = if k % 4 == 0 {
            // near or beyond joint 2's limits (±0.0524 rad, ρ = 0.0087 rad)
            0.045 + 0.02 * next() * if k % 8 == 0 { 1.0 } else { -1.0 }
        } else {
            6.0 * next() - 3.0
        };
        v.push((
            [6.0 * next() - 3.0, q2],
            [4.0 * next() - 2.0, 4.0 * next() - 2.0],
        ));
    }
    v
}

#[test]
fn fixed_ptc_equals_the_scenario_ptc_before_and_after_switching() {
    let s = Scenario::builtin("paper-fig2").unwrap();
    let built = s.build().unwrap();
    let tau = built.t_tau() - built.ptc_t0();
    let eps = built.switching().epsilon.unwrap();
    // times before the switch, at it, after it, and after t0 + τ
    let times = [0.0, 0.3, 5.0, 12.5, 18.9, tau - eps, 19.5, tau, 25.0, 50.0];
    for switching in [
        built.switching(),
        Switching::none(),
        Switching::state(0.5),
        Switching::both(eps, 0.5),
    ] {
        let mut reference = built.ptc_controller_with(switching).unwrap();
        let mut fixed = fixed_from(&s, switching);
        let (mut u_ref, mut u_fix) = (vec![0.0; 2], [0.0; 2]);
        let mut worst = 0.0_f64;
        let mut switched = 0;
        for &t in &times {
            for (q, qd) in states() {
                reference.torque(t, &q, &qd, &mut u_ref);
                fixed.torque(t, &q, &qd, &mut u_fix);
                for i in 0..2 {
                    assert!(u_fix[i].is_finite(), "{switching:?} t = {t} q = {q:?}");
                    worst = worst.max(rel(u_ref[i], u_fix[i]));
                }
                assert_eq!(reference.status(), fixed.status(), "t = {t}, q = {q:?}");
                switched += usize::from(fixed.status().switched);
            }
        }
        assert!(
            worst <= 1e-15,
            "{switching:?}: largest relative difference {worst:e}"
        );
        assert!(
            switched > 0,
            "{switching:?}: some evaluations are after the switch"
        );
        assert!(
            switched < times.len() * 200,
            "{switching:?}: some evaluations are before the switch"
        );
    }
}

#[test]
fn fixed_models_equal_the_models() {
    let mut a = TwoLinkPaper::new(9.81).unwrap();
    let mut b = TwoLinkPlanar::paper();
    for (q, _) in states() {
        let mut m = nalgebra::DMatrix::zeros(2, 2);
        let mut ms = nalgebra::Matrix2::zeros();
        let (mut g, mut gs) = (vec![0.0; 2], [0.0; 2]);
        a.mass_matrix(&q, &mut m);
        a.mass_matrix_fixed(&q, &mut ms);
        a.gravity(&q, &mut g);
        a.gravity_fixed(&q, &mut gs);
        assert_eq!(m.as_slice(), ms.as_slice());
        assert_eq!(g, gs);
        b.mass_matrix(&q, &mut m);
        b.mass_matrix_fixed(&q, &mut ms);
        b.gravity(&q, &mut g);
        b.gravity_fixed(&q, &mut gs);
        assert_eq!(m.as_slice(), ms.as_slice());
        assert_eq!(g, gs);
    }
}

#[test]
fn fixed_ptc_builds_and_runs_without_allocating() {
    let limit = JointLimit {
        joint: 1,
        q_min: -0.05,
        q_max: 0.05,
        rho: 0.01,
        eta: 1e-9,
    };
    let mut u = [0.0; 2];
    let mut sum = 0.0;
    let n = count(|| {
        let itc = FixedPd::new([-0.1, -0.1], [-1.0, -1.0], [1.5, 0.0], true)
            .and_then(|f| f.with_joint_limit(limit))
            .unwrap();
        let kappa = ptc::mapping::Exponential::k1(20.0, 1.0).unwrap();
        let mut ptc = FixedPrescribedTime::new(
            TwoLinkPlanar::paper(),
            itc,
            kappa,
            0.0,
            Switching::both(1.0, 1e-3),
        )
        .unwrap();
        for k in 0..1000 {
            let t = k as f64 * 0.03;
            ptc.torque(t, &[0.01 * k as f64, 0.04], &[0.1, -0.2], &mut u);
            ptc.torque_frozen(t, &[0.3, 0.0], &[0.0, 0.1], &mut u);
            sum += u[0] + u[1];
        }
    });
    assert!(sum.is_finite());
    assert_eq!(
        n, 0,
        "building and evaluating the fixed-size PTC allocated {n} times"
    );

    // with eq. 29's map (its terms live on the heap): evaluation still does not allocate
    let mut ptc = FixedPrescribedTime::new(
        TwoLinkPaper::default(),
        FixedPd::new([-0.1, -0.1], [-1.0, -1.0], [1.5, 0.0], true).unwrap(),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
    .unwrap();
    let n = count(|| {
        for k in 0..1000 {
            ptc.torque(k as f64 * 0.03, &[0.2, 0.01], &[0.1, -0.2], &mut u);
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn fixed_parameters_are_checked() {
    let field = |e: ptc::Error| e.field().unwrap().to_string();
    let e = FixedPd::<2>::new([-0.1, 0.0], [-1.0, -1.0], [0.0; 2], true).unwrap_err();
    assert_eq!(field(e), "p[1]");
    let e = FixedPd::<2>::new([-0.1, -0.1], [-1.0, f64::NAN], [0.0; 2], true).unwrap_err();
    assert_eq!(field(e), "d[1]");
    let e = FixedPd::<2>::new([-0.1, -0.1], [-1.0, -1.0], [f64::INFINITY, 0.0], true).unwrap_err();
    assert_eq!(field(e), "q_d[0]");
    let pd = FixedPd::<2>::new([-0.1, -0.1], [-1.0, -1.0], [0.0; 2], true).unwrap();
    let l = JointLimit {
        joint: 0,
        q_min: -1.0,
        q_max: 1.0,
        rho: 0.1,
        eta: 1.0,
    };
    let e = pd
        .with_joint_limit(JointLimit { joint: 2, ..l })
        .unwrap_err();
    assert_eq!(field(e), "joint_limit.joint");
    let e = pd
        .with_joint_limit(JointLimit { q_max: -2.0, ..l })
        .unwrap_err();
    assert_eq!(field(e), "joint_limit.q_max");
    let e = pd
        .with_joint_limit(JointLimit { rho: 0.0, ..l })
        .unwrap_err();
    assert_eq!(field(e), "joint_limit.rho");
    let e = pd
        .with_joint_limit(l)
        .and_then(|p| p.with_joint_limit(l))
        .unwrap_err();
    assert_eq!(field(e), "joint_limit.joint");
    let k = FractionalPolynomial::paper_example();
    let e = FixedPrescribedTime::new(
        TwoLinkPaper::default(),
        pd,
        k.clone(),
        0.0,
        Switching::time(20.0),
    )
    .unwrap_err();
    assert_eq!(field(e), "switching.epsilon");
    let e = FixedPrescribedTime::new(TwoLinkPaper::default(), pd, k, f64::NAN, Switching::none())
        .unwrap_err();
    assert_eq!(field(e), "t0");
    // a map that is not of class K1 (κ̇(0) = 2)
    let k = FractionalPolynomial::new(20.0, &[(40.0, 1.0, 1.0)]).unwrap();
    let e = FixedPrescribedTime::new(TwoLinkPaper::default(), pd, k, 0.0, Switching::none())
        .unwrap_err();
    assert!(matches!(e, ptc::Error::NotClassK1(_)), "{e}");
}

/// A user's own model and ITC plug into the fixed path through the two traits.
#[test]
fn user_models_and_itcs_implement_the_traits() {
    struct Pendulum;
    impl FixedModel<1> for Pendulum {
        fn mass_matrix_fixed(&mut self, _q: &[f64; 1], m: &mut nalgebra::Matrix1<f64>) {
            m[(0, 0)] = 2.0;
        }
        fn gravity_fixed(&mut self, q: &[f64; 1], g: &mut [f64; 1]) {
            g[0] = 9.81 * q[0].sin();
        }
    }
    struct Zero;
    impl FixedItc<1, Pendulum> for Zero {
        fn goal(&self) -> Option<&[f64; 1]> {
            None
        }
        fn add_torque(&mut self, _: &mut Pendulum, _: &[f64; 1], _: &[f64; 1], _: &mut [f64; 1]) {}
    }
    let k = FractionalPolynomial::paper_example();
    assert!(
        FixedPrescribedTime::new(Pendulum, Zero, k.clone(), 0.0, Switching::state(0.1)).is_err()
    );
    let mut ptc =
        FixedPrescribedTime::new(Pendulum, Zero, k.clone(), 0.0, Switching::none()).unwrap();
    let mut u = [0.0];
    ptc.torque(1.0, &[0.5], &[0.3], &mut u);
    let e = k.eval(1.0);
    let want = e.kdd / e.kd * 2.0 * 0.3 + (1.0 - e.kd * e.kd) * 9.81 * 0.5_f64.sin();
    assert!(rel(u[0], want) < 1e-15, "{} vs {want}", u[0]);
    ptc.torque(25.0, &[0.5], &[0.3], &mut u);
    assert_eq!(u, [0.0]);
}
