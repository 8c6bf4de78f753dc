//! Typed simulation failures: each way a run can stop early gives its [`Failure`] variant, at the
//! right time, with the reason text of the command line, and keeps the trajectory up to then.

use nalgebra::DMatrix;
use ptc::control::{Controller, Simulated};
use ptc::plant::{EulerLagrange, TwoLinkPlanar};
use ptc::sim::disturbance::NoDisturbance;
use ptc::sim::{simulate, Failure, Method, SimOptions, Solution, StateComponent, Status};
use ptc::Error;

/// `u = k·(q + offset)` on every joint: positive feedback, the arm diverges.
struct Diverging {
    n: usize,
}

impl Controller for Diverging {
    fn dof(&self) -> usize {
        self.n
    }
    fn torque(&mut self, _t: f64, q: &[f64], _qd: &[f64], out: &mut [f64]) {
        for (o, q) in out.iter_mut().zip(q) {
            *o = 1e3 * (q + 0.1);
        }
    }
}

impl Simulated for Diverging {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.torque(t, q, qd, out)
    }
}

/// A torque that jumps from 0 to `1e20` at `t_jump`, which it does not declare as a kink.
struct Jump {
    n: usize,
    t_jump: f64,
}

impl Controller for Jump {
    fn dof(&self) -> usize {
        self.n
    }
    fn torque(&mut self, t: f64, _q: &[f64], _qd: &[f64], out: &mut [f64]) {
        out.fill(if t < self.t_jump { 0.0 } else { 1e20 });
    }
}

impl Simulated for Jump {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.torque(t, q, qd, out)
    }
}

/// A torque that becomes NaN after `t_nan`.
struct NanAfter(f64);

impl Controller for NanAfter {
    fn dof(&self) -> usize {
        2
    }
    fn torque(&mut self, t: f64, _q: &[f64], _qd: &[f64], out: &mut [f64]) {
        out.fill(if t > self.0 { f64::NAN } else { 0.0 });
    }
}

impl Simulated for NanAfter {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.torque(t, q, qd, out)
    }
}

/// One joint with inertia `1 − q`, which is not positive definite from `q = 1` on, and no other
/// forces.
#[derive(Clone)]
struct Softening;

impl EulerLagrange for Softening {
    fn dof(&self) -> usize {
        1
    }
    fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) {
        m[(0, 0)] = 1.0 - q[0];
    }
    fn coriolis_matrix(&mut self, _q: &[f64], _qd: &[f64], c: &mut DMatrix<f64>) {
        c.fill(0.0);
    }
    fn gravity(&mut self, _q: &[f64], g: &mut [f64]) {
        g.fill(0.0);
    }
    fn coriolis_times_velocity(&mut self, _q: &[f64], _qd: &[f64], out: &mut [f64]) {
        out.fill(0.0);
    }
    fn nonlinear_effects(&mut self, _q: &[f64], _qd: &[f64], out: &mut [f64]) {
        out.fill(0.0);
    }
    fn name(&self) -> &str {
        "softening"
    }
}

fn run<C: Simulated>(plant: &mut dyn EulerLagrange, c: &mut C, o: &SimOptions) -> Solution {
    let n = plant.dof();
    let z = vec![0.0; n];
    simulate(plant, c, &NoDisturbance { n }, &z, &z, o).unwrap()
}

fn failure(sol: &Solution) -> &Failure {
    sol.status
        .failure()
        .unwrap_or_else(|| panic!("expected a failure, got {:?}", sol.status))
}

/// The trajectory ends at or before the failure and is finite; the status text is
/// `failed at t = <t> s: <reason>`.
fn check_kept(sol: &Solution) {
    let f = failure(sol);
    let tr = &sol.trajectory;
    assert!(!tr.is_empty() && *tr.t.last().unwrap() <= f.t());
    assert!(tr.q.iter().chain(&tr.qd).all(|v| v.is_finite()));
    assert_eq!(
        sol.status.to_string(),
        format!("failed at t = {} s: {f}", f.t())
    );
}

#[test]
fn divergence_beyond_max_state_is_max_state_at_the_first_step_beyond_it() {
    let o = SimOptions {
        max_state: 1e4,
        keep_steps: true,
        ..Default::default()
    };
    for method in [
        Method::Auto,
        Method::Dopri5,
        Method::Rodas4,
        Method::Exprb32,
    ] {
        let o = SimOptions {
            method,
            ..o.clone()
        };
        let sol = run(&mut TwoLinkPlanar::paper(), &mut Diverging { n: 2 }, &o);
        check_kept(&sol);
        let Failure::MaxState {
            t,
            component,
            value,
            max_state,
        } = *failure(&sol)
        else {
            panic!("{method:?}: expected MaxState, got {:?}", sol.status);
        };
        assert_eq!(max_state, 1e4);
        assert!(value.abs() > 1e4, "{value}");
        assert!(t > 0.0 && t < 1.0, "{method:?}: t = {t}");
        // every accepted step before the failure is within the limit, and the failure is at the
        // end of the step after the last one kept
        let h = sol.steps.as_ref().unwrap();
        let last = *h.times().last().unwrap();
        assert!(last < t);
        let mut y = [0.0; 4];
        sol.state_at(last, &mut y).unwrap();
        assert!(y.iter().all(|v| v.abs() <= 1e4), "{y:?}");
        let i = match component {
            StateComponent::Position(j) => j,
            StateComponent::Velocity(j) => 2 + j,
        };
        assert!(y[i].abs() < value.abs());
        assert_eq!(
            failure(&sol).to_string(),
            format!("state {component} = {value:e} is non-finite or beyond max_state = 1e4")
        );
        // the same failure as an error
        match sol.clone().into_result() {
            Err(Error::Simulation { context, failure }) => {
                assert_eq!(context, None);
                assert_eq!(&failure, sol.status.failure().unwrap());
            }
            r => panic!("{r:?}"),
        }
        let e = sol.into_result().unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("simulation stopped at t = {t} s: state ")),
            "{e}"
        );
    }
}

