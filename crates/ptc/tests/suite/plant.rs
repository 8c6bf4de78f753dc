//! Euler–Lagrange models: `M` symmetric positive definite, `Ṁ − 2C` skew-symmetric (textbook arm),
//! energy conservation, and the paper's printed model's known inconsistency.

use nalgebra::DMatrix;
use proptest::prelude::*;
use ptc::plant::{EulerLagrange, ForwardDynamics, TwoLinkPaper, TwoLinkParams, TwoLinkPlanar};
use ptc::sim::integrate::{Dopri5, OdeSystem, Stepper, Tolerances};

fn mdot_minus_2c<P: EulerLagrange>(p: &mut P, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    let n = p.dof();
    let h = 1e-6;
    let (mut mp, mut mm, mut c) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
    );
    let qp: Vec<f64> = q.iter().zip(qd).map(|(q, v)| q + h * v).collect();
    let qm: Vec<f64> = q.iter().zip(qd).map(|(q, v)| q - h * v).collect();
    p.mass_matrix(&qp, &mut mp);
    p.mass_matrix(&qm, &mut mm);
    p.coriolis_matrix(q, qd, &mut c);
    (mp - mm) / (2.0 * h) - c * 2.0
}

fn params() -> impl Strategy<Value = TwoLinkParams> {
    (
        0.2..2.0f64,
        0.2..2.0f64,
        0.0..1.0f64,
        0.0..1.0f64,
        0.1..5.0f64,
        0.1..5.0f64,
        0.0..1.0f64,
        0.0..1.0f64,
    )
        .prop_map(|(l1, l2, a, b, m1, m2, i1, i2)| TwoLinkParams {
            l1,
            l2,
            lc1: a * l1,
            lc2: b * l2,
            m1,
            m2,
            i1,
            i2,
            g0: 9.81,
        })
}

proptest! {
    #[test]
    fn mass_matrix_spd(q1 in -7.0..7.0f64, q2 in -7.0..7.0f64, p in params()) {
        let mut m = DMatrix::zeros(2, 2);
        for model in [&mut TwoLinkPlanar::new(p).unwrap() as &mut dyn EulerLagrange, &mut TwoLinkPaper::default()] {
            model.mass_matrix(&[q1, q2], &mut m);
            prop_assert!((m[(0, 1)] - m[(1, 0)]).abs() == 0.0);
            let eig = m.clone().symmetric_eigenvalues();
            prop_assert!(eig.min() > 0.0, "eigenvalues {eig}");
        }
    }

    #[test]
    fn textbook_mdot_minus_2c_skew(q1 in -7.0..7.0f64, q2 in -7.0..7.0f64, v1 in -5.0..5.0f64, v2 in -5.0..5.0f64, p in params()) {
        let mut arm = TwoLinkPlanar::new(p).unwrap();
        let n = mdot_minus_2c(&mut arm, &[q1, q2], &[v1, v2]);
        let sym = (&n + n.transpose()).norm();
        prop_assert!(sym < 1e-7 * (1.0 + n.norm()), "symmetric part {sym}");
    }

    #[test]
    fn nonlinear_effects_consistent(q1 in -7.0..7.0f64, q2 in -7.0..7.0f64, v1 in -5.0..5.0f64, v2 in -5.0..5.0f64, p in params()) {
        for model in [&mut TwoLinkPlanar::new(p).unwrap() as &mut dyn EulerLagrange, &mut TwoLinkPaper::default()] {
            let (q, v) = ([q1, q2], [v1, v2]);
            let mut c = DMatrix::zeros(2, 2);
            model.coriolis_matrix(&q, &v, &mut c);
            let (mut cv, mut g, mut nle) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            model.coriolis_times_velocity(&q, &v, &mut cv);
            model.gravity(&q, &mut g);
            model.nonlinear_effects(&q, &v, &mut nle);
            for i in 0..2 {
                let cvi = c[(i, 0)] * v[0] + c[(i, 1)] * v[1];
                prop_assert!((cvi - cv[i]).abs() < 1e-12 * (1.0 + cvi.abs()));
                prop_assert!((nle[i] - cv[i] - g[i]).abs() < 1e-12 * (1.0 + nle[i].abs()));
            }
        }
    }
}

