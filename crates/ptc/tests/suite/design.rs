//! Design tools: eq. A-2 and Lemma A-1, linearisation, eq. A-7, Assumption 1, Theorem 3's output
//! assessment against direct PTC simulations, the torque bound, and Algorithm 1.

use nalgebra::DMatrix;
use ptc::control::*;
use ptc::design::*;
use ptc::mapping::{check_k1, FractionalPolynomial, Logarithmic, MappingSpec, TimeScale};
use ptc::plant::{EulerLagrange, TwoLinkPaper, TwoLinkPlanar};
use ptc::sim::disturbance::NoDisturbance;
use ptc::sim::integrate::Tolerances;
use ptc::sim::{simulate, Method, SimOptions, Solution};
use ptc::Error;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DEG: f64 = std::f64::consts::PI / 180.0;
const GOAL: [f64; 2] = [90.0 * DEG, 0.0];

fn textbook() -> TwoLinkPlanar {
    TwoLinkPlanar::paper()
}

fn ct() -> ComputedTorque {
    ComputedTorque::diagonal(&[-4.0, -4.0], &[-4.0, -4.0], &GOAL).unwrap()
}

fn paper_itc() -> PdGravity {
    PdGravity::diagonal(&[-0.1, -0.1], &[-1.0, -1.0], &GOAL, true).unwrap()
}

fn tight() -> Tolerances {
    Tolerances {
        rtol: 1e-11,
        atol: 1e-13,
    }
}

/// Simulates a PTC on the nominal model with outputs every `dt` (and at `extra`).
fn sim_ptc<P: EulerLagrange + Clone, C: Simulated>(
    model: &P,
    ctrl: &mut C,
    t_end: f64,
    dt: f64,
    extra: Vec<f64>,
) -> Solution {
    let mut plant = model.clone();
    let opts = SimOptions {
        t0: 0.0,
        t_end,
        method: Method::Auto,
        tol: tight(),
        output_dt: dt,
        extra_outputs: extra,
        ..SimOptions::default()
    };
    simulate(
        &mut plant,
        ctrl,
        &NoDisturbance { n: model.dof() },
        &[0.0, 0.0],
        &[0.0, 0.0],
        &opts,
    )
    .unwrap()
    .into_result()
    .unwrap()
}

fn random_hurwitz(rng: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    let a = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-2.0..2.0));
    let ab = spectral_abscissa(&eigenvalues(&a));
    let shift = ab + rng.gen_range(0.05..1.5);
    a - DMatrix::identity(n, n) * shift
}

#[test]
fn lyapunov_solves_eq_a2_for_random_hurwitz_matrices() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for trial in 0..60 {
        let n = 1 + trial % 7;
        let q = random_hurwitz(&mut rng, n);
        let x = solve_lyapunov(&q).unwrap();
        let res = &x * &q + q.transpose() * &x + DMatrix::identity(n, n);
        let scale = norm2(&x) * norm2(&q);
        assert!(
            norm2(&res) <= 1e-9 * scale.max(1.0),
            "residual {}",
            norm2(&res)
        );
        assert!((&x - x.transpose()).abs().max() <= 1e-12 * x.abs().max());
        assert!(x.clone().symmetric_eigenvalues().min() > 0.0);
    }
}

#[test]
fn lyapunov_scalar_and_corollary2_closed_forms() {
    let x = solve_lyapunov(&DMatrix::from_element(1, 1, -2.0)).unwrap();
    assert!((x[(0, 0)] - 0.25).abs() < 1e-15);
    // Q = [[0, 1], [−4, −4]]: X = [[9/8, 1/8], [1/8, 5/32]]
    let q = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -4.0]);
    let x = solve_lyapunov(&q).unwrap();
    let want = DMatrix::from_row_slice(2, 2, &[1.125, 0.125, 0.125, 0.15625]);
    assert!((x - want).abs().max() < 1e-13);
}

