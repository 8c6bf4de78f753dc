//! Closed-loop simulation: Theorem 1/3 (the PTC is the ITC re-timed), the paper's example, disturbed
//! runs, reproducibility, kinks as step boundaries, event location and failures.

use ptc::control::*;
use ptc::mapping::{FractionalPolynomial, TimeScale};
use ptc::plant::{EulerLagrange, TwoLinkPaper, TwoLinkPlanar};
use ptc::sim::disturbance::*;
use ptc::sim::*;

const DEG: f64 = std::f64::consts::PI / 180.0;
const GOAL: [f64; 2] = [90.0 * DEG, 0.0];

use crate::common;
use common::paper_itc;

fn paper_ptc() -> impl Simulated {
    common::paper_ptc(Switching::time(1.0))
}

fn paper_itc_ctrl() -> impl Simulated {
    ItcController::new(TwoLinkPaper::default(), paper_itc()).unwrap()
}

fn err_at(sol: &Solution, t: f64) -> f64 {
    let tr = &sol.trajectory;
    let k =
        tr.t.iter()
            .position(|&x| x == t)
            .unwrap_or_else(|| panic!("t = {t} not on the output grid"));
    let q = tr.q_at(k);
    ((q[0] - GOAL[0]).powi(2) + (q[1] - GOAL[1]).powi(2)).sqrt()
}

fn opts(t_end: f64) -> SimOptions {
    SimOptions {
        t_end,
        extra_outputs: vec![19.0, 20.0],
        ..SimOptions::default()
    }
}

/// Theorem 1 / Theorem 3: before switching, `q_PTC(t) = q_ITC(κ(t))` and
/// `q̇_PTC(t) = κ̇(t) q̇_ITC(κ(t))`.
fn check_retiming<C1: Simulated, C2: Simulated, P: EulerLagrange>(
    plant: &mut P,
    mut itc: C1,
    mut ptc: C2,
    kappa: &dyn TimeScale,
    q0: &[f64],
    t_s: f64,
) -> (f64, f64) {
    let n = plant.dof();
    let nd = NoDisturbance { n };
    let s_end = kappa.kappa(t_s);
    let o_itc = SimOptions {
        t_end: s_end * 1.001,
        keep_steps: true,
        output_dt: s_end / 100.0,
        ..Default::default()
    };
    let itc_sol = simulate(plant, &mut itc, &nd, q0, &vec![0.0; n], &o_itc).unwrap();
    assert_eq!(itc_sol.status, Status::Completed);
    let o_ptc = SimOptions {
        t_end: t_s,
        output_dt: t_s / 400.0,
        ..Default::default()
    };
    let ptc_sol = simulate(plant, &mut ptc, &nd, q0, &vec![0.0; n], &o_ptc).unwrap();
    assert_eq!(ptc_sol.status, Status::Completed);
    let (mut dq, mut dv) = (0.0f64, 0.0f64);
    let mut y = vec![0.0; 2 * n];
    let tr = &ptc_sol.trajectory;
    for k in 0..tr.len() {
        let t = tr.t[k];
        let e = kappa.eval(t);
        itc_sol.state_at(e.k, &mut y).unwrap();
        for i in 0..n {
            dq = dq.max((tr.q_at(k)[i] - y[i]).abs());
            dv = dv.max((tr.qd_at(k)[i] - e.kd * y[n + i]).abs() / e.kd.max(1.0));
        }
    }
    (dq, dv)
}

#[test]
fn theorem1_ptc_is_itc_retimed_paper_example() {
    let kappa = FractionalPolynomial::paper_example();
    let (dq, dv) = check_retiming(
        &mut TwoLinkPaper::default(),
        paper_itc_ctrl(),
        paper_ptc(),
        &kappa,
        &[0.0, 0.0],
        19.0,
    );
    assert!(dq < 1e-6, "max |q_PTC(t) − q_ITC(κ(t))| = {dq:e} rad");
    assert!(dv < 1e-6, "max |q̇_PTC − κ̇ q̇_ITC(κ)|/κ̇ = {dv:e}");
}

#[test]
fn theorem1_ptc_is_itc_retimed_textbook_computed_torque() {
    let tau = 4.0;
    let kappa = FractionalPolynomial::new(tau, &[(tau, 1.0, 1.0)]).unwrap();
    let ct = || ComputedTorque::diagonal(&[-1.0, -1.0], &[-2.0, -2.0], &[1.2, -0.4]).unwrap();
    let itc = ItcController::new(TwoLinkPlanar::paper(), ct()).unwrap();
    let ptc = PrescribedTime::new(
        TwoLinkPlanar::paper(),
        ct(),
        kappa.clone(),
        0.0,
        Switching::time(0.2),
    )
    .unwrap();
    let (dq, dv) = check_retiming(
        &mut TwoLinkPlanar::paper(),
        itc,
        ptc,
        &kappa,
        &[0.1, 0.3],
        3.8,
    );
    assert!(dq < 1e-6, "max |q_PTC(t) − q_ITC(κ(t))| = {dq:e} rad");
    assert!(dv < 1e-6, "velocity mismatch {dv:e}");
}

