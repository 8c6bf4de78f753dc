//! One disturbed PTC run of the paper's example (`paper-fig2`, seed 1, 50 s, rtol 1e-8, atol
//! 1e-10), as the simulation bench runs it: its work (steps and right-hand-side evaluations
//! before and after switching), the state at `τ − ε`, `τ` and the end, and the accepted steps per
//! 10 ms disturbance sample, by second. For profiling (`valgrind --tool=callgrind`):
//! `cargo run --release -p ptc --example fig2_run -- [repeats] [steps|scenario]` (`steps`: also
//! the accepted steps per sample, from a second run that keeps its steps; `scenario`: the case
//! built from the scenario file as `ptc run` builds it, timed only; `end`: the same run with
//! outputs only at `0`, `19`, `20` and `50` s, as the study's Monte Carlo runs and
//! `scripts/bench-numba.py`'s loop keep them, timed).

use ptc::control::*;
use ptc::plant::TwoLinkPaper;
use ptc::sim::*;

#[path = "../benches/fixtures/mod.rs"]
mod fixtures;
use fixtures::{paper_disturbance, paper_itc, paper_ptc};

fn run(keep_steps: bool) -> Solution {
    run_with(keep_steps, None)
}

/// [`run`] with outputs only at `0`, `19`, `20` and `50` s (no output rows on the grid).
fn run_end_only() -> Solution {
    run_opts(false, None, 50.0)
}

/// [`run`] with another method and tolerances (`(method, rtol, atol)`).
fn run_with(keep_steps: bool, method: Option<(Method, f64, f64)>) -> Solution {
    run_opts(keep_steps, method, 0.01)
}

/// [`run_with`] on an output grid of spacing `output_dt` (s).
fn run_opts(keep_steps: bool, method: Option<(Method, f64, f64)>, output_dt: f64) -> Solution {
    let d = paper_disturbance(1);
    let mut plant = TwoLinkPaper::default();
    let mut opts = SimOptions {
        t_end: 50.0,
        output_dt,
        extra_outputs: vec![19.0, 20.0],
        keep_steps,
        ..SimOptions::default()
    };
    if let Some((m, rtol, atol)) = method {
        opts.method = m;
        opts.tol = integrate::Tolerances { rtol, atol };
    } else if let Ok(m) = std::env::var("PTC_METHOD") {
        // another method at the same tolerances, for comparisons
        opts.method = match m.as_str() {
            "dopri5" => Method::Dopri5,
            "rodas4" => Method::Rodas4,
            "exprb32" => Method::Exprb32,
            "exprb2" => Method::Exprb2,
            "auto" => Method::Auto,
            other => panic!("PTC_METHOD: unknown method {other:?}"),
        };
    }
    if std::env::var_os("PTC_ITC").is_some() {
        // the ITC alone (`PTC_ITC=1 ... steps`: its steps per sample)
        let mut c = ItcController::new(TwoLinkPaper::default(), paper_itc()).unwrap();
        return simulate(&mut plant, &mut c, &d, &[0.0, 0.0], &[0.0, 0.0], &opts).unwrap();
    }
    let mut c = paper_ptc();
    simulate(&mut plant, &mut c, &d, &[0.0, 0.0], &[0.0, 0.0], &opts).unwrap()
}

