//! The control law and the dynamics do not allocate per call (counted with a global allocator).

use crate::common;

use common::{count, paper_ptc};
use ptc::control::*;
use ptc::mapping::FractionalPolynomial;
use ptc::plant::{EulerLagrange, ForwardDynamics, TwoLinkPaper, TwoLinkPlanar};

#[test]
fn control_laws_and_dynamics_do_not_allocate() {
    let mut ptc = paper_ptc(Switching::both(1.0, 1e-9));
    let ct = ComputedTorque::diagonal(&[-1.0, -1.0], &[-2.0, -2.0], &[1.0, 0.5]).unwrap();
    let mut fl = PrescribedTime::new(
        TwoLinkPlanar::paper(),
        ct,
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
    .unwrap();
    let p = nalgebra::DMatrix::from_diagonal_element(2, 2, -1.0);
    let mut c1 = GainScheduledPd::new(
        TwoLinkPaper::default(),
        p.clone(),
        p.clone() * 2.0,
        &[1.0, 0.0],
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::time(1.0),
    )
    .unwrap();
    let mut c2 = FeedbackLinearizingPtc::new(
        TwoLinkPlanar::paper(),
        p.clone(),
        p * 2.0,
        &[1.0, 0.0],
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::state(1e-3),
    )
    .unwrap();
    let mut plant = TwoLinkPlanar::paper();
    let mut fd = ForwardDynamics::new(2);
    let mut u = [0.0; 2];
    let mut qdd = [0.0; 2];
    let mut m = nalgebra::DMatrix::zeros(2, 2);
    let n = count(|| {
        for k in 0..10_000 {
            let t = k as f64 * 0.003;
            let q = [0.01 * k as f64, 0.001];
            let v = [0.2, -0.1];
            ptc.torque(t, &q, &v, &mut u);
            ptc.torque_frozen(t, &q, &v, &mut u);
            fl.torque(t, &q, &v, &mut u);
            c1.torque(t, &q, &v, &mut u);
            c2.torque(t, &q, &v, &mut u);
            plant.mass_matrix(&q, &mut m);
            plant.coriolis_matrix(&q, &v, &mut m);
            assert!(fd.acceleration(&mut plant, &q, &v, &u, &mut qdd));
        }
    });
    assert_eq!(n, 0, "{n} allocations in 10 000 control-loop iterations");
}