#[test]
fn paper_example_nominal() {
    let nd = NoDisturbance { n: 2 };
    let mut plant = TwoLinkPaper::default();
    let ptc = simulate(
        &mut plant,
        &mut paper_ptc(),
        &nd,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &opts(50.0),
    )
    .unwrap();
    let itc = simulate(
        &mut plant,
        &mut paper_itc_ctrl(),
        &nd,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &opts(50.0),
    )
    .unwrap();
    assert_eq!(ptc.status, Status::Completed);
    assert_eq!(ptc.t_switch, Some(19.0));
    let (e_ptc, e_itc) = (err_at(&ptc, 19.0), err_at(&itc, 20.0));
    assert!(e_ptc < 1e-8, "PTC error at 19 s: {e_ptc:e}");
    assert!(e_itc > 0.1, "ITC error at 20 s: {e_itc:e}");
    // the PTC stays at the goal after switching
    assert!(err_at(&ptc, 50.0) < 1e-8);
}

#[test]
fn paper_example_disturbed_20_seeds() {
    let mut plant = TwoLinkPaper::default();
    for seed in 0..20u64 {
        let d = integrated_noise(
            NoiseModel::SampledIntegrated,
            2,
            0.1,
            0.01,
            0.0,
            20.5,
            run_seed(7, seed),
        )
        .unwrap();
        let o = opts(20.5);
        let ptc = simulate(
            &mut plant,
            &mut paper_ptc(),
            &d,
            &[0.0, 0.0],
            &[0.0, 0.0],
            &o,
        )
        .unwrap();
        let itc = simulate(
            &mut plant,
            &mut paper_itc_ctrl(),
            &d,
            &[0.0, 0.0],
            &[0.0, 0.0],
            &o,
        )
        .unwrap();
        let (e_ptc, e_itc) = (err_at(&ptc, 20.0), err_at(&itc, 20.0));
        assert!(e_ptc < 1e-4, "seed {seed}: PTC error at τ {e_ptc:e}");
        assert!(e_itc > 1e-2, "seed {seed}: ITC error at τ {e_itc:e}");
    }
}

#[test]
fn wiener_disturbance_also_rejected() {
    let mut plant = TwoLinkPaper::default();
    let d = integrated_noise(NoiseModel::Wiener, 2, 0.1, 0.01, 0.0, 20.5, 3).unwrap();
    let ptc = simulate(
        &mut plant,
        &mut paper_ptc(),
        &d,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &opts(20.5),
    )
    .unwrap();
    assert!(err_at(&ptc, 20.0) < 1e-4);
}

/// While one thread is held in run 0 until every other run has finished, the other thread takes
/// them all: no run waits behind another in a sequential piece of work (which would leave the
/// last runs of a study to one thread while the other idles).
#[test]
fn monte_carlo_lets_an_idle_thread_take_every_run_not_yet_started() {
    let runs = 64;
    let finished = common::Finished::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let out = pool.install(|| {
        monte_carlo(
            runs,
            3,
            |i, _| {
                if i == 0 {
                    finished.wait_for(runs - 1)
                } else {
                    finished.add();
                    true
                }
            },
            || (),
        )
    });
    assert!(
        out[0],
        "run 0 waited in vain: runs were held behind it on its thread"
    );
}

#[test]
fn monte_carlo_identical_with_one_and_two_threads() {
    let run = |_: usize, seed: u64| {
        let d =
            integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 21.0, seed).unwrap();
        let mut plant = TwoLinkPaper::default();
        simulate(
            &mut plant,
            &mut paper_ptc(),
            &d,
            &[0.0, 0.0],
            &[0.0, 0.0],
            &opts(21.0),
        )
        .unwrap()
        .trajectory
    };
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| monte_carlo(4, 11, run, || ()));
    let two = pool(2).install(|| monte_carlo(4, 11, run, || ()));
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(
            a.q.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            b.q.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(
            a.u.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            b.u.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }
    assert_ne!(one[0].q, one[1].q, "different runs must differ");
}

