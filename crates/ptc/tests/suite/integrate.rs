//! Tests of the integrators in `ptc::sim::integrate`: accuracy against exact solutions, observed
//! orders, dense output, exact stops, stiff problems, failure modes, parameter validation and the
//! absence of heap allocation per step.

use nalgebra::{DMatrix, Matrix2, Matrix4, Vector4};
use ptc::sim::integrate::{
    Dopri5, Exprb32, Exprb43, OdeSystem, Rk4, Rodas4, RodasCoefficients, StepError, Stepper,
    Tolerances,
};
use ptc::Error;

// ---------------------------------------------------------------------------------------------
// Allocation counter (per thread, so that tests running in parallel do not disturb each other).

use crate::common;
use common::allocations;

// ---------------------------------------------------------------------------------------------
// Test systems.

/// A system given by a closure, counting its evaluations.
struct FnSys<F> {
    n: usize,
    f: F,
    calls: u64,
}

fn sys<F: FnMut(f64, &[f64], &mut [f64])>(n: usize, f: F) -> FnSys<F> {
    FnSys { n, f, calls: 0 }
}

impl<F: FnMut(f64, &[f64], &mut [f64])> OdeSystem for FnSys<F> {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls += 1;
        (self.f)(t, y, dy)
    }
}

/// `ẏ = λy`.
fn linear(lambda: f64) -> FnSys<impl FnMut(f64, &[f64], &mut [f64])> {
    sys(1, move |_, y, dy| dy[0] = lambda * y[0])
}

const OMEGA: f64 = 2.0;

/// Harmonic oscillator `ẍ = −ω²x`, exact solution `(cos ωt, −ω sin ωt)` from `(1, 0)`.
fn oscillator() -> FnSys<impl FnMut(f64, &[f64], &mut [f64])> {
    sys(2, |_, y, dy| {
        dy[0] = y[1];
        dy[1] = -OMEGA * OMEGA * y[0];
    })
}

fn oscillator_exact(t: f64) -> [f64; 2] {
    [(OMEGA * t).cos(), -OMEGA * (OMEGA * t).sin()]
}

/// Pendulum `ẍ = −sin x` (nonlinear).
fn pendulum() -> FnSys<impl FnMut(f64, &[f64], &mut [f64])> {
    sys(2, |_, y, dy| {
        dy[0] = y[1];
        dy[1] = -y[0].sin();
    })
}

