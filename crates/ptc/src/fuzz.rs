//! Whole-input checks: the functions the fuzz targets (`fuzz/fuzz_targets/*.rs`) call, and the
//! test that replays their corpora (`tests/suite/fuzz_corpus.rs`) calls too.
//!
//! Each takes arbitrary bytes, feeds them through one reader of user input and what follows it,
//! and returns normally whatever the input — an error is a fine outcome. It panics only on a
//! defect: a panic inside the library, or a result that the reader's contract rules out (a
//! model accepted whose `M`, `C` or `g` is not finite, a table accepted that interpolates to a
//! non-finite value, ...).

use crate::plant::EulerLagrange;
use crate::scenario::{DisturbanceSpec, PlantSpec, Scenario};
use crate::sim::disturbance::{Disturbance, PiecewiseLinear};
use nalgebra::DMatrix;

/// TOML → [`Scenario`] → [`Scenario::build`] → a short study (at most 300 steps per run, at
/// most two disturbed runs, a coarse output grid). Scenarios that name files other than the
/// built-in robots are only parsed: the check reads nothing from the file system.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut sc) = Scenario::from_toml_str(text) else {
        return;
    };
    let reads_files =
        |p: &PlantSpec| matches!(p, PlantSpec::Urdf { file, .. } if !file.starts_with("builtin:"));
    if reads_files(&sc.plant)
        || sc.nominal.as_ref().is_some_and(reads_files)
        || matches!(sc.disturbance, DisturbanceSpec::Csv { .. })
    {
        return;
    }
    if let Ok(toml) = sc.to_toml() {
        // `ptc design` writes scenarios this way: what it writes must read back.
        if let Err(e) = Scenario::from_toml_str(&toml) {
            panic!("a scenario written as TOML does not read back: {e}\n{toml}");
        }
    }
    if sc.build().is_err() {
        return;
    }
    // Short: fewer steps, runs and output instants (each only lowers what the build checked).
    let s = &mut sc.simulation;
    s.max_steps = s.max_steps.min(300);
    s.output_dt = s.output_dt.max((s.t_end - s.t0) / 50.0);
    sc.monte_carlo.runs = sc.monte_carlo.runs.min(2);
    sc.monte_carlo.figure_runs = sc.monte_carlo.figure_runs.min(2);
    if let DisturbanceSpec::IntegratedNoise { sample_period, .. }
    | DisturbanceSpec::Wiener { sample_period, .. } = &mut sc.disturbance
    {
        *sample_period = sample_period.max((sc.simulation.t_end - sc.simulation.t0) / 1000.0);
    }
    let Ok(built) = sc.build() else {
        return;
    };
    let Ok(result) = crate::study::run(&built, &crate::study::StudyOptions::default()) else {
        return;
    };
    for c in &result.cases {
        let t = &c.solution.trajectory.t;
        assert!(
            t.windows(2).all(|w| w[0] <= w[1]),
            "output instants in order"
        );
    }
}

/// URDF text → [`crate::plant::urdf::RobotModel`] → `M`, `C`, `g` at a few states, which must
/// be finite (and `M` symmetric) when the model is accepted.
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = crate::plant::urdf::RobotModel::from_urdf_str(text) else {
        return;
    };
    let n = model.dof();
    let _ = model.joint_names();
    let mut robot = crate::plant::urdf::Robot::new(model);
    let mut m = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let mut g = vec![0.0; n];
    for (qs, vs) in [(0.0, 0.0), (0.3, -0.7), (-1.2, 2.0)] {
        let q: Vec<f64> = (0..n).map(|i| qs * (1.0 + 0.1 * i as f64)).collect();
        let v: Vec<f64> = (0..n).map(|i| vs * (1.0 - 0.05 * i as f64)).collect();
        robot.mass_matrix(&q, &mut m);
        robot.coriolis_matrix(&q, &v, &mut c);
        robot.gravity(&q, &mut g);
        assert!(m.iter().all(|x| x.is_finite()), "M finite");
        assert!(c.iter().all(|x| x.is_finite()), "C finite");
        assert!(g.iter().all(|x| x.is_finite()), "g finite");
        let scale = m.amax().max(1.0);
        assert!((&m - m.transpose()).amax() <= 1e-9 * scale, "M symmetric");
    }
}

/// Disturbance CSV text → [`PiecewiseLinear::from_csv`] for 1 to 3 joints; an accepted table
/// must evaluate to finite values, before, inside and after its samples.
pub fn disturbance_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for n in 1..=3 {
        let Ok(table) = PiecewiseLinear::from_csv(text, n) else {
            continue;
        };
        // not empty: `PiecewiseLinear::new` refuses a table without samples
        let t = table.times();
        let (a, b) = (t[0], t[t.len() - 1]);
        let mut out = vec![0.0; n];
        for x in [a - 1.0, a, 0.5 * (a + b), b, b + 1.0, f64::MAX, f64::MIN] {
            table.eval(x, &mut out);
            assert!(out.iter().all(|v| v.is_finite()), "d({x}) finite");
            let _ = table.next_kink(x);
        }
    }
}

/// Reference JSON text → [`crate::plant::urdf::reference::Reference`] → compared with the
/// built-in double pendulum (whose joints a fuzzed reference may name); an accepted reference
/// has samples and a report whose errors are numbers or NaN that fails.
pub fn reference_json(data: &[u8]) {
    use crate::plant::urdf::reference::{check, Reference};
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(r) = Reference::from_json_str(text) else {
        return;
    };
    assert!(!r.samples.is_empty(), "an accepted reference has samples");
    let model = crate::plant::urdf::RobotModel::builtin("double-pendulum")
        .expect("the built-in double pendulum loads");
    if let Ok(rep) = check(&model, &r, 1e-9) {
        for e in [rep.m, rep.g, rep.nle, rep.tau, rep.cv] {
            assert!(e.is_nan() || e >= 0.0, "a relative error is >= 0 or NaN");
            if e.is_nan() {
                assert!(!rep.passed(1e-9), "a NaN error fails the check");
            }
        }
    }
}