#[test]
fn disturbance_sample_instants_and_switching_are_step_boundaries() {
    let d = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.05, 0.0, 21.0, 5).unwrap();
    let mut plant = TwoLinkPaper::default();
    let o = SimOptions {
        t_end: 21.0,
        keep_steps: true,
        output_dt: 0.5,
        ..Default::default()
    };
    let sol = simulate(
        &mut plant,
        &mut paper_ptc(),
        &d,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &o,
    )
    .unwrap();
    let steps = sol.steps.as_ref().unwrap().times();
    // while the gains grow every sample instant ends a step; after the switch `exprb2` steps
    // across several samples, each step ending on one
    for &tk in d.times().iter().filter(|&&tk| tk <= 19.0) {
        assert!(
            steps.contains(&tk),
            "sample instant {tk} is not a step boundary"
        );
    }
    assert!(
        steps.contains(&19.0),
        "switching instant is not a step boundary"
    );
    let after: Vec<f64> = steps.iter().copied().filter(|&t| t > 19.0).collect();
    // (the first sample's steps start from the initial step size)
    for t in after.iter().filter(|&&t| t > 19.05 + 1e-9) {
        assert!(
            d.times().contains(t),
            "step end {t} is not a sample instant"
        );
    }
    let samples_after = d.times().iter().filter(|&&tk| tk > 19.0).count();
    assert!(
        after.len() * 2 < samples_after,
        "{} steps for {samples_after} samples after the switch",
        after.len()
    );
}

#[test]
fn state_switching_event_is_located() {
    let sigma = 1e-3;
    let mut ptc = PrescribedTime::new(
        TwoLinkPaper::default(),
        paper_itc(),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::state(sigma),
    )
    .unwrap();
    let mut plant = TwoLinkPaper::default();
    let o = SimOptions {
        t_end: 25.0,
        keep_steps: true,
        ..Default::default()
    };
    let sol = simulate(
        &mut plant,
        &mut ptc,
        &NoDisturbance { n: 2 },
        &[0.0, 0.0],
        &[0.0, 0.0],
        &o,
    )
    .unwrap();
    let ts = sol.t_switch.expect("state switch happened");
    assert!(ts > 5.0 && ts < 19.5, "t_s = {ts}");
    let mut y = [0.0; 4];
    sol.state_at(ts, &mut y).unwrap();
    let e =
        ((y[0] - GOAL[0]).powi(2) + (y[1] - GOAL[1]).powi(2) + y[2] * y[2] + y[3] * y[3]).sqrt();
    assert!(
        (e - sigma).abs() < 1e-6 * sigma,
        "‖e(t_s)‖ = {e:e}, σ = {sigma:e}"
    );
}

#[test]
fn fixed_step_rk4_sampled_loop() {
    let mut plant = TwoLinkPaper::default();
    let o = SimOptions {
        t_end: 20.0,
        method: Method::Rk4 { h: 1e-4 },
        extra_outputs: vec![19.0],
        ..Default::default()
    };
    let sol = simulate(
        &mut plant,
        &mut paper_ptc(),
        &NoDisturbance { n: 2 },
        &[0.0, 0.0],
        &[0.0, 0.0],
        &o,
    )
    .unwrap();
    assert_eq!(sol.status, Status::Completed);
    assert!(err_at(&sol, 19.0) < 1e-6, "{:e}", err_at(&sol, 19.0));
    assert_eq!(sol.stats.rejected, 0);
}

/// A controller that destabilises the arm, and one that returns NaN after 1 s.
struct Bad {
    nan_after: Option<f64>,
}

impl Controller for Bad {
    fn dof(&self) -> usize {
        2
    }
    fn torque(&mut self, t: f64, q: &[f64], _qd: &[f64], out: &mut [f64]) {
        match self.nan_after {
            Some(t1) if t > t1 => out.fill(f64::NAN),
            Some(_) => out.fill(0.0),
            None => {
                out[0] = 1e3 * (q[0] + 0.1);
                out[1] = 1e3 * q[1];
            }
        }
    }
}

impl Simulated for Bad {
    fn torque_frozen(&mut self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        self.torque(t, q, qd, out)
    }
}

