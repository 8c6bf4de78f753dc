//! The PTC in a sampled loop: the zero-order-hold discretisation, the spectral-radius verdict of
//! the design tools against sampled-data simulations, and the sampled simulator itself.

use nalgebra::DMatrix;
use ptc::design::{sampled_closed_loop, spectral_radius, zoh_discretize};
use ptc::scenario::{SamplingSpec, Scenario, VelocitySpec};
use ptc::sim::{simulate_sampled, Failure, Sampling, Status, VelocitySource};
use ptc::study::error_at;
use rand::{Rng, SeedableRng};

/// `e^{M}` by scaling and squaring of a Taylor series (independent of nalgebra's Padé).
fn expm_taylor(m: &DMatrix<f64>) -> DMatrix<f64> {
    let norm = m.abs().row_sum().max();
    let s = (norm.max(1e-300).log2().ceil() + 1.0).max(0.0) as i32;
    let a = m / 2f64.powi(s);
    let n = m.nrows();
    let mut term = DMatrix::<f64>::identity(n, n);
    let mut sum = term.clone();
    for k in 1..40 {
        term = &term * &a / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[test]
fn zoh_discretisation_matches_an_independent_matrix_exponential() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for _ in 0..20 {
        let nx = rng.gen_range(1..6);
        let nu = rng.gen_range(1..4);
        let a = DMatrix::from_fn(nx, nx, |_, _| rng.gen_range(-50.0..50.0));
        let b = DMatrix::from_fn(nx, nu, |_, _| rng.gen_range(-5.0..5.0));
        let t = rng.gen_range(1e-4..2e-2);
        let (phi, gamma) = zoh_discretize(&a, &b, t);
        let phi_ref = expm_taylor(&(&a * t));
        // Γ = Σ A^k T^{k+1}/(k+1)! B, from the series of the block exponential
        let mut big = DMatrix::zeros(nx + nu, nx + nu);
        big.view_mut((0, 0), (nx, nx)).copy_from(&(&a * t));
        big.view_mut((0, nx), (nx, nu)).copy_from(&(&b * t));
        let gamma_ref = expm_taylor(&big).view((0, nx), (nx, nu)).into_owned();
        let scale = phi_ref.abs().max().max(1.0);
        assert!((&phi - &phi_ref).abs().max() < 1e-12 * scale, "Φ");
        assert!(
            (&gamma - &gamma_ref).abs().max() < 1e-12 * gamma_ref.abs().max().max(1e-3),
            "Γ"
        );
    }
}

#[test]
fn a_delayed_scalar_loop_has_the_roots_of_its_characteristic_polynomial() {
    // x_{j+1} = φ x_j + γ k x_{j−1}: z² − φ z − γ k = 0
    let (phi, gamma, k) = (0.9, 0.5, -0.8);
    let m = sampled_closed_loop(
        &DMatrix::from_element(1, 1, phi),
        &DMatrix::from_element(1, 1, gamma),
        &DMatrix::from_element(1, 1, k),
        1,
    );
    let disc: f64 = phi * phi + 4.0 * gamma * k;
    let rho = if disc >= 0.0 {
        ((phi + disc.sqrt()) / 2.0)
            .abs()
            .max(((phi - disc.sqrt()) / 2.0).abs())
    } else {
        (-gamma * k).sqrt()
    };
    assert!((spectral_radius(&m) - rho).abs() < 1e-12);
    let m0 = sampled_closed_loop(
        &DMatrix::from_element(1, 1, phi),
        &DMatrix::from_element(1, 1, gamma),
        &DMatrix::from_element(1, 1, k),
        0,
    );
    assert!((spectral_radius(&m0) - (phi + gamma * k).abs()).abs() < 1e-15);
}

fn paper_sampled(period: f64, delay: usize, epsilon: Option<f64>) -> Scenario {
    let mut sc = Scenario::builtin("paper-fig2").unwrap();
    sc.simulation.t_end = 21.0;
    if let Some(e) = epsilon {
        sc.ptc.switching.epsilon = Some(e);
    }
    sc.sampling = Some(SamplingSpec {
        period,
        delay,
        resolution: vec![],
        velocity: VelocitySpec::Measured,
        filter: None,
        position_noise: 0.0,
        velocity_noise: 0.0,
        jitter: 0.0,
    });
    sc
}

/// The nominal sampled PTC: its error at τ, or the failure.
fn sampled_run(sc: &Scenario) -> Result<f64, Failure> {
    let built = sc.build().unwrap();
    let mut c = built.ptc_controller().unwrap();
    let mut p = built.plant().clone();
    let s = built.sampling(1).unwrap();
    let sol = simulate_sampled(
        &mut p,
        &mut c,
        &built.no_disturbance(),
        built.q0(),
        built.dq0(),
        built.sim_options(),
        &s,
    )
    .unwrap();
    match sol.status {
        Status::Completed => Ok(error_at(&sol.trajectory, built.goal(), built.t_tau()).unwrap()),
        Status::Failed(f) => Err(f),
    }
}

#[test]
fn the_verdict_agrees_with_the_sampled_simulation_on_both_sides_of_the_limit() {
    // the paper's example after switching: fastest mode near −2090 1/s, so T ≈ 2/2090 s is the
    // limit without delay
    for (period, delay, stable) in [
        (2.5e-4, 0, true),
        (9e-4, 0, true),
        (1e-3, 0, false),
        (2e-3, 0, false),
        (2.5e-4, 1, true),
        (5e-4, 1, false),
    ] {
        let sc = paper_sampled(period, delay, None);
        let a = sc
            .build()
            .unwrap()
            .analyze_sampling(period, delay, 0.02)
            .unwrap();
        assert_eq!(a.stable, stable, "T = {period}, delay {delay}: {a:?}");
        assert_eq!(a.stable, a.spectral_radius_after_switch < 1.0);
        match sampled_run(&sc) {
            Ok(e) => assert!(stable && e < 1e-8, "T = {period}: converged to {e}"),
            Err(f) => assert!(!stable && f.t() < 21.0, "T = {period}: {f}"),
        }
        // the ε the design proposes (with the margin where one is reachable, else 10 % above the
        // stability limit, as `ptc design` does) is stable in simulation too
        let lim = a
            .unstable_below_epsilon
            .expect("the gains grow without bound");
        let eps = a.smallest_epsilon.unwrap_or(1.1 * lim);
        assert!(eps > lim && eps < 20.0, "{eps} {lim}");
        let b = paper_sampled(period, delay, Some(eps))
            .build()
            .unwrap()
            .analyze_sampling(period, delay, 0.02)
            .unwrap();
        assert!(b.stable, "{b:?}");
        if a.smallest_epsilon.is_some() {
            assert!(b.spectral_radius_after_switch <= 0.98 + 1e-9, "{b:?}");
        }
        let e = sampled_run(&paper_sampled(period, delay, Some(eps)))
            .unwrap_or_else(|f| panic!("T = {period}, ε = {eps}: {f}"));
        assert!(e < 1e-8, "{e}");
        // and a switch later than the stability limit is unstable
        let c = paper_sampled(period, delay, Some(0.9 * lim));
        assert!(
            !c.build()
                .unwrap()
                .analyze_sampling(period, delay, 0.02)
                .unwrap()
                .stable
        );
        assert!(sampled_run(&c).is_err(), "T = {period}, ε = {}", 0.9 * lim);
    }
}

#[test]
fn sampled_runs_are_reproducible_and_their_sensors_matter() {
    let mut sc = paper_sampled(2.5e-4, 0, None);
    if let Some(s) = &mut sc.sampling {
        s.resolution = vec![1e-5];
        s.velocity = VelocitySpec::Difference;
        s.filter = Some(1e-3);
        s.position_noise = 1e-6;
        s.jitter = 2e-5;
    }
    let built = sc.build().unwrap();
    let run = |seed: u64| {
        let mut c = built.ptc_controller().unwrap();
        let mut p = built.plant().clone();
        simulate_sampled(
            &mut p,
            &mut c,
            &built.no_disturbance(),
            built.q0(),
            built.dq0(),
            built.sim_options(),
            &built.sampling(seed).unwrap(),
        )
        .unwrap()
    };
    let (a, b, c) = (run(1), run(1), run(2));
    assert_eq!(a.trajectory, b.trajectory);
    assert_ne!(a.trajectory, c.trajectory);
    // the encoder and the noise limit the accuracy: near the resolution, not at round-off
    let e = error_at(&a.trajectory, built.goal(), built.t_tau()).unwrap();
    assert!(e > 1e-9 && e < 1e-3, "{e}");
}

#[test]
fn bad_sampling_parameters_name_their_field() {
    let base = Sampling::ideal(1e-3);
    for (s, field) in [
        (
            Sampling {
                period: 0.0,
                ..base.clone()
            },
            "sampling.period",
        ),
        (
            Sampling {
                jitter: 6e-4,
                ..base.clone()
            },
            "sampling.jitter",
        ),
        (
            Sampling {
                resolution: vec![1e-3, 1e-3, 1e-3],
                ..base.clone()
            },
            "sampling.resolution",
        ),
        (
            Sampling {
                position_noise: -1.0,
                ..base.clone()
            },
            "sampling.position_noise",
        ),
        (
            Sampling {
                velocity: VelocitySource::BackwardDifference { filter: Some(0.0) },
                ..base.clone()
            },
            "sampling.filter",
        ),
    ] {
        let e = s.validate(2).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
    let mut sc = paper_sampled(1e-3, 0, None);
    sc.ptc.switching.epsilon = None;
    sc.ptc.switching.sigma = Some(1e-6);
    let e = sc.build().unwrap_err();
    assert!(e.to_string().contains("ptc.switching.epsilon"), "{e}");
}

#[test]
fn the_step_budget_stops_a_sampled_run_with_its_trajectory() {
    // a diverging loop (1 kHz, paper's ε) with a small budget stops on the budget, not later
    let mut sc = paper_sampled(1e-3, 0, None);
    sc.simulation.max_steps = 2000;
    let built = sc.build().unwrap();
    let mut c = built.ptc_controller().unwrap();
    let mut p = built.plant().clone();
    let sol = simulate_sampled(
        &mut p,
        &mut c,
        &built.no_disturbance(),
        built.q0(),
        built.dq0(),
        built.sim_options(),
        &built.sampling(1).unwrap(),
    )
    .unwrap();
    match &sol.status {
        Status::Failed(Failure::StepBudget { t, steps }) => {
            assert_eq!(*steps, 2000);
            assert!(*t > 19.0 && *t < 21.0, "{t}");
        }
        s => panic!("{s}"),
    }
    assert!(sol.trajectory.len() > 1900);
}