/// Lemma A-1 holds on a grid for random Hurwitz matrices (2-norms, `exp` from nalgebra).
#[test]
fn godunov_bound_holds_on_a_grid() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for trial in 0..40 {
        let n = 1 + trial % 6;
        let q = random_hurwitz(&mut rng, n);
        let g = Godunov::new(&q).unwrap();
        let t_max = 20.0 * g.x_norm;
        for k in 0..=200 {
            let t = t_max * k as f64 / 200.0;
            let e = norm2(&(&q * t).exp());
            assert!(
                e <= g.bound(t) * (1.0 + 1e-9) + 1e-14,
                "trial {trial}: ‖exp(Qt)‖ = {e} > bound {} at t = {t}",
                g.bound(t)
            );
        }
        assert!(g.bound(0.0) >= 1.0);
    }
}

#[test]
fn lyapunov_rejects_non_hurwitz() {
    let q = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 4.0, -1.0]);
    match solve_lyapunov(&q) {
        Err(Error::NotHurwitz { max_real_part, .. }) => assert!(max_real_part > 1.0),
        other => panic!("expected NotHurwitz, got {other:?}"),
    }
    // a pure oscillator is not Hurwitz either
    let q = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    assert!(matches!(solve_lyapunov(&q), Err(Error::NotHurwitz { .. })));
    assert!(matches!(
        solve_lyapunov(&DMatrix::zeros(2, 3)),
        Err(Error::DimensionMismatch { .. })
    ));
    let mut q = DMatrix::from_element(1, 1, -1.0);
    q[(0, 0)] = f64::NAN;
    assert!(solve_lyapunov(&q).is_err());
}

#[test]
fn numerical_linearisation_matches_corollary2() {
    let mut model = textbook();
    let mut itc = ct();
    let lin = linearize_itc(&mut model, &mut itc, &GOAL).unwrap();
    let exact = Linearization::corollary2(&ct());
    assert!((&lin.q - &exact.q).abs().max() < 1e-6, "{}", lin.q);
    assert!(lin.equilibrium_residual < 1e-12);
    assert!(lin.is_hurwitz() && exact.is_hurwitz());
    assert!((exact.max_real_part() + 2.0).abs() < 1e-6);
}

#[test]
fn linearisation_of_pd_gravity_and_of_pd_without_gravity() {
    let mut model = TwoLinkPaper::default();
    let lin = linearize_itc(&mut model, &mut paper_itc(), &GOAL).unwrap();
    assert!(lin.is_hurwitz());
    assert!(lin.max_real_part() < -0.05 && lin.max_real_part() > -0.2);
    // without gravity compensation the goal [0, 0] (arm horizontal) is no equilibrium
    let mut pd = PdGravity::diagonal(&[-1.0, -1.0], &[-1.0, -1.0], &[0.0, 0.0], false).unwrap();
    let lin = linearize_itc(&mut model, &mut pd, &[0.0, 0.0]).unwrap();
    assert!(lin.equilibrium_residual > 1.0);
}

#[test]
fn exponential_design_k1_and_fixed_alpha() {
    let q = Linearization::corollary2(&ct()).q;
    let d = ExponentialDesign::from_matrix(&q, 5.0, AlphaRule::K1).unwrap();
    assert!(d.class_k1);
    assert!((d.alpha - d.x_norm() / 5.0).abs() < 1e-15);
    assert!((d.x_norm() - 1.140_869_6).abs() < 1e-6, "{}", d.x_norm());
    check_k1(&d.mapping).unwrap();
    // the K1 member of eq. A-7 is μ(s) = τ(1 − e^{−s/τ})
    for s in [0.0, 0.3, 2.0, 17.0] {
        let want = 5.0 * (1.0 - (-s / 5.0f64).exp());
        assert!((d.mapping.mu(s) - want).abs() < 1e-12);
    }
    // τ ≤ 2‖X‖: no K1 member
    match ExponentialDesign::from_matrix(&q, 2.0, AlphaRule::K1) {
        Err(Error::InvalidParameter { field, allowed, .. }) => {
            assert_eq!(field, "tau");
            assert!(allowed.contains("2.28"), "{allowed}");
        }
        other => panic!("{other:?}"),
    }
    // a fixed α gives class K only; normalised it is K1
    let d = ExponentialDesign::from_matrix(&q, 2.0, AlphaRule::Fixed(0.25)).unwrap();
    assert!(!d.class_k1);
    assert!(check_k1(&d.mapping).is_err());
    check_k1(d.time_scale().unwrap().as_ref()).unwrap();
    assert!(ExponentialDesign::from_matrix(&q, 2.0, AlphaRule::Fixed(0.5)).is_err());
    // from the ITC directly (numerical linearisation)
    let (d2, lin) =
        ExponentialDesign::from_itc(&mut textbook(), &mut ct(), &GOAL, 5.0, AlphaRule::K1).unwrap();
    assert!((d2.x_norm() - 1.140_869_6).abs() < 1e-5);
    assert!(matches!(
        lin.method,
        LinearizationMethod::FiniteDifference { .. }
    ));
}