#[test]
fn blow_up_stops_with_when_and_why_and_keeps_the_trajectory() {
    let mut plant = TwoLinkPlanar::paper();
    let o = SimOptions {
        t_end: 50.0,
        max_state: 1e4,
        ..Default::default()
    };
    let sol = simulate(
        &mut plant,
        &mut Bad { nan_after: None },
        &NoDisturbance { n: 2 },
        &[0.0, 0.0],
        &[0.0, 0.0],
        &o,
    )
    .unwrap();
    match &sol.status {
        Status::Failed(reason) => {
            let t = &reason.t();
            assert!(*t > 0.0 && *t < 50.0);
            let reason = reason.to_string();
            assert!(
                reason.contains("max_state") || reason.contains("non-finite"),
                "{reason}"
            );
            assert!(sol.trajectory.len() > 1 && *sol.trajectory.t.last().unwrap() <= *t);
            assert!(sol.trajectory.q.iter().all(|v| v.is_finite()));
        }
        s => panic!("expected a failure, got {s:?}"),
    }
    let e = sol.clone().into_result().unwrap_err().to_string();
    assert!(e.contains("simulation stopped at t ="), "{e}");

    let sol = simulate(
        &mut plant,
        &mut Bad {
            nan_after: Some(1.0),
        },
        &NoDisturbance { n: 2 },
        &[0.0, 0.0],
        &[0.0, 0.0],
        &o,
    )
    .unwrap();
    match &sol.status {
        Status::Failed(reason) => {
            let t = reason.t();
            assert!((t - 1.0).abs() < 0.1, "t = {t}");
            assert!(reason.to_string().contains("non-finite"), "{reason}");
            assert!(sol.trajectory.t.last().unwrap() >= &0.99);
        }
        s => panic!("expected a failure, got {s:?}"),
    }
}

#[test]
fn bad_options_are_refused() {
    let mut plant = TwoLinkPaper::default();
    let nd = NoDisturbance { n: 2 };
    let e = |o: SimOptions| {
        simulate(
            &mut plant.clone(),
            &mut paper_itc_ctrl(),
            &nd,
            &[0.0, 0.0],
            &[0.0, 0.0],
            &o,
        )
        .unwrap_err()
        .to_string()
    };
    assert!(e(SimOptions {
        t_end: -1.0,
        ..Default::default()
    })
    .contains("t_end"));
    assert!(e(SimOptions {
        output_dt: 0.0,
        ..Default::default()
    })
    .contains("output_dt"));
    assert!(e(SimOptions {
        tol: ptc::sim::integrate::Tolerances {
            rtol: -1.0,
            atol: 1e-10
        },
        ..Default::default()
    })
    .contains("rtol"));
    assert!(e(SimOptions {
        method: Method::Rk4 { h: 0.0 },
        ..Default::default()
    })
    .contains("h"));
    let r = simulate(
        &mut plant,
        &mut paper_itc_ctrl(),
        &nd,
        &[0.0],
        &[0.0, 0.0],
        &SimOptions::default(),
    );
    assert!(r.unwrap_err().to_string().contains("q0"));
    let r = simulate(
        &mut plant,
        &mut paper_itc_ctrl(),
        &nd,
        &[f64::NAN, 0.0],
        &[0.0, 0.0],
        &SimOptions::default(),
    );
    assert!(r.unwrap_err().to_string().contains("q0[0]"));
    let r = simulate(
        &mut plant,
        &mut paper_itc_ctrl(),
        &NoDisturbance { n: 3 },
        &[0.0, 0.0],
        &[0.0, 0.0],
        &SimOptions::default(),
    );
    assert!(r.unwrap_err().to_string().contains("disturbance"));
}