#[test]
fn a_step_size_below_the_smallest_admissible_is_a_step_collapse() {
    // a largest step below 1e-14 s: the first step collapses at t0 with that size
    let o = SimOptions {
        t0: 0.5,
        method: Method::Dopri5,
        max_step: Some(1e-15),
        ..Default::default()
    };
    let sol = run(&mut TwoLinkPlanar::paper(), &mut Diverging { n: 2 }, &o);
    check_kept(&sol);
    assert_eq!(*failure(&sol), Failure::StepCollapse { t: 0.5, h: 1e-15 });
    assert_eq!(
        failure(&sol).to_string(),
        "step size collapsed to 1e-15 s at t = 0.5 s"
    );
    assert_eq!(sol.trajectory.t, vec![0.5]);

    // an undeclared jump of the torque: the step size shrinks to nothing just before it
    for method in [
        Method::Auto,
        Method::Dopri5,
        Method::Rodas4,
        Method::Exprb32,
    ] {
        let o = SimOptions {
            method,
            ..Default::default()
        };
        let sol = run(
            &mut TwoLinkPlanar::paper(),
            &mut Jump {
                n: 2,
                t_jump: 1.2345,
            },
            &o,
        );
        check_kept(&sol);
        let Failure::StepCollapse { t, h } = *failure(&sol) else {
            panic!("{method:?}: expected StepCollapse, got {:?}", sol.status);
        };
        assert!(t <= 1.2345 && t > 1.2345 - 1e-6, "{method:?}: t = {t}");
        assert!(h > 0.0 && h < 1e-14 * t, "{method:?}: h = {h:e}");
    }
}

#[test]
fn a_non_finite_torque_inside_the_steps_is_a_non_finite_derivative() {
    for method in [
        Method::Auto,
        Method::Dopri5,
        Method::Rodas4,
        Method::Exprb32,
        Method::Rk4 { h: 1e-3 },
    ] {
        let o = SimOptions {
            method,
            ..Default::default()
        };
        let sol = run(&mut TwoLinkPlanar::paper(), &mut NanAfter(1.0), &o);
        check_kept(&sol);
        let Failure::NonFiniteDerivative { t } = *failure(&sol) else {
            panic!(
                "{method:?}: expected NonFiniteDerivative, got {:?}",
                sol.status
            );
        };
        assert!(t <= 1.0 && t > 0.99, "{method:?}: t = {t}");
        assert_eq!(
            failure(&sol).to_string(),
            format!("non-finite state derivative at t = {t} s")
        );
    }
}

#[test]
fn an_inertia_matrix_that_is_not_positive_definite_is_singular_mass() {
    // u = 1 − q gives q̈ = 1 while M(q) = 1 − q > 0: q reaches 1, where M stops being positive
    // definite, at t = √2 s with a finite velocity; the first stage beyond it sets the failure
    struct Push;
    impl Controller for Push {
        fn dof(&self) -> usize {
            1
        }
        fn torque(&mut self, _t: f64, q: &[f64], _qd: &[f64], out: &mut [f64]) {
            out[0] = 1.0 - q[0];
        }
    }
    impl Simulated for Push {
        fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
            self.torque(t, q, qd, out)
        }
    }
    for method in [
        Method::Auto,
        Method::Dopri5,
        Method::Rodas4,
        Method::Exprb32,
    ] {
        let o = SimOptions {
            method,
            ..Default::default()
        };
        let sol = run(&mut Softening, &mut Push, &o);
        check_kept(&sol);
        let Failure::SingularMass { t } = *failure(&sol) else {
            panic!("{method:?}: expected SingularMass, got {:?}", sol.status);
        };
        // at the end of the step during which a stage met it (a stage can lie beyond the step's
        // end state: Rosenbrock stages overshoot)
        assert!(t > 0.0 && t < 2.0_f64.sqrt(), "{method:?}: t = {t}");
        assert!(sol.trajectory.q.iter().all(|&q| q < 1.0));
    }
}

#[test]
fn a_completed_run_has_no_failure() {
    let sol = run(
        &mut TwoLinkPlanar::paper(),
        &mut Jump { n: 2, t_jump: 1e9 },
        &SimOptions {
            t_end: 1.0,
            ..Default::default()
        },
    );
    assert_eq!(sol.status, Status::Completed);
    assert_eq!(sol.status.failure(), None);
    assert_eq!(sol.status.to_string(), "completed");
}