#[test]
fn assumption1_holds_for_the_designed_map_and_fails_for_a_fast_one() {
    let model = textbook();
    let resp = simulate_itc(
        &model,
        &mut ct(),
        &[0.0; 2],
        &[0.0; 2],
        20.0,
        0.005,
        &[],
        tight(),
    )
    .unwrap();
    let k = Logarithmic::new(5.0, &[5.0]).unwrap();
    let c = check_assumption1(&resp, &k);
    assert!(c.holds, "{c}");
    let tt = c.t_tilde.unwrap();
    assert!(tt > 0.1 && tt < 10.0, "{tt}");
    assert!(c.last_violation.is_some());
    // at t̃ and after, the conditions hold
    let after = resp.t.iter().position(|&t| t >= tt).unwrap();
    for k2 in after..resp.len() {
        let md = k.mu_eval(resp.t[k2]).md;
        if md * md < MU_DOT_SQ_FLOOR {
            break;
        }
        assert!(resp.qd_norm(k2) <= md);
        assert!(resp.qdd_norm(k2).min(resp.f_norm(k2)) <= md * md);
    }
    // the slow PD+g ITC of the paper against μ̇ = e^{−s/0.5}: fails at the end of the horizon
    let slow = simulate_itc(
        &TwoLinkPaper::default(),
        &mut paper_itc(),
        &[0.0; 2],
        &[0.0; 2],
        10.0,
        0.01,
        &[],
        tight(),
    )
    .unwrap();
    let fast = Logarithmic::new(0.5, &[0.5]).unwrap();
    let c = check_assumption1(&slow, &fast);
    assert!(!c.holds);
    assert!(c.t_tilde.is_none());
    let w = c.worst_in_tail.unwrap();
    assert!(w.worst_ratio() > 1.0);
    let msg = c.to_string();
    assert!(msg.contains("fails") && msg.contains("ratio"), "{msg}");
}

fn max_state_diff(a: &Assessment, sol: &Solution) -> (f64, usize) {
    let tr = &sol.trajectory;
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for k in 0..a.len() {
        let s = a.s[k];
        let j =
            tr.t.iter()
                .position(|&t| (t - s).abs() < 1e-12)
                .expect("same grid");
        for i in 0..a.n {
            worst = worst.max((a.q_at(k)[i] - tr.q_at(j)[i]).abs());
            worst = worst.max((a.qd_at(k)[i] - tr.qd_at(j)[i]).abs());
        }
        count += 1;
    }
    (worst, count)
}