#[test]
fn disturbances() {
    // reproducible, seed-dependent, right scale
    let a = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 100.0, 1).unwrap();
    let b = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 100.0, 1).unwrap();
    let c = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 100.0, 2).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    // increments: sampled construction h·N(0, σ²); Wiener N(0, σ² h)
    let incr_std = |d: &PiecewiseLinear| {
        let v = d.values();
        let inc: Vec<f64> = (1..d.times().len())
            .map(|k| v[2 * k] - v[2 * (k - 1)])
            .collect();
        (inc.iter().map(|x| x * x).sum::<f64>() / inc.len() as f64).sqrt()
    };
    let s = incr_std(&a);
    assert!((s / (0.1 * 0.01) - 1.0).abs() < 0.05, "{s}");
    let w = integrated_noise(NoiseModel::Wiener, 2, 0.1, 0.01, 0.0, 100.0, 1).unwrap();
    let s = incr_std(&w);
    assert!((s / (0.1 * 0.1) - 1.0).abs() < 0.05, "{s}");
    // piecewise linear interpolation and kinks
    let mut out = [0.0; 2];
    a.eval(0.015, &mut out);
    let v = a.values();
    assert!((out[0] - 0.5 * (v[2] + v[4])).abs() < 1e-15);
    assert_eq!(a.next_kink(0.015), Some(0.02));
    // CSV replay
    let csv = "t,d1,d2\n0,0,1\n1,2,3\n# comment\n3,4,5\n";
    let p = PiecewiseLinear::from_csv(csv, 2).unwrap();
    p.eval(2.0, &mut out);
    assert_eq!(out, [3.0, 4.0]);
    p.eval(10.0, &mut out);
    assert_eq!(out, [4.0, 5.0]);
    assert_eq!(p.next_kink(0.5), Some(1.0));
    let e = PiecewiseLinear::from_csv("t,d1,d2\n0,0,1\n1,x,3\n", 2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 3") && e.contains("column 2"), "{e}");
    let e = PiecewiseLinear::from_csv("0,0\n", 2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected 3 columns"), "{e}");
    let e = PiecewiseLinear::from_csv("0,0,0\n0,1,1\n", 2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("increase"), "{e}");
    assert!(
        integrated_noise(NoiseModel::Wiener, 2, -0.1, 0.01, 0.0, 1.0, 1)
            .unwrap_err()
            .to_string()
            .contains("sigma")
    );
    let s = Sinusoid::new(vec![1.0, 2.0], vec![1.0, 2.0], vec![0.0, 0.5]).unwrap();
    s.eval(1.0, &mut out);
    assert!((out[1] - 2.0 * (2.5f64).sin()).abs() < 1e-15);
}

/// A switching time and a disturbance sample instant one rounding error apart (2 − 0.1 = 1.9 and
/// 190 × 0.01 = 1.9000000000000001) are one stop, not a step of 1e-16 s.
#[test]
fn stops_one_rounding_error_apart_are_merged() {
    assert_ne!(2.0 - 0.1, 190.0 * 0.01);
    let kappa = FractionalPolynomial::new(2.0, &[(2.0, 1.0, 1.0)]).unwrap();
    let ct = ComputedTorque::diagonal(&[-4.0, -4.0], &[-4.0, -4.0], &[1.0, 0.0]).unwrap();
    let mut ptc =
        PrescribedTime::new(TwoLinkPlanar::paper(), ct, kappa, 0.0, Switching::time(0.1)).unwrap();
    let d = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 3.0, 1).unwrap();
    for method in [Method::Auto, Method::Dopri5, Method::Rodas4] {
        let o = SimOptions {
            t_end: 3.0,
            method,
            ..Default::default()
        };
        let sol = simulate(
            &mut TwoLinkPlanar::paper(),
            &mut ptc,
            &d,
            &[0.0, 0.0],
            &[0.0, 0.0],
            &o,
        )
        .unwrap();
        assert_eq!(sol.status, Status::Completed, "{method:?}");
        assert_eq!(*sol.trajectory.t.last().unwrap(), 3.0);
    }
}

/// Largest `|q − q_ref|` and `|q̇ − q̇_ref|` over the output instants in `[t_from, t_end]`.
fn max_diff_after(a: &Solution, b: &Solution, t_from: f64) -> (f64, f64) {
    let (ta, tb) = (&a.trajectory, &b.trajectory);
    assert_eq!(ta.t, tb.t, "different output grids");
    let (mut dq, mut dv) = (0.0f64, 0.0f64);
    for k in 0..ta.len() {
        if ta.t[k] < t_from {
            continue;
        }
        for i in 0..ta.n {
            dq = dq.max((ta.q_at(k)[i] - tb.q_at(k)[i]).abs());
            dv = dv.max((ta.qd_at(k)[i] - tb.qd_at(k)[i]).abs());
        }
    }
    (dq, dv)
}

fn paper_run(d: &dyn Disturbance, method: Method, rtol: f64, atol: f64) -> Solution {
    paper_run_with(d, method, rtol, atol, false)
}

fn paper_run_with(
    d: &dyn Disturbance,
    method: Method,
    rtol: f64,
    atol: f64,
    keep_steps: bool,
) -> Solution {
    let mut plant = TwoLinkPaper::default();
    let o = SimOptions {
        method,
        tol: ptc::sim::integrate::Tolerances { rtol, atol },
        keep_steps,
        ..opts(50.0)
    };
    let sol = simulate(
        &mut plant,
        &mut paper_ptc(),
        d,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &o,
    )
    .unwrap();
    assert_eq!(sol.status, Status::Completed);
    sol
}