/// The same case built from the scenario file, as `ptc run` runs it (the ITC's with `itc`).
fn run_scenario(controller: ptc::scenario::ControllerKind) -> Solution {
    let mut text = ptc::scenario::builtin_text("paper-fig2")
        .expect("built-in scenario")
        .to_string();
    // PTC_METHOD / PTC_RTOL: another method or tolerance, for comparisons
    if let Ok(m) = std::env::var("PTC_METHOD") {
        text = text.replace("method = \"auto\"", &format!("method = \"{m}\""));
    }
    if let Ok(r) = std::env::var("PTC_RTOL") {
        text = text.replace("rtol = 1e-8", &format!("rtol = {r}"));
    }
    let built = ptc::scenario::Scenario::from_toml_str(&text)
        .and_then(|s| s.build())
        .expect("built-in scenario");
    let case = ptc::study::Case {
        controller,
        disturbed: true,
        index: Some(0),
        seed: Some(1),
    };
    ptc::study::run_case(&built, &case, false)
        .expect("run")
        .solution
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .map_or(1, |s| s.parse().expect("repeats: a whole number"));
    let mode = std::env::args().nth(2);
    if let Some(kind) = match mode.as_deref() {
        Some("scenario") => Some(ptc::scenario::ControllerKind::Ptc),
        Some("itc") => Some(ptc::scenario::ControllerKind::Itc),
        _ => None,
    } {
        let mut best = f64::INFINITY;
        for _ in 0..repeats {
            let start = std::time::Instant::now();
            let sol = run_scenario(kind);
            best = best.min(start.elapsed().as_secs_f64());
            assert!(sol.status.failure().is_none());
        }
        let sol = run_scenario(kind);
        println!("scenario path, min seconds per run: {best:e}");
        println!("stats: {:?}", sol.stats);
        println!("integrators: {:?}", sol.integrators);
        let tr = &sol.trajectory;
        println!(
            "end: q = {:?}, dq = {:?}",
            tr.q_at(tr.t.len() - 1),
            tr.qd_at(tr.t.len() - 1)
        );
        return;
    }
    let end_only = mode.as_deref() == Some("end");
    let one = || if end_only { run_end_only() } else { run(false) };
    let mut best = f64::INFINITY;
    let mut sol = one();
    for _ in 1..repeats {
        let start = std::time::Instant::now();
        sol = one();
        best = best.min(start.elapsed().as_secs_f64());
    }
    if repeats > 1 {
        println!("min seconds per run: {best:e}");
    }
    println!("stats: {:?}", sol.stats);
    println!("integrators: {:?}", sol.integrators);
    let tr = &sol.trajectory;
    for target in [19.0, 20.0, 50.0] {
        let k =
            tr.t.iter()
                .position(|&t| t == target)
                .expect("output instant");
        println!("t = {target}: q = {:?}, dq = {:?}", tr.q_at(k), tr.qd_at(k));
    }
    if std::env::args().nth(2).as_deref() == Some("accuracy") {
        // against Dormand–Prince at rtol 1e-13, atol 1e-15 throughout
        let reference = run_with(false, Some((Method::Dopri5, 1e-13, 1e-15)));
        let (a, b) = (&sol.trajectory, &reference.trajectory);
        assert_eq!(a.t, b.t, "output grids");
        for (from, to) in [(0.0, 10.0), (10.0, 15.0), (15.0, 19.0), (19.0, 50.0)] {
            let (mut dq, mut dv) = (0.0f64, 0.0f64);
            for k in (0..a.len()).filter(|&k| a.t[k] >= from && a.t[k] <= to) {
                for i in 0..a.n {
                    dq = dq.max((a.q_at(k)[i] - b.q_at(k)[i]).abs());
                    dv = dv.max((a.qd_at(k)[i] - b.qd_at(k)[i]).abs());
                }
            }
            println!("t in [{from}, {to}]: max |Δq| = {dq:.2e} rad, max |Δq̇| = {dv:.2e} rad/s");
        }
        return;
    }
    if std::env::args().nth(2).as_deref() != Some("steps") {
        return;
    }
    let h = run(true).steps.expect("steps kept");
    let times = h.times();
    let mut per_second = vec![0usize; 50];
    for w in times.windows(2) {
        per_second[(w[0] as usize).min(49)] += 1;
    }
    println!("accepted steps per 10 ms sample, by second:");
    for (s, k) in per_second.iter().enumerate() {
        print!("{s}:{:.2} ", *k as f64 / 100.0);
    }
    println!();
}