/// The pendulum from `(2, 0)` at `t` by Dopri5 at rtol = atol = 1e-13.
fn pendulum_reference(t: f64) -> Vec<f64> {
    let mut st = Dopri5::new(2, tol(1e-13, 1e-13)).unwrap();
    run(&mut st, &mut pendulum(), 0.0, &[2.0, 0.0], t)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Integrates from `(t0, y0)` to `t_end`, returns the final state.
fn run(st: &mut dyn Stepper, s: &mut dyn OdeSystem, t0: f64, y0: &[f64], t_end: f64) -> Vec<f64> {
    st.reset(s, t0, y0);
    st.advance_to(s, t_end).expect("integration failed");
    assert_eq!(st.t(), t_end);
    st.y().to_vec()
}

fn tol(rtol: f64, atol: f64) -> Tolerances {
    Tolerances { rtol, atol }
}

// ---------------------------------------------------------------------------------------------
// Exact solutions of simple problems.

#[test]
fn all_methods_solve_linear_scalar_and_oscillator() {
    let t = tol(1e-10, 1e-12);
    let steppers: Vec<(Box<dyn Stepper>, f64)> = vec![
        (Box::new(Dopri5::new(1, t).unwrap()), 1e-8),
        (Box::new(Rodas4::new(1, t).unwrap()), 1e-8),
        (Box::new(Exprb32::new(1, t).unwrap()), 1e-8),
        (Box::new(Exprb43::new(1, t).unwrap()), 1e-8),
        (Box::new(Rk4::new(1, 1e-3).unwrap()), 1e-11),
    ];
    for (mut st, bound) in steppers {
        for &lambda in &[-1.5, 0.7] {
            let mut s = linear(lambda);
            let y = run(st.as_mut(), &mut s, 0.0, &[1.0], 3.0);
            let exact = (lambda * 3.0).exp();
            let e = (y[0] - exact).abs() / exact;
            assert!(e < bound, "λ = {lambda}: relative error {e:e} ≥ {bound:e}");
        }
    }
    let steppers: Vec<(Box<dyn Stepper>, f64)> = vec![
        (Box::new(Dopri5::new(2, t).unwrap()), 1e-7),
        (Box::new(Rodas4::new(2, t).unwrap()), 1e-7),
        (Box::new(Exprb32::new(2, t).unwrap()), 1e-7),
        (Box::new(Exprb43::new(2, t).unwrap()), 1e-7),
        (Box::new(Rk4::new(2, 1e-3).unwrap()), 1e-9),
    ];
    for (mut st, bound) in steppers {
        let mut s = oscillator();
        let y = run(st.as_mut(), &mut s, 0.0, &[1.0, 0.0], 10.0);
        let e = max_abs_diff(&y, &oscillator_exact(10.0));
        assert!(e < bound, "oscillator error {e:e} ≥ {bound:e}");
        assert_eq!(
            st.stats().rhs_evaluations,
            s.calls,
            "rhs evaluations miscounted"
        );
    }
}

#[test]
fn rk4_observed_order_is_four() {
    let mut errs_lin = Vec::new();
    let mut errs_osc = Vec::new();
    for k in 0..4 {
        let h = 0.1 / f64::from(1 << k);
        let mut st = Rk4::new(1, h).unwrap();
        let y = run(&mut st, &mut linear(-1.0), 0.0, &[1.0], 2.0);
        errs_lin.push((y[0] - (-2.0f64).exp()).abs());
        let mut st = Rk4::new(2, h).unwrap();
        let y = run(&mut st, &mut oscillator(), 0.0, &[1.0, 0.0], 2.0);
        errs_osc.push(max_abs_diff(&y, &oscillator_exact(2.0)));
        assert_eq!(st.stats().steps, (2.0 / h).round() as u64);
    }
    for errs in [&errs_lin, &errs_osc] {
        for w in errs.windows(2) {
            let p = (w[0] / w[1]).log2();
            assert!(
                (3.8..4.2).contains(&p),
                "observed order {p} (errors {errs:?})"
            );
        }
    }
}

#[test]
fn rk4_counts_four_evaluations_per_step() {
    let mut s = oscillator();
    let mut st = Rk4::new(2, 0.01).unwrap();
    run(&mut st, &mut s, 0.0, &[1.0, 0.0], 1.0);
    assert_eq!(st.stats().steps, 100);
    assert_eq!(st.stats().rhs_evaluations, 1 + 4 * 100);
    assert_eq!(s.calls, st.stats().rhs_evaluations);
}

#[test]
fn adaptive_global_error_scales_with_tolerance() {
    for name in ["dopri5", "rodas4", "exprb32", "exprb2", "exprb43"] {
        let mut errs = Vec::new();
        let tols = [1e-4, 1e-6, 1e-8, 1e-10];
        for &tl in &tols {
            let mut st: Box<dyn Stepper> = match name {
                "dopri5" => Box::new(Dopri5::new(2, tol(tl, tl)).unwrap()),
                "rodas4" => Box::new(Rodas4::new(2, tol(tl, tl)).unwrap()),
                "exprb32" => Box::new(Exprb32::new(2, tol(tl, tl)).unwrap()),
                "exprb2" => Box::new(
                    Exprb32::new(2, tol(tl, tl))
                        .unwrap()
                        .with_local_extrapolation(false),
                ),
                _ => Box::new(Exprb43::new(2, tol(tl, tl)).unwrap()),
            };
            // The exponential methods integrate the (linear) oscillator exactly whatever the
            // step; the pendulum tests them where they are not exact.
            if name.starts_with("exprb") {
                let y = run(st.as_mut(), &mut pendulum(), 0.0, &[2.0, 0.0], 5.0);
                errs.push(max_abs_diff(&y, &pendulum_reference(5.0)));
            } else {
                let y = run(st.as_mut(), &mut oscillator(), 0.0, &[1.0, 0.0], 5.0);
                errs.push(max_abs_diff(&y, &oscillator_exact(5.0)));
            }
        }
        println!("{name}: errors {errs:?}");
        for (i, w) in errs.windows(2).enumerate() {
            // 100× tighter tolerance: at least 15× smaller error.
            assert!(w[1] < w[0] / 15.0, "{name}: errors {errs:?} at step {i}");
        }
        // exprb2 propagates the solution whose local error it estimates (no local
        // extrapolation): on the undamped pendulum nothing damps the steps' errors, which add
        // up over the run (3.4e−7 at tol 1e−10, against exprb32's 2.9e−9). It is meant for
        // contracting loops near their goal (after switching), where they die out.
        let bound = if name == "exprb2" { 1e4 } else { 1e3 };
        for (e, tl) in errs.iter().zip(tols) {
            assert!(*e < bound * tl, "{name}: error {e:e} at tol {tl:e}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Dense output.

fn check_dense(st: &mut dyn Stepper, bound: f64) {
    let mut s = oscillator();
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    let mut out = [0.0; 2];
    let mut worst: f64 = 0.0;
    let mut y_prev = [1.0, 0.0];
    while st.t() < 6.0 {
        st.step(&mut s, 6.0).unwrap();
        let (a, b) = (st.t_prev(), st.t());
        // Ends of the step reproduce the nodes.
        st.interpolate(a, &mut out);
        assert!(max_abs_diff(&out, &y_prev) < 1e-13);
        st.interpolate(b, &mut out);
        assert!(max_abs_diff(&out, st.y()) < 1e-13);
        for k in 1..8 {
            let tq = a + (b - a) * f64::from(k) / 8.0;
            st.interpolate(tq, &mut out);
            worst = worst.max(max_abs_diff(&out, &oscillator_exact(tq)));
        }
        y_prev.copy_from_slice(st.y());
    }
    assert!(worst < bound, "dense output error {worst:e} ≥ {bound:e}");
}

#[test]
fn dense_output_is_accurate_inside_steps() {
    check_dense(&mut Dopri5::new(2, tol(1e-8, 1e-10)).unwrap(), 2e-7);
    check_dense(&mut Rodas4::new(2, tol(1e-8, 1e-10)).unwrap(), 2e-7);
    check_dense(
        &mut Rodas4::new(2, tol(1e-8, 1e-10))
            .unwrap()
            .with_coefficients(RodasCoefficients::HairerWanner),
        2e-7,
    );
    check_dense(&mut Rk4::new(2, 0.01).unwrap(), 1e-7);
    // The exponential method integrates the linear oscillator exactly with any step, so its steps
    // grow without bound; its Hermite interpolant is accurate for steps short on the scale of the
    // solution, which is how `simulate` uses it (outputs are step ends).
    check_dense(
        &mut Exprb32::new(2, tol(1e-8, 1e-10))
            .unwrap()
            .with_max_step(0.02),
        2e-7,
    );
    // Interpolating right after a reset returns the initial state.
    let mut st = Dopri5::new(2, Tolerances::default()).unwrap();
    st.reset(&mut oscillator(), 1.0, &[0.3, 0.4]);
    let mut out = [0.0; 2];
    st.interpolate(1.0, &mut out);
    assert_eq!(out, [0.3, 0.4]);
    assert_eq!(st.t_prev(), st.t());
}

/// Dormand–Prince forms its dense output at the first interpolation after a step: a failed step
/// after it, whose attempts overwrite the stages, leaves the last step's dense output as it was,
/// bit for bit, whether it was formed before the failure or after it, and interpolating twice
/// gives the same values; for 2 states and for the 4 of the two-link loops (their own path).
#[test]
fn dopri5_dense_output_survives_a_failed_step() {
    for n in [2usize, 4] {
        let fail = std::cell::Cell::new(false);
        let mut s = sys(n, |t, y, dy| {
            for i in 0..n {
                dy[i] = if fail.get() && t > 0.3 {
                    f64::NAN
                } else {
                    -(i as f64 + 1.0) * y[i] + (3.0 * t + i as f64).sin()
                };
            }
        });
        let y0: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut a = Dopri5::new(n, tol(1e-8, 1e-10)).unwrap();
        a.reset(&mut s, 0.0, &y0);
        while a.t() < 0.3 {
            a.step(&mut s, 0.3).unwrap();
        }
        let mut b = a.clone();
        let (t0, t1) = (a.t_prev(), a.t());
        assert!(t0 < t1);
        let tq = t0 + 0.37 * (t1 - t0);
        let bits = |st: &Dopri5| {
            let mut out = vec![0.0; n];
            st.interpolate(tq, &mut out);
            out.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        let before = bits(&a);
        assert_eq!(bits(&a), before, "n = {n}: a second interpolation");
        assert!(before.iter().all(|&v| f64::from_bits(v).is_finite()));
        fail.set(true);
        assert!(a.step(&mut s, 1.0).is_err());
        assert!(b.step(&mut s, 1.0).is_err());
        assert_eq!((a.t_prev(), a.t()), (t0, t1));
        assert_eq!(bits(&a), before, "n = {n}: formed before the failure");
        assert_eq!(bits(&b), before, "n = {n}: formed after the failure");
    }
}

#[test]
fn rk4_dense_output_converges_with_order_four() {
    let mut errs = Vec::new();
    for h in [0.1, 0.05, 0.025] {
        let mut s = oscillator();
        let mut st = Rk4::new(2, h).unwrap();
        st.reset(&mut s, 0.0, &[1.0, 0.0]);
        let mut worst: f64 = 0.0;
        let mut out = [0.0; 2];
        while st.t() < 2.0 - 1e-12 {
            st.step(&mut s, 2.0).unwrap();
            let tq = 0.5 * (st.t_prev() + st.t());
            st.interpolate(tq, &mut out);
            worst = worst.max(max_abs_diff(&out, &oscillator_exact(tq)));
        }
        errs.push(worst);
    }
    for w in errs.windows(2) {
        let p = (w[0] / w[1]).log2();
        assert!((3.5..4.5).contains(&p), "dense order {p}, errors {errs:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Stops.

fn check_stops(st: &mut dyn Stepper, name: &str) {
    let stops = [
        0.1,
        0.1 + 1e-12,
        0.37,
        0.37 + 1e-9,
        1.0,
        2.5,
        2.5 + 1e-6,
        7.0,
        7.0 + 1e-14,
        10.0,
    ];
    let mut s = oscillator();
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    st.advance_to(&mut s, 10.0).unwrap();
    let free = st.stats().steps;
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    for &stop in &stops {
        loop {
            st.step(&mut s, stop).unwrap();
            assert!(st.t() <= stop, "{name}: step crossed the stop {stop}");
            assert!(st.t_prev() < st.t());
            if st.t() == stop {
                break;
            }
        }
        assert_eq!(st.t(), stop);
    }
    let stopped = st.stats().steps - free;
    println!(
        "{name}: {free} free steps, {stopped} with {} stops",
        stops.len()
    );
    // The stops add a step each but must not permanently shrink the step size.
    assert!(
        stopped <= free + 2 * stops.len() as u64,
        "{name}: {stopped} steps with stops vs {free} without"
    );
    let e = max_abs_diff(st.y(), &oscillator_exact(10.0));
    assert!(e < 1e-5, "{name}: error {e:e} after stops");
    // A limit not after the current time is an error, not a hang or a backward step.
    assert!(st.step(&mut s, 10.0).is_err());
    assert_eq!(st.t(), 10.0);
}

#[test]
fn steps_end_exactly_on_stops() {
    check_stops(&mut Dopri5::new(2, tol(1e-7, 1e-9)).unwrap(), "dopri5");
    check_stops(&mut Rodas4::new(2, tol(1e-7, 1e-9)).unwrap(), "rodas4");
    check_stops(&mut Rk4::new(2, 0.01).unwrap(), "rk4");
    check_stops(&mut Exprb32::new(2, tol(1e-7, 1e-9)).unwrap(), "exprb32");
    check_stops(
        &mut Exprb32::new(2, tol(1e-7, 1e-9))
            .unwrap()
            .with_local_extrapolation(false),
        "exprb2",
    );
    check_stops(&mut Exprb43::new(2, tol(1e-7, 1e-9)).unwrap(), "exprb43");
}

/// A rotation `ẋ = −ω y`, `ẏ = ω x` from `(1, 0)`, exact `(cos ωt, sin ωt)`: at a tolerance set
/// by `atol` alone its local error norm is the same at every step, so the step size settles.
fn rotation() -> FnSys<impl FnMut(f64, &[f64], &mut [f64])> {
    sys(2, |_, y, dy| {
        dy[0] = -OMEGA * y[1];
        dy[1] = OMEGA * y[0];
    })
}

/// Steps of `st` on the rotation with a stop every `spacing` up to `t_end`: the steps per
/// interval, the largest step and the error at the end.
fn steps_between_stops(st: &mut dyn Stepper, spacing: f64, t_end: f64) -> (f64, f64, f64) {
    let mut s = rotation();
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    let (before, mut h_largest) = (st.stats().steps, 0.0_f64);
    let intervals = (t_end / spacing).round() as usize;
    for k in 1..=intervals {
        let stop = k as f64 * spacing;
        while st.t() < stop {
            st.step(&mut s, stop).unwrap();
            h_largest = h_largest.max(st.t() - st.t_prev());
        }
    }
    let t = st.t();
    let e = max_abs_diff(st.y(), &[(OMEGA * t).cos(), (OMEGA * t).sin()]);
    let steps = (st.stats().steps - before) as f64;
    (steps / intervals as f64, h_largest, e)
}

/// Stops a little farther apart than the step Dormand–Prince settles at (as a sampled
/// disturbance's kinks are): it stretches its step to the stop when the last step predicts an
/// error norm of at most 0.6 (one step per interval instead of the proposal and a remainder),
/// and the error stays that of the free run's order; stops 1.6 steps apart (beyond the largest
/// stretch, 1.5) still take two, and no step is longer than `h_max`.
#[test]
fn dopri5_stretches_a_step_to_a_stop_just_beyond_it() {
    let tl = tol(1e-13, 1e-8);
    let mut st = Dopri5::new(2, tl).unwrap();
    let mut s = rotation();
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    st.advance_to(&mut s, 20.0).unwrap();
    let h_free = 20.0 / st.stats().steps as f64;
    let e_free = max_abs_diff(st.y(), &[(OMEGA * 20.0).cos(), (OMEGA * 20.0).sin()]);
    for ratio in [1.02, 1.04] {
        let (per, _, e) = steps_between_stops(&mut st, ratio * h_free, 20.0);
        println!(
            "stops {ratio} h apart: {per:.3} steps per interval, error {e:e} (free {e_free:e})"
        );
        assert!(per < 1.05, "{ratio}: {per} steps per interval");
        assert!(e < 3.0 * e_free, "{ratio}: error {e:e}, free {e_free:e}");
    }
    let (per, _, _) = steps_between_stops(&mut st, 1.6 * h_free, 20.0);
    assert!(per >= 1.9, "1.6: {per} steps per interval");
    // h_max bounds the stretch: stops 1.3 h_max apart need two steps
    let h_max = 0.2 * h_free;
    let mut limited = Dopri5::new(2, tl).unwrap().with_max_step(h_max);
    let (per, h_largest, _) = steps_between_stops(&mut limited, 1.3 * h_max, 4.0);
    // (a step's length as `t − t_prev` carries the rounding of `t`)
    assert!(
        h_largest <= h_max * (1.0 + 1e-12),
        "a step of {h_largest} beyond h_max = {h_max}"
    );
    assert!(per >= 1.99, "h_max: {per} steps per interval");
}

#[test]
fn a_kink_on_a_step_boundary_is_integrated_exactly() {
    // ẏ = |t − 1|: y = t − t²/2 before the kink, 1/2 + (t − 1)²/2 after it; each piece is a
    // polynomial of degree 2, integrated exactly by all three methods once t = 1 is a boundary.
    let exact = |t: f64| {
        if t < 1.0 {
            t - t * t / 2.0
        } else {
            0.5 + (t - 1.0).powi(2) / 2.0
        }
    };
    // Rodas4 and Exprb32 use a forward difference for ∂F/∂t, accurate to ~1e-8 only.
    let steppers: Vec<(Box<dyn Stepper>, f64)> = vec![
        (Box::new(Dopri5::new(1, tol(1e-6, 1e-9)).unwrap()), 1e-13),
        (Box::new(Rodas4::new(1, tol(1e-6, 1e-9)).unwrap()), 1e-8),
        (Box::new(Exprb32::new(1, tol(1e-6, 1e-9)).unwrap()), 1e-8),
        (Box::new(Rk4::new(1, 0.3).unwrap()), 1e-13),
    ];
    for (mut st, bound) in steppers {
        let mut s = sys(1, |t, _, dy| dy[0] = (t - 1.0).abs());
        st.reset(&mut s, 0.0, &[0.0]);
        st.advance_to(&mut s, 1.0).unwrap();
        let e1 = (st.y()[0] - 0.5).abs();
        st.advance_to(&mut s, 2.5).unwrap();
        let e2 = (st.y()[0] - exact(2.5)).abs();
        let mut out = [0.0];
        let tq = 0.5 * (st.t_prev() + st.t());
        st.interpolate(tq, &mut out);
        let e3 = (out[0] - exact(tq)).abs();
        println!("kink: errors {e1:e} {e2:e} {e3:e}");
        assert!(
            e1 < bound && e2 < bound && e3 < bound,
            "{e1:e} {e2:e} {e3:e}"
        );
    }
}

#[test]
fn max_and_initial_step_are_honoured() {
    let mut s = oscillator();
    let mut st = Dopri5::new(2, tol(1e-3, 1e-3))
        .unwrap()
        .with_max_step(0.01)
        .with_initial_step(1e-4);
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    st.step(&mut s, 1.0).unwrap();
    assert!((st.t() - 1e-4).abs() < 1e-18);
    st.advance_to(&mut s, 1.0).unwrap();
    assert!(st.stats().steps >= 100);
    let mut st = Rodas4::new(2, tol(1e-3, 1e-3))
        .unwrap()
        .with_max_step(0.01)
        .with_initial_step(1e-4);
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    st.step(&mut s, 1.0).unwrap();
    assert!((st.t() - 1e-4).abs() < 1e-18);
    st.advance_to(&mut s, 1.0).unwrap();
    assert!(st.stats().steps >= 100);
    let mut st = Exprb32::new(2, tol(1e-3, 1e-3))
        .unwrap()
        .with_max_step(0.01)
        .with_initial_step(1e-4);
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    st.step(&mut s, 1.0).unwrap();
    assert!((st.t() - 1e-4).abs() < 1e-18);
    st.advance_to(&mut s, 1.0).unwrap();
    assert!(st.stats().steps >= 100);
}

#[test]
fn reset_keeps_statistics() {
    let mut s = oscillator();
    let mut st = Dopri5::new(2, Tolerances::default()).unwrap();
    run(&mut st, &mut s, 0.0, &[1.0, 0.0], 1.0);
    let a = st.stats();
    st.reset(&mut s, 0.0, &[1.0, 0.0]);
    assert_eq!(st.stats(), a);
    run(&mut st, &mut s, 0.0, &[1.0, 0.0], 1.0);
    assert_eq!(st.stats().steps, 2 * a.steps);
}

// ---------------------------------------------------------------------------------------------
// Stiff problems.

/// A 4×4 real matrix with eigenvalues −2090, −41, −55 ± 38i (`V·D·V⁻¹`, `D` in real block form),
/// its eigenvector matrix and block-diagonal part.
fn stiff_matrix() -> (Matrix4<f64>, Matrix4<f64>, Matrix4<f64>) {
    let v = Matrix4::new(
        1.0, 0.2, -0.3, 0.1, //
        0.1, 1.0, 0.25, -0.2, //
        -0.2, 0.3, 1.0, 0.15, //
        0.3, -0.1, 0.2, 1.0,
    );
    let mut d = Matrix4::zeros();
    d[(0, 0)] = -2090.0;
    d[(1, 1)] = -41.0;
    d.fixed_view_mut::<2, 2>(2, 2)
        .copy_from(&Matrix2::new(-55.0, 38.0, -38.0, -55.0));
    let a = v * d * v.try_inverse().unwrap();
    (a, v, d)
}

/// `exp(A·t)` through the eigen-decomposition `A = V·D·V⁻¹`, with `exp(D·t)` in closed form.
fn stiff_expm(t: f64) -> Matrix4<f64> {
    let (_, v, _) = stiff_matrix();
    let mut e = Matrix4::zeros();
    e[(0, 0)] = (-2090.0 * t).exp();
    e[(1, 1)] = (-41.0 * t).exp();
    let r = (-55.0 * t).exp();
    let (s, c) = (38.0 * t).sin_cos();
    e.fixed_view_mut::<2, 2>(2, 2)
        .copy_from(&Matrix2::new(r * c, r * s, -r * s, r * c));
    v * e * v.try_inverse().unwrap()
}

/// Smooth non-autonomous forcing: the solution of `ẏ = A(y − g) + ġ` is `g + exp(At)(y0 − g(0))`.
fn g(t: f64) -> Vector4<f64> {
    Vector4::new(
        t.sin(),
        (2.0 * t).cos(),
        1.0 + 0.5 * (0.5 * t).sin(),
        (-0.1 * t).exp(),
    )
}

fn g_dot(t: f64) -> Vector4<f64> {
    Vector4::new(
        t.cos(),
        -2.0 * (2.0 * t).sin(),
        0.25 * (0.5 * t).cos(),
        -0.1 * (-0.1 * t).exp(),
    )
}

struct StiffLinear {
    a: Matrix4<f64>,
    forced: bool,
    analytic_jacobian: bool,
}

impl OdeSystem for StiffLinear {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let y = Vector4::from_column_slice(y);
        let f = if self.forced {
            self.a * (y - g(t)) + g_dot(t)
        } else {
            self.a * y
        };
        dy.copy_from_slice(f.as_slice());
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) -> bool {
        if self.analytic_jacobian {
            jac.copy_from(&self.a);
        }
        self.analytic_jacobian
    }
}

const Y0: [f64; 4] = [1.0, -0.5, 2.0, 0.3];

fn stiff_exact(t: f64, forced: bool) -> Vector4<f64> {
    let y0 = Vector4::from_column_slice(&Y0);
    if forced {
        g(t) + stiff_expm(t) * (y0 - g(0.0))
    } else {
        stiff_expm(t) * y0
    }
}

#[test]
fn stiff_matrix_has_the_requested_eigenvalues() {
    let (a, _, _) = stiff_matrix();
    let mut ev: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    ev.sort_by(|p, q| p.partial_cmp(q).unwrap());
    let want = [(-2090.0, 0.0), (-55.0, -38.0), (-55.0, 38.0), (-41.0, 0.0)];
    for (e, w) in ev.iter().zip(want) {
        assert!(
            (e.0 - w.0).abs() < 1e-8 && (e.1 - w.1).abs() < 1e-8,
            "{ev:?}"
        );
    }
    // The closed-form exponential agrees with a Taylor series at a small time.
    let t = 1e-4;
    let mut term = Matrix4::identity();
    let mut sum = Matrix4::identity();
    for k in 1..30 {
        term = term * a * t / f64::from(k);
        sum += term;
    }
    assert!((sum - stiff_expm(t)).abs().max() < 1e-13);
}

/// Integrates the stiff linear system over 30 s through a list of output times; returns the
/// worst absolute error and the stats.
fn stiff_run(
    st: &mut dyn Stepper,
    forced: bool,
    analytic: bool,
) -> (f64, ptc::sim::integrate::SolverStats) {
    let (a, _, _) = stiff_matrix();
    let mut s = StiffLinear {
        a,
        forced,
        analytic_jacobian: analytic,
    };
    let before = st.stats();
    st.reset(&mut s, 0.0, &Y0);
    let mut worst: f64 = 0.0;
    let mut out = [0.0; 4];
    for &tq in &[1e-4, 1e-3, 0.01, 0.05, 0.1, 0.5, 1.0, 3.0, 10.0, 20.0, 30.0] {
        st.advance_to(&mut s, tq).unwrap();
        worst = worst.max(max_abs_diff(st.y(), stiff_exact(tq, forced).as_slice()));
    }
    // Dense output inside the last step.
    let tq = 0.5 * (st.t_prev() + st.t());
    st.interpolate(tq, &mut out);
    worst = worst.max(max_abs_diff(&out, stiff_exact(tq, forced).as_slice()));
    let mut stats = st.stats();
    stats.steps -= before.steps;
    stats.rejected -= before.rejected;
    stats.rhs_evaluations -= before.rhs_evaluations;
    (worst, stats)
}

#[test]
fn stiff_linear_system_dopri5_vs_rodas4() {
    let tl = tol(1e-8, 1e-10);
    for forced in [false, true] {
        let mut dp = Dopri5::new(4, tl).unwrap();
        let (e_dp, s_dp) = stiff_run(&mut dp, forced, false);
        let mut ro = Rodas4::new(4, tl).unwrap();
        let (e_ro, s_ro) = stiff_run(&mut ro, forced, true);
        let mut ro_fd = Rodas4::new(4, tl).unwrap();
        let (e_fd, s_fd) = stiff_run(&mut ro_fd, forced, false);
        println!(
            "forced = {forced}: dopri5 {} steps ({} rejected, {} rhs), error {e_dp:e}; \
             rodas4 {} steps ({} rejected, {} rhs), error {e_ro:e}; \
             rodas4 with FD Jacobian {} steps ({} rhs), error {e_fd:e}",
            s_dp.steps,
            s_dp.rejected,
            s_dp.rhs_evaluations,
            s_ro.steps,
            s_ro.rejected,
            s_ro.rhs_evaluations,
            s_fd.steps,
            s_fd.rhs_evaluations
        );
        assert!(e_dp < 1e-6, "dopri5 error {e_dp:e}");
        assert!(e_ro < 1e-6, "rodas4 error {e_ro:e}");
        assert!(e_fd < 1e-6, "rodas4 (FD Jacobian) error {e_fd:e}");
        let mut hw = Rodas4::new(4, tl)
            .unwrap()
            .with_coefficients(RodasCoefficients::HairerWanner);
        let (e_hw, s_hw) = stiff_run(&mut hw, forced, true);
        println!(
            "forced = {forced}: rodas4 with Hairer-Wanner coefficients {} steps, error {e_hw:e}",
            s_hw.steps
        );
        assert!(e_hw < 1e-6, "rodas4 (Hairer-Wanner) error {e_hw:e}");
        assert!(
            s_ro.steps * 10 <= s_dp.steps,
            "rodas4 {} steps vs dopri5 {}",
            s_ro.steps,
            s_dp.steps
        );
    }
}

/// Robertson's chemical kinetics (Hairer & Wanner, *Solving ODEs II*, Sec. IV.1, eq. 1.4).
struct Robertson;

impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        dy[2] = 3e7 * y[1] * y[1];
        dy[1] = -dy[0] - dy[2];
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) -> bool {
        jac[(0, 0)] = -0.04;
        jac[(0, 1)] = 1e4 * y[2];
        jac[(0, 2)] = 1e4 * y[1];
        jac[(2, 0)] = 0.0;
        jac[(2, 1)] = 6e7 * y[1];
        jac[(2, 2)] = 0.0;
        for j in 0..3 {
            jac[(1, j)] = -jac[(0, j)] - jac[(2, j)];
        }
        true
    }
}

#[test]
fn robertson_against_tight_references() {
    let y0 = [1.0, 0.0, 0.0];
    let t_end = 40.0;
    // Tight Rodas4 reference, cross-checked against a tight (and slow: the problem is stiff)
    // Dopri5 solution.
    let mut reference = Rodas4::new(3, tol(1e-12, 1e-18)).unwrap();
    let y_ref = run(&mut reference, &mut Robertson, 0.0, &y0, t_end);
    let mut dp = Dopri5::new(3, tol(1e-11, 1e-17)).unwrap();
    let y_dp = run(&mut dp, &mut Robertson, 0.0, &y0, t_end);
    println!(
        "robertson: rodas4 ref {y_ref:?} ({} steps), dopri5 ref {y_dp:?} ({} steps)",
        reference.stats().steps,
        dp.stats().steps
    );
    for i in 0..3 {
        assert!(
            (y_ref[i] - y_dp[i]).abs() <= 1e-8 * y_ref[i].abs(),
            "references disagree: {y_ref:?} vs {y_dp:?}"
        );
    }
    let mut st = Rodas4::new(3, tol(1e-6, 1e-12)).unwrap();
    let y = run(&mut st, &mut Robertson, 0.0, &y0, t_end);
    println!("robertson rtol 1e-6: {y:?}, {:?}", st.stats());
    for i in 0..3 {
        let e = (y[i] - y_ref[i]).abs() / y_ref[i].abs();
        assert!(e < 1e-4, "component {i}: relative error {e:e}");
    }
    assert!(st.stats().steps < 200);
    // The original Hairer-Wanner coefficients as well.
    let mut hw = Rodas4::new(3, tol(1e-6, 1e-12))
        .unwrap()
        .with_coefficients(RodasCoefficients::HairerWanner);
    assert_eq!(hw.coefficients(), RodasCoefficients::HairerWanner);
    let y = run(&mut hw, &mut Robertson, 0.0, &y0, t_end);
    for i in 0..3 {
        let e = (y[i] - y_ref[i]).abs() / y_ref[i].abs();
        assert!(
            e < 1e-4,
            "Hairer-Wanner, component {i}: relative error {e:e}"
        );
    }
}

/// Van der Pol's oscillator with μ = 1000 (stiff, Jacobian changing by orders of magnitude).
fn vdp() -> FnSys<impl FnMut(f64, &[f64], &mut [f64])> {
    const MU: f64 = 1000.0;
    sys(2, |_, y, dy| {
        dy[0] = y[1];
        dy[1] = MU * (1.0 - y[0] * y[0]) * y[1] - y[0];
    })
}

#[test]
fn van_der_pol_stiff_with_finite_difference_jacobian() {
    let y0 = [2.0, 0.0];
    let outputs = [100.0, 500.0, 1000.0, 2000.0, 3000.0];
    let mut reference = Rodas4::new(2, tol(1e-11, 1e-11)).unwrap();
    let mut st = Rodas4::new(2, tol(1e-7, 1e-7)).unwrap();
    let mut s_ref = vdp();
    let mut s = vdp();
    reference.reset(&mut s_ref, 0.0, &y0);
    st.reset(&mut s, 0.0, &y0);
    for &tq in &outputs {
        reference.advance_to(&mut s_ref, tq).unwrap();
        st.advance_to(&mut s, tq).unwrap();
        let e = (st.y()[0] - reference.y()[0]).abs();
        println!(
            "vdp t = {tq}: y1 = {} (ref {}), error {e:e}",
            st.y()[0],
            reference.y()[0]
        );
        assert!(e < 1e-3, "t = {tq}: error {e:e}");
    }
    let stats = st.stats();
    println!("vdp: {stats:?}; reference {:?}", reference.stats());
    assert_eq!(stats.rhs_evaluations, s.calls);
    assert!(stats.steps < 5000);
}

// ---------------------------------------------------------------------------------------------
// Failure modes.

#[test]
fn non_finite_rhs_is_reported() {
    let steppers: Vec<Box<dyn Stepper>> = vec![
        Box::new(Dopri5::new(1, Tolerances::default()).unwrap()),
        Box::new(Rodas4::new(1, Tolerances::default()).unwrap()),
        Box::new(Exprb32::new(1, Tolerances::default()).unwrap()),
        Box::new(Exprb43::new(1, Tolerances::default()).unwrap()),
        Box::new(Rk4::new(1, 0.01).unwrap()),
    ];
    for mut st in steppers {
        // NaN everywhere.
        let mut s = sys(1, |_, _, dy| dy[0] = f64::NAN);
        st.reset(&mut s, 0.0, &[1.0]);
        assert!(matches!(
            st.step(&mut s, 1.0),
            Err(StepError::NonFinite { .. })
        ));
        // NaN past t = 0.5: the steppers may shrink the step a few times, but must end with
        // NonFinite before t = 0.5 rather than hang.
        let mut s = sys(1, |t, y, dy| dy[0] = if t > 0.5 { f64::NAN } else { -y[0] });
        st.reset(&mut s, 0.0, &[1.0]);
        let mut result = Ok(());
        for _ in 0..100_000 {
            result = st.step(&mut s, 1.0);
            if result.is_err() {
                break;
            }
        }
        match result {
            Err(StepError::NonFinite { t }) => assert!(t <= 0.5),
            other => panic!("expected NonFinite, got {other:?} at t = {}", st.t()),
        }
        assert!(st.t() <= 0.5);
    }
}

#[test]
fn finite_time_blow_up_is_an_error_not_a_hang() {
    // ẏ = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1.
    let steppers: Vec<Box<dyn Stepper>> = vec![
        Box::new(Dopri5::new(1, Tolerances::default()).unwrap()),
        Box::new(Rodas4::new(1, Tolerances::default()).unwrap()),
        Box::new(Exprb32::new(1, Tolerances::default()).unwrap()),
        Box::new(Exprb43::new(1, Tolerances::default()).unwrap()),
        Box::new(Rk4::new(1, 0.01).unwrap()),
    ];
    for mut st in steppers {
        let mut s = sys(1, |_, y, dy| dy[0] = y[0] * y[0]);
        st.reset(&mut s, 0.0, &[1.0]);
        let mut result = Ok(());
        let mut n = 0;
        while st.t() < 2.0 && n < 1_000_000 {
            result = st.step(&mut s, 2.0);
            n += 1;
            if result.is_err() {
                break;
            }
        }
        println!("blow-up: {result:?} after {n} steps at t = {}", st.t());
        assert!(result.is_err(), "no error, t = {}", st.t());
    }
}

#[test]
fn invalid_parameters_are_rejected_naming_the_field() {
    let field = |e: Error| match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("unexpected error {other:?}"),
    };
    for (rtol, atol, name) in [
        (0.0, 1e-9, "rtol"),
        (-1e-6, 1e-9, "rtol"),
        (f64::NAN, 1e-9, "rtol"),
        (f64::INFINITY, 1e-9, "rtol"),
        (1e-6, 0.0, "atol"),
        (1e-6, f64::NAN, "atol"),
        (1e-6, -1.0, "atol"),
    ] {
        let t = tol(rtol, atol);
        assert_eq!(field(Dopri5::new(2, t).unwrap_err()), name);
        assert_eq!(field(Rodas4::new(2, t).unwrap_err()), name);
        assert_eq!(field(Exprb32::new(2, t).unwrap_err()), name);
        assert_eq!(field(Exprb43::new(2, t).unwrap_err()), name);
    }
    assert_eq!(
        field(Dopri5::new(0, Tolerances::default()).unwrap_err()),
        "dim"
    );
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(field(Rk4::new(2, h).unwrap_err()), "h");
    }
    let msg = Dopri5::new(2, tol(-1.0, 1.0)).unwrap_err().to_string();
    assert!(msg.contains("rtol") && msg.contains("> 0"), "{msg}");
}

// ---------------------------------------------------------------------------------------------
// No heap allocation per step.

#[test]
fn step_interpolate_and_reset_do_not_allocate() {
    let (a, _, _) = stiff_matrix();
    let mut s = StiffLinear {
        a,
        forced: true,
        analytic_jacobian: false,
    };
    let mut steppers: Vec<Box<dyn Stepper>> = vec![
        Box::new(Dopri5::new(4, Tolerances::default()).unwrap()),
        Box::new(Rodas4::new(4, Tolerances::default()).unwrap()),
        Box::new(Rk4::new(4, 1e-3).unwrap()),
        Box::new(Exprb32::new(4, Tolerances::default()).unwrap()),
        Box::new(Exprb43::new(4, Tolerances::default()).unwrap()),
    ];
    let mut out = [0.0; 4];
    for st in steppers.iter_mut() {
        let before = allocations();
        for round in 0..3 {
            st.reset(&mut s, 0.0, &Y0);
            for k in 1..=50 {
                let stop = 0.01 * f64::from(k) + f64::from(round);
                st.reset(&mut s, st.t(), &Y0);
                while st.t() < stop {
                    st.step(&mut s, stop).unwrap();
                    st.interpolate(0.5 * (st.t_prev() + st.t()), &mut out);
                }
            }
        }
        let _ = st.stats();
        assert_eq!(
            allocations() - before,
            0,
            "heap allocations during stepping"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The exponential Rosenbrock method.

/// `ẏ = A(y − g(t)) + ġ(t)` with `g(t) = c0 + c1·t`: stiff, linear, forcing linear in `t`.
struct StiffRamp {
    a: Matrix4<f64>,
    c0: Vector4<f64>,
    c1: Vector4<f64>,
}

impl OdeSystem for StiffRamp {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let y = Vector4::from_column_slice(y);
        let f = self.a * (y - self.c0 - self.c1 * t) + self.c1;
        dy.copy_from_slice(f.as_slice());
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) -> bool {
        jac.copy_from(&self.a);
        true
    }
    fn time_derivative(&mut self, _t: f64, _y: &[f64], dfdt: &mut [f64]) -> bool {
        dfdt.copy_from_slice((-self.a * self.c1).as_slice());
        true
    }
}

#[test]
fn exponential_methods_are_exact_in_one_step_for_a_stiff_linear_system_with_ramp_forcing() {
    // Eigenvalues −2090 … −41: hλ = −1045 for h = 0.5, where explicit methods need thousands
    // of steps and an L-stable method still has to resolve the transient.
    let (a, _, _) = stiff_matrix();
    let c0 = Vector4::new(0.3, -0.2, 0.1, 0.5);
    let c1 = Vector4::new(1.0, -2.0, 0.5, 3.0);
    let steppers: Vec<(&str, Box<dyn Stepper>)> = vec![
        (
            "exprb32",
            Box::new(
                Exprb32::new(4, tol(1e-10, 1e-12))
                    .unwrap()
                    .with_initial_step(0.5),
            ),
        ),
        (
            "exprb2",
            Box::new(
                Exprb32::new(4, tol(1e-10, 1e-12))
                    .unwrap()
                    .with_initial_step(0.5)
                    .with_local_extrapolation(false),
            ),
        ),
        (
            "exprb43",
            Box::new(
                Exprb43::new(4, tol(1e-10, 1e-12))
                    .unwrap()
                    .with_initial_step(0.5),
            ),
        ),
    ];
    for (name, mut st) in steppers {
        let mut s = StiffRamp { a, c0, c1 };
        st.reset(&mut s, 0.0, &Y0);
        st.step(&mut s, 0.5).unwrap();
        assert_eq!(st.t(), 0.5);
        let y0 = Vector4::from_column_slice(&Y0);
        let exact = c0 + c1 * 0.5 + stiff_expm(0.5) * (y0 - c0);
        let e = max_abs_diff(st.y(), exact.as_slice());
        println!("{name}, one step of 0.5 s: error {e:e}, {:?}", st.stats());
        assert!(e < 1e-11, "{name}: error {e:e}");
        assert_eq!(st.stats().steps, 1);
        assert_eq!(st.stats().rejected, 0);
    }
}

/// Fixed steps `h = 0.1 … 0.0125` (tolerances so loose that every step is accepted, step capped)
/// on `ẏ = A(y − g(t)) + ġ(t)` with smooth nonlinear `g`, `|hλ|` up to 209: the errors at 2 s and
/// the observed orders between successive halvings.
fn stiff_forced_orders(make: impl Fn(f64) -> Box<dyn Stepper>) -> (Vec<f64>, Vec<f64>) {
    let (a, _, _) = stiff_matrix();
    let mut errs = Vec::new();
    for h in [0.1, 0.05, 0.025, 0.0125] {
        let mut s = StiffLinear {
            a,
            forced: true,
            analytic_jacobian: true,
        };
        let mut st = make(h);
        let y = run(st.as_mut(), &mut s, 0.0, &Y0, 2.0);
        assert_eq!(st.stats().steps, (2.0 / h).round() as u64);
        errs.push(max_abs_diff(&y, stiff_exact(2.0, true).as_slice()));
    }
    let orders = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    (errs, orders)
}

/// [`stiff_forced_orders`] of an exponential Rosenbrock method (`Exprb32`, with local
/// extrapolation `extrapolate`) asserted to lie in `range`.
fn assert_exprb_orders(name: &str, extrapolate: bool, range: std::ops::Range<f64>) {
    let (errs, orders) = stiff_forced_orders(|h| {
        Box::new(
            Exprb32::new(4, tol(1e3, 1e3))
                .unwrap()
                .with_initial_step(h)
                .with_max_step(h)
                .with_local_extrapolation(extrapolate),
        )
    });
    println!("{name} fixed-step errors {errs:?}");
    for p in orders {
        assert!(
            range.contains(&p),
            "{name}: observed order {p}, errors {errs:?}"
        );
    }
}

#[test]
fn exprb32_observed_order_is_three_on_a_stiff_forced_system() {
    assert_exprb_orders("exprb32", true, 2.7..3.5);
}

#[test]
fn exprb2_observed_order_is_two_on_a_stiff_forced_system() {
    // without local extrapolation: the exponential Rosenbrock–Euler solution, stiff order 2
    assert_exprb_orders("exprb2", false, 1.7..2.5);
}

#[test]
fn exprb2_takes_exprb32_s_steps_with_one_evaluation_fewer_each_and_stays_within_tolerance() {
    // The same error estimates (of the propagated solution for exprb2, of the embedded one for
    // exprb32), so about the same steps; each accepted step of exprb32 evaluates F at its new
    // point, exprb2's new point is the stage, whose F is known.
    let tl = tol(1e-8, 1e-10);
    for forced in [false, true] {
        let mut e3 = Exprb32::new(4, tl).unwrap();
        let (err3, s3) = stiff_run(&mut e3, forced, true);
        let mut e2 = Exprb32::new(4, tl).unwrap().with_local_extrapolation(false);
        let (err2, s2) = stiff_run(&mut e2, forced, true);
        println!(
            "forced = {forced}: exprb32 {} steps ({} rejected, {} rhs), error {err3:e}; \
             exprb2 {} steps ({} rejected, {} rhs), error {err2:e}",
            s3.steps, s3.rejected, s3.rhs_evaluations, s2.steps, s2.rejected, s2.rhs_evaluations
        );
        let attempts = |s: &ptc::sim::integrate::SolverStats| s.steps + s.rejected;
        // per attempt F at the stage, per step ∂F/∂t by a forward difference (both) and F at
        // the new point (exprb32 only); the rest (F at the start, the initial step) the same
        assert_eq!(
            s3.rhs_evaluations - attempts(&s3) - 2 * s3.steps,
            s2.rhs_evaluations - attempts(&s2) - s2.steps
        );
        let ratio = s2.steps as f64 / s3.steps as f64;
        assert!(
            (0.8..1.25).contains(&ratio),
            "steps {} vs {}",
            s2.steps,
            s3.steps
        );
        assert!(err2 < 1e-6, "exprb2 error {err2:e}");
    }
}

#[test]
fn exprb32_on_the_stiff_linear_system() {
    let tl = tol(1e-8, 1e-10);
    for forced in [false, true] {
        for analytic in [true, false] {
            let mut ex = Exprb32::new(4, tl).unwrap();
            let (e_ex, s_ex) = stiff_run(&mut ex, forced, analytic);
            let mut ro = Rodas4::new(4, tl).unwrap();
            let (e_ro, s_ro) = stiff_run(&mut ro, forced, analytic);
            println!(
                "forced = {forced}, analytic J = {analytic}: exprb32 {} steps ({} rejected, {} rhs, \
                 {} φ), error {e_ex:e}; rodas4 {} steps, error {e_ro:e}",
                s_ex.steps,
                s_ex.rejected,
                s_ex.rhs_evaluations,
                ex.stats().matrix_functions,
                s_ro.steps
            );
            assert!(e_ex < 1e-6, "exprb32 error {e_ex:e}");
            if !forced {
                // Unforced, the linear system is integrated exactly: the steps only grow.
                assert!(
                    s_ex.steps * 10 <= s_ro.steps,
                    "exprb32 {} steps vs rodas4 {}",
                    s_ex.steps,
                    s_ro.steps
                );
            }
            // Forced smoothly (Prothero–Robinson type, ẏ = A(y − g(t)) + ġ(t)), the embedded
            // estimate (exponential Rosenbrock–Euler, local error ≈ h²·g̈/2 when |hλ| ≫ 1) is
            // far above the error of the 3rd-order solution and the steps are small: the case
            // `Method::Auto` hands over to Rodas4 (see simulation tests).
        }
    }
}

#[test]
fn exponential_methods_renew_a_stale_jacobian() {
    // Van der Pol with μ = 1000 changes its Jacobian by orders of magnitude along the limit
    // cycle; the steps must stay accurate against a tight Rodas4 reference.
    let y0 = [2.0, 0.0];
    let steppers: Vec<(&str, Box<dyn Stepper>)> = vec![
        (
            "exprb32",
            Box::new(Exprb32::new(2, tol(1e-7, 1e-7)).unwrap()),
        ),
        (
            "exprb2",
            Box::new(
                Exprb32::new(2, tol(1e-7, 1e-7))
                    .unwrap()
                    .with_local_extrapolation(false),
            ),
        ),
        (
            "exprb43",
            Box::new(Exprb43::new(2, tol(1e-7, 1e-7)).unwrap()),
        ),
    ];
    for (name, mut st) in steppers {
        let mut reference = Rodas4::new(2, tol(1e-11, 1e-11)).unwrap();
        let (mut s_ref, mut s) = (vdp(), vdp());
        reference.reset(&mut s_ref, 0.0, &y0);
        st.reset(&mut s, 0.0, &y0);
        for &tq in &[100.0, 500.0, 1000.0, 2000.0] {
            reference.advance_to(&mut s_ref, tq).unwrap();
            st.advance_to(&mut s, tq).unwrap();
            let e = (st.y()[0] - reference.y()[0]).abs();
            println!("{name} vdp t = {tq}: error {e:e}");
            assert!(e < 1e-3, "{name} t = {tq}: error {e:e}");
        }
        let stats = st.stats();
        println!("{name} vdp: {stats:?}");
        assert!(stats.jacobian_evaluations > 10);
        assert_eq!(stats.rhs_evaluations, s.calls);
    }
}

// ---------------------------------------------------------------------------------------------
// exprb43.

#[test]
fn exprb43_observed_order_is_four_on_a_stiff_forced_system() {
    // stiff order 4: the forcing's third derivative sets the error, whatever hλ
    let (errs, orders) = stiff_forced_orders(|h| {
        Box::new(
            Exprb43::new(4, tol(1e3, 1e3))
                .unwrap()
                .with_initial_step(h)
                .with_max_step(h),
        )
    });
    println!("exprb43 fixed-step errors {errs:?}");
    for p in orders {
        assert!(
            (3.6..4.6).contains(&p),
            "observed order {p}, errors {errs:?}"
        );
    }
}

#[test]
fn exprb43_takes_far_fewer_steps_than_exprb32_on_the_smoothly_forced_stiff_system() {
    // Where exprb32's estimate (against exponential Euler) is set by the forcing's second
    // derivative and its steps are small, exprb43's is set by the third (stops every 10 ms; the
    // forcing's derivatives are O(1), so at atol 1e-10 it still takes about four steps a stop).
    let (a, _, _) = stiff_matrix();
    let (mut s43, mut s32) = (
        StiffLinear {
            a,
            forced: true,
            analytic_jacobian: true,
        },
        StiffLinear {
            a,
            forced: true,
            analytic_jacobian: true,
        },
    );
    let tl = tol(1e-8, 1e-10);
    let mut e43 = Exprb43::new(4, tl).unwrap();
    let mut e32 = Exprb32::new(4, tl).unwrap();
    e43.reset(&mut s43, 0.0, &Y0);
    e32.reset(&mut s32, 0.0, &Y0);
    let mut worst: f64 = 0.0;
    for k in 1..=300 {
        let stop = 0.01 * f64::from(k);
        e43.advance_to(&mut s43, stop).unwrap();
        e32.advance_to(&mut s32, stop).unwrap();
        worst = worst.max(max_abs_diff(e43.y(), stiff_exact(stop, true).as_slice()));
    }
    println!(
        "300 stops: exprb43 {:?}, error {worst:e}; exprb32 {} steps",
        e43.stats(),
        e32.stats().steps
    );
    assert!(worst < 1e-8, "error {worst:e}");
    assert!(
        e32.stats().steps > 10 * e43.stats().steps,
        "exprb43 {:?}, exprb32 {} steps",
        e43.stats(),
        e32.stats().steps
    );
}