#[test]
fn auto_is_accurate_and_takes_one_step_per_disturbance_sample_as_the_gains_grow_and_after() {
    // The paper's disturbance: kinks every 10 ms excite the fast mode, about −5.4·κ̇(t) 1/s, as
    // the gains grow, and restart the stiff transient after switching.
    let d = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 50.0, 3).unwrap();
    let auto = paper_run_with(&d, Method::Auto, 1e-8, 1e-10, true);
    let dopri = paper_run(&d, Method::Dopri5, 1e-8, 1e-10);
    let reference = paper_run(&d, Method::Dopri5, 1e-13, 1e-15);
    let (dq, dv) = max_diff_after(&auto, &reference, 19.0);
    let (dq_dp, dv_dp) = max_diff_after(&dopri, &reference, 19.0);
    let (dq10, dv10) = max_diff_after(&auto, &reference, 10.0);
    let (dq10_dp, dv10_dp) = max_diff_after(&dopri, &reference, 10.0);
    println!(
        "from 10 s: auto |Δq| {dq10:e} |Δq̇| {dv10:e}, dopri5 |Δq| {dq10_dp:e} |Δq̇| {dv10_dp:e}; \
         after switching: auto |Δq| {dq:e} |Δq̇| {dv:e} ({:?}, {:?}); dopri5 |Δq| {dq_dp:e} \
         |Δq̇| {dv_dp:e} ({} steps)",
        auto.stats, auto.integrators, dopri.stats.steps
    );
    assert!(dq < 1e-9 && dv < 1e-8, "auto: |Δq| {dq:e}, |Δq̇| {dv:e}");
    // as the gains grow, in the ITC's time: as accurate as Dormand–Prince in t
    assert!(
        dq10 < 1e-9 && dv10 < 1e-8,
        "auto: |Δq| {dq10:e}, |Δq̇| {dv10:e}"
    );
    assert!(
        auto.stats.matrix_functions > 0,
        "no exponential method was used"
    );
    assert_eq!(auto.integrators.first(), Some(&(0.0, Integrator::Dopri5)));
    assert_eq!(auto.integrators.last(), Some(&(19.0, Integrator::Exprb2)));
    let (t_exp, _) = *auto
        .integrators
        .iter()
        .rev()
        .find(|&&(_, m)| m == Integrator::Exprb43)
        .expect("exprb43 in the ITC's time before switching");
    assert!(t_exp < 16.0, "exprb43 from {t_exp} s");
    // from then on one step per 10 ms sample, where Dormand–Prince takes 4–9
    let times = auto.steps.as_ref().expect("steps kept").times();
    let steps = times.iter().filter(|&&t| t > t_exp && t <= 19.0).count() as f64;
    let samples = ((19.0 - t_exp) / 0.01).round();
    assert!(
        steps <= 1.05 * samples,
        "{steps} steps for {samples} samples from {t_exp} s"
    );
    // after switching `exprb2` steps across several samples: far fewer steps than the 3 100
    // samples, with the outputs on the 10 ms grid read off its pieces (accurate as above)
    let after = times.iter().filter(|&&t| t > 19.0).count();
    assert!(after * 10 < 3100, "{after} steps after switching");
    assert_eq!(dopri.integrators, vec![(0.0, Integrator::Dopri5)]);
    // 1900 samples before switching, 3100 after: Dormand–Prince alone needs ~36 000 steps.
    assert!(
        auto.stats.steps * 5 < dopri.stats.steps,
        "auto {} steps vs dopri5 {}",
        auto.stats.steps,
        dopri.stats.steps
    );
}

#[test]
fn auto_hands_a_smooth_fast_disturbance_over_to_another_method() {
    // A sinusoid makes exprb32's embedded estimate pessimistic (Prothero–Robinson type forcing);
    // Auto must then not cost much more than Rodas4 throughout, and stay accurate.
    let d = Sinusoid::new(
        vec![1.0, 0.5],
        vec![std::f64::consts::TAU, 3.0],
        vec![0.0, 1.0],
    )
    .unwrap();
    let auto = paper_run(&d, Method::Auto, 1e-8, 1e-10);
    let rodas = paper_run(&d, Method::Rodas4, 1e-8, 1e-10);
    let exprb = paper_run(&d, Method::Exprb32, 1e-8, 1e-10);
    let reference = paper_run(&d, Method::Dopri5, 1e-12, 1e-14);
    let (dq, dv) = max_diff_after(&auto, &reference, 19.0);
    println!(
        "sinusoid: auto {:?}, |Δq| {dq:e} |Δq̇| {dv:e}; rodas4 {} rhs; exprb32 {} rhs",
        auto.stats, rodas.stats.rhs_evaluations, exprb.stats.rhs_evaluations
    );
    assert!(dq < 1e-9 && dv < 1e-8, "auto: |Δq| {dq:e}, |Δq̇| {dv:e}");
    assert!(
        auto.stats.rhs_evaluations < 2 * rodas.stats.rhs_evaluations,
        "auto {} rhs vs rodas4 {}",
        auto.stats.rhs_evaluations,
        rodas.stats.rhs_evaluations
    );
    assert!(auto.stats.rhs_evaluations * 4 < exprb.stats.rhs_evaluations);
    assert!(
        auto.integrators
            .iter()
            .any(|&(_, m)| m == Integrator::Rodas4),
        "{:?}",
        auto.integrators
    );
}