/// Theorem 3: the PTC predicted from one ITC run equals a direct PTC simulation before switching,
/// and the predicted peak torque matches the simulated one (the bound is above it).
#[test]
fn assessment_matches_direct_ptc_simulation_computed_torque() {
    let model = textbook();
    let tau = 5.0;
    let eps = 0.0125;
    let d = ExponentialDesign::from_matrix(&Linearization::corollary2(&ct()).q, tau, AlphaRule::K1)
        .unwrap();
    let sw = Switching::time(eps);
    let dt = 0.005;
    let mut ptc = PrescribedTime::new(model.clone(), ct(), d.mapping, 0.0, sw).unwrap();
    let sol = sim_ptc(&model, &mut ptc, 6.0, dt, vec![tau - eps]);
    let grid: Vec<f64> = sol.trajectory.t.clone();
    let a = assess(
        &model,
        &mut ct(),
        &d.mapping,
        0.0,
        sw,
        &[0.0; 2],
        &[0.0; 2],
        &grid,
        tight(),
    )
    .unwrap();
    assert_eq!(a.switch_kind, Some(SwitchKind::Time));
    assert!((a.t_switch.unwrap() - (tau - eps)).abs() < 1e-12);
    assert!((a.s.last().unwrap() - (tau - eps)).abs() < 1e-12);
    let (err, count) = max_state_diff(&a, &sol);
    assert!(count > 900);
    assert!(err < 1e-6, "assessment vs simulation: {err:e}");
    // torque: predicted peak over [0, t_s] vs the simulated one on the same grid
    let n = 2;
    let ks: Vec<usize> = (0..sol.trajectory.len())
        .filter(|&k| sol.trajectory.t[k] <= tau - eps + 1e-12)
        .collect();
    let sim_peak = ks
        .iter()
        .flat_map(|&k| sol.trajectory.u_at(k).iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    assert!(
        (a.peak.value - sim_peak).abs() <= 1e-6 * sim_peak,
        "predicted {} vs simulated {sim_peak}",
        a.peak.value
    );
    assert!(a.bound_peak >= sim_peak);
    for k in 0..a.len() {
        let u = a.u_at(k);
        let norm = (u[0] * u[0] + u[1] * u[1]).sqrt();
        assert!(a.u_bound[k] >= norm * (1.0 - 1e-12));
        assert!(a.l_tilde_bound[k] >= a.l_tilde_norm[k] * (1.0 - 1e-12) - 1e-12);
    }
    let _ = n;
}

/// The same for the paper's nonlinear example (eq. 36 without joint limits, eq. 29 map, ε = 1 s).
#[test]
fn assessment_matches_direct_ptc_simulation_paper_example() {
    let model = TwoLinkPaper::default();
    let k = FractionalPolynomial::paper_example();
    let sw = Switching::time(1.0);
    let mut ptc = PrescribedTime::new(model.clone(), paper_itc(), k.clone(), 0.0, sw).unwrap();
    let sol = sim_ptc(&model, &mut ptc, 20.0, 0.02, vec![19.0]);
    let a = assess(
        &model,
        &mut paper_itc(),
        &k,
        0.0,
        sw,
        &[0.0; 2],
        &[0.0; 2],
        &sol.trajectory.t,
        tight(),
    )
    .unwrap();
    let (err, count) = max_state_diff(&a, &sol);
    assert!(count > 900);
    assert!(err < 1e-6, "{err:e}");
    let sim_peak = (0..sol.trajectory.len())
        .filter(|&j| sol.trajectory.t[j] <= 19.0 + 1e-12)
        .flat_map(|j| sol.trajectory.u_at(j).iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    assert!((a.peak.value - sim_peak).abs() <= 1e-6 * sim_peak);
    assert!(a.bound_peak >= sim_peak);
}

/// State switching is predicted: the first `s` where `‖[q − q_d; q̇]‖ < σ`.
#[test]
fn assessment_predicts_state_switching() {
    let model = textbook();
    let k = Logarithmic::new(5.0, &[5.0]).unwrap();
    let sw = Switching::both(0.0125, 1e-3);
    let mut ptc = PrescribedTime::new(model.clone(), ct(), k, 0.0, sw).unwrap();
    let sol = sim_ptc(&model, &mut ptc, 6.0, 0.001, vec![]);
    let a = assess(
        &model,
        &mut ct(),
        &k,
        0.0,
        sw,
        &[0.0; 2],
        &[0.0; 2],
        &sol.trajectory.t,
        tight(),
    )
    .unwrap();
    assert_eq!(a.switch_kind, Some(SwitchKind::State));
    let ts_sim = sol.t_switch.unwrap();
    assert!(
        (a.t_switch.unwrap() - ts_sim).abs() < 1e-3,
        "{:?} vs {ts_sim}",
        a.t_switch
    );
    assert!(a.s.iter().all(|&s| s <= ts_sim + 1e-9));
    let (err, _) = max_state_diff(&a, &sol);
    assert!(err < 1e-6);
}

/// Theorem 3's output maps: `V(q̇, q, s) = W(q̇/κ̇(s), q, κ(s))` and back; a Lyapunov function of
/// the ITC evaluated on the PTC state equals its value on the ITC run at `κ(s)`.
#[test]
fn output_maps_both_ways() {
    let k = Logarithmic::new(5.0, &[5.0]).unwrap();
    // W = ½|q̇|² + 2|q − q_d|² + t (an arbitrary time-dependent output)
    let w = |qd: &[f64], q: &[f64], t: f64| {
        0.5 * (qd[0] * qd[0] + qd[1] * qd[1]) + 2.0 * ((q[0] - GOAL[0]).powi(2) + q[1] * q[1]) + t
    };
    let mut v = ptc_output(&k, w);
    let (qd, q, s) = ([0.7, -0.2], [0.4, 0.1], 3.1);
    let e = k.eval(s);
    let direct = w(&[qd[0] / e.kd, qd[1] / e.kd], &q, e.k);
    assert!((v(&qd, &q, s) - direct).abs() < 1e-14);
    // round trip: W(q̇, q, t) = V(q̇/μ̇(t), q, μ(t))
    let mut w_back = itc_output(&k, ptc_output(&k, w));
    let t = 2.4;
    assert!((w_back(&qd, &q, t) - w(&qd, &q, t)).abs() < 1e-12);

    // on a direct PTC simulation
    let model = textbook();
    let sw = Switching::time(0.05);
    let mut ptc = PrescribedTime::new(model.clone(), ct(), k, 0.0, sw).unwrap();
    let sol = sim_ptc(&model, &mut ptc, 5.0, 0.01, vec![]);
    let a = assess(
        &model,
        &mut ct(),
        &k,
        0.0,
        sw,
        &[0.0; 2],
        &[0.0; 2],
        &sol.trajectory.t,
        tight(),
    )
    .unwrap();
    let lyap_itc = a.map_output(|qd, q, _t| w(qd, q, 0.0));
    let mut v = ptc_output(&k, |qd: &[f64], q: &[f64], _t: f64| w(qd, q, 0.0));
    for kk in (0..a.len()).step_by(37) {
        let j = sol.trajectory.t.iter().position(|&t| t == a.s[kk]).unwrap();
        let vs = v(sol.trajectory.qd_at(j), sol.trajectory.q_at(j), a.s[kk]);
        assert!(
            (vs - lyap_itc[kk]).abs() < 1e-7 * lyap_itc[kk].max(1e-3),
            "{vs} vs {}",
            lyap_itc[kk]
        );
    }
    // and it decreases (a Lyapunov function of the PTC, Corollary after Theorem 3)
    assert!(lyap_itc.last().unwrap() < &(lyap_itc[0] * 1e-6));
}

#[test]
fn torque_formula_pieces() {
    // l = κ̇² f + κ̈ M q̇ + (1 − κ̇²) g
    let mut out = [0.0; 2];
    ptc_torque_in_itc_time(&[1.0, 2.0], &[0.5, 0.0], &[0.1, 0.2], 3.0, 4.0, &mut out);
    assert_eq!(out, [9.0 + 0.4 - 4.0, 18.0 + 0.8]);
    assert_eq!(normalized_torque_bound(2.0, 3.0, 0.5, 3.0, 4.0), 18.0 + 6.0);
    // κ̇ = 1/μ̇, κ̈ = −μ̈/μ̇³ (Lemma 1.1)
    let k = FractionalPolynomial::paper_example();
    let t = 7.3;
    let e = k.eval(t);
    let (kd, kdd) = kappa_derivatives_from_mu(k.mu_eval(e.k));
    assert!((kd - e.kd).abs() < 1e-10 * e.kd && (kdd - e.kdd).abs() < 1e-9 * e.kdd);
    let p = peak_torque(&[0.0, 1.0], None, &[1.0, -3.0, 2.0, 0.5], 2).unwrap();
    assert_eq!((p.value, p.joint, p.at), (3.0, 1, 0.0));
    assert_eq!(p.per_joint, vec![2.0, 3.0]);
}

fn textbook_options() -> DesignOptions {
    DesignOptions {
        closed_loop_matrix: Some(Linearization::corollary2(&ct()).q),
        ..DesignOptions::new(5.0)
    }
}

/// Algorithm 1 on the textbook arm with Corollary 2's ITC: the exponential branch.
#[test]
fn algorithm1_exponential_branch() {
    let d = design_ptc(textbook(), ct(), &[0.0; 2], &[0.0; 2], &textbook_options()).unwrap();
    let r = &d.report;
    assert_eq!(r.branch, Branch::Exponential);
    assert!(r.exponentially_stable);
    match r.mapping {
        MappingSpec::Exponential { alpha, x_norm } => {
            assert!((x_norm - 1.140_869_6).abs() < 1e-6);
            assert!((alpha - x_norm / 5.0).abs() < 1e-15);
        }
        ref m => panic!("{m:?}"),
    }
    assert!(r.assumption.holds, "{}", r.assumption);
    assert!((r.epsilon - 5.0 / 400.0).abs() < 1e-9, "{}", r.epsilon);
    assert_eq!(r.sigma, None);
    assert!(r.peak_torque().value > 39.0);
    let text = r.to_string();
    for s in [
        "eigenvalues of Q",
        "‖X‖",
        "α = ",
        "ε = ",
        "σ",
        "peak torque",
        "Assumption 1",
    ] {
        assert!(text.contains(s), "missing {s} in\n{text}");
    }
    // the designed PTC reaches the goal by the switching time, with the predicted peak torque
    let mut ptc = d.ptc;
    let sol = sim_ptc(&textbook(), &mut ptc, 5.0, 0.005, vec![5.0 - r.epsilon]);
    let k = sol
        .trajectory
        .t
        .iter()
        .position(|&t| t >= 5.0 - r.epsilon)
        .unwrap();
    let q = sol.trajectory.q_at(k);
    assert!((q[0] - GOAL[0]).abs() < 1e-8 && q[1].abs() < 1e-8);
    let sim_peak = (0..=k)
        .flat_map(|j| sol.trajectory.u_at(j).iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    assert!((sim_peak - r.peak_torque().value).abs() < 1e-3 * sim_peak);
}

/// A torque limit below the free peak moves the switch earlier: the smallest ε that keeps it.
/// With τ = 1 s (≤ 2‖X‖, so steps 3-4 choose eq. 29) the PTC torque peaks late, near the switch.
#[test]
fn algorithm1_epsilon_from_torque_limit() {
    let free = design_ptc(
        textbook(),
        ct(),
        &[0.0; 2],
        &[0.0; 2],
        &DesignOptions::new(1.0),
    )
    .unwrap();
    assert_eq!(free.report.branch, Branch::FamilySearch);
    let peak = free.report.peak_torque().value;
    assert!(
        free.report.peak_torque().at > 0.5,
        "{:?}",
        free.report.peak_torque()
    );
    let limit = 45.0;
    assert!(limit < peak);
    let opts = DesignOptions {
        torque_limit: Some(limit),
        ..DesignOptions::new(1.0)
    };
    let d = design_ptc(textbook(), ct(), &[0.0; 2], &[0.0; 2], &opts).unwrap();
    let r = &d.report;
    assert!(r.epsilon > free.report.epsilon);
    assert!(r.peak_torque().value <= limit);
    assert!(
        r.peak_torque().value > 0.95 * limit,
        "{}",
        r.peak_torque().value
    );
    assert!(r.epsilon_rule.contains("torque limit"));
    // the direct simulation stays under the limit up to the switch
    let mut ptc = d.ptc;
    let ts = r.t_switch().unwrap();
    let sol = sim_ptc(&textbook(), &mut ptc, 1.5, 0.0005, vec![ts]);
    let sim_peak = (0..sol.trajectory.len())
        .filter(|&j| sol.trajectory.t[j] <= ts)
        .flat_map(|j| sol.trajectory.u_at(j).iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    assert!(sim_peak <= limit * (1.0 + 1e-6), "{sim_peak} > {limit}");
    // with an accuracy: σ = A
    let opts = DesignOptions {
        accuracy: Some(1e-4),
        ..textbook_options()
    };
    let d = design_ptc(textbook(), ct(), &[0.0; 2], &[0.0; 2], &opts).unwrap();
    assert_eq!(d.report.sigma, Some(1e-4));
    assert_eq!(d.report.predicted.switch_kind, Some(SwitchKind::State));
    // too low: below the initial torque
    let opts = DesignOptions {
        torque_limit: Some(10.0),
        ..textbook_options()
    };
    match design_ptc(textbook(), ct(), &[0.0; 2], &[0.0; 2], &opts) {
        Err(Error::InvalidParameter { field, allowed, .. }) => {
            assert_eq!(field, "torque_limit");
            assert!(allowed.contains("39."), "{allowed}");
        }
        other => panic!("{:?}", other.map(|d| d.report)),
    }
}

/// Numerical linearisation (no exact Q) of the paper's nonlinear ITC with τ = 20 s: τ ≤ 2‖X‖, so
/// eq. A-7 has no K1 member and the family search runs.
#[test]
fn algorithm1_family_search_for_the_paper_itc() {
    let opts = DesignOptions {
        itc_horizon: Some(400.0),
        ..DesignOptions::new(20.0)
    };
    let d = design_ptc(
        TwoLinkPaper::default(),
        paper_itc(),
        &[0.0; 2],
        &[0.0; 2],
        &opts,
    )
    .unwrap();
    let r = &d.report;
    assert!(r.exponentially_stable);
    assert!(r.godunov.as_ref().unwrap().x_norm > 10.0);
    assert_eq!(r.branch, Branch::FamilySearch);
    assert!(r.assumption.holds);
    assert!(!r.candidates.is_empty());
    check_k1(d.ptc.kappa().as_ref()).unwrap();
}

/// A user-defined ITC that destabilises the goal.
struct Unstable;
impl Itc<TwoLinkPlanar> for Unstable {
    fn dof(&self) -> usize {
        2
    }
    fn goal(&self) -> Option<&[f64]> {
        Some(&GOAL)
    }
    fn add_torque(&mut self, m: &mut TwoLinkPlanar, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let mut g = [0.0; 2];
        m.gravity(q, &mut g);
        for i in 0..2 {
            out[i] += g[i] + 2.0 * (q[i] - GOAL[i]) - qd[i];
        }
    }
}

#[test]
fn algorithm1_bad_inputs() {
    match design_ptc(
        textbook(),
        Unstable,
        &[0.0; 2],
        &[0.0; 2],
        &DesignOptions::new(5.0),
    ) {
        Err(Error::NotHurwitz {
            max_real_part,
            field,
        }) => {
            assert!(max_real_part > 0.1);
            assert!(field.contains("eigenvalues"));
        }
        other => panic!("{:?}", other.map(|d| d.report)),
    }
    // slow ITC, short τ, short horizon: no candidate satisfies Assumption 1
    let opts = DesignOptions {
        itc_horizon: Some(10.0),
        ..DesignOptions::new(1.0)
    };
    match design_ptc(
        TwoLinkPaper::default(),
        paper_itc(),
        &[0.0; 2],
        &[0.0; 2],
        &opts,
    ) {
        Err(Error::Numerical { context, reason }) => {
            assert!(context.contains("Assumption 1"));
            assert!(
                reason.contains("eq. 29") && reason.contains("ratio"),
                "{reason}"
            );
        }
        other => panic!("{:?}", other.map(|d| d.report)),
    }
    // goal not an equilibrium
    let pd = PdGravity::diagonal(&[-1.0, -1.0], &[-1.0, -1.0], &[0.0, 0.0], false).unwrap();
    match design_ptc(
        TwoLinkPaper::default(),
        pd,
        &[0.0; 2],
        &[0.0; 2],
        &DesignOptions::new(5.0),
    ) {
        Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, "itc.goal"),
        other => panic!("{:?}", other.map(|d| d.report)),
    }
    assert!(design_ptc(
        textbook(),
        ct(),
        &[0.0; 3],
        &[0.0; 2],
        &DesignOptions::new(5.0)
    )
    .is_err());
    assert!(design_ptc(
        textbook(),
        ct(),
        &[0.0; 2],
        &[0.0; 2],
        &DesignOptions::new(-1.0)
    )
    .is_err());
}

/// Eq. A-7 with `α ∈ [0.25, 0.5)` is not covered by Lemma A-1 for the `q̈` condition: on the
/// textbook arm with computed torque `P = −I`, `D = −10 I` and `τ = 12 s` (`α = 0.43`) Assumption 1
/// fails numerically, and the design must not take eq. A-7 because the closed loop is exactly
/// linear; the PTC it takes instead is 45 times closer to the goal at its switch than eq. A-7's.
#[test]
fn algorithm1_checks_assumption1_even_for_an_exact_linear_closed_loop() {
    let slow = || ComputedTorque::diagonal(&[-1.0, -1.0], &[-10.0, -10.0], &GOAL).unwrap();
    let d = design_ptc(
        textbook(),
        slow(),
        &[0.0; 2],
        &[0.0; 2],
        &DesignOptions::new(12.0),
    )
    .unwrap();
    let r = &d.report;
    let a7 = &r.candidates[0];
    match a7.mapping {
        MappingSpec::Exponential { alpha, .. } => assert!(alpha > 0.25 && alpha < 0.5, "{alpha}"),
        ref m => panic!("{m:?}"),
    }
    assert!(!a7.assumption.holds);
    assert_eq!(r.branch, Branch::FamilySearch);
    assert!(r.assumption.holds);
    assert!(r.to_string().contains("α = 0.429126 ∈ [0.25, 0.5)"), "{r}");
    // the PTC's error at its switch (each with its own ε: κ̇(τ − ε) = 400): the design's, and
    // eq. A-7's
    let at_switch = |kappa: Box<dyn ptc::mapping::TimeScale>| {
        let (mut lo, mut hi) = (0.0, 12.0);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if kappa.kappa_dot(m) <= 400.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        let eps = 12.0 - lo;
        let mut ptc =
            PrescribedTime::new(textbook(), slow(), kappa, 0.0, Switching::time(eps)).unwrap();
        let ts = 12.0 - eps;
        let opts = SimOptions {
            t_end: ts,
            tol: tight(),
            ..SimOptions::default()
        };
        let sol = simulate(
            &mut textbook(),
            &mut ptc,
            &NoDisturbance { n: 2 },
            &[0.0; 2],
            &[0.0; 2],
            &opts,
        )
        .unwrap();
        let q = sol.trajectory.q_at(sol.trajectory.len() - 1);
        ((q[0] - GOAL[0]).powi(2) + (q[1] - GOAL[1]).powi(2)).sqrt()
    };
    let designed = at_switch(r.mapping.build(12.0).unwrap());
    let exponential = at_switch(a7.mapping.build(12.0).unwrap());
    // measured: 2.4e-5 rad against 1.1e-3 rad
    assert!(designed < 1e-4, "{designed}");
    assert!(exponential > 10.0 * designed, "{exponential} vs {designed}");
}