#[test]
fn textbook_gravity_is_gradient_of_potential() {
    let arm = TwoLinkPlanar::paper();
    let mut a = arm.clone();
    let q = [0.4, -1.1];
    let mut g = [0.0; 2];
    a.gravity(&q, &mut g);
    let h = 1e-6;
    for i in 0..2 {
        let (mut qp, mut qm) = (q, q);
        qp[i] += h;
        qm[i] -= h;
        let fd = (arm.potential_energy(&qp) - arm.potential_energy(&qm)) / (2.0 * h);
        assert!(
            (fd - g[i]).abs() < 1e-7,
            "g[{i}] = {} vs dP/dq = {fd}",
            g[i]
        );
    }
}

#[test]
fn paper_model_matches_textbook_m11_and_g_but_not_m12() {
    let mut paper = TwoLinkPaper::default();
    let mut book = TwoLinkPlanar::paper();
    let q = [0.7, 0.3];
    let (mut mp, mut mb) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
    paper.mass_matrix(&q, &mut mp);
    book.mass_matrix(&q, &mut mb);
    assert!((mp[(0, 0)] - mb[(0, 0)]).abs() < 1e-14);
    assert!((mp[(0, 1)] - mb[(0, 1)]).abs() > 1e-2);
    let (mut gp, mut gb) = ([0.0; 2], [0.0; 2]);
    paper.gravity(&q, &mut gp);
    book.gravity(&q, &mut gb);
    assert!((gp[0] - gb[0]).abs() < 1e-12 && (gp[1] - gb[1]).abs() < 1e-12);
    // The printed model violates the skew-symmetry property (SPEC's first trap).
    let n = mdot_minus_2c(&mut paper, &q, &[1.0, -0.5]);
    assert!((&n + n.transpose()).norm() > 1e-2);
}

struct Unforced(TwoLinkPlanar, ForwardDynamics);

impl OdeSystem for Unforced {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[..2].copy_from_slice(&y[2..]);
        assert!(self
            .1
            .acceleration(&mut self.0, &y[..2], &y[2..], &[0.0, 0.0], &mut dy[2..]));
    }
}

#[test]
fn textbook_arm_conserves_energy() {
    let arm = TwoLinkPlanar::paper();
    let energy = |arm: &TwoLinkPlanar, y: &[f64]| {
        let mut m = DMatrix::zeros(2, 2);
        arm.clone().mass_matrix(&y[..2], &mut m);
        let v = nalgebra::Vector2::new(y[2], y[3]);
        let mv = &m * nalgebra::DVector::from_column_slice(&[y[2], y[3]]);
        0.5 * (v[0] * mv[0] + v[1] * mv[1]) + arm.potential_energy(&y[..2])
    };
    let mut sys = Unforced(arm.clone(), ForwardDynamics::new(2));
    let y0 = [0.3, 1.2, 1.5, -2.0];
    let e0 = energy(&arm, &y0);
    let mut st = Dopri5::new(
        4,
        Tolerances {
            rtol: 1e-11,
            atol: 1e-12,
        },
    )
    .unwrap();
    st.reset(&mut sys, 0.0, &y0);
    let mut worst: f64 = 0.0;
    while st.t() < 10.0 {
        st.step(&mut sys, 10.0).unwrap();
        worst = worst.max((energy(&arm, st.y()) - e0).abs());
    }
    assert!(
        worst < 1e-7 * e0.abs().max(1.0),
        "energy drift {worst} (E0 = {e0})"
    );
}

#[test]
fn bad_parameters_are_refused() {
    let mut p = TwoLinkParams::paper();
    p.m1 = -1.0;
    let e = TwoLinkPlanar::new(p).unwrap_err().to_string();
    assert!(e.contains("m1") && e.contains("> 0"), "{e}");
    let mut p = TwoLinkParams::paper();
    p.g0 = f64::NAN;
    assert!(TwoLinkPlanar::new(p)
        .unwrap_err()
        .to_string()
        .contains("g0"));
    assert!(TwoLinkPaper::new(f64::INFINITY)
        .unwrap_err()
        .to_string()
        .contains("g0"));
}