#[test]
fn disturbance_rates_are_right_derivatives() {
    let mut r = [0.0; 2];
    let mut lo = [0.0; 2];
    let mut hi = [0.0; 2];
    // piecewise linear: inside a piece, at a kink (the slope of the piece starting there), just
    // before a kink within round-off (counts as passed), and outside the table
    let p = PiecewiseLinear::from_csv("t,d1,d2\n0,0,1\n1,2,3\n3,4,-5\n", 2).unwrap();
    assert!(p.rate(0.5, &mut r));
    assert_eq!(r, [2.0, 2.0]);
    assert!(p.rate(1.0, &mut r));
    assert_eq!(r, [1.0, -4.0]);
    assert!(p.rate(1.0 - 1e-15, &mut r));
    assert_eq!(r, [1.0, -4.0]);
    assert!(p.rate(5.0, &mut r));
    assert_eq!(r, [0.0, 0.0]);
    assert!(p.rate(-1.0, &mut r));
    assert_eq!(r, [0.0, 0.0]);
    // sinusoid against a central difference
    let s = Sinusoid::new(vec![1.0, 2.0], vec![3.0, 0.5], vec![0.2, -1.0]).unwrap();
    let (t, h) = (0.7, 1e-6);
    assert!(s.rate(t, &mut r));
    s.eval(t - h, &mut lo);
    s.eval(t + h, &mut hi);
    for i in 0..2 {
        assert!((r[i] - (hi[i] - lo[i]) / (2.0 * h)).abs() < 1e-8);
    }
    let c = Constant::new(vec![1.0, 2.0]).unwrap();
    assert!(c.rate(3.0, &mut r));
    assert_eq!(r, [0.0, 0.0]);
    assert!(NoDisturbance { n: 2 }.rate(3.0, &mut r));
}

#[test]
fn closed_loop_time_derivative_is_exact_once_the_gains_are_frozen() {
    use ptc::sim::integrate::OdeSystem;
    let d = integrated_noise(NoiseModel::SampledIntegrated, 2, 0.1, 0.01, 0.0, 50.0, 4).unwrap();
    let mut plant = TwoLinkPaper::default();
    let mut c = paper_ptc();
    let mut sys = ClosedLoop::new(&mut plant, &mut c, &d).unwrap();
    let y = [GOAL[0] + 1e-4, -2e-4, 3e-3, -1e-3];
    let mut v = [0.0; 4];
    // before switching the gains move with t: no exact derivative
    assert!(!sys.time_derivative(10.0, &y, &mut v));
    // after switching (t ≥ 19 s) ∂F/∂t = [0; M⁻¹ḋ]: compare with a central difference inside a
    // disturbance sample
    let t = 30.005;
    assert!(sys.time_derivative(t, &y, &mut v));
    let h = 1e-4;
    let (mut f0, mut f1) = ([0.0; 4], [0.0; 4]);
    sys.rhs(t - h, &y, &mut f0);
    sys.rhs(t + h, &y, &mut f1);
    for i in 0..4 {
        let fd = (f1[i] - f0[i]) / (2.0 * h);
        assert!(
            (v[i] - fd).abs() < 1e-6 * fd.abs().max(1e-3),
            "component {i}: {} vs {fd}",
            v[i]
        );
    }
    assert_eq!(v[0], 0.0);
    assert!(v[2] != 0.0);
}

/// The controller's own instants (`t0 + τ − ε`, `t0 + τ`) are on the output grid without
/// `extra_outputs`; listing them there too gives the same run.
#[test]
fn controller_instants_are_on_the_output_grid_without_extra_outputs() {
    let o = SimOptions {
        t_end: 25.0,
        output_dt: 0.3,
        ..Default::default()
    };
    let run = |c: &mut dyn Simulated, o: &SimOptions| {
        let sol = simulate(
            &mut TwoLinkPaper::default(),
            c,
            &NoDisturbance { n: 2 },
            &[0.0, 0.0],
            &[0.0, 0.0],
            o,
        )
        .unwrap();
        assert_eq!(sol.status, Status::Completed);
        sol
    };
    let on_grid = |sol: &Solution, t: f64| sol.trajectory.t.contains(&t);
    let plain = run(&mut paper_ptc(), &o);
    assert!(on_grid(&plain, 19.0) && on_grid(&plain, 20.0));
    assert!(err_at(&plain, 19.0) < 1e-9, "{:e}", err_at(&plain, 19.0));
    let listed = run(
        &mut paper_ptc(),
        &SimOptions {
            extra_outputs: vec![20.0, 19.0, 19.0],
            ..o.clone()
        },
    );
    assert_eq!(plain, listed);
    // state switching only: t0 + τ, also once switched (earlier); the ITC has none
    let mut state = PrescribedTime::new(
        TwoLinkPaper::default(),
        paper_itc(),
        FractionalPolynomial::paper_example(),
        0.0,
        Switching::state(1e-3),
    )
    .unwrap();
    let s = run(&mut state, &o);
    assert!(s.t_switch.unwrap() < 19.0);
    assert!(on_grid(&s, 20.0) && !on_grid(&s, 19.0));
    let itc = run(&mut paper_itc_ctrl(), &o);
    assert!(!on_grid(&itc, 19.0) && !on_grid(&itc, 20.0));
    assert_eq!(itc.trajectory.len() + 2, plain.trajectory.len());
}

#[test]
fn time_scaled_stepper_is_the_itc_in_its_own_time_and_fails_cleanly_without_a_time_scale() {
    use ptc::sim::integrate::{OdeSystem, StepError, Stepper, TimeScaled, Tolerances};
    // Theorem 1 through the stepper itself: on the nominal plant, integrating the PTC's closed
    // loop in the ITC's time is integrating the ITC, so its state at t is the ITC's at κ(t)
    let kappa = FractionalPolynomial::paper_example();
    let nd = NoDisturbance { n: 2 };
    let stops = [0.5, 2.0, 5.0, 10.0, 15.0, 18.0, 18.99];
    let mut plant = TwoLinkPaper::default();
    let mut ptc = paper_ptc();
    let mut sys = ClosedLoop::new(&mut plant, &mut ptc, &nd).unwrap();
    let tol = Tolerances {
        rtol: 1e-11,
        atol: 1e-13,
    };
    let mut st = TimeScaled::new(4, tol).unwrap();
    st.reset(&mut sys, 0.0, &[0.0; 4]);
    let o_itc = SimOptions {
        t_end: kappa.kappa(19.0),
        method: Method::Dopri5,
        tol,
        keep_steps: true,
        ..Default::default()
    };
    let itc = simulate(
        &mut TwoLinkPaper::default(),
        &mut paper_itc_ctrl(),
        &nd,
        &[0.0; 2],
        &[0.0; 2],
        &o_itc,
    )
    .unwrap();
    let mut y_itc = [0.0; 4];
    let mut mid = [0.0; 4];
    for &t in &stops {
        st.advance_to(&mut sys, t).unwrap();
        assert_eq!(st.t(), t);
        let e = kappa.eval(t);
        itc.state_at(e.k, &mut y_itc).unwrap();
        let y = st.y();
        for i in 0..2 {
            assert!(
                (y[i] - y_itc[i]).abs() < 1e-8,
                "t = {t}: q{i} {} vs ITC at κ(t) {}",
                y[i],
                y_itc[i]
            );
            assert!(
                (y[2 + i] - e.kd * y_itc[2 + i]).abs() < 1e-8 * e.kd,
                "t = {t}: q̇{i} {} vs κ̇·q̇_ITC {}",
                y[2 + i],
                e.kd * y_itc[2 + i]
            );
        }
        // dense output inside the last step, against the ITC re-timed
        let tm = 0.5 * (st.t_prev() + st.t());
        st.interpolate(tm, &mut mid);
        let em = kappa.eval(tm);
        itc.state_at(em.k, &mut y_itc).unwrap();
        assert!(
            (mid[0] - y_itc[0]).abs() < 1e-7,
            "t = {tm}: {mid:?} vs {y_itc:?}"
        );
    }
    println!("TimeScaled to 18.99 s: {:?}", st.stats());
    // a closed loop whose law has no time scale (an ITC): the step fails, no panic
    let mut plant = TwoLinkPaper::default();
    let mut itc_c = paper_itc_ctrl();
    let mut sys = ClosedLoop::new(&mut plant, &mut itc_c, &nd).unwrap();
    assert!(sys.time_scale().is_none());
    let mut st = TimeScaled::new(4, Tolerances::default()).unwrap();
    st.reset(&mut sys, 0.0, &[0.0; 4]);
    assert!(matches!(
        st.step(&mut sys, 1.0),
        Err(StepError::NonFinite { .. })
    ));
    assert!(TimeScaled::new(3, Tolerances::default()).is_err());
}
